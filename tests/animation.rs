//! Animation: keyframed RON scenes and glTF animations rendered to numbered
//! sequences, frame by frame identical to single renders, sharded and
//! resumable, without rebuilding mesh BVHs.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use wavetrace::{parse_scene, render_scene};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_wavetrace"))
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("wavetrace-anim-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run(args: &[&std::ffi::OsStr]) -> Output {
    let o = bin().args(args).output().unwrap();
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

fn orbit() -> PathBuf {
    common::repo().join("scenes/whitted_orbit.ron")
}

fn animate(dir: &Path, extra: &[&str]) -> Output {
    let pattern = dir.join("f_####.png");
    let orbit = orbit();
    let mut args: Vec<&std::ffi::OsStr> = vec![
        "animate".as_ref(),
        orbit.as_os_str(),
        "-o".as_ref(),
        pattern.as_os_str(),
    ];
    args.extend(["--width", "48", "--height", "36", "--frames", "0..8"].map(std::ffi::OsStr::new));
    args.extend(extra.iter().map(std::ffi::OsStr::new));
    run(&args)
}

fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .map(|p| {
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

#[test]
fn an_animated_frame_equals_render_at_that_frame() {
    let dir = scratch("identical");
    animate(&dir, &[]);
    let single = dir.join("single.png");
    run(&[
        "render".as_ref(),
        orbit().as_os_str(),
        "--frame".as_ref(),
        "5".as_ref(),
        "--width".as_ref(),
        "48".as_ref(),
        "--height".as_ref(),
        "36".as_ref(),
        "-q".as_ref(),
        "-o".as_ref(),
        single.as_os_str(),
    ]);
    assert_eq!(
        std::fs::read(dir.join("f_0005.png")).unwrap(),
        std::fs::read(&single).unwrap()
    );
    // And the frames really move.
    assert_ne!(
        std::fs::read(dir.join("f_0000.png")).unwrap(),
        std::fs::read(dir.join("f_0005.png")).unwrap()
    );
}

#[test]
fn animate_takes_the_same_overrides_as_render() {
    // Every quality and exposure flag of `render`, given to `animate`, gives
    // the same frame as `render --frame` with them; and they take effect.
    let flags = [
        "--exposure",
        "0.25",
        "--min-weight",
        "0.01",
        "--adaptive-threshold",
        "0.1",
        "--adaptive-level",
        "1",
        "--bvh-quality",
        "fastest",
        "--max-depth",
        "3",
    ];
    let dir = scratch("overrides");
    animate(&dir, &flags);
    let single = dir.join("single.png");
    let orbit = orbit();
    let mut args: Vec<&std::ffi::OsStr> = vec![
        "render".as_ref(),
        orbit.as_os_str(),
        "-o".as_ref(),
        single.as_os_str(),
        "-q".as_ref(),
    ];
    args.extend(
        ["--frame", "5", "--width", "48", "--height", "36"]
            .iter()
            .chain(&flags)
            .map(std::ffi::OsStr::new),
    );
    run(&args);
    let frame5 = std::fs::read(dir.join("f_0005.png")).unwrap();
    assert_eq!(frame5, std::fs::read(&single).unwrap());
    let plain = scratch("overrides-plain");
    animate(&plain, &[]);
    assert_ne!(frame5, std::fs::read(plain.join("f_0005.png")).unwrap());
}

#[test]
fn shards_together_render_every_frame_once() {
    let whole = scratch("whole");
    animate(&whole, &[]);
    let sharded = scratch("sharded");
    let mut seen = Vec::new();
    for i in 0..3 {
        let o = animate(&sharded, &["--shard", &format!("{i}/3")]);
        let err = String::from_utf8_lossy(&o.stderr);
        for line in err.lines().filter(|l| l.trim_start().starts_with("frame")) {
            seen.push(
                line.split_whitespace()
                    .nth(1)
                    .unwrap()
                    .parse::<u32>()
                    .unwrap(),
            );
        }
    }
    seen.sort();
    assert_eq!(seen, (0..8).collect::<Vec<_>>(), "each frame exactly once");
    assert_eq!(files(&sharded), files(&whole));
}

#[test]
fn resume_after_an_interruption_gives_the_same_files() {
    let whole = scratch("uninterrupted");
    animate(&whole, &[]);
    let resumed = scratch("resumed");
    // The "interrupted" run got through frames 0..3; a killed write leaves
    // only a hidden temporary file, never a frame, so resume is safe.
    let o = {
        let pattern = resumed.join("f_####.png");
        run(&[
            "animate".as_ref(),
            orbit().as_os_str(),
            "-o".as_ref(),
            pattern.as_os_str(),
            "--width".as_ref(),
            "48".as_ref(),
            "--height".as_ref(),
            "36".as_ref(),
            "--frames".as_ref(),
            "0..3".as_ref(),
        ])
    };
    assert!(String::from_utf8_lossy(&o.stderr).contains("wrote 3 frames"));
    std::fs::write(resumed.join(".f_0003.png.99999.tmp"), b"half a frame").unwrap();
    let o = animate(&resumed, &["--resume"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.matches("skipped (--resume)").count(), 3, "{err}");
    // Written and skipped frames are counted apart.
    assert!(
        err.contains("wrote 5 frames, skipped 3 already written (--resume) of 0..8"),
        "{err}"
    );
    // The killed run's temporary file (its process, 99999, is gone) was
    // removed when frame 3 was written.
    assert!(!resumed.join(".f_0003.png.99999.tmp").exists());
    assert_eq!(files(&resumed), files(&whole));
}

const MOVING_MESH: &str = r#"Scene(
    camera: (position: (0.0, 1.0, -4.0), look_at: (0.0, 0.5, 0.0)),
    render: (width: 32, height: 24),
    lights: [ Directional(direction: (0.2, -1.0, 0.3), irradiance: (2.0, 2.0, 2.0)) ],
    objects: [
        (name: "floor", shape: Plane),
        (name: "tri", shape: Mesh(positions: [(-1.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.5, 0.0)], indices: [0, 1, 2])),
    ],
    animation: (
        fps: 10.0,
        frames: (0, 6),
        tracks: [
            (target: Object("tri"), property: Translation, interpolation: Step,
                keys: [(0.0, (0.0, 0.0, 0.0)), (0.2, (0.3, 0.0, 0.0)), (0.4, (0.6, 0.0, 0.0))]),
            (target: Object("tri"), property: Rotation, interpolation: Linear,
                keys: [(0.0, (0.0, 0.0, 0.0)), (0.5, (0.0, 90.0, 0.0))]),
            (target: Light(0), property: Rotation, interpolation: Linear,
                keys: [(0.0, (0.0, 0.0, 0.0)), (0.5, (10.0, 0.0, 0.0))]),
        ],
    ),
)"#;

#[test]
fn meshes_are_not_rebuilt_when_only_transforms_move() {
    let mut scene = parse_scene(MOVING_MESH, Path::new("moving.ron")).unwrap();
    let mut builds = Vec::new();
    let mut films = Vec::new();
    for f in 0..6 {
        scene.frame = Some(f);
        let frame = render_scene(&mut scene, &|_| {});
        builds.push(frame.accel.blas_builds);
        films.push(frame.film);
    }
    assert_eq!(builds, [1, 0, 0, 0, 0, 0]);
    assert_ne!(films[0], films[3], "the mesh moves");
}

#[test]
fn unchanged_frames_are_reused() {
    let dir = scratch("reuse");
    let scene = dir.join("still.ron");
    // Frames 5.. hold still: every track has reached its last key.
    std::fs::write(
        &scene,
        MOVING_MESH.replace("frames: (0, 6)", "frames: (0, 9)"),
    )
    .unwrap();
    let pattern = dir.join("s_##.png");
    let o = run(&[
        "animate".as_ref(),
        scene.as_os_str(),
        "-o".as_ref(),
        pattern.as_os_str(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.matches("previous frame reused").count(), 3, "{err}");
    assert_eq!(
        std::fs::read(dir.join("s_06.png")).unwrap(),
        std::fs::read(dir.join("s_05.png")).unwrap()
    );
}

#[test]
fn bad_tracks_name_the_track() {
    for (from, to, needle) in [
        (
            r#"Object("tri"), property: Translation"#,
            r#"Object("triangle"), property: Translation"#,
            "no object named \"triangle\"",
        ),
        (
            "(0.2, (0.3, 0.0, 0.0))",
            "(0.0, (0.3, 0.0, 0.0))",
            "times must increase",
        ),
        (
            "(0.4, (0.6, 0.0, 0.0))",
            "(0.4, (NaN, 0.0, 0.0))",
            "not a finite number",
        ),
        (
            "Light(0), property: Rotation",
            "Light(3), property: Rotation",
            "no light 3",
        ),
        (
            "Light(0), property: Rotation",
            "Light(0), property: Scale",
            "cannot be animated by Scale",
        ),
    ] {
        assert!(MOVING_MESH.contains(from), "{from}");
        let e = parse_scene(&MOVING_MESH.replacen(from, to, 1), Path::new("bad.ron"))
            .err()
            .expect(to)
            .to_string();
        assert!(
            e.contains("animation track") && e.contains(needle) && e.contains("bad.ron:"),
            "{e}"
        );
    }
}

#[test]
fn cesium_milk_truck_rolls_its_wheels() {
    let Some(shared) = common::shared("the CesiumMilkTruck animation test") else {
        return;
    };
    let path = shared.join("assets/gltf/CesiumMilkTruck/glTF-Binary/CesiumMilkTruck.glb");
    let mut scene = wavetrace::load_scene(&path).unwrap();
    let anim = scene.animation.clone().expect("the truck is animated");
    assert!(
        anim.frames.1 > 10 && anim.tracks.len() >= 2,
        "{:?}",
        anim.frames
    );
    scene.settings.width = 320;
    scene.settings.height = 240;
    // The tracks turn the wheel nodes: their rotations differ between frames.
    use wavetrace::scene::animation::Target;
    let rotations = |scene: &wavetrace::Scene| -> Vec<glam::DQuat> {
        anim.tracks
            .iter()
            .filter_map(|t| match t.target {
                Target::Transform(e) => scene
                    .world
                    .get::<&wavetrace::scene::components::Transform>(e)
                    .ok()
                    .map(|tr| tr.rotation),
                _ => None,
            })
            .collect()
    };
    // Loaded, the scene is set to the first frame; rendering poses it.
    assert_eq!(scene.frame, Some(anim.frames.0));
    let first = render_scene(&mut scene, &|_| {}).film;
    let before = rotations(&scene);
    let quarter = anim.frames.1 / 4;
    assert!(wavetrace::pose_frame(&mut scene, quarter));
    let after = rotations(&scene);
    let turned = before
        .iter()
        .zip(&after)
        .filter(|(a, b)| a.dot(**b).abs() < 0.999)
        .count();
    assert!(turned >= 2, "{turned} wheel nodes turned");
    let later = render_scene(&mut scene, &|_| {});
    assert_eq!(later.accel.blas_builds, 0);
    let moved = first
        .pixels
        .iter()
        .zip(&later.film.pixels)
        .filter(|(a, b)| (**a - **b).abs().max_element() > 1e-3)
        .count();
    // Wheels turning about their axles change only the few pixels of the
    // hub details (their tyres are round): some pixels, and not the body.
    // A wrong axis would wobble the wheels and change far more.
    assert!(moved > 0, "no pixel changed: the wheels should turn");
    assert!(moved < first.pixels.len() / 100, "{moved} pixels changed");
}

#[test]
fn a_gltf_object_in_a_ron_scene_plays_its_named_animation() {
    let Some(_) = common::shared("the glTF-in-RON animation test") else {
        return;
    };
    let mut scene =
        wavetrace::load_scene(&common::repo().join("scenes/with_shared_assets/gltf_showcase.ron"))
            .unwrap();
    let anim = scene
        .animation
        .clone()
        .expect("the truck's Wheels animation");
    assert_eq!(anim.fps, 24.0);
    assert!(anim.tracks.len() >= 2 && anim.frames.1 > 10);
    assert!(
        wavetrace::pose_frame(&mut scene, 5),
        "frame 5 turns the wheels"
    );
    // A name the file does not have is an error naming the ones it has.
    let text =
        std::fs::read_to_string(common::repo().join("scenes/with_shared_assets/gltf_showcase.ron"))
            .unwrap();
    let bad = text.replace("animation: \"Wheels\"", "animation: \"Doors\"");
    let path = common::repo().join("scenes/with_shared_assets/__bad.ron");
    let e = wavetrace::parse_scene(&bad, &path)
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("no animation named \"Doors\"") && e.contains("Wheels"),
        "{e}"
    );
}

/// A glTF file: node "rig" slides from x = 0 to x = 2 over one second
/// (frames 0 to 24); a point light of intensity 10 W/sr (6830 cd at 683
/// lm/W) sits 2 above it; a camera
/// looks straight down from 5 above either the rig (`camera_on_rig`) or the
/// origin; a white Lambert floor quad lies in y = 0.
fn rig_gltf(dir: &Path, camera_on_rig: bool) -> PathBuf {
    let floats: [f32; 20] = [
        0.0, 1.0, // key times
        0.0, 0.0, 0.0, 2.0, 0.0, 0.0, // rig translations
        -10.0, 0.0, -10.0, 10.0, 0.0, -10.0, 10.0, 0.0, 10.0, -10.0, 0.0, 10.0, // floor
    ];
    let mut bytes: Vec<u8> = floats.iter().flat_map(|f| f.to_le_bytes()).collect();
    bytes.extend([0u16, 2, 1, 0, 3, 2].iter().flat_map(|i| i.to_le_bytes()));
    let (rig_children, root_nodes) = if camera_on_rig {
        ("[1, 2]", "[0, 3]")
    } else {
        ("[1]", "[0, 2, 3]")
    };
    // Rotation -90 degrees about x: the camera's -z looks down -y.
    let h = std::f32::consts::FRAC_1_SQRT_2;
    let json = format!(
        r#"{{
  "asset": {{"version": "2.0"}},
  "extensionsUsed": ["KHR_lights_punctual"],
  "extensions": {{"KHR_lights_punctual": {{"lights": [{{"type": "point", "intensity": 6830.0}}]}}}},
  "scene": 0,
  "scenes": [{{"nodes": {root_nodes}}}],
  "nodes": [
    {{"name": "rig", "children": {rig_children}}},
    {{"name": "lamp", "translation": [0, 2, 0], "extensions": {{"KHR_lights_punctual": {{"light": 0}}}}}},
    {{"name": "eye", "translation": [0, 5, 0], "rotation": [-{h}, 0, 0, {h}], "camera": 0}},
    {{"name": "floor", "mesh": 0}}
  ],
  "cameras": [{{"type": "perspective", "perspective": {{"yfov": 0.5, "znear": 0.01, "aspectRatio": 1.0}}}}],
  "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 2}}, "indices": 3}}]}}],
  "animations": [{{"channels": [{{"sampler": 0, "target": {{"node": 0, "path": "translation"}}}}],
                  "samplers": [{{"input": 0, "output": 1, "interpolation": "LINEAR"}}]}}],
  "accessors": [
    {{"bufferView": 0, "componentType": 5126, "count": 2, "type": "SCALAR", "min": [0], "max": [1]}},
    {{"bufferView": 0, "byteOffset": 8, "componentType": 5126, "count": 2, "type": "VEC3"}},
    {{"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-10, 0, -10], "max": [10, 0, 10]}},
    {{"bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR"}}
  ],
  "bufferViews": [
    {{"buffer": 0, "byteOffset": 0, "byteLength": 32}},
    {{"buffer": 0, "byteOffset": 32, "byteLength": 48, "target": 34962}},
    {{"buffer": 0, "byteOffset": 80, "byteLength": 12, "target": 34963}}
  ],
  "buffers": [{{"byteLength": {len}, "uri": "data:application/octet-stream;base64,{data}"}}]
}}"#,
        len = bytes.len(),
        data = common::base64(&bytes),
    );
    let path = dir.join(if camera_on_rig {
        "eye_on_rig.gltf"
    } else {
        "lamp_on_rig.gltf"
    });
    std::fs::write(&path, json).unwrap();
    path
}

#[test]
fn a_light_on_an_animated_gltf_node_moves_with_it() {
    let dir = scratch("lamp-on-rig");
    let mut scene = wavetrace::load_scene(&rig_gltf(&dir, false)).unwrap();
    // An odd size puts the centre pixel's ray straight down at the origin.
    scene.settings.width = 65;
    scene.settings.height = 65;
    let mut centre = |frame: u32| {
        scene.frame = Some(frame);
        let f = render_scene(&mut scene, &|_| {});
        let world = wavetrace::systems::run_frame_systems(&mut scene).render;
        let wavetrace::light::Light::Point { position, .. } = world.lights[0] else {
            panic!("a point light")
        };
        (f.film.get(32, 32), world.origin + position.as_dvec3())
    };
    // Frame 0: the lamp 2 above the origin; radiance of the white floor
    // below it: (1/pi) I cos / r^2 = 10 / (4 pi).
    let (l0, p0) = centre(0);
    assert!(
        (p0 - glam::DVec3::new(0.0, 2.0, 0.0)).length() < 1e-6,
        "{p0}"
    );
    let expect0 = 10.0 / (4.0 * std::f32::consts::PI);
    // Frame 24 (one second): the rig and lamp at x = 2; r^2 = 8, cos = 2/sqrt 8.
    let (l24, p24) = centre(24);
    assert!(
        (p24 - glam::DVec3::new(2.0, 2.0, 0.0)).length() < 1e-6,
        "{p24}"
    );
    let expect24 = 10.0 * (2.0 / 8f32.sqrt()) / 8.0 / std::f32::consts::PI;
    // Frame 12: halfway, r^2 = 5, cos = 2/sqrt 5.
    let (l12, _) = centre(12);
    let expect12 = 10.0 * (2.0 / 5f32.sqrt()) / 5.0 / std::f32::consts::PI;
    for (got, want) in [(l0, expect0), (l12, expect12), (l24, expect24)] {
        // f32 shading of a hit a few ulps off the origin.
        assert!(
            (got - glam::Vec3::splat(want)).abs().max_element() < 1e-4 * want,
            "{got} against {want}"
        );
    }
}

#[test]
fn a_camera_on_an_animated_gltf_node_moves_with_it() {
    let dir = scratch("eye-on-rig");
    let mut scene = wavetrace::load_scene(&rig_gltf(&dir, true)).unwrap();
    scene.settings.width = 65;
    scene.settings.height = 65;
    for (frame, x) in [(0, 0.0), (12, 1.0), (24, 2.0), (30, 2.0)] {
        scene.frame = Some(frame);
        let rs = wavetrace::systems::run_frame_systems(&mut scene).render;
        // Render space is centred on the camera: its origin is the eye.
        let eye = glam::DVec3::new(x, 5.0, 0.0);
        assert!(
            (rs.origin - eye).length() < 1e-6,
            "frame {frame}: {}",
            rs.origin
        );
        assert!((rs.camera.forward - glam::Vec3A::NEG_Y).length() < 1e-6);
        // The lamp rides along: still 3 below the eye.
        let wavetrace::light::Light::Point { position, .. } = rs.lights[0] else {
            panic!("a point light")
        };
        assert!((position - glam::Vec3A::new(0.0, -3.0, 0.0)).length() < 1e-6);
    }
    // Eye and lamp move together, so the floor straight below the eye is
    // always the point straight below the lamp: 10 / (4 pi) at every
    // frame. An eye left behind at x = 0 would see 10 cos / r^2 / pi with
    // r^2 = 8 at frame 24, and a lamp left behind the same.
    let want = 10.0 / (4.0 * std::f32::consts::PI);
    for frame in [0, 24] {
        scene.frame = Some(frame);
        let l = render_scene(&mut scene, &|_| {}).film.get(32, 32);
        assert!(
            (l - glam::Vec3::splat(want)).abs().max_element() < 1e-4 * want,
            "frame {frame}: {l} against {want}"
        );
    }
}

#[test]
fn shard_auto_reads_slurm_and_kubernetes_and_refuses_without_them() {
    let whole = scratch("auto-whole");
    animate(&whole, &[]);
    let sharded = scratch("auto-sharded");
    let pattern = sharded.join("f_####.png");
    let orbit = orbit();
    let shard = |env: &[(&str, &str)]| {
        let mut c = bin();
        c.args([
            "animate".as_ref(),
            orbit.as_os_str(),
            "-o".as_ref(),
            pattern.as_os_str(),
        ])
        .args([
            "--width", "48", "--height", "36", "--frames", "0..8", "--shard", "auto",
        ]);
        for k in [
            "SLURM_ARRAY_TASK_ID",
            "SLURM_ARRAY_TASK_MIN",
            "SLURM_ARRAY_TASK_MAX",
            "SLURM_ARRAY_TASK_COUNT",
            "SLURM_ARRAY_TASK_STEP",
            "JOB_COMPLETION_INDEX",
            "WAVETRACE_SHARD_COUNT",
        ] {
            c.env_remove(k);
        }
        c.envs(env.iter().copied()).output().unwrap()
    };
    // A Slurm array 1-2 and a Kubernetes index 0 of 3 between them: shards
    // 0, 1 and 2 of 3.
    for env in [
        vec![
            ("SLURM_ARRAY_TASK_ID", "1"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_MAX", "3"),
        ],
        vec![
            ("SLURM_ARRAY_TASK_ID", "3"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
        ],
        vec![
            ("JOB_COMPLETION_INDEX", "1"),
            ("WAVETRACE_SHARD_COUNT", "3"),
        ],
    ] {
        let o = shard(&env);
        assert!(
            o.status.success(),
            "{env:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    assert_eq!(files(&sharded), files(&whole));
    let o = shard(&[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("no scheduler") && err.contains("--shard i/n"),
        "{err}"
    );
}

#[test]
fn gnu_parallel_over_three_shards_writes_every_frame_once() {
    if Command::new("parallel").arg("--version").output().is_err() {
        eprintln!("notice: GNU parallel is not installed (.ci/run installs it); skipping");
        return;
    }
    let whole = scratch("parallel-whole");
    animate(&whole, &[]);
    let dir = scratch("parallel");
    let pattern = dir.join("f_####.png");
    // The README's line, with the test's size and frames.
    let o = Command::new("parallel")
        .args(["--halt", "now,fail=1", "-j", "3"])
        .arg(env!("CARGO_BIN_EXE_wavetrace"))
        .args([
            "animate".as_ref(),
            orbit().as_os_str(),
            "-o".as_ref(),
            pattern.as_os_str(),
        ])
        .args([
            "--width", "48", "--height", "36", "--frames", "0..8", "--shard", "{}/3", ":::", "0",
            "1", "2",
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    // Each frame written exactly once across the three runs, and the same
    // files as one unsharded run.
    let mut written: Vec<&str> = err
        .lines()
        .filter(|l| l.trim_start().starts_with("frame"))
        .filter_map(|l| l.split_whitespace().nth(1))
        .collect();
    written.sort();
    assert_eq!(written, ["0", "1", "2", "3", "4", "5", "6", "7"], "{err}");
    assert_eq!(files(&dir), files(&whole));
}
