//! glTF import against the real sample assets in ../shared/assets/gltf
//! (skipped with a notice where that folder is absent), and against small
//! files written here for the error cases.

mod common;

use std::path::{Path, PathBuf};

use glam::Vec3;
use wavetrace::{load_scene, render_scene};

fn assets() -> Option<PathBuf> {
    common::shared("the glTF asset tests").map(|s| s.join("assets/gltf"))
}

fn all_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "gltf" || x == "glb") {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

fn render_small(path: &Path, w: u32, h: u32) -> wavetrace::Frame {
    let mut scene = load_scene(path).unwrap_or_else(|e| panic!("{e}"));
    scene.settings.width = w;
    scene.settings.height = h;
    render_scene(&mut scene, &|_| {})
}

#[test]
fn every_asset_renders_or_fails_clearly() {
    let Some(dir) = assets() else { return };
    let files = all_files(&dir);
    assert!(files.len() >= 50, "{} files", files.len());
    for f in files {
        match load_scene(&f) {
            Err(e) => {
                let msg = e.to_string();
                // Only IridescenceSuzanne may fail, and it must say why.
                assert!(
                    f.to_string_lossy().contains("IridescenceSuzanne"),
                    "{}: {msg}",
                    f.display()
                );
                assert!(
                    msg.contains("KHR_materials_iridescence")
                        && msg.contains("IridescenceSuzanne.glb"),
                    "{msg}"
                );
            }
            Ok(mut scene) => {
                assert!(
                    !f.to_string_lossy().contains("IridescenceSuzanne"),
                    "must fail"
                );
                scene.settings.width = 48;
                scene.settings.height = 36;
                let bg = scene.background;
                let frame = render_scene(&mut scene, &|_| {});
                assert_eq!(frame.stats.non_finite_pixels, 0, "{}", f.display());
                let drawn = frame
                    .film
                    .pixels
                    .iter()
                    .filter(|p| (**p - bg).abs().max_element() > 0.02)
                    .count();
                assert!(
                    drawn > 20,
                    "{}: only {drawn} pixels show the model",
                    f.display()
                );
            }
        }
    }
}

/// Mean position of the pixels that `pred` picks, in pixels.
fn centroid(film: &wavetrace::Film, pred: impl Fn(Vec3) -> bool) -> Option<(f32, f32, usize)> {
    let (mut sx, mut sy, mut n) = (0.0, 0.0, 0);
    for y in 0..film.height {
        for x in 0..film.width {
            if pred(film.get(x, y)) {
                sx += x as f32;
                sy += y as f32;
                n += 1;
            }
        }
    }
    (n > 0).then(|| (sx / n as f32, sy / n as f32, n))
}

#[test]
fn texture_coordinate_test_squares_are_where_their_labels_say() {
    let Some(dir) = assets() else { return };
    for file in [
        "TextureCoordinateTest/glTF-Binary/TextureCoordinateTest.glb",
        "TextureCoordinateTest/glTF/TextureCoordinateTest.gltf",
    ] {
        let frame = render_small(&dir.join(file), 160, 120);
        let f = &frame.film;
        // The squares: yellow "Top Left", orange-red "Top Right", blue
        // "Bottom Left", green "Bottom Right" (colours from the texture).
        let yellow = centroid(f, |c| c.x > 0.25 && c.y > 0.25 && c.z < 0.1 * c.x).unwrap();
        let red = centroid(f, |c| c.x > 0.25 && c.y < 0.5 * c.x && c.z < 0.2 * c.x).unwrap();
        let blue = centroid(f, |c| c.z > 0.2 && c.x < 0.3 * c.z && c.y < 0.6 * c.z).unwrap();
        let green = centroid(f, |c| c.y > 0.2 && c.x < 0.5 * c.y && c.z < 0.5 * c.y).unwrap();
        assert!(
            yellow.0 < red.0 && blue.0 < green.0,
            "{file}: left/right {yellow:?} {red:?} {blue:?} {green:?}"
        );
        assert!(
            yellow.1 < blue.1 && red.1 < green.1,
            "{file}: top/bottom {yellow:?} {red:?} {blue:?} {green:?}"
        );
    }
}

#[test]
fn orientation_test_arrows_point_along_their_axes() {
    let Some(dir) = assets() else { return };
    let frame = render_small(
        &dir.join("OrientationTest/glTF-Binary/OrientationTest.glb"),
        160,
        120,
    );
    let f = &frame.film;
    let (cx, cy) = (80.0, 60.0);
    // The framing camera looks from above the front-left (+z is glTF's
    // front): +y is up in the image, the +z face turns to the right and the
    // -x face to the left. The green arrow sits on +y, the blue one on +z
    // and the cyan one (the X test done with a matrix) on -x.
    let green = centroid(f, |c| c.y > 0.15 && c.x < 0.4 * c.y && c.z < 0.4 * c.y).unwrap();
    let blue = centroid(f, |c| c.z > 0.15 && c.x < 0.4 * c.z && c.y < 0.4 * c.z).unwrap();
    let cyan = centroid(f, |c| c.y > 0.15 && c.z > 0.15 && c.x < 0.4 * c.y.min(c.z)).unwrap();
    assert!(
        green.1 < cy - 10.0,
        "green (+y) arrow not above the centre: {green:?}"
    );
    assert!(
        blue.0 > cx + 10.0,
        "blue (+z) arrow not right of the centre: {blue:?}"
    );
    assert!(
        cyan.0 < cx - 10.0,
        "cyan (-x face) arrow not left of the centre: {cyan:?}"
    );
}

#[test]
fn glass_asset_refracts() {
    let Some(dir) = assets() else { return };
    let frame = render_small(
        &dir.join("TransmissionTest/glTF-Binary/TransmissionTest.glb"),
        80,
        60,
    );
    assert!(frame.stats.refraction_rays > 1000, "{}", frame.stats);
    assert!(frame.plan.refraction_wave);
}

#[test]
fn instancing_shares_one_blas() {
    let Some(dir) = assets() else { return };
    let frame = render_small(
        &dir.join("SimpleInstancing/glTF-Binary/SimpleInstancing.glb"),
        32,
        24,
    );
    assert_eq!(
        (frame.accel.blas_builds, frame.accel.tlas_instances),
        (1, 125)
    );
    // Two nodes share one mesh in SimpleMeshes.
    let frame = render_small(&dir.join("SimpleMeshes/glTF/SimpleMeshes.gltf"), 32, 24);
    assert_eq!(
        (frame.accel.blas_builds, frame.accel.tlas_instances),
        (1, 2)
    );
}

#[test]
fn cameras_points_and_lines_and_scenes() {
    let Some(dir) = assets() else { return };
    // Cameras.gltf: its first camera (aspect 1.0) decides the image shape.
    let scene = load_scene(&dir.join("Cameras/glTF/Cameras.gltf")).unwrap();
    assert_eq!((scene.settings.width, scene.settings.height), (480, 480));
    // Points and lines are skipped with a warning naming the mesh.
    let scene = load_scene(&dir.join("MeshPrimitiveModes/glTF/MeshPrimitiveModes.gltf")).unwrap();
    assert!(
        scene
            .warnings
            .iter()
            .any(|w| w.contains("Points skipped") && w.contains("mesh")),
        "{:?}",
        scene.warnings
    );
    assert!(
        scene.warnings.iter().any(|w| w.contains("Lines")),
        "{:?}",
        scene.warnings
    );
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("wavetrace-gltf-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn bad_gltf_files_fail_with_clear_errors() {
    let dir = scratch("bad");
    let base = r#"{"asset":{"version":"2.0"},"buffers":[{"byteLength":36,"uri":"URI"}]}"#;
    for (uri, expect) in [
        ("../outside.bin", "escapes the model's folder"),
        ("missing.bin", "missing.bin"),
        ("/etc/passwd", "absolute path"),
        (
            "data:application/octet-stream;base64,@@@@",
            "invalid base64",
        ),
    ] {
        let p = write(&dir, "m.gltf", &base.replace("URI", uri));
        let e = load_scene(&p).err().expect(uri).to_string();
        assert!(e.contains("m.gltf") && e.contains(expect), "{uri}: {e}");
    }
    let p = write(&dir, "garbage.glb", "glTF\u{2}\0\0\0 not really");
    let e = load_scene(&p).err().unwrap().to_string();
    assert!(e.contains("garbage.glb"), "{e}");
    let p = write(
        &dir,
        "req.gltf",
        r#"{"asset":{"version":"2.0"},"extensionsUsed":["KHR_draco_mesh_compression"],"extensionsRequired":["KHR_draco_mesh_compression"]}"#,
    );
    let e = load_scene(&p).err().unwrap().to_string();
    assert!(e.contains("KHR_draco_mesh_compression"), "{e}");
    // A RON object naming a missing glTF file names both.
    let ron = write(
        &dir,
        "s.ron",
        r#"Scene(camera: (position: (0.0, 0.0, -3.0), look_at: (0.0, 0.0, 0.0)), objects: [(name: "m", shape: Gltf(path: "nope.glb"))])"#,
    );
    let e = load_scene(&ron).err().unwrap().to_string();
    assert!(
        e.contains("s.ron") && e.contains("object \"m\"") && e.contains("nope.glb"),
        "{e}"
    );
}

#[test]
fn shipped_gltf_scene_needs_no_external_files() {
    let mut scene = common::scene("gltf_inline.ron");
    scene.settings.width = 64;
    scene.settings.height = 48;
    let frame = render_scene(&mut scene, &|_| {});
    // Two glTF meshes (tetrahedron, gem) built once each, plus the sphere.
    assert_eq!(
        (frame.accel.blas_builds, frame.accel.tlas_instances),
        (2, 3)
    );
    assert!(
        frame.stats.refraction_rays > 0,
        "the glass tetrahedron refracts"
    );
}

#[test]
fn showcase_mixes_gltf_with_spheres_and_glass() {
    let Some(_) = assets() else { return };
    let mut scene =
        load_scene(&common::repo().join("scenes/with_shared_assets/gltf_showcase.ron")).unwrap();
    scene.settings.width = 64;
    scene.settings.height = 48;
    let frame = render_scene(&mut scene, &|_| {});
    assert!(frame.accel.tlas_instances >= 6 && frame.stats.refraction_rays > 0);
    assert_eq!(frame.stats.non_finite_pixels, 0);
}

#[test]
fn negative_scale_test_rows_match_their_mirrored_halves() {
    let Some(dir) = assets() else { return };
    let frame = render_small(
        &dir.join("NegativeScaleTest/glTF-Binary/NegativeScaleTest.glb"),
        320,
        240,
    );
    let f = &frame.film;
    // Green check marks (front faces shown) and red crosses (back faces).
    let green = |c: Vec3| c.y > 0.2 && c.x < 0.5 * c.y && c.z < 0.5 * c.y;
    let red = |c: Vec3| c.x > 0.2 && c.y < 0.4 * c.x && c.z < 0.4 * c.x;
    let rows: Vec<u32> = (0..f.height)
        .filter(|&y| (0..f.width).any(|x| green(f.get(x, y))))
        .collect();
    let mid = (rows[0] + rows[rows.len() - 1]) / 2;
    let count = |pred: &dyn Fn(Vec3) -> bool, ys: std::ops::Range<u32>| {
        ys.flat_map(|y| (0..f.width).map(move |x| (x, y)))
            .filter(|&(x, y)| pred(f.get(x, y)))
            .count()
    };
    let (g1, g2) = (count(&green, 0..mid), count(&green, mid..f.height));
    let (r1, r2) = (count(&red, 0..mid), count(&red, mid..f.height));
    // The second row (scale -1) must show what the first (scale 1) shows:
    // the same checks in the front and sample columns, the same crosses
    // in the back column.
    assert!(g1 > 20 && g2 > 20, "checks: {g1} {g2}");
    let close = |a: usize, b: usize| (a as f64 - b as f64).abs() <= 0.35 * a.max(b) as f64;
    assert!(close(g1, g2), "checks per row: {g1} vs {g2}");
    // The back column's quads are single-sided and face away: each shows
    // the green check behind it, never its red cross.
    assert!(r1 + r2 <= 2, "red crosses shown: {r1} and {r2}");
}

#[test]
fn texture_settings_test_hides_the_back_of_its_single_sided_quad() {
    let Some(dir) = assets() else { return };
    let frame = render_small(
        &dir.join("TextureSettingsTest/glTF-Binary/TextureSettingsTest.glb"),
        320,
        240,
    );
    let f = &frame.film;
    let red = |c: Vec3| c.x > 0.2 && c.y < 0.4 * c.x && c.z < 0.4 * c.x;
    let crosses = f.pixels.iter().filter(|c| red(**c)).count();
    assert!(crosses <= 2, "{crosses} red pixels: a back face is shown");
}

/// A glTF file of one unit quad in z = 0 whose counter-clockwise (front)
/// side faces +z, white, single- or double-sided.
fn quad_gltf(dir: &Path, double_sided: bool) -> PathBuf {
    quad_gltf_with(
        dir,
        &format!("sided_{double_sided}"),
        &format!(
            r#"{{"doubleSided": {double_sided}, "pbrMetallicRoughness": {{"metallicFactor": 0.0}}}}"#
        ),
    )
}

/// [`quad_gltf`] with the material `material` (glTF JSON), saved as `name`.
fn quad_gltf_with(dir: &Path, name: &str, material: &str) -> PathBuf {
    let floats: [f32; 12] = [
        -0.5, -0.5, 0.0, 0.5, -0.5, 0.0, 0.5, 0.5, 0.0, -0.5, 0.5, 0.0,
    ];
    let mut bytes: Vec<u8> = floats.iter().flat_map(|f| f.to_le_bytes()).collect();
    bytes.extend([0u16, 1, 2, 0, 2, 3].iter().flat_map(|i| i.to_le_bytes()));
    let json = format!(
        r#"{{"asset": {{"version": "2.0"}}, "scene": 0, "scenes": [{{"nodes": [0]}}],
  "nodes": [{{"mesh": 0}}],
  "materials": [{material}],
  "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}}, "indices": 1, "material": 0}}]}}],
  "accessors": [
    {{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-0.5, -0.5, 0], "max": [0.5, 0.5, 0]}},
    {{"bufferView": 1, "componentType": 5123, "count": 6, "type": "SCALAR"}}],
  "bufferViews": [{{"buffer": 0, "byteLength": 48}}, {{"buffer": 0, "byteOffset": 48, "byteLength": 12}}],
  "buffers": [{{"byteLength": 60, "uri": "data:application/octet-stream;base64,{}"}}]}}"#,
        common::base64(&bytes)
    );
    write(dir, &format!("quad_{name}.gltf"), &json)
}

