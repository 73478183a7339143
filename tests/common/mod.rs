//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use wavetrace::render::scene::RenderScene;
use wavetrace::{Scene, load_scene};

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `../shared`, where the reference images and assets live; `None` (with a
/// printed notice) on a fresh clone without it.
pub fn shared(what: &str) -> Option<PathBuf> {
    let p = repo().join("..").join("shared");
    if p.is_dir() {
        Some(p)
    } else {
        // Written to the stream itself, not through eprintln!, so the test
        // harness does not capture it: the skip is visible in every run.
        use std::io::Write;
        let _ = writeln!(
            std::io::stderr(),
            "notice: ../shared is absent; skipping {what}"
        );
        None
    }
}

pub fn scene(name: &str) -> Scene {
    load_scene(&repo().join("scenes").join(name)).unwrap_or_else(|e| panic!("{e}"))
}

pub fn extract(scene: &mut Scene) -> RenderScene {
    wavetrace::systems::run_frame_systems(scene).render
}

pub fn scenes_dir_files() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(repo().join("scenes"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .collect();
    v.sort();
    v
}

/// A film's pixels as bits, for bit-identity checks.
pub fn film_bits(f: &wavetrace::Film) -> Vec<[u32; 3]> {
    f.pixels
        .iter()
        .map(|p| p.to_array().map(f32::to_bits))
        .collect()
}

pub fn exists(p: &Path) -> bool {
    p.exists()
}

use glam::{DVec3, Vec3};
use hecs::World;
use wavetrace::light::Light;
use wavetrace::material::Material;
use wavetrace::scene::components::{
    Camera, GlobalTransform, MaterialRef, MeshGeometry, Name, Shape, Transform,
};

/// A small deterministic generator (PCG32), so every stress run is the same.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407))
    }
    pub fn next_u32(&mut self) -> u32 {
        let old = self.0;
        self.0 = old
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        let rot = (old >> 59) as u32;
        xorshifted.rotate_right(rot)
    }
    /// Uniform in [0, 1).
    pub fn f64(&mut self) -> f64 {
        self.next_u32() as f64 / 4294967296.0
    }
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.f64()
    }
    pub fn below(&mut self, n: usize) -> usize {
        (self.f64() * n as f64) as usize
    }
    /// Uniform in the unit ball.
    pub fn in_ball(&mut self) -> DVec3 {
        loop {
            let p = DVec3::new(
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
            );
            if p.length_squared() <= 1.0 {
                return p;
            }
        }
    }
    pub fn unit(&mut self) -> DVec3 {
        loop {
            let p = self.in_ball();
            let l = p.length();
            if l > 1e-3 {
                return p / l;
            }
        }
    }
}

pub enum TestShape {
    Analytic(Shape),
    Mesh(MeshGeometry),
}

/// A scene spawned straight into a hecs world, for tests that generate
/// geometry.
pub fn build_scene(
    camera: Camera,
    background: Vec3,
    lights: &[Light],
    objects: Vec<(TestShape, Transform, Material)>,
) -> Scene {
    let mut world = World::new();
    world.spawn((camera,));
    for &l in lights {
        world.spawn((l,));
    }
    for (i, (shape, transform, material)) in objects.into_iter().enumerate() {
        let m = world.spawn((Name(format!("material {i}")), material));
        let shape = match shape {
            TestShape::Analytic(s) => s,
            TestShape::Mesh(g) => Shape::Mesh(world.spawn((g,))),
        };
        world.spawn((
            Name(format!("object {i}")),
            transform,
            GlobalTransform(transform.to_affine()),
            shape,
            MaterialRef(m),
        ));
    }
    Scene {
        world,
        settings: wavetrace::RenderSettings::default(),
        background,
        ambient_light: Vec3::ZERO,
        shadows: Default::default(),
        source: "generated".into(),
        warnings: Vec::new(),
        animation: None,
        frame: None,
    }
}

pub fn camera_at(position: DVec3, look_at: DVec3) -> Camera {
    Camera {
        position,
        look_at,
        up: DVec3::Y,
        vfov_deg: 40.0,
    }
}

pub fn translated(t: DVec3) -> Transform {
    Transform {
        translation: t,
        ..Default::default()
    }
}

