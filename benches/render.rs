//! Whole-frame throughput on the classic scene, in rays (camera, shadow,
//! reflection and refraction rays traced), at 1 and 16 samples per pixel.
//!
//! cargo bench --bench render

use std::path::Path;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use wavetrace::render::render_frame;
use wavetrace::systems::run_frame_systems;

/// The allocator the `wavetrace` binary installs, so the figures are what
/// it gets.
#[global_allocator]
static ALLOC: wavetrace::alloc::HugePageAlloc = wavetrace::alloc::HugePageAlloc;

fn frame(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/whitted.ron");
    let mut group = c.benchmark_group("whitted_640x480");
    group.sample_size(10);
    for spp in [1u32, 16] {
        let mut scene = wavetrace::load_scene(&path).expect("shipped scene loads");
        scene.settings.samples_per_pixel = spp;
        let rs = run_frame_systems(&mut scene).render;
        let settings = scene.settings;
        let (_, stats) = render_frame(&rs, &settings, &|_| {});
        group.throughput(Throughput::Elements(stats.rays_traced()));
        group.bench_function(format!("{spp}spp"), |b| {
            b.iter(|| render_frame(&rs, &settings, &|_| {}))
        });
    }
    group.finish();

    c.bench_function("systems_whitted", |b| {
        let mut scene = wavetrace::load_scene(&path).expect("shipped scene loads");
        b.iter(|| run_frame_systems(&mut scene))
    });
}

criterion_group!(benches, frame);
criterion_main!(benches);