#[test]
fn single_sided_materials_hide_their_back_but_still_cast_shadows() {
    use wavetrace::render::trace::{intersect, occluded};
    let dir = scratch("sided");
    for double_sided in [false, true] {
        let mut scene = load_scene(&quad_gltf(&dir, double_sided)).unwrap();
        let rs = wavetrace::systems::run_frame_systems(&mut scene).render;
        let at = |x: f64, y: f64, z: f64| {
            glam::Vec3A::from((glam::DVec3::new(x, y, z) - rs.origin).as_vec3())
        };
        // From the front (+z, looking -z) the quad is always hit.
        let front = intersect(&rs, at(0.1, 0.1, 2.0), glam::Vec3A::NEG_Z, f32::INFINITY);
        assert!(front.is_hit());
        // From behind, a camera, reflection or refraction ray sees it only
        // when it is double-sided...
        let back = intersect(&rs, at(0.1, 0.1, -2.0), glam::Vec3A::Z, f32::INFINITY);
        assert_eq!(back.is_hit(), double_sided, "double-sided {double_sided}");
        // ...but it blocks shadow rays from either side.
        assert!(occluded(&rs, at(0.1, 0.1, -2.0), glam::Vec3A::Z, 4.0));
        assert!(occluded(&rs, at(0.1, 0.1, 2.0), glam::Vec3A::NEG_Z, 4.0));
    }
}

