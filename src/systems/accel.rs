//! Acceleration structures: one BLAS per mesh (built once and cached on the
//! mesh entity), and a TLAS over the bounded instances in render space.

use std::hash::BuildHasherDefault;
use std::sync::Arc;
use std::time::{Duration, Instant};

use glam::{DAffine3, DVec3, Vec3A};
use hecs::{Entity, World};
use obvhs::BvhBuildParams;
use obvhs::aabb::Aabb;
use obvhs::triangle::Triangle;
use rayon::prelude::*;

use super::collapse::{build_bvh8, build_bvh8_from_tris, build_bvh8_unless_crowded};
use crate::render::scene::{Blas, Bvh8};
use crate::scene::components::{GlobalTransform, MeshGeometry, Shape};

/// The cached BLAS of a mesh entity.
pub struct BlasHandle(pub Arc<Blas>);

#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AccelStats {
    /// BLAS built this frame (0 when every mesh was cached).
    pub blas_builds: u32,
    pub blas_time: Duration,
    pub tlas_instances: u32,
    pub tlas_time: Duration,
    /// Instances left out of the frame because their bounds in render
    /// space are not finite or reach past [`MAX_RENDER_EXTENT`] (a
    /// transform hierarchy multiplying in-range values past what f32 BVH
    /// arithmetic holds).
    pub dropped_instances: u32,
}

/// Largest coordinate of an instance's bounds in render space: the BVH
/// builder squares extents, and (2e15)^2 is far inside f32.
pub const MAX_RENDER_EXTENT: f32 = 1e15;

impl AccelStats {
    pub fn total_time(&self) -> Duration {
        self.blas_time + self.tlas_time
    }
}

/// The frame's TLAS and the instance order it was built over.
pub struct AccelFrame {
    pub tlas: Bvh8,
    /// Entities in TLAS primitive order.
    pub bounded: Vec<Entity>,
    /// Infinite planes: tested by every ray, outside the TLAS.
    pub unbounded: Vec<Entity>,
    pub stats: AccelStats,
}

/// Builds the BLAS of a mesh: triangles reordered to BVH primitive order so
/// that a primitive id indexes them directly.
pub fn build_blas(mesh: &MeshGeometry, params: BvhBuildParams) -> Blas {
    let tris = mesh_triangles(mesh);
    // Exact duplicates (a mesh of copies of one triangle) make PLOC
    // quadratic; they are told apart as for instances, from the boxes. A
    // box repeated more than MAX_REPEATS times makes as many primitives
    // share a Morton code, which PLOC finds once it has sorted the codes;
    // only then are the boxes checked. A mesh without them is built from
    // its triangles as always.
    let bvh = if params.pre_split {
        build_bvh8_from_tris(&tris, params)
    } else {
        build_bvh8_unless_crowded(&tris, params, MAX_REPEATS).unwrap_or_else(|| {
            match duplicates_separated(&tris) {
                Some(boxes) => build_bvh8(&boxes, params),
                None => build_bvh8(&tris, params),
            }
        })
    };
    let triangles = bvh
        .primitive_indices
        .par_iter()
        .map(|&i| {
            let t = &tris[i as usize];
            [t.v0, t.v1, t.v2]
        })
        .collect();
    let order = &bvh.primitive_indices;
    let normals = mesh.normals.as_ref().map(|n| {
        order
            .par_iter()
            .map(|&i| mesh.indices[i as usize].map(|v| Vec3A::from(n[v as usize])))
            .collect()
    });
    let per_vertex = |attr: &Vec<glam::Vec2>| -> Vec<[glam::Vec2; 3]> {
        order
            .par_iter()
            .map(|&i| mesh.indices[i as usize].map(|v| attr[v as usize]))
            .collect()
    };
    let uvs = [
        mesh.uvs[0].as_ref().map(per_vertex),
        mesh.uvs[1].as_ref().map(per_vertex),
    ];
    let colors = mesh.colors.as_ref().map(|c| {
        order
            .par_iter()
            .map(|&i| mesh.indices[i as usize].map(|v| c[v as usize]))
            .collect()
    });
    let slots = mesh
        .slots
        .as_ref()
        .map(|s| order.par_iter().map(|&i| s[i as usize]).collect());
    let mut bounds = Aabb::empty();
    for p in &mesh.positions {
        bounds.extend((*p).into());
    }
    let mut bvh = Bvh8::new(bvh);
    // The triangles are stored in slot order: a slot indexes them directly,
    // and the slot-to-input map is needed no more (4 bytes a triangle).
    bvh.primitive_indices = Vec::new();
    Blas {
        bvh,
        triangles,
        normals,
        uvs,
        colors,
        slots,
        bounds,
    }
}

