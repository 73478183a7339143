//! `scenes/whitted.ron --spp 16` against an independent renderer's image of
//! ../shared/scenes/whitted1980.json (same meaning, same 4x4 sub-pixel grid).

mod common;

use wavetrace::image_io::read_image;
use wavetrace::render_scene;

#[test]
fn whitted_matches_independent_reference() {
    let Some(shared) = common::shared("the whitted1980 reference comparison") else {
        return;
    };
    let reference = read_image(&shared.join("scenes/whitted1980.ref16.exr")).unwrap();
    let mut scene = common::scene("whitted.ron");
    scene.settings.samples_per_pixel = 16;
    assert_eq!((scene.settings.width, scene.settings.height), (640, 480));
    let frame = render_scene(&mut scene, &|_| {});
    assert_eq!((reference.width, reference.height), (640, 480));

    let n = reference.pixels.len();
    let mut max_err = 0.0f32;
    let mut over_1e3 = 0;
    let mut over_1e2 = 0;
    let mut sum_sq = 0.0f64;
    for (a, b) in frame.film.pixels.iter().zip(&reference.pixels) {
        let e = (*a - *b).abs().max_element();
        max_err = max_err.max(e);
        sum_sq += (e as f64).powi(2);
        if e > 1e-3 {
            over_1e3 += 1;
        }
        if e > 1e-2 {
            over_1e2 += 1;
        }
    }
    let rmse = (sum_sq / n as f64).sqrt();
    eprintln!(
        "vs reference: rmse {rmse:.3e}, max {max_err:.3e}, {over_1e3} px > 1e-3, {over_1e2} px > 1e-2"
    );
    // Float noise everywhere but on silhouettes and in the two bands where
    // the glass sphere minifies the far checkerboard to many cells per
    // pixel: there, which cell a sample lands in depends on the renderer's
    // ray-offset scheme (moving our offsets to a fixed 1e-4 along the normal
    // halves the count). Those bands hold under 1% of the image.
    assert!(
        over_1e3 * 100 <= n,
        "{over_1e3} pixels differ by more than 1e-3"
    );
    assert!(
        over_1e2 * 200 <= n,
        "{over_1e2} pixels differ by more than 1e-2"
    );
    assert!(rmse < 2e-3, "rmse {rmse}");
}