/// Albedo luminance of TextureTransformTest's panel (in the plane z = 0)
/// at world point (x, y), seen from the front; `None` where the ray meets
/// something else first (a marker quad at z = 0.01) or nothing.
fn panel_albedo(scene: &mut wavetrace::Scene, x: f64, y: f64) -> Option<f32> {
    use wavetrace::render::surface::{albedo, surface};
    let rs = wavetrace::systems::run_frame_systems(scene).render;
    let p = (glam::DVec3::new(x, y, 1.0) - rs.origin).as_vec3();
    let o = glam::Vec3A::from(p);
    let d = glam::Vec3A::NEG_Z;
    let hit = wavetrace::render::trace::intersect(&rs, o, d, f32::INFINITY);
    if !hit.is_hit() || (hit.t - 1.0).abs() > 1e-3 {
        return None;
    }
    let s = surface(&rs, o, d, &hit);
    let a = albedo(
        wavetrace::geom::simd::Baseline,
        &rs,
        &rs.materials[s.material as usize],
        &s,
    );
    Some(a.dot(Vec3::new(0.2126, 0.7152, 0.0722)))
}

/// Dark (arrow) samples of the panel within `r` of marker centre (x, y).
fn arrow_near(scene: &mut wavetrace::Scene, (x, y): (f64, f64), r: f64) -> usize {
    let mut dark = 0;
    for i in -10..=10 {
        for j in -10..=10 {
            let (dx, dy) = (i as f64 * r / 10.0, j as f64 * r / 10.0);
            if dx * dx + dy * dy <= r * r
                && panel_albedo(scene, x + dx, y + dy).is_some_and(|l| l < 0.05)
            {
                dark += 1;
            }
        }
    }
    dark
}

