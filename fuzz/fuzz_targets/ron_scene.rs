//! RON scene text through the loader, the frame systems (BVH builds
//! included) and a tiny render. Any panic is a bug: bad text must give an
//! error.
#![no_main]

use libfuzzer_sys::fuzz_target;

#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    // The scene's folder for any glTF or mesh file it names: the fuzz
    // seeds' own folder, so relative paths resolve to files that exist.
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("seeds/ron_scene/fuzz.ron");
    if let Ok(mut scene) = wavetrace::parse_scene(text, &path) {
        common::render_small(&mut scene);
    }
});