/// A mesh's triangles in index order, as obvhs builds over them.
pub fn mesh_triangles(mesh: &MeshGeometry) -> Vec<Triangle> {
    mesh.indices
        .par_iter()
        .map(|&[a, b, c]| Triangle {
            v0: mesh.positions[a as usize].into(),
            v1: mesh.positions[b as usize].into(),
            v2: mesh.positions[c as usize].into(),
        })
        .collect()
}

/// Local-space bounds of a bounded shape.
fn local_bounds(shape: &Shape, world: &World) -> Option<Aabb> {
    match *shape {
        Shape::Sphere { radius } => Some(Aabb::new(Vec3A::splat(-radius), Vec3A::splat(radius))),
        Shape::Quad { half_x, half_z } => Some(Aabb::new(
            Vec3A::new(-half_x, 0.0, -half_z),
            Vec3A::new(half_x, 0.0, half_z),
        )),
        Shape::Plane => None,
        Shape::Mesh(mesh) => world.get::<&BlasHandle>(mesh).ok().map(|b| b.0.bounds),
    }
}

/// Bounds of `local` under `m` (render space), widened by one ulp-scale
/// margin so the f32 rounding of the corners cannot shrink them.
fn transformed_bounds(local: Aabb, m: &DAffine3) -> Aabb {
    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = DVec3::splat(f64::NEG_INFINITY);
    for i in 0..8 {
        let c = DVec3::new(
            if i & 1 == 0 { local.min.x } else { local.max.x } as f64,
            if i & 2 == 0 { local.min.y } else { local.max.y } as f64,
            if i & 4 == 0 { local.min.z } else { local.max.z } as f64,
        );
        let p = m.transform_point3(c);
        lo = lo.min(p);
        hi = hi.max(p);
    }
    let pad = (lo.abs().max(hi.abs())) * (f32::EPSILON as f64);
    Aabb::new((lo - pad).as_vec3().into(), (hi + pad).as_vec3().into())
}

/// Grows every repeat of an exactly duplicated box by a different tiny
/// amount (at most 2^-16 of its extent, plus one ulp-scale step, per side),
/// so no two boxes are equal.
///
/// PLOC (obvhs', and [`super::ploc`] after it) pairs nodes with their
/// cheapest neighbour and, between equal costs, always the rightmost one:
/// among identical boxes almost no two nodes choose each other, each pass
/// merges a handful, and the build is quadratic (16,384 coincident
/// spheres: 9 s). Distinct boxes restore the usual pairing. Growing a box
/// keeps it conservative, and scenes without duplicates are untouched.
/// Used for the TLAS (instances) and, after a cheap hash check
/// ([`duplicates_separated`]), for a mesh's triangles.
fn separate_duplicates(boxes: &mut [Aabb]) {
    let key = box_key;
    let mut seen: std::collections::HashMap<[u32; 6], u32, BuildHasherDefault<FxHasher>> =
        std::collections::HashMap::with_capacity_and_hasher(boxes.len(), Default::default());
    for b in boxes.iter_mut() {
        let repeat = seen.entry(key(b)).or_insert(0);
        let k = *repeat;
        *repeat += 1;
        if k == 0 {
            continue;
        }
        // A fixed per-repeat fraction in (0, 1] for each side: a hash of k.
        let mut h = (k as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15);
        let mut next = || {
            h ^= h >> 29;
            h = h.wrapping_mul(0xbf58_476d_1ce4_e5b9);
            ((h >> 40) as f32 + 1.0) / (1u64 << 24) as f32
        };
        let extent = (b.max - b.min).max(b.max.abs().max(b.min.abs()) * f32::EPSILON);
        let scale = extent * (1.0 / 65536.0);
        b.min -= scale * Vec3A::new(next(), next(), next());
        b.max += scale * Vec3A::new(next(), next(), next());
    }
}

/// Repeats of one box below which a BLAS is built as it always was (a
/// group of k equal boxes costs PLOC about k^2).
const MAX_REPEATS: usize = 64;

/// A box by its exact bits.
fn box_key(b: &Aabb) -> [u32; 6] {
    [b.min.x, b.min.y, b.min.z, b.max.x, b.max.y, b.max.z].map(f32::to_bits)
}

