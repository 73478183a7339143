//! Measuring error: `wavetrace compare`, the reference mode, adaptive
//! anti-aliasing's convergence, and the fast path against the reference.

mod common;

use std::path::PathBuf;
use std::process::Command;

use glam::Vec3;
use wavetrace::image_io::compare::compare;
use wavetrace::image_io::{OutputFormat, write_image};
use wavetrace::render::reference::render_recursive;
use wavetrace::render::render_frame;
use wavetrace::settings::Adaptive;
use wavetrace::{Film, parse_scene};

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("wavetrace-quality-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn film(w: u32, h: u32, f: impl Fn(u32, u32) -> Vec3) -> Film {
    let mut film = Film::new(w, h);
    for y in 0..h {
        for x in 0..w {
            film.set(x, y, f(x, y));
        }
    }
    film
}

fn compare_cmd(args: &[&std::ffi::OsStr]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_wavetrace"))
        .arg("compare")
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn compare_reports_metrics_and_its_exit_code_follows_max_rmse() {
    let dir = scratch("compare");
    let a = dir.join("a.exr");
    let b = dir.join("b.exr");
    // 4x1: one pixel off by 0.5 in red: MSE = 0.25 / 12, RMSE = 0.1443.
    write_image(
        &film(4, 1, |x, _| {
            Vec3::splat(0.25) + Vec3::X * if x == 2 { 0.5 } else { 0.0 }
        }),
        &a,
        OutputFormat::Exr,
        wavetrace::settings::Look::PLAIN,
    )
    .unwrap();
    write_image(
        &film(4, 1, |_, _| Vec3::splat(0.25)),
        &b,
        OutputFormat::Exr,
        wavetrace::settings::Look::PLAIN,
    )
    .unwrap();
    let diff = dir.join("diff.png");
    let o = compare_cmd(&[
        a.as_os_str(),
        b.as_os_str(),
        "--diff".as_ref(),
        diff.as_os_str(),
    ]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{out} {}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(out.contains("rmse          1.443376e-1"), "{out}");
    assert!(out.contains("max abs       5.000000e-1"), "{out}");
    assert!(out.contains("25.0000% of pixels"), "{out}");
    let d = image::open(&diff).unwrap();
    assert_eq!(
        (d.width(), d.height()),
        (4, 1 + 24),
        "diff image with its legend strip"
    );

    let o = compare_cmd(&[
        a.as_os_str(),
        b.as_os_str(),
        "--max-rmse".as_ref(),
        "0.2".as_ref(),
    ]);
    assert_eq!(o.status.code(), Some(0));
    let o = compare_cmd(&[
        a.as_os_str(),
        b.as_os_str(),
        "--max-rmse".as_ref(),
        "0.1".as_ref(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("exceeds --max-rmse"));
}

#[test]
fn compare_rejects_mismatched_and_unreadable_images() {
    let dir = scratch("compare-bad");
    let a = dir.join("a.exr");
    let b = dir.join("b.png");
    write_image(
        &film(4, 2, |_, _| Vec3::ONE),
        &a,
        OutputFormat::Exr,
        wavetrace::settings::Look::PLAIN,
    )
    .unwrap();
    write_image(
        &film(2, 4, |_, _| Vec3::ONE),
        &b,
        OutputFormat::Png8,
        wavetrace::settings::Look::PLAIN,
    )
    .unwrap();
    let o = compare_cmd(&[a.as_os_str(), b.as_os_str()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2));
    assert!(err.contains("differ in size: 4x2 and 2x4"), "{err}");
    let missing = dir.join("missing.exr");
    let o = compare_cmd(&[a.as_os_str(), missing.as_os_str()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("missing.exr"));
}

#[test]
fn png_is_srgb_decoded_on_read() {
    let dir = scratch("png");
    let p = dir.join("grey.png");
    write_image(
        &film(1, 1, |_, _| Vec3::splat(0.18)),
        &p,
        OutputFormat::Png16,
        wavetrace::settings::Look::PLAIN,
    )
    .unwrap();
    let back = wavetrace::image_io::read_image(&p).unwrap();
    assert!((back.get(0, 0) - Vec3::splat(0.18)).abs().max_element() < 1e-4);
}

const TEST_SCENE: &str = r#"Scene(
    camera: (position: (0.0, 1.2, -4.0), look_at: (0.0, 0.6, 0.0)),
    render: (width: 64, height: 48, max_depth: 6),
    background: (0.2, 0.3, 0.5),
    materials: {
        "floor": (albedo: Checker(size: 2.0, a: (0.8, 0.8, 0.8), b: (0.2, 0.2, 0.2))),
        "red": (albedo: (0.8, 0.2, 0.1), specular: 0.3, shininess: 20.0),
        "mirror": (diffuse: 0.0, reflect: (0.8, 0.8, 0.8)),
    },
    lights: [ Directional(direction: (0.3, -1.0, 0.4), irradiance: (2.5, 2.5, 2.5)) ],
    objects: [
        (shape: Quad(half_size: (4.0, 4.0)), material: "floor"),
        (shape: Sphere(radius: 0.6), material: "red", transform: (translation: (-0.7, 0.6, 0.0))),
        (shape: Sphere(radius: 0.5), material: "mirror", transform: (translation: (0.8, 0.5, 0.4))),
    ],
)"#;

#[test]
fn adaptive_error_falls_monotonically_with_the_threshold() {
    let mut scene = parse_scene(TEST_SCENE, std::path::Path::new("test.ron")).unwrap();
    let rs = common::extract(&mut scene);
    let reference_settings = scene.settings.reference(256, scene.settings.max_depth);
    let (reference, _) = render_recursive(&rs, &reference_settings, &|_| {});
    let mut last = f64::INFINITY;
    let mut rays = 0;
    for threshold in [0.4, 0.2, 0.1, 0.05, 0.02] {
        let settings = wavetrace::RenderSettings {
            adaptive: Some(Adaptive {
                threshold,
                max_level: 3,
            }),
            ..scene.settings
        };
        let (img, stats) = render_frame(&rs, &settings, &|_| {});
        let m = compare(&img, &reference, 0.0).unwrap();
        eprintln!(
            "threshold {threshold}: rmse {:.4e}, {} camera rays",
            m.rmse, stats.camera_rays
        );
        assert!(
            m.rmse < last,
            "threshold {threshold}: rmse {} did not fall below {last}",
            m.rmse
        );
        assert!(
            stats.camera_rays > rays,
            "a lower threshold subdivides more"
        );
        last = m.rmse;
        rays = stats.camera_rays;
    }
    // Deterministic, and independent of the thread count.
    let settings = wavetrace::RenderSettings {
        adaptive: Some(Adaptive {
            threshold: 0.05,
            max_level: 3,
        }),
        ..scene.settings
    };
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| render_frame(&rs, &settings, &|_| {}).0);
    let two = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap()
        .install(|| render_frame(&rs, &settings, &|_| {}).0);
    assert_eq!(one, two);
}

#[test]
fn adaptive_with_zero_threshold_is_the_trapezoid_rule_of_its_lattice() {
    // With threshold 0 every square that is not flat splits to the last
    // level; a constant image is never split.
    let text = r#"Scene(
        camera: (position: (0.0, 0.0, -5.0), look_at: (0.0, 0.0, 0.0)),
        render: (width: 8, height: 8),
        background: (0.3, 0.6, 0.9),
    )"#;
    let mut scene = parse_scene(text, std::path::Path::new("empty.ron")).unwrap();
    scene.settings.adaptive = Some(Adaptive {
        threshold: 0.0,
        max_level: 3,
    });
    let rs = common::extract(&mut scene);
    let (img, stats) = render_frame(&rs, &scene.settings, &|_| {});
    assert!(
        img.pixels
            .iter()
            .all(|p| (*p - Vec3::new(0.3, 0.6, 0.9)).abs().max_element() < 1e-6)
    );
    // One 16x16 tile: (8 + 1)^2 shared corners, nothing subdivided.
    assert_eq!(stats.camera_rays, 81);
}

/// The fast path (waves, default culling) against the reference (recursive
/// integrator, culling only below 1e-6) at the same samples and depth, on
/// every shipped scene. Culling drops rays carrying under 1e-4 of a sample, so per pixel
/// the difference is bounded by 1e-4 times the radiance those rays would
/// have brought, summed over the culled rays: the stated bound is 1e-3 per
/// channel, and an RMSE of 1e-4.
#[test]
fn fast_path_agrees_with_the_reference_on_every_shipped_scene() {
    for file in common::scenes_dir_files() {
        let mut scene = wavetrace::load_scene(&file).unwrap();
        scene.settings.width = 80;
        scene.settings.height = 60;
        scene.settings.samples_per_pixel = 4;
        let rs = common::extract(&mut scene);
        let (fast, _) = render_frame(&rs, &scene.settings, &|_| {});
        let reference_settings = scene.settings.reference(4, scene.settings.max_depth);
        let (reference, _) = render_recursive(&rs, &reference_settings, &|_| {});
        let m = compare(&fast, &reference, 1e-3).unwrap();
        eprintln!(
            "{}: rmse {:.3e}, max {:.3e}",
            file.display(),
            m.rmse,
            m.max_abs
        );
        assert!(m.max_abs <= 1e-3, "{}: max {}", file.display(), m.max_abs);
        assert!(m.rmse <= 1e-4, "{}: rmse {}", file.display(), m.rmse);
    }
}

#[test]
fn render_reference_flag_writes_a_reference() {
    let dir = scratch("reference");
    let out = dir.join("ref.exr");
    let o = Command::new(env!("CARGO_BIN_EXE_wavetrace"))
        .args([
            "render",
            "--reference",
            "--spp",
            "4",
            "--width",
            "16",
            "--height",
            "12",
            "-o",
        ])
        .arg(&out)
        .arg(common::repo().join("scenes/whitted.ron"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("reference: recursive integrator") && err.contains("max depth 32"),
        "{err}"
    );
    assert!(err.contains("min weight 1e-6"), "{err}");
    let img = wavetrace::image_io::read_image(&out).unwrap();
    assert_eq!((img.width, img.height), (16, 12));
}