/// Icosphere of unit radius, `subdivisions` times split, vertices shared.
pub fn icosphere(subdivisions: u32) -> MeshGeometry {
    let t = (1.0 + 5f32.sqrt()) / 2.0;
    let mut positions: Vec<Vec3> = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| Vec3::new(x, y, z).normalize())
    .collect();
    let mut faces: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..subdivisions {
        let mut mid = std::collections::HashMap::new();
        let mut midpoint = |a: u32, b: u32, positions: &mut Vec<Vec3>| {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                positions.push(((positions[a as usize] + positions[b as usize]) * 0.5).normalize());
                positions.len() as u32 - 1
            })
        };
        let mut next = Vec::with_capacity(faces.len() * 4);
        for [a, b, c] in faces {
            let ab = midpoint(a, b, &mut positions);
            let bc = midpoint(b, c, &mut positions);
            let ca = midpoint(c, a, &mut positions);
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        faces = next;
    }
    MeshGeometry {
        positions,
        normals: None,
        indices: faces,
        ..Default::default()
    }
}

/// UV sphere of unit radius with `rings` latitude bands and `segments`
/// longitude slices; the poles are single shared vertices (fans of thin
/// triangles).
pub fn uv_sphere(rings: u32, segments: u32) -> MeshGeometry {
    let mut positions = vec![Vec3::Y];
    for r in 1..rings {
        let theta = std::f32::consts::PI * r as f32 / rings as f32;
        for s in 0..segments {
            let phi = 2.0 * std::f32::consts::PI * s as f32 / segments as f32;
            positions.push(Vec3::new(
                theta.sin() * phi.cos(),
                theta.cos(),
                theta.sin() * phi.sin(),
            ));
        }
    }
    positions.push(-Vec3::Y);
    let south = positions.len() as u32 - 1;
    let ring = |r: u32, s: u32| 1 + (r - 1) * segments + s % segments;
    let mut indices = Vec::new();
    for s in 0..segments {
        indices.push([0, ring(1, s + 1), ring(1, s)]);
        indices.push([south, ring(rings - 1, s), ring(rings - 1, s + 1)]);
    }
    for r in 1..rings - 1 {
        for s in 0..segments {
            let (a, b, c, d) = (
                ring(r, s),
                ring(r, s + 1),
                ring(r + 1, s),
                ring(r + 1, s + 1),
            );
            indices.push([a, b, d]);
            indices.push([a, d, c]);
        }
    }
    MeshGeometry {
        positions,
        normals: None,
        indices,
        ..Default::default()
    }
}

