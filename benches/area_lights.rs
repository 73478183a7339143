//! Area lights: what a 10,000-triangle emissive mesh costs beside one quad
//! light of the same size and radiance (the same image, up to rounding), and
//! time against error on the Cornell box at 1, 4, 16 and 64 light samples,
//! for the exact-term ratio estimator that `render` uses and for plain area
//! sampling with the same shadow rays, against the ratio estimator at 1024.
//! The errors are printed before the timings.
//!
//! cargo bench --bench area_lights

use std::fmt::Write as _;
use std::path::Path;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use wavetrace::image_io::compare::compare;
use wavetrace::render::render_frame;
use wavetrace::render::scene::AreaEstimator;
use wavetrace::systems::run_frame_systems;
use wavetrace::{parse_scene, render_scene};

/// A floor, a sphere casting a soft shadow, and the lamp `lamp` (RON).
fn lamp_scene(lamp: &str) -> String {
    format!(
        r#"Scene(
        camera: (position: (0.0, 2.0, -4.0), look_at: (0.0, 0.3, 0.0)),
        render: (width: 160, height: 120, light_samples: 4),
        materials: {{
            "white": (albedo: (0.8, 0.8, 0.8), ambient: 0.0),
            "lamp": (diffuse: 0.0, ambient: 0.0, emission: (5.0, 5.0, 5.0)),
        }},
        objects: [
            (name: "floor", shape: Quad(half_size: (4.0, 4.0)), material: "white"),
            (name: "ball", shape: Sphere(radius: 0.5), material: "white", transform: (translation: (0.0, 0.5, 0.0))),
            {lamp}
        ],
    )"#
    )
}

/// A 1 x 1 downward-facing lamp at height 2 as one quad.
const QUAD: &str = r#"(name: "lamp", shape: Quad(half_size: (0.5, 0.5)), material: "lamp",
    transform: (translation: (0.0, 2.0, 0.0), rotation: (180.0, 0.0, 0.0))),"#;

/// The same lamp as a 50 x 100 grid of cells, two triangles each: 10,000.
fn grid_lamp() -> String {
    let (nx, nz) = (50, 100);
    let mut positions = String::new();
    for j in 0..=nz {
        for i in 0..=nx {
            let (x, z) = (i as f32 / nx as f32 - 0.5, j as f32 / nz as f32 - 0.5);
            let _ = write!(positions, "({x}, 2.0, {z}),");
        }
    }
    let mut indices = String::new();
    let v = |i: usize, j: usize| j * (nx + 1) + i;
    for j in 0..nz {
        for i in 0..nx {
            // Wound to face down (-y).
            let (a, b, c, d) = (v(i, j), v(i + 1, j), v(i + 1, j + 1), v(i, j + 1));
            let _ = write!(indices, "{a},{b},{c},{a},{c},{d},");
        }
    }
    format!(
        r#"(name: "lamp", shape: Mesh(positions: [{positions}], indices: [{indices}]), material: "lamp"),"#
    )
}

fn emitter_count(c: &mut Criterion) {
    let mut group = c.benchmark_group("area_light_160x120");
    group.sample_size(10);
    for (name, lamp) in [
        ("quad_2_triangles", QUAD.to_string()),
        ("mesh_10000_triangles", grid_lamp()),
    ] {
        let text = lamp_scene(&lamp);
        group.bench_function(name, |b| {
            b.iter(|| {
                let mut scene = parse_scene(&text, Path::new("bench.ron")).expect("bench scene");
                render_scene(&mut scene, &|_| {}).stats.area_shadow_rays
            })
        });
    }
    group.finish();
}

fn cornell_time_against_error(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell.ron");
    let mut scene = wavetrace::load_scene(&path).expect("shipped scene");
    scene.settings.width = 256;
    scene.settings.height = 256;
    let mut rs = run_frame_systems(&mut scene).render;
    let settings = scene.settings;
    let render = |rs: &mut wavetrace::render::scene::RenderScene, n: u32| {
        let mut s = settings;
        s.light_samples = n;
        rs.area_lights.samples = n;
        render_frame(rs, &s, &|_| {}).0
    };
    rs.area_lights.estimator = AreaEstimator::Exact;
    let reference = render(&mut rs, 1024);
    let estimators = [
        ("exact_ratio", AreaEstimator::Exact),
        ("area_sampling", AreaEstimator::AreaSampling),
    ];
    for (name, estimator) in estimators {
        rs.area_lights.estimator = estimator;
        for n in [1u32, 4, 16, 64] {
            let m = compare(&render(&mut rs, n), &reference, 1.0 / 255.0).expect("same size");
            println!(
                "cornell 256x256 {name} light_samples {n}: rmse {:.4e}",
                m.rmse
            );
        }
    }
    let mut group = c.benchmark_group("cornell_256x256");
    group.sample_size(10);
    for (name, estimator) in estimators {
        rs.area_lights.estimator = estimator;
        for n in [1u32, 4, 16, 64] {
            group.bench_with_input(BenchmarkId::new(name, n), &n, |b, &n| {
                b.iter(|| render(&mut rs, n).pixels.len())
            });
        }
    }
    group.finish();
}

criterion_group!(benches, emitter_count, cornell_time_against_error);
criterion_main!(benches);