/// Of 8 steps from `from` towards `to` (40% to 75% of the way), how many
/// meet the arrow within 0.04 on either side of the line.
fn arrow_along(scene: &mut wavetrace::Scene, from: (f64, f64), to: (f64, f64)) -> usize {
    let (dx, dy) = (to.0 - from.0, to.1 - from.1);
    let len = (dx * dx + dy * dy).sqrt();
    let (nx, ny) = (-dy / len, dx / len);
    (0..8)
        .filter(|&k| {
            let f = 0.4 + 0.05 * k as f64;
            (-4..=4).any(|w| {
                let o = w as f64 * 0.01;
                let (x, y) = (from.0 + f * dx + o * nx, from.1 + f * dy + o * ny);
                panel_albedo(scene, x, y).is_some_and(|l| l < 0.05)
            })
        })
        .count()
}

#[test]
fn texture_transform_test_arrows_point_at_their_green_markers() {
    let Some(dir) = assets() else { return };
    let mut scene =
        load_scene(&dir.join("TextureTransformTest/glTF/TextureTransformTest.gltf")).unwrap();
    // Positions from the file. The "Rotation" panel (centre (-1.1, -0.55),
    // UV (0, 0) at its top-left corner) turns the arrow about that corner:
    // its Correct marker lies at (-0.079, -0.516) from the centre, its
    // Error marker (rotated the other way) at (0.516, 0.079), both 1.1 from
    // the corner. The "All" panel's Correct marker is at (-0.07, -0.25)
    // from its centre (1.1, -0.55), where the arrow's tip must be.
    let corner = (-1.6, -0.05);
    let correct = (-1.1 - 0.079, -0.55 - 0.516);
    let error = (-1.1 + 0.516, -0.55 + 0.079);
    let to_correct = arrow_along(&mut scene, corner, correct);
    let to_error = arrow_along(&mut scene, corner, error);
    assert!(
        to_correct >= 7 && to_error == 0,
        "rotation: the arrow runs {to_correct}/8 towards the green marker, {to_error}/8 towards the red"
    );
    let all = arrow_near(&mut scene, (1.1 - 0.07, -0.55 - 0.25), 0.2);
    assert!(all > 5, "all: {all} dark samples near the green marker");
}

