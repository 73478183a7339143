//! Hostile and absurd input: every file below once crashed (exit 101),
//! hung, or silently rendered something wrong. Each must now fail with a
//! clear error naming the file and the field, or render correctly.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("wavetrace-hostile-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Renders `scene` small with the binary; returns (exit code, stderr).
fn render(scene: &Path, out: &Path) -> (Option<i32>, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_wavetrace"))
        .arg("render")
        .arg(scene)
        .args(["--width", "16", "--height", "12", "-o"])
        .arg(out)
        .output()
        .unwrap();
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

const RON: &str = r#"Scene(
    camera: (position: (0.0, 1.0, -6.0), look_at: (0.0, 0.5, 0.0)),
    materials: { "m": (albedo: (0.5, 0.5, 0.5), reflect: (0.1, 0.1, 0.1)) },
    lights: [ Point(position: (0.0, 4.0, -2.0), intensity: (9.0, 9.0, 9.0)) ],
    objects: [
        (name: "unit", shape: Sphere(radius: 1.0), material: "m"),
        (name: "other", shape: Sphere(radius: 0.5), material: "m", transform: (translation: (2.0, 0.0, 0.0))),
        (name: "tri", shape: Mesh(positions: [(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0)], indices: [0, 1, 2])),
    ],
    animation: (fps: 24.0, tracks: [
        (target: Object("other"), property: Translation, keys: [(0.0, (2.0, 0.0, 0.0)), (1.0, (3.0, 0.0, 0.0))]),
    ]),
)"#;

#[test]
fn absurd_numbers_in_ron_scenes_are_refused_naming_the_field() {
    let dir = scratch("ron");
    let cases = [
        ("Sphere(radius: 0.5)", "Sphere(radius: 1e38)", "radius"),
        (
            "translation: (2.0, 0.0, 0.0))),",
            "translation: (1e19, 0.0, 0.0))),",
            "transform.translation",
        ),
        (
            "translation: (2.0, 0.0, 0.0))),",
            "translation: (2.0, 0.0, 0.0), scale: (1e19, 1.0, 1.0))),",
            "transform.scale",
        ),
        (
            "(1.0, 0.0, 0.0), (0.0, 1.0, 0.0)]",
            "(3.4e38, 0.0, 0.0), (0.0, 1.0, 0.0)]",
            "positions",
        ),
        ("(1.0, (3.0, 0.0, 0.0))", "(1.0, (1e20, 0.0, 0.0))", "keys"),
        (
            "reflect: (0.1, 0.1, 0.1)",
            "reflect: (1e38, 0.1, 0.1)",
            "reflect",
        ),
        ("fps: 24.0", "fps: 1e300", "fps"),
        ("(1.0, (3.0", "(1e11, (3.0", "fps"),
    ];
    for (from, to, field) in cases {
        assert!(RON.contains(from), "{from}");
        let scene = dir.join("bad.ron");
        std::fs::write(&scene, RON.replacen(from, to, 1)).unwrap();
        let out = dir.join("x.png");
        let (code, err) = render(&scene, &out);
        assert_eq!(code, Some(2), "{to}: {err}");
        assert!(
            err.contains("bad.ron:") && err.contains(&format!("field `{field}`")),
            "{to}: {err}"
        );
        assert!(!err.contains("panicked") && !out.exists(), "{to}: {err}");
    }
}

#[test]
fn in_range_values_that_multiply_past_f32_are_left_out_not_crashed_on() {
    // Radius 1e12 under a scale of 1e12: each value within the limit, the
    // product 1e24 past what the BVH's f32 area arithmetic holds.
    let dir = scratch("product");
    let scene = dir.join("big.ron");
    std::fs::write(
        &scene,
        RON.replacen(
            r#"Sphere(radius: 0.5), material: "m", transform: (translation: (2.0, 0.0, 0.0))"#,
            r#"Sphere(radius: 1e12), material: "m", transform: (translation: (2.0, 0.0, 0.0), scale: (1e12, 1e12, 1e12))"#,
            1,
        ),
    )
    .unwrap();
    let out = dir.join("x.png");
    let (code, err) = render(&scene, &out);
    assert_eq!(code, Some(0), "{err}");
    assert!(err.contains("warning: 1 instances left out"), "{err}");
    assert!(out.is_file());
}

