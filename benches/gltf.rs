//! glTF load and BVH build times for the largest sample assets in
//! ../shared/assets/gltf (skipped, with a notice, where it is absent).
//!
//! cargo bench --bench gltf

use std::path::Path;

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use wavetrace::systems::run_frame_systems;

const ASSETS: [(&str, &str); 3] = [
    ("SheenCloth", "SheenCloth/glTF/SheenCloth.gltf"),
    (
        "TransmissionTest",
        "TransmissionTest/glTF-Binary/TransmissionTest.glb",
    ),
    (
        "MetalRoughSpheresNoTextures",
        "MetalRoughSpheresNoTextures/glTF-Binary/MetalRoughSpheresNoTextures.glb",
    ),
];

fn gltf(c: &mut Criterion) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/assets/gltf");
    if !dir.is_dir() {
        eprintln!("notice: ../shared/assets/gltf is absent; skipping the glTF benchmarks");
        return;
    }
    let mut group = c.benchmark_group("gltf");
    group.sample_size(10);
    for (name, file) in ASSETS {
        let path = dir.join(file);
        group.bench_function(format!("{name}/load"), |b| {
            b.iter(|| wavetrace::load_scene(&path).expect("asset loads"))
        });
        group.bench_function(format!("{name}/bvh_build"), |b| {
            b.iter_batched(
                || wavetrace::load_scene(&path).expect("asset loads"),
                |mut scene| run_frame_systems(&mut scene).accel,
                BatchSize::LargeInput,
            )
        });
    }
    group.finish();
}

criterion_group!(benches, gltf);
criterion_main!(benches);