#[test]
fn alpha_masks_cut_holes_for_every_ray() {
    use wavetrace::render::trace::{intersect, occluded};
    let dir = scratch("mask");
    // Base colour alpha 0.3 against cutoffs on either side of it.
    for (cutoff, solid) in [(0.5, false), (0.2, true)] {
        let material = format!(
            r#"{{"alphaMode": "MASK", "alphaCutoff": {cutoff}, "doubleSided": true,
                "pbrMetallicRoughness": {{"baseColorFactor": [1, 1, 1, 0.3], "metallicFactor": 0.0}}}}"#
        );
        let mut scene =
            load_scene(&quad_gltf_with(&dir, &format!("mask{cutoff}"), &material)).unwrap();
        let rs = wavetrace::systems::run_frame_systems(&mut scene).render;
        let at = |x: f64, y: f64, z: f64| {
            glam::Vec3A::from((glam::DVec3::new(x, y, z) - rs.origin).as_vec3())
        };
        let camera = intersect(&rs, at(0.1, 0.1, 2.0), glam::Vec3A::NEG_Z, f32::INFINITY);
        assert_eq!(camera.is_hit(), solid, "cutoff {cutoff}: camera ray");
        let shadow = occluded(&rs, at(0.1, 0.1, -2.0), glam::Vec3A::Z, 4.0);
        assert_eq!(shadow, solid, "cutoff {cutoff}: shadow ray");
    }
}

