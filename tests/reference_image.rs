//! `scenes/whitted.ron --spp 16` against an independent renderer's image of
//! ../shared/scenes/whitted1980.json (same meaning, same 4x4 sub-pixel grid).

mod common;

use glam::DVec3;
use wavetrace::image_io::read_image;
use wavetrace::render_scene;

/// Whether the camera ray through pixel (x, y)'s centre passes within
/// `margin * r` of the glass sphere (centre (0.8, 0.75, -0.6), r 0.75), or
/// sees it in the mirror sphere's reflection: the footprint where rays
/// bounce inside glass and each renderer's ray-offset scheme decides
/// which cell of the minified checkerboard a sample lands in.
fn sees_glass(x: u32, y: u32, margin: f64) -> bool {
    let pos = DVec3::new(0.0, 1.6, -5.0);
    let f = (DVec3::new(0.0, 0.9, 0.0) - pos).normalize();
    let r = f.cross(DVec3::Y).normalize();
    let u = r.cross(f);
    let tan = 20f64.to_radians().tan();
    let (s, t) = ((x as f64 + 0.5) / 640.0, (y as f64 + 0.5) / 480.0);
    let d =
        (f + (2.0 * s - 1.0) * tan * (640.0 / 480.0) * r + (1.0 - 2.0 * t) * tan * u).normalize();
    let near = |o: DVec3, d: DVec3, c: DVec3, rad: f64| {
        let oc = c - o;
        let along = oc.dot(d).max(0.0);
        (oc - along * d).length() < rad
    };
    let glass = DVec3::new(0.8, 0.75, -0.6);
    if near(pos, d, glass, 0.75 * margin) {
        return true;
    }
    // Reflected in the mirror sphere (centre (-0.9, 1.0, 1.2), r 1).
    let m = DVec3::new(-0.9, 1.0, 1.2);
    let oc = pos - m;
    let b = oc.dot(d);
    let disc = b * b - (oc.length_squared() - 1.0);
    if disc > 0.0 {
        let hit = pos + (-b - disc.sqrt()) * d;
        let n = (hit - m).normalize();
        let refl = d - 2.0 * d.dot(n) * n;
        return near(hit, refl, glass, 0.75 * margin);
    }
    false
}

#[test]
fn whitted_matches_independent_reference() {
    let Some(shared) = common::shared("the whitted1980 reference comparison") else {
        return;
    };
    let reference = read_image(&shared.join("scenes/whitted1980.ref16.exr")).unwrap();
    assert_eq!((reference.width, reference.height), (640, 480));
    let mut scene = common::scene("whitted.ron");
    scene.settings.samples_per_pixel = 16;
    assert_eq!((scene.settings.width, scene.settings.height), (640, 480));
    let ours = render_scene(&mut scene, &|_| {}).film;

    let (mut outside, mut outside_over, mut glass, mut glass_over, mut glass_over_1e2) =
        (0, 0, 0, 0, 0);
    let mut sum_sq = 0.0f64;
    for y in 0..480 {
        for x in 0..640 {
            let e = (ours.get(x, y) - reference.get(x, y)).abs().max_element();
            sum_sq += (e as f64).powi(2);
            if sees_glass(x, y, 1.02) {
                glass += 1;
                glass_over += (e > 1e-3) as usize;
                glass_over_1e2 += (e > 1e-2) as usize;
            } else {
                outside += 1;
                outside_over += (e > 1e-3) as usize;
            }
        }
    }
    let rmse = (sum_sq / (640.0 * 480.0)).sqrt();
    eprintln!(
        "vs reference: rmse {rmse:.3e}; outside the glass {outside_over} of {outside} pixels > 1e-3; \
         through the glass {glass_over} of {glass} > 1e-3, {glass_over_1e2} > 1e-2"
    );
    // Everywhere rays do not pass through glass: float noise but for
    // silhouette pixels, at most 0.1% of them.
    assert!(
        outside_over * 1000 <= outside,
        "{outside_over} of {outside} pixels off the glass differ by > 1e-3"
    );
    // Through the glass, each renderer's offsets decide samples in the
    // minified checkerboard bands (a fixed 1e-4 normal offset in place of
    // ours halves the count): a quarter of those pixels may differ by more
    // than 1e-3, a tenth by more than 1e-2.
    assert!(
        glass_over * 4 <= glass,
        "{glass_over} of {glass} glass pixels differ by > 1e-3"
    );
    assert!(
        glass_over_1e2 * 10 <= glass,
        "{glass_over_1e2} of {glass} glass pixels differ by > 1e-2"
    );
    assert!(rmse < 2e-3, "rmse {rmse}");
}