/// A glTF quad (4 positions, 6 u16 indices, then 4 bytes of padding and
/// 16 zero bytes that bufferView 2 names) with `edit` applied to its JSON;
/// `first` replaces the first position's x.
fn gltf_with(dir: &Path, name: &str, first: f32, edit: impl Fn(String) -> String) -> PathBuf {
    let floats: [f32; 12] = [
        first, -1.0, 0.0, 1.0, -1.0, 0.0, 1.0, 1.0, 0.0, -1.0, 1.0, 0.0,
    ];
    let mut bytes: Vec<u8> = floats.iter().flat_map(|f| f.to_le_bytes()).collect();
    bytes.extend([0u16, 1, 2, 0, 2, 3].iter().flat_map(|i| i.to_le_bytes()));
    bytes.extend([0u8; 20]);
    let json = format!(
        r#"{{"asset": {{"version": "2.0"}}, "scene": 0, "scenes": [{{"nodes": [0]}}],
  "nodes": [{{"mesh": 0}}],
  "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}}, "indices": 1}}]}}],
  "accessors": [
    {{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-1, -1, 0], "max": [1, 1, 0]}},
    {{"bufferView": 1, "componentType": 5123, "count": 6, "type": "SCALAR"}}],
  "bufferViews": [{{"buffer": 0, "byteLength": 48}}, {{"buffer": 0, "byteOffset": 48, "byteLength": 12}},
    {{"buffer": 0, "byteOffset": 64, "byteLength": 16}}],
  "buffers": [{{"byteLength": 80, "uri": "data:application/octet-stream;base64,{}"}}]}}"#,
        common::base64(&bytes)
    );
    let path = dir.join(format!("{name}.gltf"));
    std::fs::write(&path, edit(json)).unwrap();
    path
}

fn gltf(dir: &Path, name: &str, edit: impl Fn(String) -> String) -> PathBuf {
    gltf_with(dir, name, -1.0, edit)
}