#[test]
fn alpha_blend_lets_one_minus_alpha_through_unbent() {
    let dir = scratch("blend");
    // The same lit quad (its default key light, ambient 0.1) opaque and
    // blended at alpha 0.25, framed identically (alpha does not move the
    // framing); background radiance 0.3.
    let opaque = r#"{"pbrMetallicRoughness": {"metallicFactor": 0.0}}"#;
    let blend = r#"{"alphaMode": "BLEND", "pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 0.25], "metallicFactor": 0.0}}"#;
    let centre = |name: &str, material: &str| {
        let mut scene = load_scene(&quad_gltf_with(&dir, name, material)).unwrap();
        scene.settings.width = 33;
        scene.settings.height = 33;
        let frame = render_scene(&mut scene, &|_| {});
        (frame.film.get(16, 16), frame.stats)
    };
    let (lit, _) = centre("opaque", opaque);
    let (mixed, stats) = centre("blend", blend);
    let want = 0.25 * lit + Vec3::splat(0.75 * 0.3);
    assert!(lit.x > 0.35, "the opaque quad is lit: {lit}");
    assert!(
        (mixed - want).abs().max_element() < 1e-5,
        "{mixed} against 0.25 x {lit} + 0.75 x background = {want}"
    );
    // The continuation rays are traced in the refraction wave.
    assert!(stats.refraction_rays > 0);
}

#[test]
fn alpha_blend_mode_test_shows_no_red_crosses() {
    let Some(dir) = assets() else { return };
    let frame = render_small(
        &dir.join("AlphaBlendModeTest/glTF-Binary/AlphaBlendModeTest.glb"),
        640,
        480,
    );
    let red = |c: Vec3| c.x > 0.3 && c.y < 0.3 * c.x && c.z < 0.3 * c.x;
    let crosses = frame.film.pixels.iter().filter(|c| red(**c)).count();
    assert!(crosses <= 3, "{crosses} red pixels: an alpha mode is wrong");
}

#[test]
fn a_model_on_its_own_is_seen_from_the_front_left_and_lit_over_the_right_shoulder() {
    let Some(dir) = assets() else { return };
    let mut scene = load_scene(&dir.join("BoxTextured/glTF/BoxTextured.gltf")).unwrap();
    let rs = wavetrace::systems::run_frame_systems(&mut scene).render;
    // The unit box is centred on the origin: the camera (render space's
    // origin) stands above its front-left, 45 degrees round from the front.
    let eye = rs.origin;
    assert!(eye.x < 0.0 && eye.y > 0.0 && eye.z > 0.0, "{eye}");
    assert!(
        (eye.x + eye.z).abs() < 1e-9 * eye.length(),
        "three-quarter view: {eye}"
    );
    let [wavetrace::light::Light::Directional { direction, .. }] = rs.lights[..] else {
        panic!("one key light: {:?}", rs.lights)
    };
    let (view, right, up) = (
        rs.camera.forward,
        rs.camera.right.normalize(),
        rs.camera.up.normalize(),
    );
    // From behind the viewer, from the right, from above.
    assert!(direction.dot(view) > 0.0 && direction.dot(right) < 0.0 && direction.dot(up) < 0.0);
    // So of the two side faces in view, the one on the viewer's right (+z,
    // the front) gets more light than the one on the left (-x).
    let lit = |n: glam::Vec3A| (-direction).dot(n).max(0.0);
    assert!(lit(glam::Vec3A::Z) > lit(glam::Vec3A::NEG_X) + 0.2);
    assert!(right.dot(glam::Vec3A::Z) > 0.0 && right.dot(glam::Vec3A::NEG_X) < 0.0);
}

