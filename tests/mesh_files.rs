//! OBJ and PLY meshes, in RON scenes and on their own, and scene files
//! chosen by extension.

mod common;

use std::path::{Path, PathBuf};

use wavetrace::{load_scene, parse_scene, render_scene};

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("wavetrace-mesh-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A unit square in y = 0, facing +y, as one four-sided polygon.
const OBJ: &str = "mtllib red.mtl
v -1 0 -1
v 1 0 -1
v 1 0 1
v -1 0 1
vn 0 1 0
vt 0 0
vt 1 0
vt 1 1
vt 0 1
usemtl red
f 1/1/1 4/4/1 3/3/1 2/2/1
";

const MTL: &str = "newmtl red
Kd 0.9 0.1 0.1
Ks 0 0 0
Ns 16
";

const PLY_ASCII: &str = "ply
format ascii 1.0
comment the same square
element vertex 4
property float x
property float y
property float z
property float nx
property float ny
property float nz
element face 1
property list uchar int vertex_indices
end_header
-1 0 -1 0 1 0
1 0 -1 0 1 0
1 0 1 0 1 0
-1 0 1 0 1 0
4 0 3 2 1
";

fn ply_binary() -> Vec<u8> {
    let mut b = b"ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar uint vertex_indices\nend_header\n".to_vec();
    for p in [
        [-1.0f32, 0.0, -1.0],
        [1.0, 0.0, -1.0],
        [1.0, 0.0, 1.0],
        [-1.0, 0.0, 1.0],
    ] {
        for c in p {
            b.extend(c.to_le_bytes());
        }
    }
    b.push(4);
    for i in [0u32, 3, 2, 1] {
        b.extend(i.to_le_bytes());
    }
    b
}

/// A scene that shows `shape` (a floor square) from above, lit.
fn scene_with(shape: &str, material: &str) -> String {
    format!(
        r#"Scene(
    camera: (position: (0.3, 3.0, 0.2), look_at: (0.0, 0.0, 0.0)),
    render: (width: 24, height: 18),
    materials: {{ "red": (albedo: (0.9, 0.1, 0.1)) }},
    lights: [ Directional(direction: (0.3, -1.0, 0.2), irradiance: (2.0, 2.0, 2.0)) ],
    objects: [ (name: "square", shape: {shape}{material}) ],
)"#
    )
}

fn write_files(dir: &Path) {
    std::fs::write(dir.join("square.obj"), OBJ).unwrap();
    std::fs::write(dir.join("red.mtl"), MTL).unwrap();
    std::fs::write(dir.join("square.ply"), PLY_ASCII).unwrap();
    std::fs::write(dir.join("binary.ply"), ply_binary()).unwrap();
}

#[test]
fn obj_and_ply_squares_render_exactly_like_the_same_inline_mesh() {
    let dir = scratch("same");
    write_files(&dir);
    let inline = "Mesh(positions: [(-1.0, 0.0, -1.0), (1.0, 0.0, -1.0), (1.0, 0.0, 1.0), (-1.0, 0.0, 1.0)], indices: [0, 3, 2, 0, 2, 1])";
    let render = |text: String| {
        let mut s = parse_scene(&text, &dir.join("s.ron")).unwrap();
        render_scene(&mut s, &|_| {}).film
    };
    let want = render(scene_with(inline, r#", material: "red""#));
    // The OBJ's own MTL material is the same red; the PLY takes the scene's.
    assert_eq!(render(scene_with(r#"Obj("square.obj")"#, "")), want);
    for ply in [r#"Ply("square.ply")"#, r#"Ply("binary.ply")"#] {
        assert_eq!(
            render(scene_with(ply, r#", material: "red""#)),
            want,
            "{ply}"
        );
    }
    // The mesh is the two triangles of the fan, with the file's normals.
    let mut s = load_scene(&dir.join("square.ply")).unwrap();
    let rs = wavetrace::systems::run_frame_systems(&mut s).render;
    assert_eq!(rs.meshes.len(), 1);
    assert_eq!(rs.meshes[0].triangles.len(), 2);
    assert!(rs.meshes[0].normals.is_some());
}

#[test]
fn models_render_on_their_own_and_scene_files_go_by_extension() {
    let dir = scratch("alone");
    write_files(&dir);
    for f in ["square.obj", "square.ply", "binary.ply"] {
        let mut s = load_scene(&dir.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        s.settings.width = 32;
        s.settings.height = 24;
        let frame = render_scene(&mut s, &|_| {});
        // The framing camera sees the square: not every pixel is background.
        let background = glam::Vec3::splat(0.3);
        assert!(frame.film.pixels.iter().any(|p| *p != background), "{f}");
    }
    for (name, bytes) in [
        ("scene.pov", &b"camera { }"[..]),
        ("mesh.stl", &[0u8, 159, 146, 150][..]),
    ] {
        std::fs::write(dir.join(name), bytes).unwrap();
        let e = load_scene(&dir.join(name)).err().unwrap().to_string();
        assert!(
            e.contains(name) && e.contains(".ron") && e.contains(".obj") && e.contains(".ply"),
            "{e}"
        );
    }
}

#[test]
fn bad_mesh_files_fail_naming_the_file() {
    let dir = scratch("bad");
    write_files(&dir);
    let cases: [(&str, &[u8], &str); 5] = [
        ("escape.obj", b"mtllib ../../secret.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "escapes"),
        ("empty.obj", b"v 0 0 0\n", "no triangles"),
        ("range.ply", b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n", "beyond"),
        ("noface.ply", b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n", "face"),
        ("garbage.ply", b"not a ply file at all", "PLY"),
    ];
    for (name, bytes, needle) in cases {
        std::fs::write(dir.join(name), bytes).unwrap();
        let e = load_scene(&dir.join(name))
            .err()
            .unwrap_or_else(|| panic!("{name} loaded"))
            .to_string();
        assert!(e.contains(name) && e.contains(needle), "{name}: {e}");
    }
    // A missing mesh named from RON names the RON file, line and field.
    let e = parse_scene(&scene_with(r#"Obj("missing.obj")"#, ""), &dir.join("s.ron"))
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("s.ron:") && e.contains("field `shape`") && e.contains("missing.obj"),
        "{e}"
    );
}

#[test]
fn header_counts_beyond_the_file_are_an_error_not_an_allocation() {
    // Headers that promise 2^32 - 1 vertices and faces in a few bytes: the
    // reader must run out of file, not allocate for the promise.
    let dir = scratch("huge-counts");
    let ascii = dir.join("ascii.ply");
    std::fs::write(
        &ascii,
        "ply\nformat ascii 1.0\nelement vertex 4294967295\nproperty float x\nproperty float y\nproperty float z\nelement face 4294967295\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n",
    )
    .unwrap();
    let binary = dir.join("binary.ply");
    let mut b = b"ply\nformat binary_little_endian 1.0\nelement vertex 4294967295\nproperty float x\nproperty float y\nproperty float z\nend_header\n".to_vec();
    b.extend([0u8; 1000]);
    std::fs::write(&binary, b).unwrap();
    // An OBJ face that names vertex 4294967295 of three.
    let obj = dir.join("far.obj");
    std::fs::write(&obj, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4294967295\n").unwrap();
    for path in [&ascii, &binary, &obj] {
        let start = std::time::Instant::now();
        let e = match load_scene(path) {
            Ok(_) => panic!("{} loaded", path.display()),
            Err(e) => e.to_string(),
        };
        assert!(e.contains(&path.display().to_string()), "{e}");
        assert!(start.elapsed().as_secs() < 5, "{}", path.display());
    }
    let _ = std::fs::remove_dir_all(&dir);
}
