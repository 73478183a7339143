//! The `wavetrace` binary: good renders write the requested format, bad
//! input is reported with file, line and field, exits non-zero, and writes
//! no image.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_wavetrace"))
}

/// A fresh, empty scratch folder for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("wavetrace-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn render(scene: &Path, out: &Path, extra: &[&str]) -> Output {
    bin()
        .arg("render")
        .arg(scene)
        .arg("-o")
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

const GOOD: &str = r#"Scene(
    camera: (position: (0.0, 1.0, -4.0), look_at: (0.0, 0.5, 0.0)),
    render: (width: 32, height: 24),
    materials: {
        "matte": (albedo: (0.5, 0.5, 0.5)),
    },
    lights: [
        Directional(direction: (0.0, -1.0, 0.2), irradiance: (1.0, 1.0, 1.0)),
    ],
    objects: [
        (name: "floor", shape: Quad(half_size: (5.0, 5.0)), material: "matte"),
        (name: "ball", shape: Sphere(radius: 0.5), material: "matte", transform: (translation: (0.0, 0.5, 0.0))),
    ],
)
"#;

/// Renders `GOOD` with `from` replaced by `to`; asserts failure, that stderr
/// names the file, the line and every one of `needles`, and that no image
/// (nor a temporary file) was left behind.
fn expect_error(name: &str, from: &str, to: &str, needles: &[&str], line: usize) {
    assert!(GOOD.contains(from), "{from}");
    let dir = scratch(name);
    let scene = dir.join("bad.ron");
    std::fs::write(&scene, GOOD.replacen(from, to, 1)).unwrap();
    let out = dir.join("out.png");
    let o = render(&scene, &out, &["--quiet"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{name}: succeeded");
    assert!(
        err.contains(&format!("bad.ron:{line}")),
        "{name}: no line {line} in: {err}"
    );
    for n in needles {
        assert!(err.contains(n), "{name}: no `{n}` in: {err}");
    }
    assert!(!err.contains("panicked"), "{name}: {err}");
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .filter(|n| n != "bad.ron")
        .collect();
    assert!(left.is_empty(), "{name}: left {left:?}");
}

#[test]
fn malformed_ron_names_line_and_column() {
    // Line 8 loses its closing parenthesis; the parser notices on line 9,
    // column 5, where `]` stands instead of another field.
    expect_error(
        "malformed",
        "irradiance: (1.0, 1.0, 1.0)),",
        "irradiance: (1.0, 1.0, 1.0),",
        &["bad.ron:9:5:", "Expected identifier"],
        9,
    );
}

#[test]
fn unknown_field_is_an_error() {
    expect_error(
        "unknown-field",
        "(albedo: (0.5, 0.5, 0.5))",
        "(albedo: (0.5, 0.5, 0.5), shiny: 2.0)",
        &["shiny"],
        5,
    );
}

#[test]
fn unknown_material_names_object_and_field() {
    expect_error(
        "unknown-material",
        r#"material: "matte", transform"#,
        r#"material: "chrome", transform"#,
        &["object \"ball\"", "material", "chrome", "matte"],
        12,
    );
}

#[test]
fn negative_radius_names_object_and_field() {
    expect_error(
        "negative-radius",
        "radius: 0.5",
        "radius: -0.5",
        &["object \"ball\"", "radius"],
        12,
    );
}

#[test]
fn nan_is_rejected() {
    expect_error(
        "nan",
        "radius: 0.5",
        "radius: NaN",
        &["object \"ball\"", "radius", "finite"],
        12,
    );
    expect_error(
        "inf",
        "irradiance: (1.0, 1.0, 1.0)",
        "irradiance: (1.0, inf, 1.0)",
        &["light 0", "irradiance", "finite"],
        8,
    );
}

#[test]
fn other_semantic_errors() {
    expect_error(
        "zero-direction",
        "direction: (0.0, -1.0, 0.2)",
        "direction: (0.0, 0.0, 0.0)",
        &["light 0", "direction", "non-zero"],
        8,
    );
    expect_error(
        "ior",
        "(albedo: (0.5, 0.5, 0.5))",
        "(albedo: (0.5, 0.5, 0.5), ior: 0.5)",
        &["material \"matte\"", "ior"],
        5,
    );
    expect_error(
        "zero-area-quad",
        "half_size: (5.0, 5.0)",
        "half_size: (5.0, 0.0)",
        &["object \"floor\"", "half_size"],
        11,
    );
    expect_error(
        "spp",
        "height: 24)",
        "height: 24, samples_per_pixel: 5)",
        &["samples_per_pixel", "square"],
        3,
    );
}

#[test]
fn missing_scene_and_bad_output_fail_cleanly() {
    let dir = scratch("missing");
    let o = render(&dir.join("nope.ron"), &dir.join("x.png"), &["-q"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("nope.ron"));

    let scene = dir.join("good.ron");
    std::fs::write(&scene, GOOD).unwrap();
    let o = render(&scene, &dir.join("x.jpg"), &["-q"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("extension"));
}

#[test]
fn missing_output_folders_are_created_for_every_command() {
    let dir = scratch("folders");
    let scene = dir.join("good.ron");
    std::fs::write(&scene, GOOD).unwrap();
    let out = dir.join("no/such/dir/x.png");
    let o = render(&scene, &out, &["-q"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.is_file());
    // animate, with the README's own pattern.
    let o = bin()
        .args([
            "animate".as_ref(),
            common::repo().join("scenes/whitted_orbit.ron").as_os_str(),
        ])
        .args([
            "--frames", "0..2", "--width", "16", "--height", "12", "-q", "-o",
        ])
        .arg(dir.join("out/frame_####.png"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(dir.join("out/frame_0001.png").is_file());
    // sweep, against a reference of the same size.
    let reference = dir.join("ref.exr");
    assert!(
        render(&scene, &reference, &["-q", "--reference", "--spp", "4"])
            .status
            .success()
    );
    let o = bin()
        .arg("sweep")
        .arg(&scene)
        .arg("--reference")
        .arg(&reference)
        .args(["--repeats", "1", "-q", "-o"])
        .arg(dir.join("sweeps/good"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        dir.join("sweeps/good/good.csv").is_file() && dir.join("sweeps/good/good.svg").is_file()
    );
}

#[test]
fn outputs_are_checked_before_rendering_and_errors_name_the_users_path() {
    let dir = scratch("outputs");
    let scene = dir.join("good.ron");
    std::fs::write(&scene, GOOD).unwrap();
    // A folder named like an image.
    let folder = dir.join("dir.png");
    std::fs::create_dir_all(&folder).unwrap();
    let o = render(&scene, &folder, &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("dir.png") && err.contains("is a folder"),
        "{err}"
    );
    assert!(!err.contains("rays traced"), "it rendered first: {err}");
    // A folder that takes no file: the message names the user's path, not
    // a temporary file.
    let o = render(&scene, Path::new("/proc/x.png"), &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("/proc/x.png"), "{err}");
    assert!(
        !err.contains(".tmp") && !err.contains("rays traced"),
        "{err}"
    );
}

#[test]
fn flags_that_would_be_ignored_warn() {
    let dir = scratch("ignored");
    let scene = dir.join("good.ron");
    std::fs::write(&scene, GOOD).unwrap();
    let o = render(&scene, &dir.join("a.exr"), &["--png16"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.success() && err.contains("warning: --png16"),
        "{err}"
    );
    let o = render(
        &scene,
        &dir.join("b.png"),
        &["--spp", "4", "--adaptive-threshold", "0.1"],
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.success() && err.contains("warning: --spp"),
        "{err}"
    );
    // Nothing to warn about: no warning.
    let o = render(&scene, &dir.join("c.png"), &["--png16", "--spp", "4"]);
    assert!(!String::from_utf8_lossy(&o.stderr).contains("warning"));
}

#[test]
fn renders_every_format_with_overrides_and_a_summary() {
    let dir = scratch("formats");
    let scene = dir.join("good.ron");
    std::fs::write(&scene, GOOD).unwrap();
    for (name, extra) in [
        ("a.png", vec![]),
        ("b.png", vec!["--png16"]),
        ("c.exr", vec![]),
        ("d.hdr", vec![]),
    ] {
        let out = dir.join(name);
        let mut args = vec![
            "--width",
            "20",
            "--height",
            "10",
            "--spp",
            "4",
            "--threads",
            "2",
        ];
        args.extend(extra);
        let o = render(&scene, &out, &args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{name}: {err}");
        assert!(
            err.contains("Mrays/s") && err.contains("BVH build"),
            "{err}"
        );
        let img = image::open(&out).unwrap();
        assert_eq!((img.width(), img.height()), (20, 10), "{name}");
        let depth16 = matches!(img.color(), image::ColorType::Rgb16);
        assert_eq!(depth16, name == "b.png", "{name}: {:?}", img.color());
    }
    // 20x10 at 4 spp = 800 camera rays, as the summary says.
    let o = render(
        &scene,
        &dir.join("e.png"),
        &["--width", "20", "--height", "10", "--spp", "4"],
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("camera 800"));
}

#[test]
fn shipped_scene_renders_from_the_command_line() {
    let dir = scratch("shipped");
    let out = dir.join("whitted.png");
    let scene = common::repo().join("scenes/whitted.ron");
    let o = render(&scene, &out, &["--width", "64", "--height", "48", "-q"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(o.stderr.is_empty(), "--quiet prints nothing");
    let img = image::open(&out).unwrap().into_rgb8();
    // Top-left pixel is the sky: background (0.05, 0.12, 0.35) in sRGB.
    let sky = img.get_pixel(0, 0).0;
    let expect =
        [0.05f32, 0.12, 0.35].map(|v| (wavetrace::color::srgb_encode(v) * 255.0 + 0.5) as u8);
    assert_eq!(sky, expect);
}

#[test]
fn two_objects_of_one_name_are_refused_naming_both_lines() {
    // "ball" (line 12) renamed "floor", the name of line 11's object.
    expect_error(
        "duplicate",
        r#"(name: "ball""#,
        r#"(name: "floor""#,
        &[
            "object \"floor\"",
            "field `name`",
            "already names object 0 (line 11)",
            "unique",
        ],
        12,
    );
}

#[test]
fn a_scene_that_nothing_lights_warns() {
    let dir = scratch("unlit");
    let scene = dir.join("dark.ron");
    let dark = GOOD.replace("irradiance: (1.0, 1.0, 1.0)", "irradiance: (0.0, 0.0, 0.0)");
    std::fs::write(&scene, &dark).unwrap();
    let o = render(&scene, &dir.join("a.png"), &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.success() && err.contains("warning: ") && err.contains("no light with power"),
        "{err}"
    );
    // Ambient light, or an emitter, is enough.
    for lit in [
        dark.replace(
            "materials: {",
            "ambient_light: (0.2, 0.2, 0.2),\n    materials: {",
        ),
        dark.replace(
            "(albedo: (0.5, 0.5, 0.5))",
            "(albedo: (0.5, 0.5, 0.5), emission: (1.0, 1.0, 1.0))",
        ),
        GOOD.to_string(),
    ] {
        std::fs::write(&scene, &lit).unwrap();
        let o = render(&scene, &dir.join("b.png"), &[]);
        assert!(!String::from_utf8_lossy(&o.stderr).contains("warning"));
    }
}

#[test]
fn negative_numbers_get_range_errors_not_clap_advice() {
    let dir = scratch("negative");
    let scene = dir.join("good.ron");
    std::fs::write(&scene, GOOD).unwrap();
    for (flag, value, needle) in [
        ("--exposure", "-1", "above 0"),
        ("--width", "-5", "at least 1"),
        ("--height", "0", "at least 1"),
        ("--min-weight", "-0.5", "at least 0"),
        ("--spp", "-4", "at least 1"),
        ("--width", "70000", "at most 65536"),
    ] {
        let o = render(&scene, &dir.join("x.png"), &[flag, value]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{flag} {value}");
        assert!(
            err.contains(needle) && !err.contains("-- "),
            "{flag} {value}: {err}"
        );
        assert!(!dir.join("x.png").exists());
    }
}

#[test]
fn tone_curves_and_exposure_shape_png_output_only() {
    let dir = scratch("tonemap");
    let scene = dir.join("good.ron");
    std::fs::write(&scene, GOOD).unwrap();
    let linear = dir.join("a.exr");
    assert!(render(&scene, &linear, &["-q"]).status.success());
    let exr = wavetrace::image_io::read_image(&linear).unwrap();
    for (args, curve, exposure) in [
        (
            vec!["--tonemap", "reinhard", "--exposure", "2"],
            wavetrace::settings::Tonemap::Reinhard,
            2.0,
        ),
        (
            vec!["--tonemap", "aces"],
            wavetrace::settings::Tonemap::Aces,
            1.0,
        ),
        (
            vec!["--exposure", "auto"],
            wavetrace::settings::Tonemap::Clamp,
            wavetrace::color::auto_exposure(&exr.pixels),
        ),
    ] {
        let png = dir.join("b.png");
        let mut all = args.clone();
        all.push("-q");
        assert!(render(&scene, &png, &all).status.success(), "{args:?}");
        // The EXR is unchanged by the flags; the PNG is srgb(curve(e x)).
        let o = render(&scene, &dir.join("c.exr"), &all);
        assert!(o.status.success());
        assert_eq!(
            std::fs::read(dir.join("c.exr")).unwrap(),
            std::fs::read(&linear).unwrap()
        );
        let img = image::open(&png).unwrap().into_rgb8();
        for (x, y, p) in img.enumerate_pixels() {
            let c = exr.get(x, y) * exposure;
            let want = c
                .to_array()
                .map(|v| (wavetrace::color::srgb_encode(curve.apply(v)) * 255.0 + 0.5) as u8);
            assert_eq!(p.0, want, "{args:?} at ({x}, {y})");
        }
    }
    // The same from the scene's render section.
    let flagged = dir.join("d.png");
    assert!(
        render(
            &scene,
            &flagged,
            &["-q", "--tonemap", "reinhard", "--exposure", "auto"]
        )
        .status
        .success()
    );
    let in_file = dir.join("in_file.ron");
    std::fs::write(
        &in_file,
        GOOD.replace(
            "height: 24)",
            "height: 24, exposure: Auto, tonemap: Reinhard)",
        ),
    )
    .unwrap();
    let from_file = dir.join("e.png");
    assert!(render(&in_file, &from_file, &["-q"]).status.success());
    assert_eq!(
        std::fs::read(&flagged).unwrap(),
        std::fs::read(&from_file).unwrap()
    );
}

#[test]
fn a_frame_too_large_for_memory_is_refused_before_allocating() {
    let dir = scratch("huge");
    let scene = dir.join("good.ron");
    std::fs::write(&scene, GOOD).unwrap();
    let start = std::time::Instant::now();
    let o = render(
        &scene,
        &dir.join("x.png"),
        &["--width", "65536", "--height", "65536"],
    );
    let err = String::from_utf8_lossy(&o.stderr);
    // 2^32 pixels at 27 bytes each is 108 GiB: no machine this runs on has it.
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("108.0 GiB") && err.contains("available"),
        "{err}"
    );
    assert!(
        !err.contains("panicked") && !err.contains("memory allocation"),
        "{err}"
    );
    assert!(start.elapsed().as_secs() < 10, "it tried first");
    assert!(!dir.join("x.png").exists());
}

#[test]
fn shell_completions_cover_every_subcommand() {
    for shell in ["bash", "zsh", "fish"] {
        let o = bin().args(["completions", shell]).output().unwrap();
        let script = String::from_utf8_lossy(&o.stdout);
        assert!(o.status.success(), "{shell}");
        for word in [
            "wavetrace",
            "render",
            "animate",
            "compare",
            "sweep",
            "tonemap",
        ] {
            assert!(script.contains(word), "{shell}: no {word}");
        }
    }
    assert!(
        !bin()
            .args(["completions", "cmd.exe"])
            .output()
            .unwrap()
            .status
            .success()
    );
}

#[test]
fn a_read_only_output_is_refused_before_rendering_and_kept() {
    let dir = scratch("readonly");
    let scene = dir.join("good.ron");
    std::fs::write(&scene, GOOD).unwrap();
    let out = dir.join("keep.png");
    std::fs::write(&out, b"the user's file").unwrap();
    let mut perms = std::fs::metadata(&out).unwrap().permissions();
    perms.set_readonly(true);
    std::fs::set_permissions(&out, perms).unwrap();
    let o = render(&scene, &out, &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("keep.png") && err.contains("read-only"),
        "{err}"
    );
    assert!(!err.contains("rays traced"), "rendered first: {err}");
    assert_eq!(std::fs::read(&out).unwrap(), b"the user's file");

    // Asked to, it is replaced by a whole image.
    let o = render(&scene, &out, &["-q", "--replace-read-only"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(image::open(&out).is_ok(), "not a whole PNG");
}

#[test]
fn a_closed_stdout_ends_compare_quietly() {
    let dir = scratch("pipe");
    let scene = dir.join("good.ron");
    std::fs::write(&scene, GOOD).unwrap();
    let a = dir.join("a.exr");
    assert!(render(&scene, &a, &["-q"]).status.success());
    // `compare A B | head -0`: the reader is gone before the first line.
    let mut child = bin()
        .arg("compare")
        .arg(&a)
        .arg(&a)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success() && !err.contains("panicked"), "{err}");
}

#[test]
fn background_and_ambient_light_errors_name_their_line() {
    expect_error(
        "background",
        "    materials: {",
        "    background: (0.1, 0.1, 0.1),\n    ambient_light: (-1.0, 0.0, 0.0),\n    materials: {",
        &["field `ambient_light`", "negative"],
        5,
    );
}

#[test]
fn animate_refuses_a_read_only_frame_before_rendering_it() {
    let dir = scratch("readonly-frames");
    let pattern = dir.join("f_##.png");
    let frame = |n: u32| dir.join(format!("f_{n:02}.png"));
    std::fs::write(frame(1), b"protected").unwrap();
    let mut perms = std::fs::metadata(frame(1)).unwrap().permissions();
    perms.set_readonly(true);
    std::fs::set_permissions(frame(1), perms).unwrap();
    let animate = |extra: &[&str]| {
        bin()
            .arg("animate")
            .arg(common::repo().join("scenes/whitted_orbit.ron"))
            .args(["--frames", "0..3", "--width", "16", "--height", "12", "-q"])
            .args(extra)
            .arg("-o")
            .arg(&pattern)
            .output()
            .unwrap()
    };
    let o = animate(&[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("f_01.png") && err.contains("read-only"),
        "{err}"
    );
    assert_eq!(std::fs::read(frame(1)).unwrap(), b"protected");
    assert!(frame(0).is_file(), "frame 0 comes before the refusal");
    assert!(!frame(2).exists(), "went on past the refusal");
    let o = animate(&["--replace-read-only"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(image::open(frame(1)).is_ok() && frame(2).is_file());
}
