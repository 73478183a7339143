//! The parallel BVH collapse (`systems::collapse`) against obvhs' serial
//! `bvh2_to_cwbvh`, its arbiter: the same compressed wide BVH, node for
//! node and primitive for primitive, on random soups at every scale,
//! degenerate meshes, every build preset, real glTF meshes, and 1, 2 and 3
//! worker threads, in the build of every instruction-set level the CPU runs.

mod common;

use common::{Rng, on_threads, soup, v};
use glam::Vec3A;
use obvhs::BvhBuildParams;
use obvhs::cwbvh::CwBvh;
use obvhs::cwbvh::builder::build_cwbvh_from_tris;
use obvhs::cwbvh::bvh2_to_cwbvh::bvh2_to_cwbvh;
use obvhs::triangle::Triangle;
use wavetrace::geom::simd::Level;
use wavetrace::settings::BvhQuality;
use wavetrace::systems::accel::mesh_triangles;
use wavetrace::systems::collapse::{build_bvh2, build_bvh8_from_tris, collapse, collapse_at};

fn assert_same(what: &str, got: &CwBvh, want: &CwBvh) {
    assert_eq!(got.nodes.len(), want.nodes.len(), "{what}: node count");
    if let Some(i) = (0..got.nodes.len()).find(|&i| got.nodes[i] != want.nodes[i]) {
        panic!(
            "{what}: node {i} of {} differs:\n got  {:?}\n want {:?}",
            got.nodes.len(),
            got.nodes[i],
            want.nodes[i]
        );
    }
    assert_eq!(
        got.primitive_indices, want.primitive_indices,
        "{what}: primitive order"
    );
    assert_eq!(got.total_aabb, want.total_aabb, "{what}: bounds");
    assert_eq!(got.uses_spatial_splits, want.uses_spatial_splits, "{what}");
}

/// The collapse of `tris`' binary BVH (built with `p`) equals obvhs' for
/// every leaf size and thread count, in the build the CPU runs (at most
/// AVX2's) and in the build of every level below it.
fn check(what: &str, tris: &[Triangle], p: BvhBuildParams) {
    let b = build_bvh2(tris, p);
    for leaf in 1..=3 {
        let want = bvh2_to_cwbvh(&b, leaf, true, false);
        for threads in [1, 2, 3] {
            let got = on_threads(threads, || collapse(&b, leaf));
            assert_same(
                &format!("{what}, {leaf} per leaf, {threads} threads"),
                &got,
                &want,
            );
        }
        for level in Level::ALL
            .into_iter()
            .filter(|&l| l < Level::active().min(Level::Avx2))
        {
            let got = on_threads(2, || collapse_at(level, &b, leaf));
            assert_same(&format!("{what}, {leaf} per leaf, {level:?}"), &got, &want);
        }
    }
}

#[test]
fn random_soups_at_every_scale() {
    common::each_soup(
        7,
        &[1, 2, 3, 4, 9, 17, 100, 3000, 40_000],
        |what, _, tris| {
            check(what, tris, BvhBuildParams::medium_build());
        },
    );
}

#[test]
fn every_preset() {
    let mut rng = Rng::new(11);
    let tris = soup(&mut rng, 20_000, 0.0, 10.0);
    for q in BvhQuality::ALL {
        let p = q.params();
        check(q.name(), &tris, p);
        // The whole build, spatial pre-splits included where the preset
        // asks for them.
        let want = build_cwbvh_from_tris(&tris, p, &mut Default::default());
        for threads in [1, 2] {
            let got = on_threads(threads, || build_bvh8_from_tris(&tris, p));
            assert_same(
                &format!("{} build, {threads} threads", q.name()),
                &got,
                &want,
            );
        }
    }
}

#[test]
fn degenerate_meshes() {
    let p = BvhBuildParams::medium_build();
    // A regular grid: many equal boxes and equal costs.
    let mut grid = Vec::new();
    for i in 0..60 {
        for j in 0..60 {
            let (x, z) = (i as f32, j as f32);
            grid.push(Triangle {
                v0: Vec3A::new(x, 0.0, z),
                v1: Vec3A::new(x + 1.0, 0.0, z),
                v2: Vec3A::new(x, 0.0, z + 1.0),
            });
        }
    }
    check("flat grid", &grid, p);
    // A fan around one vertex, and triangles collapsed to points and lines.
    check("fan", &common::fan(), p);
    let mut rng = Rng::new(3);
    let slivers: Vec<Triangle> = (0..400)
        .map(|i| {
            let a = v(rng.in_ball());
            let b = if i % 2 == 0 { a } else { v(rng.in_ball()) };
            Triangle {
                v0: a,
                v1: b,
                v2: a,
            }
        })
        .collect();
    check("points and lines", &slivers, p);
    check("icosphere", &mesh_triangles(&common::icosphere(5)), p);
}

#[test]
fn real_gltf_meshes() {
    common::each_gltf_mesh(
        "the glTF collapse test",
        &[
            "CesiumMilkTruck/glTF-Binary/CesiumMilkTruck.glb",
            "Suzanne/glTF/Suzanne.gltf",
            "SpecularTest/glTF-Binary/SpecularTest.glb",
            "GlassVaseFlowers/glTF-Binary/GlassVaseFlowers.glb",
        ],
        |asset, tris| {
            check(asset, tris, BvhBuildParams::medium_build());
        },
    );
}

/// 10,000 nested triangles: PLOC pairs each with the next larger one, so
/// the binary tree is a chain 10,000 deep. The collapse walks it without
/// recursion (level by level, and on an explicit stack), on workers with a 256 KiB stack (a recursion of the
/// collapse's frame size would need megabytes).
#[test]
fn a_chain_ten_thousand_deep() {
    let tris = common::nested_triangles(10_000);
    let b = build_bvh2(&tris, BvhBuildParams::medium_build());
    let mut stack = vec![(0usize, 1usize)];
    let mut depth = 0;
    while let Some((n, d)) = stack.pop() {
        depth = depth.max(d);
        let node = &b.nodes[n];
        if node.prim_count == 0 {
            stack.push((node.first_index as usize, d + 1));
            stack.push((node.first_index as usize + 1, d + 1));
        }
    }
    assert!(depth > 5000, "the binary tree is {depth} deep");
    let want = bvh2_to_cwbvh(&b, 3, true, false);
    for threads in [1, 2] {
        let got = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .stack_size(256 << 10)
            .build()
            .unwrap()
            .install(|| collapse(&b, 3));
        assert_same(&format!("chain, {threads} threads"), &got, &want);
    }
}
