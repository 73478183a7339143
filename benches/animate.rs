//! A 24-frame sequence rendered in one process by the library's sequence
//! loop (one World: meshes' BLAS built once, unchanged frames reused)
//! against 24 separate loads and renders of the same frames.
//!
//! cargo bench --bench animate

use std::path::{Path, PathBuf};

use criterion::{Criterion, criterion_group, criterion_main};
use wavetrace::sequence::{FrameSink, SequenceProgress, render_sequence};
use wavetrace::{Film, load_scene, render_scene};

/// Keeps the frames in memory.
struct Films(Vec<Film>);

impl FrameSink for Films {
    fn store(&mut self, _frame: u32, film: &Film) -> wavetrace::Result<()> {
        self.0.push(film.clone());
        Ok(())
    }
}

fn sequence(path: &Path, width: u32, height: u32) -> Vec<Film> {
    let mut scene = load_scene(path).expect("scene loads");
    scene.settings.width = width;
    scene.settings.height = height;
    let mut films = Films(Vec::with_capacity(24));
    let progress = SequenceProgress {
        tile: &|_| {},
        frame: &|_| {},
    };
    render_sequence(&mut scene, 0..24, &mut films, &progress).expect("in memory");
    films.0
}

fn separate(path: &Path, width: u32, height: u32) -> Vec<Film> {
    (0..24)
        .map(|f| {
            let mut scene = load_scene(path).expect("scene loads");
            scene.settings.width = width;
            scene.settings.height = height;
            scene.frame = Some(f);
            render_scene(&mut scene, &|_| {}).film
        })
        .collect()
}

fn animate(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut cases: Vec<(&str, PathBuf)> =
        vec![("whitted_orbit", root.join("scenes/whitted_orbit.ron"))];
    let truck = root.join("../shared/assets/gltf/CesiumMilkTruck/glTF-Binary/CesiumMilkTruck.glb");
    if truck.exists() {
        cases.push(("cesium_milk_truck", truck));
    } else {
        eprintln!("notice: ../shared is absent; benchmarking the orbit scene only");
    }
    let mut group = c.benchmark_group("24_frames_320x240");
    group.sample_size(10);
    for (name, path) in &cases {
        group.bench_function(format!("{name}/sequence"), |b| {
            b.iter(|| sequence(path, 320, 240))
        });
        group.bench_function(format!("{name}/separate_renders"), |b| {
            b.iter(|| separate(path, 320, 240))
        });
    }
    group.finish();
}

criterion_group!(benches, animate);
criterion_main!(benches);
