//! Shared by the fuzz targets: a frame small enough to render per input.

use wavetrace::Scene;

/// Runs the frame systems and renders a tiny frame, with the scene's own
/// quality knobs clamped so each input costs milliseconds.
pub fn render_small(scene: &mut Scene) {
    let s = &mut scene.settings;
    s.width = s.width.min(8);
    s.height = s.height.min(6);
    s.samples_per_pixel = s.samples_per_pixel.min(4);
    if s.grid_size() * s.grid_size() != s.samples_per_pixel {
        s.samples_per_pixel = 1;
    }
    s.max_depth = s.max_depth.min(4);
    if let Some(a) = &mut s.adaptive {
        a.max_level = a.max_level.min(2);
    }
    if s.validate().is_err() {
        return;
    }
    if let Some(a) = &scene.animation {
        let (start, end) = a.frames;
        scene.frame = Some(start + (end - start) / 2);
    }
    let frame = wavetrace::render_scene(scene, &|_| {});
    assert_eq!(frame.film.pixels.len(), (scene.settings.width * scene.settings.height) as usize);
}
