//! Cost of robustness: the watertight triangle test and the conservative
//! node test (on planes decoded when the BVH is built, `Bvh8`) against
//! obvhs' stock Moller-Trumbore and quantized CWBVH node test, on the same
//! tree over a ~1M-triangle mesh, closest hit, in rays per second.
//!
//! cargo bench --bench robustness

mod common;

use common::sphere_mesh;
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glam::{UVec2, Vec3A};
use obvhs::aabb::Aabb;
use obvhs::cwbvh::CwBvh;
use obvhs::cwbvh::builder::build_cwbvh_from_tris;
use obvhs::ray::{Ray, RayHit};
use obvhs::traverse;
use obvhs::triangle::Triangle;
use wavetrace::geom::intersect;
use wavetrace::geom::simd::Baseline;
use wavetrace::render::scene::{Blas, Bvh8};
use wavetrace::render::trace::{BoxRay, blas_closest};

fn rays(count: usize) -> Vec<(Vec3A, Vec3A)> {
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 40) as f32 / (1u64 << 24) as f32 * 2.0 - 1.0
    };
    (0..count)
        .map(|_| {
            let o = Vec3A::new(next(), next(), next()).normalize() * 3.0;
            let target = Vec3A::new(next(), next(), next()) * 0.7;
            (o, (target - o).normalize())
        })
        .collect()
}

fn stock_closest(cw: &CwBvh, tris: &[Triangle], o: Vec3A, d: Vec3A) -> f32 {
    let mut hit = RayHit::none();
    cw.ray_traverse(Ray::new_inf(o, d), &mut hit, |r, id| tris[id].intersect(r));
    hit.t
}

/// Stock node test, watertight triangles.
fn stock_nodes_watertight(cw: &CwBvh, blas: &Blas, o: Vec3A, d: Vec3A) -> f32 {
    let mut ray = Ray::new_inf(o, d);
    let mut state = cw.new_traversal(d);
    let mut node;
    traverse!(cw, node, state, node.intersect_ray(&ray, state.oct_inv4), {
        let [p0, p1, p2] = blas.triangles[state.primitive_id as usize];
        if let Some(h) = intersect::triangle(o, d, p0, p1, p2, ray.tmax) {
            ray.tmax = h.t;
        }
    });
    ray.tmax
}

/// Conservative node test, Moller-Trumbore triangles.
fn conservative_nodes_mt(blas: &Blas, tris: &[Triangle], o: Vec3A, d: Vec3A) -> f32 {
    let mut ray = BoxRay::new(o, d, f32::INFINITY);
    let obvhs_ray = Ray::new_inf(o, d);
    let mut state = blas.bvh.new_traversal(ray.dir);
    let mut node;
    traverse!(
        blas.bvh,
        node,
        state,
        node.hits_prefetch(Baseline, &blas.bvh.nodes, &ray, state.oct_inv4),
        {
            let t = tris[state.primitive_id as usize].intersect(&obvhs_ray);
            if t < ray.t_max {
                ray.t_max = t;
            }
        }
    );
    ray.t_max
}

fn robustness(c: &mut Criterion) {
    let mesh = sphere_mesh(708);
    let input: Vec<Triangle> = mesh
        .indices
        .iter()
        .map(|t| {
            let [v0, v1, v2] = t.map(|i| Vec3A::from(mesh.positions[i as usize]));
            Triangle { v0, v1, v2 }
        })
        .collect();
    // One tree, walked through obvhs' quantized nodes and through ours.
    let params = wavetrace::settings::BvhQuality::Medium.params();
    let cw = build_cwbvh_from_tris(&input, params, &mut Default::default());
    let tris: Vec<Triangle> = cw
        .primitive_indices
        .iter()
        .map(|&i| input[i as usize])
        .collect();
    let blas = Blas {
        bvh: Bvh8::new(cw.clone()),
        triangles: tris.iter().map(|t| [t.v0, t.v1, t.v2]).collect(),
        normals: None,
        uvs: [None, None],
        colors: None,
        slots: None,
        bounds: Aabb::empty(),
    };
    let rays = rays(1 << 14);
    let mut group = c.benchmark_group(format!("closest_hit_{}k_tris", blas.triangles.len() / 1000));
    group.throughput(Throughput::Elements(rays.len() as u64));
    group.sample_size(20);
    group.bench_function("stock_nodes_moller_trumbore", |b| {
        b.iter(|| {
            rays.iter()
                .map(|&(o, d)| stock_closest(&cw, &tris, o, d))
                .sum::<f32>()
        })
    });
    group.bench_function("stock_nodes_watertight", |b| {
        b.iter(|| {
            rays.iter()
                .map(|&(o, d)| stock_nodes_watertight(&cw, &blas, o, d))
                .sum::<f32>()
        })
    });
    group.bench_function("conservative_nodes_moller_trumbore", |b| {
        b.iter(|| {
            rays.iter()
                .map(|&(o, d)| conservative_nodes_mt(&blas, &tris, o, d))
                .sum::<f32>()
        })
    });
    group.bench_function("conservative_nodes_watertight", |b| {
        b.iter(|| {
            rays.iter()
                .map(|&(o, d)| {
                    blas_closest(Baseline, &blas, o, d, f32::INFINITY)
                        .map_or(f32::INFINITY, |h| h.0)
                })
                .sum::<f32>()
        })
    });
    group.finish();
}

criterion_group!(benches, robustness);
criterion_main!(benches);
