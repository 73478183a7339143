//! Reinsertion (`systems::reinsertion`) against obvhs'
//! `ReinsertionOptimizer`, its arbiter: the same binary tree, node for
//! node, with the same parent links, on the trees PLOC builds over random
//! soups at every scale, every preset's batch size, meshes full of equal
//! boxes and costs, real glTF meshes and a chain thousands deep, on 1, 2
//! and 3 worker threads.

mod common;

use common::{Rng, assert_same_bvh2, bvh2_node, on_threads, quads, soup};
use obvhs::BvhBuildParams;
use obvhs::bvh2::Bvh2;
use obvhs::bvh2::reinsertion::ReinsertionOptimizer;
use obvhs::triangle::Triangle;
use wavetrace::settings::BvhQuality;
use wavetrace::systems::accel::mesh_triangles;
use wavetrace::systems::{ploc, reinsertion};

/// Every node, every parent link, the primitives and the tree's flags.
fn assert_same(what: &str, got: &Bvh2, want: &Bvh2) {
    assert_same_bvh2(what, got, want);
    assert_eq!(got.parents, want.parents, "{what}: parents");
    assert_eq!(
        got.primitive_indices, want.primitive_indices,
        "{what}: primitives"
    );
}

/// Reinsertion over PLOC's tree of `tris` (built with `p`) makes obvhs'
/// tree on every thread count. Returns how many nodes it changed.
fn check(what: &str, tris: &[Triangle], p: BvhBuildParams) -> usize {
    let start = ploc::build(
        tris,
        (0..tris.len() as u32).collect(),
        p.ploc_search_distance,
        p.sort_precision,
        p.search_depth_threshold,
    );
    let ratio = p.reinsertion_batch_ratio;
    let mut changed = 0;
    for threads in [1, 2, 3] {
        let mut want = start.clone();
        on_threads(threads, || {
            ReinsertionOptimizer::default().run(&mut want, ratio, None)
        });
        let mut got = start.clone();
        on_threads(threads, || reinsertion::optimize(&mut got, ratio));
        assert_same(&format!("{what}, {threads} threads"), &got, &want);
        changed = (0..start.nodes.len())
            .filter(|&i| bvh2_node(&start, i) != bvh2_node(&got, i))
            .count();
    }
    changed
}

#[test]
fn random_soups_at_every_scale() {
    common::each_soup(
        23,
        &[1, 2, 3, 4, 9, 17, 100, 3000, 40_000, 200_000],
        |what, n, tris| {
            let changed = check(what, tris, BvhBuildParams::medium_build());
            // The comparison means something: the trees were improved.
            if n >= 3000 {
                assert!(changed > 0, "{what}: reinsertion moved nothing");
            }
        },
    );
}

/// Every preset's batch size (none at all for the fastest).
#[test]
fn every_preset() {
    let mut rng = Rng::new(29);
    let tris = soup(&mut rng, 30_000, 0.0, 10.0);
    for q in BvhQuality::ALL {
        check(q.name(), &tris, q.params());
    }
}

/// Equal boxes and equal savings everywhere: the order among equal keys
/// of both sorts decides which moves a round makes.
#[test]
fn equal_boxes_and_costs() {
    let p = BvhBuildParams::medium_build();
    assert!(check("quads", &quads(150), p) > 0);
    let mut rng = Rng::new(31);
    let shapes = soup(&mut rng, 7, 0.0, 1.0);
    let copies: Vec<Triangle> = (0..20_000).map(|_| shapes[rng.below(7)]).collect();
    check("copies of seven triangles", &copies, p);
    check("fan", &common::fan(), p);
    check("icosphere", &mesh_triangles(&common::icosphere(6)), p);
}

#[test]
fn real_gltf_meshes() {
    common::each_gltf_mesh(
        "the glTF reinsertion test",
        &[
            "ToyCar/glTF/ToyCar.gltf",
            "CesiumMilkTruck/glTF-Binary/CesiumMilkTruck.glb",
            "SheenCloth/glTF/SheenCloth.gltf",
        ],
        |asset, tris| {
            check(asset, tris, BvhBuildParams::medium_build());
        },
    );
}

/// Nested triangles, each inside the next: a tree as deep as it has
/// leaves, whose searches run thousands of steps up.
#[test]
fn a_chain_thousands_deep() {
    let tris = common::nested_triangles(3000);
    check("chain", &tris, BvhBuildParams::medium_build());
}