/// The triangles' boxes with exact duplicates grown apart
/// ([`separate_duplicates`]), or `None` when no box repeats more than
/// [`MAX_REPEATS`] times. Pairs of equal boxes are common (a rectangle cut
/// into two triangles) and harmless; what makes PLOC quadratic is a large
/// group of them. Asked only where PLOC found more than [`MAX_REPEATS`]
/// triangles sharing a Morton code (every repeat of a box shares its
/// code; a crowd of small distinct triangles can too). The check counts
/// one 64-bit hash per box into about two buckets per box (a few
/// milliseconds for a million triangles); only a bucket of more than
/// [`MAX_REPEATS`] goes on to sorting the hashes, and only a long run of
/// equal hashes to the exact pass. Equal hashes share a bucket, so the
/// counts pass no mesh the sort would have stopped.
fn duplicates_separated(tris: &[Triangle]) -> Option<Vec<Aabb>> {
    use std::hash::{BuildHasher, Hasher};
    let key = box_key;
    let hasher = BuildHasherDefault::<FxHasher>::default();
    if tris.len() <= MAX_REPEATS {
        return None;
    }
    let mut hashes: Vec<u64> = tris
        .par_iter()
        .map(|t| {
            let mut h = hasher.build_hasher();
            for k in key(&t.aabb()) {
                h.write_u32(k);
            }
            h.finish()
        })
        .collect();
    // The hash's high bits pick the bucket (FxHash mixes them best).
    let bits = (2 * tris.len()).next_power_of_two().trailing_zeros();
    let mut load = vec![0u8; 1 << bits];
    let overfull = hashes.iter().any(|&h| {
        let n = &mut load[(h >> (64 - bits)) as usize];
        *n = n.saturating_add(1);
        *n as usize > MAX_REPEATS
    });
    if !overfull {
        return None;
    }
    hashes.par_sort_unstable();
    let longest = hashes
        .chunk_by(|a, b| a == b)
        .map(<[u64]>::len)
        .max()
        .unwrap_or(0);
    if longest <= MAX_REPEATS {
        return None;
    }
    let mut boxes: Vec<Aabb> = tris.iter().map(Triangle::aabb).collect();
    let before: Vec<[u32; 6]> = boxes.iter().map(key).collect();
    separate_duplicates(&mut boxes);
    boxes
        .iter()
        .zip(&before)
        .any(|(b, k)| key(b) != *k)
        .then_some(boxes)
}

/// A fast, non-cryptographic hasher for the duplicate check (rustc's
/// FxHash step): keys are box bits this crate made, not adversarial input
/// that could flood one bucket (a flood would only slow the check).
#[derive(Default)]
struct FxHasher(u64);

impl std::hash::Hasher for FxHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for chunk in bytes.chunks(4) {
            let mut w = [0u8; 4];
            w[..chunk.len()].copy_from_slice(chunk);
            self.write_u32(u32::from_le_bytes(w));
        }
    }
    fn write_u32(&mut self, i: u32) {
        self.0 = (self.0.rotate_left(5) ^ i as u64).wrapping_mul(0x517c_c1b7_2722_0a95);
    }
}

/// Builds missing BLAS and this frame's TLAS, in render space centred on
/// `origin`.
pub fn sync_accel(world: &mut World, origin: DVec3, params: BvhBuildParams) -> AccelFrame {
    let mut stats = AccelStats::default();

    let start = Instant::now();
    let missing: Vec<Entity> = world
        .query::<(Entity, &MeshGeometry)>()
        .without::<&BlasHandle>()
        .iter()
        .map(|(e, _)| e)
        .collect();
    // Meshes build independently: one per rayon task.
    let built: Vec<(Entity, Blas)> = {
        let world = &*world;
        missing
            .par_iter()
            .map(|&entity| {
                let mesh = world.get::<&MeshGeometry>(entity).expect("queried above");
                (entity, build_blas(&mesh, params))
            })
            .collect()
    };
    for (entity, blas) in built {
        world
            .insert_one(entity, BlasHandle(Arc::new(blas)))
            .expect("entity exists");
        stats.blas_builds += 1;
    }
    stats.blas_time = start.elapsed();

    let start = Instant::now();
    let to_render = DAffine3::from_translation(-origin);
    let mut bounded = Vec::new();
    let mut unbounded = Vec::new();
    let mut boxes = Vec::new();
    for (entity, shape, global) in world.query::<(Entity, &Shape, &GlobalTransform)>().iter() {
        match local_bounds(shape, world) {
            Some(local) => {
                let b = transformed_bounds(local, &(to_render * global.0));
                let lo = b.min.abs().max_element();
                let hi = b.max.abs().max_element();
                if !(lo <= MAX_RENDER_EXTENT && hi <= MAX_RENDER_EXTENT) {
                    stats.dropped_instances += 1;
                    continue;
                }
                boxes.push(b);
                bounded.push(entity);
            }
            None => unbounded.push(entity),
        }
    }
    // Entity ids order the instances, so the frame is deterministic.
    let mut order: Vec<usize> = (0..bounded.len()).collect();
    order.sort_by_key(|&i| bounded[i].to_bits());
    let bounded: Vec<Entity> = order.iter().map(|&i| bounded[i]).collect();
    let mut boxes: Vec<Aabb> = order.iter().map(|&i| boxes[i]).collect();
    separate_duplicates(&mut boxes);
    unbounded.sort_by_key(|e| e.to_bits());

    let tlas = if boxes.is_empty() {
        Bvh8::default()
    } else {
        Bvh8::new(build_bvh8(&boxes, params))
    };
    stats.tlas_instances = bounded.len() as u32;
    stats.tlas_time = start.elapsed();
    AccelFrame {
        tlas,
        bounded,
        unbounded,
        stats,
    }
}