#[test]
fn photometric_lights_are_converted_and_models_on_their_own_are_exposed() {
    // KHR_lights_punctual's candela become W/sr at 683 lm/W: a 683 cd white
    // point light has radiant intensity 1.
    let dir = scratch("units");
    let light = r#"{"type": "point", "intensity": 683.0, "color": [1.0, 0.5, 0.25]}"#;
    let path = quad_gltf_with(
        &dir,
        "lit",
        r#"{"pbrMetallicRoughness": {"metallicFactor": 0.0}}"#,
    );
    let text = std::fs::read_to_string(&path).unwrap().replace(
        r#""nodes": [{"mesh": 0}],"#,
        &format!(
            r#""nodes": [{{"mesh": 0}}, {{"translation": [0, 0, 1], "extensions": {{"KHR_lights_punctual": {{"light": 0}}}}}}],
  "extensionsUsed": ["KHR_lights_punctual"],
  "extensions": {{"KHR_lights_punctual": {{"lights": [{light}]}}}},"#
        ),
    ).replace(r#""scenes": [{"nodes": [0]}]"#, r#""scenes": [{"nodes": [0, 1]}]"#);
    std::fs::write(&path, text).unwrap();
    let mut scene = load_scene(&path).unwrap();
    // A file on its own gets automatic exposure and the filmic curve.
    assert_eq!(scene.settings.exposure, wavetrace::settings::Exposure::Auto);
    assert_eq!(scene.settings.tonemap, wavetrace::settings::Tonemap::Aces);
    let rs = wavetrace::systems::run_frame_systems(&mut scene).render;
    let [wavetrace::light::Light::Point { intensity, .. }] = rs.lights[..] else {
        panic!("{:?}", rs.lights)
    };
    assert_eq!(intensity, Vec3::new(1.0, 0.5, 0.25));
}

#[test]
fn lamp_and_cameras_assets_are_not_blown_out() {
    let Some(dir) = assets() else { return };
    let out = scratch("exposed");
    for (file, most) in [
        ("LightsPunctualLamp/glTF/LightsPunctualLamp.gltf", 0.01),
        ("Cameras/glTF/Cameras.gltf", 0.0),
    ] {
        let png = out.join("x.png");
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_wavetrace"))
            .arg("render")
            .arg(dir.join(file))
            .args(["--width", "160", "--height", "120", "-q", "-o"])
            .arg(&png)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let img = image::open(&png).unwrap().into_rgb8();
        let white = img
            .pixels()
            .filter(|p| p.0.iter().all(|&c| c >= 250))
            .count();
        let share = white as f64 / (img.width() * img.height()) as f64;
        assert!(
            share <= most,
            "{file}: {:.1}% of pixels blown out",
            share * 100.0
        );
    }
}

#[test]
fn emissive_models_are_lit_by_their_emitters() {
    // The shared Cornell box and EmissiveStrengthTest have no punctual
    // lights: on their own they get no key light and no ambient, and the
    // light their walls and floors show comes from their emitters.
    let Some(dir) = assets() else { return };
    for file in [
        "CornellBox-Vinc3r/glTF/cornellBox-2.80-Eevee-gltf.gltf",
        "EmissiveStrengthTest/glTF-Binary/EmissiveStrengthTest.glb",
    ] {
        let mut scene = load_scene(&dir.join(file)).unwrap_or_else(|e| panic!("{e}"));
        scene.settings.width = 80;
        scene.settings.height = 60;
        assert_eq!(scene.ambient_light, Vec3::ZERO, "{file}");
        let systems = wavetrace::systems::run_frame_systems(&mut scene);
        assert!(
            systems.plan.lights.is_empty() && systems.plan.area_wave,
            "{file}"
        );
        let mut rs = systems.render;
        let settings = scene.settings;
        let (lit, stats) = wavetrace::render::render_frame(&rs, &settings, &|_| {});
        assert!(
            stats.area_shadow_rays - stats.area_shadow_occluded > 1000,
            "{file}: {stats}"
        );
        // Without the area lights only the emitters themselves (and the
        // background, grey 0.3) would show. (The Cornell box is dim in
        // absolute terms: its lamp is small; auto exposure brightens it.)
        rs.area_lights.lights.clear();
        let (dark, _) = wavetrace::render::render_frame(&rs, &settings, &|_| {});
        let above_background = |f: &wavetrace::Film| {
            f.pixels
                .iter()
                .filter(|p| {
                    p.max_element() > 1e-4 && (**p - Vec3::splat(0.3)).abs().max_element() > 1e-3
                })
                .count()
        };
        let (n_lit, n_dark) = (above_background(&lit), above_background(&dark));
        assert!(
            n_lit > 3 * n_dark + 100,
            "{file}: {n_lit} lit pixels against {n_dark}"
        );
    }
}
