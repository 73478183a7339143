//! Ray throughput on the shared benchmark data of `../shared/peers/perf`
//! (built by its `setup.sh` into `$WAVETRACE_PERF`, default
//! `~/.cache/wavetrace-perf`): the 940,544-triangle bunny and an eighth of
//! each ray set (eight runs of consecutive rays spread evenly over the set:
//! consecutive, so that neighbouring rays still travel together as packets
//! as they do in the full set; spread, so that every part of the image
//! takes part), traced as `wavetrace bench-rays` traces them.
//! Without the data it measures nothing and says so.
//!
//! cargo bench --bench rays

use std::path::PathBuf;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use wavetrace::bench_rays::{Query, mesh_scene, read_rays, trace_all};
use wavetrace::render::rays::RayBatch;
use wavetrace::systems::run_frame_systems;

/// The allocator the `wavetrace` binary installs, so the figures are what
/// it gets.
#[global_allocator]
static ALLOC: wavetrace::alloc::HugePageAlloc = wavetrace::alloc::HugePageAlloc;

fn data() -> Option<PathBuf> {
    let root = std::env::var_os("WAVETRACE_PERF")
        .map(PathBuf::from)
        .or_else(|| {
            std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache/wavetrace-perf"))
        })?;
    root.join("mesh/bunny_l4_verts.f32")
        .is_file()
        .then_some(root)
}

fn rays(c: &mut Criterion) {
    let Some(root) = data() else {
        eprintln!("notice: no ray benchmark data (run ../shared/peers/perf/setup.sh); skipping");
        return;
    };
    let mut scene = mesh_scene(&root.join("mesh/bunny_l4")).expect("the shared mesh");
    let rs = run_frame_systems(&mut scene).render;
    let mut group = c.benchmark_group("bunny_940k");
    group.sample_size(10);
    for (set, query, name) in [
        ("primary", Query::Closest, "primary_closest"),
        ("incoherent", Query::Closest, "incoherent_closest"),
        ("incoherent", Query::Any, "incoherent_any"),
        ("shadow", Query::Any, "shadow_any"),
    ] {
        let all = read_rays(&root.join(format!("rays/bunny_l4_{set}.f32"))).expect("a ray set");
        let mut batch = RayBatch::with_capacity(all.len() / 8 + 1);
        let run = all.len() / 64;
        for start in (0..8).map(|k| k * all.len() / 8) {
            for i in start..start + run {
                batch.push(all.origin(i), all.direction(i), all.t_max()[i]);
            }
        }
        group.throughput(Throughput::Elements(batch.len() as u64));
        group.bench_function(name, |b| b.iter(|| trace_all(&rs, &batch, query)));
    }
    group.finish();
}

criterion_group!(benches, rays);
criterion_main!(benches);