/// Standard base64 (with padding), for glTF test files' data URIs.
pub fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::new();
    for c in bytes.chunks(3) {
        let n = (c[0] as u32) << 16
            | (*c.get(1).unwrap_or(&0) as u32) << 8
            | *c.get(2).unwrap_or(&0) as u32;
        for k in 0..4 {
            if k <= c.len() {
                out.push(A[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// The triangles of each mesh of the shared glTF `asset` (a path under
/// `assets/gltf` in `shared`), one list a mesh; at least one mesh.
pub fn gltf_mesh_triangles(shared: &Path, asset: &str) -> Vec<Vec<obvhs::triangle::Triangle>> {
    let path = shared.join("assets/gltf").join(asset);
    let scene = load_scene(&path).unwrap_or_else(|e| panic!("{e}"));
    let meshes: Vec<_> = scene
        .world
        .query::<&wavetrace::scene::components::MeshGeometry>()
        .iter()
        .map(wavetrace::systems::accel::mesh_triangles)
        .collect();
    assert!(!meshes.is_empty(), "{asset}: no meshes");
    meshes
}

// BVH builder tests: thread pools, generated meshes, tree comparison.

/// A binary node's box, primitive count and first index.
pub fn bvh2_node(b: &obvhs::bvh2::Bvh2, i: usize) -> (obvhs::aabb::Aabb, u32, u32) {
    let n = &b.nodes[i];
    (*n.aabb(), n.prim_count, n.first_index)
}

/// Two binary trees are the same node for node, with the same depth and
/// order flag.
pub fn assert_same_bvh2(what: &str, got: &obvhs::bvh2::Bvh2, want: &obvhs::bvh2::Bvh2) {
    assert_eq!(got.nodes.len(), want.nodes.len(), "{what}: node count");
    if let Some(i) = (0..got.nodes.len()).find(|&i| bvh2_node(got, i) != bvh2_node(want, i)) {
        panic!(
            "{what}: node {i} of {} differs:\n got  {:?}\n want {:?}",
            got.nodes.len(),
            got.nodes[i],
            want.nodes[i]
        );
    }
    assert_eq!(got.max_depth, want.max_depth, "{what}: depth");
    assert_eq!(
        got.children_are_ordered_after_parents, want.children_are_ordered_after_parents,
        "{what}"
    );
}

/// Runs `f` on a pool of `threads` workers.
pub fn on_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

/// `p` in single precision.
pub fn v(p: glam::DVec3) -> glam::Vec3A {
    glam::Vec3A::new(p.x as f32, p.y as f32, p.z as f32)
}

/// `n` triangles of size about `size / 50` scattered through a cube of
/// side `size` around `centre`.
pub fn soup(rng: &mut Rng, n: usize, centre: f64, size: f64) -> Vec<obvhs::triangle::Triangle> {
    (0..n)
        .map(|_| {
            let c = glam::DVec3::splat(centre) + rng.in_ball() * size;
            let t = |rng: &mut Rng| v(c + rng.in_ball() * (size / 50.0));
            obvhs::triangle::Triangle {
                v0: t(rng),
                v1: t(rng),
                v2: t(rng),
            }
        })
        .collect()
}

/// Calls `f` with random soups of each size in `sizes` at four scales
/// (around the origin, tiny near it, large far from it, and huge at
/// -2e9), named for the message of a failed check.
pub fn each_soup(
    seed: u64,
    sizes: &[usize],
    mut f: impl FnMut(&str, usize, &[obvhs::triangle::Triangle]),
) {
    let mut rng = Rng::new(seed);
    for &n in sizes {
        for (centre, size) in [(0.0, 1.0), (1e-5, 1e-6), (3e5, 1e5), (-2e9, 1e8)] {
            let tris = soup(&mut rng, n, centre, size);
            f(&format!("{n} triangles at {centre} size {size}"), n, &tris);
        }
    }
}

/// An `n` by `n` grid of unit quads in the plane y = 0, two triangles
/// each: the two share a box, so every Morton code is shared.
pub fn quads(n: usize) -> Vec<obvhs::triangle::Triangle> {
    let mut tris = Vec::new();
    for i in 0..n {
        for j in 0..n {
            let (x, z) = (i as f32, j as f32);
            let p = |dx: f32, dz: f32| glam::Vec3A::new(x + dx, 0.0, z + dz);
            tris.push(obvhs::triangle::Triangle {
                v0: p(0.0, 0.0),
                v1: p(1.0, 0.0),
                v2: p(0.0, 1.0),
            });
            tris.push(obvhs::triangle::Triangle {
                v0: p(1.0, 0.0),
                v1: p(1.0, 1.0),
                v2: p(0.0, 1.0),
            });
        }
    }
    tris
}

/// 500 thin triangles around one vertex, as a fan.
pub fn fan() -> Vec<obvhs::triangle::Triangle> {
    (0..500)
        .map(|i| {
            let a = i as f32 * 0.0125;
            obvhs::triangle::Triangle {
                v0: glam::Vec3A::ZERO,
                v1: glam::Vec3A::new(a.cos(), a.sin(), 0.0),
                v2: glam::Vec3A::new((a + 0.0125).cos(), (a + 0.0125).sin(), 0.0),
            }
        })
        .collect()
}

/// `n` nested triangles, each 1.001 times the one inside it: PLOC pairs
/// each with the next larger one, so the binary tree is a chain `n` deep.
pub fn nested_triangles(n: i32) -> Vec<obvhs::triangle::Triangle> {
    (0..n)
        .map(|k| {
            let x = 1.001f32.powi(k);
            obvhs::triangle::Triangle {
                v0: glam::Vec3A::new(-x, -x, 0.0),
                v1: glam::Vec3A::new(x, -x, 0.0),
                v2: glam::Vec3A::new(0.0, x, 0.0),
            }
        })
        .collect()
}

/// Calls `f` with each mesh's triangles of each shared glTF asset in
/// `assets`; nothing where the shared assets are missing (`what` names
/// the test in the notice).
pub fn each_gltf_mesh(
    what: &str,
    assets: &[&str],
    mut f: impl FnMut(&str, &[obvhs::triangle::Triangle]),
) {
    let Some(shared) = shared(what) else {
        return;
    };
    for asset in assets {
        for tris in gltf_mesh_triangles(&shared, asset) {
            f(asset, &tris);
        }
    }
}
