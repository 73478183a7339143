//! glTF and GLB bytes through the glTF loader (as a file on its own, in a
//! scratch folder), the frame systems and a tiny render.
#![no_main]

use libfuzzer_sys::fuzz_target;

#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| {
    let dir = std::env::temp_dir().join(format!("wavetrace-fuzz-gltf-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    // GLB starts with its magic; anything else is tried as JSON.
    let name = if data.starts_with(b"glTF") { "model.glb" } else { "model.gltf" };
    let path = dir.join(name);
    if std::fs::write(&path, data).is_err() {
        return;
    }
    if let Ok(mut scene) = wavetrace::load_scene(&path) {
        common::render_small(&mut scene);
    }
});
