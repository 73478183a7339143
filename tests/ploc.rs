//! The PLOC builder (`systems::ploc`) against obvhs' `PlocBuilder`, its
//! arbiter: the same binary tree, node for node, on random soups at every
//! scale, every preset's search distance and code width, meshes whose
//! primitives share Morton codes, real glTF meshes, and 1, 2 and 3 worker
//! threads, in the build of every instruction-set level the CPU runs.
//!
//! Where codes are equal the builder keeps the primitives' input order,
//! which obvhs' unstable sort does not promise. So the arbiter is obvhs'
//! builder run on the primitives already put in Morton order by a stable
//! sort (obvhs' sort then finds them in order and leaves them so); where
//! all codes differ, it is also obvhs' builder on the primitives as given.

mod common;

use common::{Rng, assert_same_bvh2 as assert_same, on_threads, quads, soup, v};
use glam::DVec3;
use obvhs::BvhBuildParams;
use obvhs::aabb::Aabb;
use obvhs::bvh2::Bvh2;
use obvhs::ploc::morton::{morton_encode_u64_unorm, morton_encode_u128_unorm};
use obvhs::ploc::{PlocBuilder, SortPrecision};
use obvhs::triangle::Triangle;
use wavetrace::geom::simd::Level;
use wavetrace::settings::BvhQuality;
use wavetrace::systems::accel::mesh_triangles;
use wavetrace::systems::ploc;

/// The Morton code of each primitive's box centre, computed as obvhs
/// computes it, as a u128 whatever the width.
fn codes(prims: &[Triangle], precision: SortPrecision) -> Vec<u128> {
    let mut bounds = Aabb::empty();
    for p in prims {
        bounds.extend(p.aabb().min);
        bounds.extend(p.aabb().max);
    }
    let scale = 1.0 / bounds.diagonal().as_dvec3();
    let offset = -bounds.min.as_dvec3() * scale;
    prims
        .iter()
        .map(|p| {
            let c: DVec3 = p.aabb().center().as_dvec3() * scale + offset;
            match precision {
                SortPrecision::U64 => morton_encode_u64_unorm(c) as u128,
                SortPrecision::U128 => morton_encode_u128_unorm(c),
            }
        })
        .collect()
}

fn obvhs(prims: &[Triangle], indices: Vec<u32>, p: BvhBuildParams) -> Bvh2 {
    PlocBuilder::with_capacity(prims.len()).build(
        p.ploc_search_distance,
        prims,
        indices,
        p.sort_precision,
        p.search_depth_threshold,
    )
}

/// The tree of `prims` (built with `p`'s PLOC parameters) equals the
/// arbiter's for every thread count, in the build the CPU runs (at most
/// AVX2's) and in the build of every level below it, and carries the given
/// primitive indices.
fn check(what: &str, prims: &[Triangle], p: BvhBuildParams) {
    // Indices other than the positions, so that a leaf naming its
    // position rather than its index is caught.
    let indices: Vec<u32> = (0..prims.len() as u32).map(|i| 3 * i + 1).collect();
    let codes = codes(prims, p.sort_precision);
    let mut order: Vec<usize> = (0..prims.len()).collect();
    order.sort_by_key(|&i| codes[i]);
    let sorted: Vec<Triangle> = order.iter().map(|&i| prims[i]).collect();
    let want = obvhs(&sorted, order.iter().map(|&i| indices[i]).collect(), p);
    let distinct = order.windows(2).all(|w| codes[w[0]] != codes[w[1]]);
    if distinct {
        let direct = obvhs(prims, indices.clone(), p);
        assert_same(
            &format!("{what}: the arbiter against obvhs"),
            &want,
            &direct,
        );
    }
    let build = |level: Level| {
        ploc::build_at(
            level,
            prims,
            indices.clone(),
            p.ploc_search_distance,
            p.sort_precision,
            p.search_depth_threshold,
        )
    };
    for threads in [1, 2, 3] {
        let got = on_threads(threads, || build(Level::active()));
        assert_same(&format!("{what}, {threads} threads"), &got, &want);
        assert_eq!(got.primitive_indices, indices, "{what}: primitive indices");
    }
    for level in Level::ALL
        .into_iter()
        .filter(|&l| l < Level::active().min(Level::Avx2))
    {
        let got = on_threads(2, || build(level));
        assert_same(&format!("{what}, {level:?}"), &got, &want);
    }
}

