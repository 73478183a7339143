//! Throughput of each wave kind on its own, on frozen ray sets recorded from
//! a real render of scenes/glass_floor.ron (camera, shadow, reflection and
//! refraction rays), traced as the waves trace them (`packet`: groups of
//! eight consecutive rays as packets) and one ray at a time (`single`); BVH build time per quality preset; and the wave loop
//! against the recursive reference integrator on the classic scene and on
//! glass_floor.
//!
//! cargo bench --bench waves

use std::path::Path;

mod common;

use common::sphere_mesh;
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use wavetrace::render::capture::capture_rays;
use wavetrace::render::rays::RayBatch;
use wavetrace::render::reference::render_recursive;
use wavetrace::render::render_frame;
use wavetrace::render::trace::packet::{PacketStacks, intersect_batch, occluded_batch};
use wavetrace::render::trace::{intersect, occluded};
use wavetrace::settings::BvhQuality;
use wavetrace::systems::accel::build_blas;
use wavetrace::systems::run_frame_systems;

/// The allocator the `wavetrace` binary installs, so the figures are what
/// it gets.
#[global_allocator]
static ALLOC: wavetrace::alloc::HugePageAlloc = wavetrace::alloc::HugePageAlloc;

fn scene_path(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name)
}

fn wave_kinds(c: &mut Criterion) {
    let mut scene = wavetrace::load_scene(&scene_path("glass_floor.ron")).expect("shipped scene");
    scene.settings.width = 320;
    scene.settings.height = 240;
    let rs = run_frame_systems(&mut scene).render;
    let rays = capture_rays(&rs, &scene.settings);
    let mut group = c.benchmark_group("wave_kind_glass_floor_320x240");
    group.sample_size(20);
    let single = |batch: &RayBatch| {
        (0..batch.len())
            .map(|i| intersect(&rs, batch.origin(i), batch.direction(i), batch.t_max()[i]).t)
            .filter(|t| t.is_finite())
            .sum::<f32>()
    };
    let mut stacks = PacketStacks::default();
    let mut packet = |batch: &RayBatch| {
        let mut sum = 0.0f32;
        intersect_batch(
            &rs,
            batch,
            0..batch.len(),
            &mut stacks,
            #[inline(always)]
            |_, hits| {
                for h in hits.iter().filter(|h| h.t.is_finite()) {
                    sum += h.t
                }
            },
        );
        sum
    };
    for (name, batch) in [
        ("camera", &rays.camera),
        ("reflection", &rays.reflection),
        ("refraction", &rays.refraction),
    ] {
        group.throughput(Throughput::Elements(batch.len() as u64));
        group.bench_function(format!("{name}/single"), |b| b.iter(|| single(batch)));
        group.bench_function(format!("{name}/packet"), |b| b.iter(|| packet(batch)));
    }
    let shadow = &rays.shadow;
    group.throughput(Throughput::Elements(shadow.len() as u64));
    group.bench_function("shadow_any_hit/single", |b| {
        b.iter(|| {
            (0..shadow.len())
                .filter(|&i| {
                    occluded(
                        &rs,
                        shadow.origin(i),
                        shadow.direction(i),
                        shadow.t_max()[i],
                    )
                })
                .count()
        })
    });
    group.bench_function("shadow_any_hit/packet", |b| {
        b.iter(|| {
            let mut n = 0;
            occluded_batch(
                &rs,
                shadow,
                0..shadow.len(),
                &mut stacks,
                #[inline(always)]
                |_, o| n += o as u32,
            );
            n
        })
    });
    group.finish();
}

fn bvh_build(c: &mut Criterion) {
    let mesh = sphere_mesh(224); // 100k triangles
    let mut group = c.benchmark_group("blas_build_100k_tris");
    group.sample_size(10);
    group.throughput(Throughput::Elements(mesh.indices.len() as u64));
    for q in BvhQuality::ALL {
        group.bench_with_input(BenchmarkId::from_parameter(q.name()), &q, |b, &q| {
            b.iter(|| build_blas(&mesh, q.params()).triangles.len())
        });
    }
    group.finish();
}

fn waves_vs_recursive(c: &mut Criterion) {
    for name in ["whitted", "glass_floor"] {
        let mut scene =
            wavetrace::load_scene(&scene_path(&format!("{name}.ron"))).expect("shipped scene");
        scene.settings.width = 320;
        scene.settings.height = 240;
        let rs = run_frame_systems(&mut scene).render;
        let settings = scene.settings;
        let (_, stats) = render_frame(&rs, &settings, &|_| {});
        let mut group = c.benchmark_group(format!("{name}_320x240_integrator"));
        group.sample_size(10);
        group.throughput(Throughput::Elements(stats.rays_traced()));
        group.bench_function("waves", |b| {
            b.iter(|| render_frame(&rs, &settings, &|_| {}))
        });
        group.bench_function("recursive", |b| {
            b.iter(|| render_recursive(&rs, &settings, &|_| {}))
        });
        group.finish();
    }
}

criterion_group!(benches, wave_kinds, bvh_build, waves_vs_recursive);
criterion_main!(benches);
