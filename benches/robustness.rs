//! Cost of robustness: the watertight triangle test and the conservative
//! CWBVH node test against obvhs' stock Moller-Trumbore and node test, on a
//! ~1M-triangle mesh, closest hit, in rays per second.
//!
//! cargo bench --bench robustness

mod common;

use common::sphere_mesh;
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glam::{UVec2, Vec3A};
use obvhs::ray::{Ray, RayHit};
use obvhs::traverse;
use obvhs::triangle::Triangle;
use wavetrace::geom::intersect;
use wavetrace::render::scene::Blas;
use wavetrace::render::trace::{BoxRay, blas_closest, node_hits};
use wavetrace::systems::accel::build_blas;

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

fn stock_closest(blas: &Blas, tris: &[Triangle], o: Vec3A, d: Vec3A) -> f32 {
    let mut hit = RayHit::none();
    blas.bvh
        .ray_traverse(Ray::new_inf(o, d), &mut hit, |r, id| tris[id].intersect(r));
    hit.t
}

/// Stock node test, watertight triangles.
fn stock_nodes_watertight(blas: &Blas, o: Vec3A, d: Vec3A) -> f32 {
    let mut ray = Ray::new_inf(o, d);
    let mut state = blas.bvh.new_traversal(d);
    let mut node;
    traverse!(
        blas.bvh,
        node,
        state,
        node.intersect_ray(&ray, state.oct_inv4),
        {
            let [p0, p1, p2] = blas.triangles[state.primitive_id as usize];
            if let Some(h) = intersect::triangle(o, d, p0, p1, p2, ray.tmax) {
                ray.tmax = h.t;
            }
        }
    );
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
        node_hits(node, &ray, state.oct_inv4),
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
    let blas = build_blas(&mesh, wavetrace::settings::BvhQuality::Medium.params());
    let tris: Vec<Triangle> = blas
        .triangles
        .iter()
        .map(|&[v0, v1, v2]| Triangle { v0, v1, v2 })
        .collect();
    let rays = rays(1 << 14);
    let mut group = c.benchmark_group(format!("closest_hit_{}k_tris", blas.triangles.len() / 1000));
    group.throughput(Throughput::Elements(rays.len() as u64));
    group.sample_size(20);
    group.bench_function("stock_nodes_moller_trumbore", |b| {
        b.iter(|| {
            rays.iter()
                .map(|&(o, d)| stock_closest(&blas, &tris, o, d))
                .sum::<f32>()
        })
    });
    group.bench_function("stock_nodes_watertight", |b| {
        b.iter(|| {
            rays.iter()
                .map(|&(o, d)| stock_nodes_watertight(&blas, o, d))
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
                    blas_closest(&blas, o, d, f32::INFINITY).map_or(f32::INFINITY, |h| h.0)
                })
                .sum::<f32>()
        })
    });
    group.finish();
}

criterion_group!(benches, robustness);
criterion_main!(benches);