#[test]
fn random_soups_at_every_scale() {
    common::each_soup(
        17,
        &[1, 2, 3, 4, 9, 17, 100, 3000, 40_000, 200_000],
        |what, _, tris| {
            check(what, tris, BvhBuildParams::medium_build());
        },
    );
}

/// Every preset's search distance (1 to 32), depth of one-neighbour
/// passes and code width (64 and 128 bits).
#[test]
fn every_preset() {
    let mut rng = Rng::new(19);
    let tris = soup(&mut rng, 30_000, 0.0, 10.0);
    let mut grid = quads(40);
    grid.extend(soup(&mut rng, 500, 20.0, 20.0));
    for q in BvhQuality::ALL {
        check(q.name(), &tris, q.params());
        check(&format!("{}, quads", q.name()), &grid, q.params());
    }
}

#[test]
fn shared_codes_and_degenerate_meshes() {
    let p = BvhBuildParams::medium_build();
    check("quads", &quads(150), p);
    // Many copies of a few boxes, shuffled: long runs of one code, equal
    // costs everywhere.
    let mut rng = Rng::new(5);
    let shapes = soup(&mut rng, 7, 0.0, 1.0);
    let copies: Vec<Triangle> = (0..30_000).map(|_| shapes[rng.below(7)]).collect();
    check("copies of seven triangles", &copies, p);
    // Triangles collapsed to points and lines, and a fan around one vertex.
    let slivers: Vec<Triangle> = (0..2000)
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
    check("fan", &common::fan(), p);
    check("icosphere", &mesh_triangles(&common::icosphere(6)), p);
}

#[test]
fn real_gltf_meshes() {
    common::each_gltf_mesh(
        "the glTF PLOC test",
        &[
            "ToyCar/glTF/ToyCar.gltf",
            "Suzanne/glTF/Suzanne.gltf",
            "GlassVaseFlowers/glTF-Binary/GlassVaseFlowers.glb",
        ],
        |asset, tris| {
            check(asset, tris, BvhBuildParams::medium_build());
        },
    );
}

/// `build_unless_crowded` declines exactly where more than `max`
/// primitives share a Morton code, and otherwise builds `build`'s tree.
#[test]
fn crowded_codes_are_reported() {
    let p = BvhBuildParams::medium_build();
    let mut rng = Rng::new(23);
    let one = soup(&mut rng, 1, 0.0, 1.0)[0];
    for copies in [63, 64, 65, 200] {
        let mut tris = soup(&mut rng, 500, 0.0, 1.0);
        for k in 0..copies {
            // Spread through the soup, so the copies meet only in the sort.
            let at = (k * 7) % (tris.len() + 1);
            tris.insert(at, one);
        }
        let indices: Vec<u32> = (0..tris.len() as u32).collect();
        let run = |max: usize| {
            ploc::build_unless_crowded(
                &tris,
                indices.clone(),
                p.ploc_search_distance,
                p.sort_precision,
                p.search_depth_threshold,
                Some(max),
            )
        };
        let want = ploc::build(
            &tris,
            indices.clone(),
            p.ploc_search_distance,
            p.sort_precision,
            p.search_depth_threshold,
        );
        for max in [63, 64] {
            match run(max) {
                Some(got) => {
                    assert!(copies <= max, "{copies} copies built under {max}");
                    assert_same(&format!("{copies} copies, at most {max}"), &got, &want);
                }
                None => assert!(copies > max, "{copies} copies refused under {max}"),
            }
        }
    }
    // Pairs of triangles sharing a box (and a code) everywhere: built.
    let grid = quads(60);
    let indices: Vec<u32> = (0..grid.len() as u32).collect();
    let got = ploc::build_unless_crowded(
        &grid,
        indices.clone(),
        p.ploc_search_distance,
        p.sort_precision,
        p.search_depth_threshold,
        Some(64),
    )
    .expect("pairs are not a crowd");
    let want = ploc::build(
        &grid,
        indices,
        p.ploc_search_distance,
        p.sort_precision,
        p.search_depth_threshold,
    );
    assert_same("quads", &got, &want);
}
