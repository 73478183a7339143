//! Image bytes through `compare`'s reader (PNG, EXR, HDR by the first byte
//! chosen as the extension) and the comparison metrics.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&kind, bytes)) = data.split_first() else {
        return;
    };
    let ext = ["png", "exr", "hdr"][kind as usize % 3];
    let dir = std::env::temp_dir().join(format!("wavetrace-fuzz-image-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let path = dir.join(format!("image.{ext}"));
    if std::fs::write(&path, bytes).is_err() {
        return;
    }
    if let Ok(film) = wavetrace::image_io::read_image(&path) {
        let _ = wavetrace::image_io::compare::compare(&film, &film, 0.01);
    }
});