#[test]
fn hostile_gltf_files_are_refused_naming_what_is_wrong() {
    let dir = scratch("gltf");
    // The base file is fine.
    let ok = gltf(&dir, "ok", |j| j);
    assert!(wavetrace::load_scene(&ok).is_ok());
    type Edit = Box<dyn Fn(String) -> String>;
    let r = |a: &'static str, b: &'static str| -> Edit {
        Box::new(move |j: String| j.replacen(a, b, 1))
    };
    let cases: Vec<(&str, Edit, &str)> = vec![
        // Accessors of a type or layout the spec does not allow.
        ("float_indices", r(r#""componentType": 5123, "count": 6"#, r#""componentType": 5126, "count": 3"#), "does not allow for"),
        ("u32_texcoord", r(r#""POSITION": 0}"#, r#""POSITION": 0, "TEXCOORD_0": 2}"#).chain(r(r#""type": "SCALAR"}]"#, r#""type": "SCALAR"}, {"bufferView": 0, "componentType": 5125, "count": 4, "type": "VEC2"}]"#)), "TEXCOORD_0"),
        ("vec2_color", r(r#""POSITION": 0}"#, r#""POSITION": 0, "COLOR_0": 2}"#).chain(r(r#""type": "SCALAR"}]"#, r#""type": "SCALAR"}, {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC2"}]"#)), "COLOR_0"),
        ("stride_4", r(r#"{"buffer": 0, "byteLength": 48}"#, r#"{"buffer": 0, "byteLength": 48, "byteStride": 4}"#), "byteStride 4"),
        ("no_position", r(r#""attributes": {"POSITION": 0}"#, r#""attributes": {}"#), "POSITION"),
        // Found by the gltf_file fuzz target: panicked in gltf-json's own validation.
        ("position_past_accessors", r(r#""accessors": ["#, r#""no_accessors": ["#), "accessor 0 does not exist (0 accessors)"),
        ("few_normals", r(r#""POSITION": 0}"#, r#""POSITION": 0, "NORMAL": 2}"#).chain(r(r#""type": "SCALAR"}]"#, r#""type": "SCALAR"}, {"bufferView": 0, "componentType": 5126, "count": 2, "type": "VEC3"}]"#)), "NORMAL has 2 values for 4"),
        ("long_indices", r(r#""componentType": 5123, "count": 6"#, r#""componentType": 5123, "count": 9"#), "do not fit"),
        ("sparse_huge", r(r#"{"bufferView": 1, "componentType": 5123, "count": 6, "type": "SCALAR"}"#, r#"{"bufferView": 1, "componentType": 5123, "count": 6, "type": "SCALAR"}, {"componentType": 5126, "count": 4294967295, "type": "VEC3", "min": [-1, -1, 0], "max": [1, 1, 0], "sparse": {"count": 1, "indices": {"bufferView": 1, "componentType": 5123}, "values": {"bufferView": 0}}}"#).chain(r(r#""POSITION": 0}"#, r#""POSITION": 2}"#)), "no buffer view behind them"),
        // Absurd values.
        ("huge_scale", r(r#""nodes": [{"mesh": 0}]"#, r#""nodes": [{"mesh": 0, "scale": [3.4e38, 1, 1]}]"#), "beyond the limit"),
        ("zero_quaternion", r(r#""nodes": [{"mesh": 0}]"#, r#""extensionsUsed": ["EXT_mesh_gpu_instancing"], "nodes": [{"mesh": 0, "extensions": {"EXT_mesh_gpu_instancing": {"attributes": {"ROTATION": 2}}}}]"#).chain(r(r#""type": "SCALAR"}]"#, r#""type": "SCALAR"}, {"bufferView": 2, "componentType": 5126, "count": 1, "type": "VEC4"}]"#)), "zero or non-finite rotation"),
        ("dag", Box::new(|j: String| {
            // 24 levels, each listing the next twice: 2^24 paths.
            let mut nodes: Vec<String> = (0..24).map(|i| format!(r#"{{"children": [{0}, {0}]}}"#, i + 1)).collect();
            nodes.push(r#"{"mesh": 0}"#.into());
            j.replacen(r#""nodes": [{"mesh": 0}]"#, &format!(r#""nodes": [{}]"#, nodes.join(", ")), 1)
        }), "node graph expands"),
        ("no_image_source", r(r#""nodes": [{"mesh": 0}]"#, r#""nodes": [{"mesh": 0}], "images": [{}], "textures": [{"source": 0}], "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}]"#).chain(r(r#""indices": 1}"#, r#""indices": 1, "material": 0}"#)), "image 0"),
        ("image_without_mime", r(r#""nodes": [{"mesh": 0}]"#, r#""nodes": [{"mesh": 0}], "images": [{"bufferView": 0}], "textures": [{"source": 0}], "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}]"#).chain(r(r#""indices": 1}"#, r#""indices": 1, "material": 0}"#)), "image 0"),
    ];
    let huge: (&str, Edit, &str) = (
        "huge_position",
        r(r#""min": [-1, -1, 0]"#, r#""min": [-1, -1, 0]"#),
        "beyond the limit",
    );
    for (i, (name, edit, needle)) in cases.into_iter().chain([huge]).enumerate() {
        let first = if name == "huge_position" {
            3.4e38
        } else {
            -1.0
        };
        let _ = i;
        let path = gltf_with(&dir, name, first, edit);
        let out = dir.join("x.png");
        let (code, err) = render(&path, &out);
        assert_eq!(code, Some(2), "{name}: {err}");
        assert!(
            err.contains(&format!("{name}.gltf")) && err.contains(needle),
            "{name}: {err}"
        );
        assert!(!err.contains("panicked") && !out.exists(), "{name}: {err}");
    }
}

trait Chain {
    fn chain(self, next: Box<dyn Fn(String) -> String>) -> Box<dyn Fn(String) -> String>;
}

impl Chain for Box<dyn Fn(String) -> String> {
    fn chain(self, next: Box<dyn Fn(String) -> String>) -> Box<dyn Fn(String) -> String> {
        Box::new(move |j| next(self(j)))
    }
}

#[cfg(unix)]
#[test]
fn symlinks_and_special_files_named_by_a_model_are_refused() {
    let dir = scratch("links");
    let model = dir.join("model");
    std::fs::create_dir_all(&model).unwrap();
    std::fs::write(dir.join("secret.txt"), "TOP SECRET").unwrap();
    let with_uri = |name: &str, uri: &str| {
        let base = gltf(&model, "base", |j| j);
        let text = std::fs::read_to_string(&base).unwrap();
        let start = text.find("data:application").unwrap();
        let end = start + text[start..].find('"').unwrap();
        let path = model.join(format!("{name}.gltf"));
        std::fs::write(&path, format!("{}{uri}{}", &text[..start], &text[end..])).unwrap();
        path
    };
    std::os::unix::fs::symlink(dir.join("secret.txt"), model.join("escape.bin")).unwrap();
    std::os::unix::fs::symlink(&dir, model.join("tree")).unwrap();
    std::os::unix::fs::symlink("/dev/zero", model.join("zero.bin")).unwrap();
    let fifo = model.join("fifo.bin");
    assert!(
        Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    for (name, uri, needle) in [
        ("escape", "escape.bin", "outside the model's folder"),
        ("tree", "tree/secret.txt", "outside the model's folder"),
        ("zero", "zero.bin", "outside the model's folder"),
        ("fifo", "fifo.bin", "not a regular file"),
    ] {
        let path = with_uri(name, uri);
        let start = std::time::Instant::now();
        let out = dir.join("x.png");
        let (code, err) = render(&path, &out);
        assert_eq!(code, Some(2), "{name}: {err}");
        assert!(
            err.contains(needle) && !err.contains("TOP SECRET"),
            "{name}: {err}"
        );
        assert!(start.elapsed().as_secs() < 10, "{name}: it hung");
    }
}

/// CRC-32 (PNG's), for hand-made chunks.
fn crc32(bytes: &[u8]) -> u32 {
    let mut c = 0xffff_ffffu32;
    for &b in bytes {
        c ^= b as u32;
        for _ in 0..8 {
            c = if c & 1 != 0 {
                0xedb8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
    }
    !c
}

#[test]
fn a_texture_too_large_to_decode_is_refused_from_its_header() {
    // A PNG that claims 17000 x 17000 pixels (289 million texels, about
    // 5.8 GB decoded) in a few dozen bytes: refused before decoding.
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut ihdr = b"IHDR".to_vec();
    ihdr.extend(17000u32.to_be_bytes());
    ihdr.extend(17000u32.to_be_bytes());
    ihdr.extend([8, 2, 0, 0, 0]);
    png.extend(13u32.to_be_bytes());
    png.extend(&ihdr);
    png.extend(crc32(&ihdr).to_be_bytes());
    // A first image-data chunk (an empty zlib stream) ends the header.
    for (kind, data) in [
        (
            &b"IDAT"[..],
            &[0x78u8, 0x9c, 0x03, 0x00, 0x00, 0x00, 0x00, 0x01][..],
        ),
        (b"IEND", &[]),
    ] {
        let mut chunk = kind.to_vec();
        chunk.extend(data);
        png.extend((data.len() as u32).to_be_bytes());
        png.extend(&chunk);
        png.extend(crc32(&chunk).to_be_bytes());
    }
    let dir = scratch("texture");
    let uri = format!("data:image/png;base64,{}", common::base64(&png));
    let path = gltf(&dir, "huge_texture", |j| {
        j.replacen(
            r#""nodes": [{"mesh": 0}]"#,
            &format!(r#""nodes": [{{"mesh": 0}}], "images": [{{"uri": "{uri}"}}], "textures": [{{"source": 0}}], "materials": [{{"pbrMetallicRoughness": {{"baseColorTexture": {{"index": 0}}}}}}]"#),
            1,
        )
        .replacen(r#""indices": 1}"#, r#""indices": 1, "material": 0}"#, 1)
    });
    let start = std::time::Instant::now();
    let (code, err) = render(&path, &dir.join("x.png"));
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("17000x17000") && err.contains("texels"),
        "{err}"
    );
    assert!(start.elapsed().as_secs() < 10);
}

#[test]
fn coincident_objects_build_their_bvh_in_time() {
    // 16,384 spheres at one place: PLOC's tie-breaking made the TLAS build
    // quadratic (about 9 s here); with duplicates told apart it takes
    // milliseconds.
    let dir = scratch("coincident");
    let spheres = vec!["(shape: Sphere(radius: 0.5))"; 16384].join(",\n");
    let scene = dir.join("spheres.ron");
    std::fs::write(
        &scene,
        format!(
            r#"Scene(camera: (position: (0.2, 0.2, -5.0), look_at: (0.2, 0.2, 0.0)),
    lights: [Directional(direction: (0.0, 0.0, 1.0), irradiance: (1.0, 1.0, 1.0))],
    objects: [{spheres}])"#
        ),
    )
    .unwrap();
    let start = std::time::Instant::now();
    let (code, err) = render(&scene, &dir.join("spheres.png"));
    assert_eq!(code, Some(0), "{err}");
    assert!(start.elapsed().as_secs_f64() < 4.0, "{:?}", start.elapsed());
}

#[test]
fn normalized_integer_morph_weights_are_accepted() {
    // glTF allows morph target weights as normalized u8: such a file loads
    // (its weights are not applied, with a warning), as float ones do.
    let dir = scratch("weights");
    let path = gltf(&dir, "weights", |j| {
        j.replacen(
            r#""type": "SCALAR"}]"#,
            r#""type": "SCALAR"},
    {"bufferView": 0, "byteOffset": 12, "componentType": 5126, "count": 1, "type": "SCALAR", "min": [1], "max": [1]},
    {"bufferView": 2, "componentType": 5121, "normalized": true, "count": 1, "type": "SCALAR"}],
  "animations": [{"channels": [{"sampler": 0, "target": {"node": 0, "path": "weights"}}],
                  "samplers": [{"input": 2, "output": 3}]}]"#,
            1,
        )
    });
    let scene = wavetrace::load_scene(&path).unwrap_or_else(|e| panic!("{e}"));
    assert!(
        scene
            .warnings
            .iter()
            .any(|w| w.contains("morph target weights")),
        "{:?}",
        scene.warnings
    );
}

#[test]
fn a_mesh_of_duplicated_triangles_builds_its_bvh_in_time() {
    // 16,384 copies of one triangle in one mesh: the BLAS build had the same
    // quadratic tie-breaking as coincident instances.
    let dir = scratch("duplicated-triangles");
    let n = 16384;
    let positions = "(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0)";
    let indices = vec!["0, 1, 2"; n].join(", ");
    let scene = dir.join("tris.ron");
    std::fs::write(
        &scene,
        format!(
            r#"Scene(camera: (position: (0.2, 0.2, -5.0), look_at: (0.2, 0.2, 0.0)),
    lights: [Directional(direction: (0.0, 0.0, 1.0), irradiance: (1.0, 1.0, 1.0))],
    objects: [(shape: Mesh(positions: [{positions}], indices: [{indices}]))])"#
        ),
    )
    .unwrap();
    let start = std::time::Instant::now();
    let (code, err) = render(&scene, &dir.join("tris.png"));
    assert_eq!(code, Some(0), "{err}");
    assert!(start.elapsed().as_secs_f64() < 4.0, "{:?}", start.elapsed());
    // And the triangle is where it is: the centre pixel sees it lit.
    let img = image::open(dir.join("tris.png")).unwrap().to_rgb8();
    let (w, h) = img.dimensions();
    assert!(
        img.get_pixel(w / 2, h / 2)[0] > 0,
        "the triangle is not seen"
    );
}
