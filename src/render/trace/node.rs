//! The node layout both kernels walk: obvhs' CWBVH (Ylitie, Karras and
//! Laine 2017) with its child boxes decoded once, when the BVH is built,
//! into conservative f32 planes, eight children side by side per axis (the
//! layout of Embree's BVH8 nodes).
//!
//! The CWBVH stores each child box as 8-bit offsets on a per-node grid, so
//! a traversal decodes and widens 48 planes at every node it visits, for
//! every ray. Here that is done once: a node test is, per axis, two
//! subtractions, two multiplications, a maximum and a minimum, then one
//! comparison, each across the eight children at once. The tree, its
//! child order and its child metadata are obvhs' own, so obvhs'
//! `traverse!` macro walks it unchanged and visits children in the CWBVH's
//! octant order. [`RayInterval`] and [`children_hit_interval`] test
//! a packet whose rays share an octant against the eight children at once.

use glam::{UVec2, Vec3A};
use obvhs::cwbvh::node::CwBvhNode;
use obvhs::cwbvh::{CwBvh, Traversal};
use rayon::prelude::*;

use super::BoxRay;
use crate::geom::float::gamma;
use crate::geom::prefetch;
use crate::geom::simd::Simd;

/// Eight floats, one per child (or, in a packet, one per lane).
pub type F8 = [f32; 8];

/// `a < b ? a : b`: one `minps`. Where `a` is NaN it is `b`: the slab
/// tests pass the plane distance first, so the NaN of a ray lying in a
/// plane (`0 * inf`) leaves the interval as it was.
#[inline(always)]
pub fn min(a: f32, b: f32) -> f32 {
    if a < b { a } else { b }
}

/// `a > b ? a : b`: one `maxps`; `b` where `a` is NaN, as [`min`].
#[inline(always)]
pub fn max(a: f32, b: f32) -> f32 {
    if a > b { a } else { b }
}

/// The far end of a slab interval is widened by this factor, so rounding
/// in the slab test never culls a box that the ray enters (Ize 2013,
/// "Robust BVH ray traversal"; pbrt-v4's `Bounds3::IntersectP`).
pub const WIDEN_FAR: f32 = 1.0 + 2.0 * gamma(3);

/// One node: its eight child boxes as planes and obvhs' child metadata.
/// 224 bytes, aligned to 32 so a plane row is one AVX2 load.
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(32))]
pub struct Node8 {
    /// Per axis, each child's low plane.
    pub lo: [F8; 3],
    /// Per axis, each child's high plane.
    pub hi: [F8; 3],
    /// As in [`CwBvhNode`]: first child node, first primitive slot, which
    /// children are inner nodes, and each child's slot metadata.
    pub child_base_idx: u32,
    pub primitive_base_idx: u32,
    pub imask: u8,
    pub child_meta: [u8; 8],
    /// The child slots that are not empty (`child_meta` not zero), as a
    /// bit mask: found once here rather than at every visit.
    occupied: u8,
    /// Per inner child, its node's offset from `child_base_idx` (the
    /// inner children before it in the CWBVH's slot order), decoded once
    /// here from `imask` and its slot rather than at every push; zero for
    /// a leaf or an empty slot. In what was the node's padding.
    child_offset: [u8; 8],
}

// `prefetch` asks for four cache lines: a node, 32-byte aligned, spans
// four whatever its offset in a line.
const _: () = assert!(size_of::<Node8>() == 224);

impl Node8 {
    /// `node`'s child boxes as conservative planes. Each decodes as
    /// `p + q * extent`, exactly rounded once (`q * extent` is exact, the
    /// extent being a power of two), and rounding is monotone, so it cannot
    /// pass the f32 coordinate it bounds; it is moved outward by an ulp all
    /// the same, a margin that costs nothing here, where the stock decode
    /// would pay for it at every node of every ray.
    pub fn new(node: &CwBvhNode) -> Self {
        const PLANE_ULP: f32 = f32::EPSILON;
        let ext = node.compute_extent();
        let q = [
            (&node.child_min_x, &node.child_max_x),
            (&node.child_min_y, &node.child_max_y),
            (&node.child_min_z, &node.child_max_z),
        ];
        let mut n = Self {
            child_base_idx: node.child_base_idx,
            primitive_base_idx: node.primitive_base_idx,
            imask: node.imask,
            child_meta: node.child_meta,
            occupied: (0..8).fold(0, |m, c| m | (u8::from(!node.is_child_empty(c)) << c)),
            child_offset: std::array::from_fn(|c| {
                if node.is_leaf(c) {
                    0
                } else {
                    (node.child_node_index(c) - node.child_base_idx) as u8
                }
            }),
            ..Self::default()
        };
        for a in 0..3 {
            for c in 0..8 {
                if node.is_child_empty(c) {
                    // An inverted box: every slab test misses it.
                    (n.lo[a][c], n.hi[a][c]) = (f32::INFINITY, f32::NEG_INFINITY);
                    continue;
                }
                let lo = node.p[a] + q[a].0[c] as f32 * ext[a];
                let hi = node.p[a] + q[a].1[c] as f32 * ext[a];
                n.lo[a][c] = lo - lo.abs() * PLANE_ULP;
                n.hi[a][c] = hi + hi.abs() * PLANE_ULP;
            }
        }
        n
    }

    /// Whether child `c` is a leaf (or empty).
    #[inline(always)]
    pub fn is_leaf(&self, c: usize) -> bool {
        self.imask & (1 << c) == 0
    }

    /// The child slots that are not empty, as a bit mask.
    #[inline(always)]
    pub fn occupied(&self) -> u8 {
        self.occupied
    }

    /// Whether child slot `c` is empty.
    #[inline(always)]
    pub fn is_empty(&self, c: usize) -> bool {
        self.child_meta[c] == 0
    }

    /// Leaf child `c`'s first primitive slot and primitive count.
    #[inline(always)]
    pub fn child_primitives(&self, c: usize) -> (u32, u32) {
        let meta = self.child_meta[c];
        (
            self.primitive_base_idx + (meta & 0b11111) as u32,
            (meta & 0b1110_0000).count_ones(),
        )
    }

    /// Inner child `c`'s node index.
    #[inline(always)]
    pub fn child_node_index(&self, c: usize) -> u32 {
        self.child_base_idx + self.child_offset[c] as u32
    }

    /// The hit mask obvhs' `traverse!` expects for the children in
    /// `children` (bit `c` for child `c`), for a ray of octant `oct_inv4`:
    /// inner children's bits, in traversal priority, in the high byte;
    /// leaf children's primitive bits below (as `CwBvhNode::intersect_ray`
    /// builds it).
    #[inline(always)]
    pub fn hit_mask(&self, children: u8, oct_inv4: u32) -> u32 {
        let oct8 = oct_inv4 as u64 | ((oct_inv4 as u64) << 32);
        let meta8 = u64::from_le_bytes(self.child_meta);
        // Inner children's metadata is 24..32: of bits 3 and 4 only they
        // have both set.
        let inner8 = ((meta8 & (meta8 << 1)) & 0x1010_1010_1010_1010) >> 4;
        let bit_index8 = (meta8 ^ (oct8 & (inner8 * 0xff))) & 0x1f1f_1f1f_1f1f_1f1f;
        let child_bits8 = (meta8 >> 5) & 0x0707_0707_0707_0707;
        let mut mask = 0;
        let mut m = children;
        while m != 0 {
            let c = m.trailing_zeros() * 8;
            m &= m - 1;
            mask |= ((child_bits8 >> c) as u32 & 0xff) << ((bit_index8 >> c) as u32 & 0xff);
        }
        mask
    }

    /// The children whose box `ray` enters before `ray.t_max`, as a bit
    /// mask (never an empty slot): the slab test with each axis's entry
    /// plane chosen by the ray's direction, the far end widened by
    /// [`WIDEN_FAR`].
    #[inline(always)]
    pub fn children_hit(&self, isa: impl Simd, ray: &BoxRay) -> u8 {
        self.children_entered(isa, ray).0
    }

    /// Per axis, the rows of planes that rays whose direction has the
    /// signs of `negative` enter these children through (`[0]`) and leave
    /// through (`[1]`): chosen by index, once for the node, not by a
    /// branch for each child.
    #[inline(always)]
    pub fn oriented_rows(&self, negative: &[bool; 3]) -> [[&F8; 3]; 2] {
        let planes = [&self.lo, &self.hi];
        std::array::from_fn(|k| std::array::from_fn(|a| &planes[negative[a] as usize ^ k][a]))
    }

    /// [`Node8::children_hit`], and where the ray enters each child.
    #[inline(always)]
    pub fn children_entered(&self, isa: impl Simd, ray: &BoxRay) -> (u8, F8) {
        let (o, inv) = (ray.origin, ray.inv_dir);
        let mut t_near = [0.0f32; 8];
        let mut t_far = [f32::INFINITY; 8];
        for a in 0..3 {
            let (near, far) = if inv[a] < 0.0 {
                (&self.hi[a], &self.lo[a])
            } else {
                (&self.lo[a], &self.hi[a])
            };
            slab(&mut t_near, &mut t_far, near, far, o[a], inv[a]);
        }
        for f in &mut t_far {
            *f = min(*f * WIDEN_FAR, ray.t_max);
        }
        (isa.le_mask(&t_near, &t_far), t_near)
    }

    /// obvhs' hit mask for the children `ray` enters (see
    /// [`Node8::children_hit`]); a ray of octant `oct_inv4`.
    #[inline(always)]
    pub fn hits(&self, isa: impl Simd, ray: &BoxRay, oct_inv4: u32) -> u32 {
        self.hit_mask(self.children_hit(isa, ray), oct_inv4)
    }

    /// [`Node8::hits`], first asking the memory system for the nodes of
    /// the inner children hit, so that they arrive while the others are
    /// walked.
    #[inline(always)]
    pub fn hits_prefetch(
        &self,
        isa: impl Simd,
        nodes: &[Node8],
        ray: &BoxRay,
        oct_inv4: u32,
    ) -> u32 {
        let m = self.children_hit(isa, ray);
        let mut inner = m & self.imask;
        while inner != 0 {
            let c = inner.trailing_zeros() as usize;
            inner &= inner - 1;
            prefetch(&nodes[self.child_node_index(c) as usize]);
        }
        self.hit_mask(m, oct_inv4)
    }
}

/// A packet of rays whose directions have one sign per axis, as intervals:
/// per axis, the range of the lanes' origins and of their inverse
/// directions (the interval-arithmetic frustum of Boulos, Edwards, Butler,
/// Shirley and Wald 2007, "Packet-based Whitted and distribution ray
/// tracing"), kept as what [`children_hit_interval`] reads: it tests the
/// interval against eight children at once, as one ray is tested.
#[derive(Clone, Copy, Debug, Default)]
pub struct RayInterval {
    /// Per axis, the end of the origins' range that gives the least entry
    /// distances (the greatest origin where `inv` is positive, the least
    /// where it is negative), and the end that gives the greatest exit
    /// distances (the other): chosen once here, not at every node.
    o_enter: [f32; 3],
    o_leave: [f32; 3],
    inv_lo: [f32; 3],
    inv_hi: [f32; 3],
    /// Per axis, where an exit plane's offset `y` from `o_leave` starts to
    /// take `inv_hi`: see [`children_hit_interval`].
    up_from: [f32; 3],
}

impl RayInterval {
    /// The interval of the `lanes` (at least one) of origins `o` and
    /// inverse directions `inv`, `inv` having one sign per axis over them
    /// (where `negative` says).
    #[inline(always)]
    pub fn new(isa: impl Simd, o: &[F8; 3], inv: &[F8; 3], lanes: u8, negative: [bool; 3]) -> Self {
        let mut o_lo = [0.0; 3];
        let mut o_hi = [0.0; 3];
        let mut r = Self::default();
        // `o` and `inv` are never NaN in a lane. Of a zero origin and a
        // negative zero, `range` may take either: no bound below depends
        // on the sign of a zero `o_enter` or `o_leave` (`p - o` compares
        // with zero, and is multiplied, the same either way).
        for a in 0..3 {
            (o_lo[a], o_hi[a]) = isa.range(&o[a], lanes);
            (r.inv_lo[a], r.inv_hi[a]) = isa.range(&inv[a], lanes);
        }
        for a in 0..3 {
            (r.o_enter[a], r.o_leave[a]) = if negative[a] {
                (o_lo[a], o_hi[a])
            } else {
                (o_hi[a], o_lo[a])
            };
            // Negative `inv`: `y > 0`, which is `y >=` the least positive
            // (subnormal) f32, NaN failing both; positive: `y >= 0`. (The
            // renderer never sets the CPU to flush subnormals to zero.)
            r.up_from[a] = if negative[a] { f32::from_bits(1) } else { 0.0 };
        }
        r
    }
}

/// The children of a node that some ray of `rays` may enter before
/// `t_max`: every child that [`Node8::children_hit`] finds for one of its
/// rays (with that ray's `t_max` at most `t_max`), and perhaps others.
/// `rows` are the node's [`Node8::oriented_rows`] for the interval's
/// octant.
///
/// Each bound is the slab test's own arithmetic on the interval's
/// extreme ends, so it bounds each ray's rounded result: rounding is
/// monotone, and the entry distance `fl(fl(p - o) * inv)` of a ray is
/// at least `fl(fl(p - o_enter) * inv_ext)` (`inv_ext` the least `inv`
/// where `p - o_enter >= 0`, the greatest elsewhere), its exit at most
/// the mirror image. A NaN bound (`0 * inf`) is dropped, which only
/// widens the interval, as the slab test drops it. Where an exit plane's
/// offset `y` is zero, the multiplier of the greatest magnitude is taken
/// (`inv_hi` for positive `inv`, `inv_lo` for negative), so that a ray
/// whose `0 * inf` is NaN (and drops the bound) is not bounded by another
/// ray's zero: `inv_hi` where `y > 0`, or `y == 0` and `inv` is positive,
/// which is `y >= up_from`, one comparison.
#[inline(always)]
pub fn children_hit_interval(
    isa: impl Simd,
    rows: &[[&F8; 3]; 2],
    rays: &RayInterval,
    t_max: f32,
) -> u8 {
    let mut t_near = [0.0f32; 8];
    let mut t_far = [f32::INFINITY; 8];
    for (a, (near, far)) in rows[0].iter().zip(&rows[1]).enumerate() {
        let (o_enter, o_leave) = (rays.o_enter[a], rays.o_leave[a]);
        let (inv_lo, inv_hi, up_from) = (rays.inv_lo[a], rays.inv_hi[a], rays.up_from[a]);
        for c in 0..8 {
            let x = near[c] - o_enter;
            let enter = x * if x >= 0.0 { inv_lo } else { inv_hi };
            t_near[c] = max(enter, t_near[c]);
            let y = far[c] - o_leave;
            let leave = y * if y >= up_from { inv_hi } else { inv_lo };
            t_far[c] = min(leave, t_far[c]);
        }
    }
    for f in &mut t_far {
        *f = min(*f * WIDEN_FAR, t_max);
    }
    isa.le_mask(&t_near, &t_far)
}

/// One axis of the slab test for eight boxes: narrows `[t_near, t_far]` to
/// the parameters between entry planes `near` and exit planes `far` of a
/// ray with origin `o` and inverse direction `inv` on that axis.
#[inline(always)]
fn slab(t_near: &mut F8, t_far: &mut F8, near: &F8, far: &F8, o: f32, inv: f32) {
    for c in 0..8 {
        t_near[c] = max((near[c] - o) * inv, t_near[c]);
        t_far[c] = min((far[c] - o) * inv, t_far[c]);
    }
}

/// A BVH in [`Node8`]s: obvhs' CWBVH, planes decoded.
#[derive(Clone, Debug, Default)]
pub struct Bvh8 {
    /// Named as in `CwBvh`, for obvhs' `traverse!`.
    pub nodes: Vec<Node8>,
    /// Primitive slot to input primitive, as `CwBvh::primitive_indices`
    /// (the TLAS's; a BLAS drops it, its triangles stored in slot order).
    pub primitive_indices: Vec<u32>,
}

impl Bvh8 {
    /// `bvh`'s tree with every node's planes decoded.
    pub fn new(bvh: CwBvh) -> Self {
        Self {
            nodes: bvh.nodes.par_iter().map(Node8::new).collect(),
            primitive_indices: bvh.primitive_indices,
        }
    }

    /// Traversal state for obvhs' `traverse!` over this tree, for rays
    /// whose direction has the signs of `dir` (as `CwBvh::new_traversal`).
    #[inline(always)]
    pub fn new_traversal(&self, dir: Vec3A) -> Traversal {
        let mut state = Traversal {
            oct_inv4: octant_inv4(dir),
            traversal_direction: dir,
            ..Traversal::default()
        };
        if self.nodes.is_empty() {
            state.current_group = UVec2::ZERO;
        }
        state
    }
}

/// obvhs' encoding of a direction's octant for the CWBVH's child order:
/// each byte holds, per axis, a bit set where the direction is not
/// negative.
#[inline(always)]
pub fn octant_inv4(dir: Vec3A) -> u32 {
    (if dir.x < 0.0 { 0 } else { 0x0404_0404 })
        | (if dir.y < 0.0 { 0 } else { 0x0202_0202 })
        | (if dir.z < 0.0 { 0 } else { 0x0101_0101 })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::simd::Baseline;
    use obvhs::BvhBuildParams;
    use obvhs::cwbvh::builder::build_cwbvh_from_tris;
    use obvhs::triangle::Triangle;

    /// A hash-based stream of floats in [0, 1).
    struct Stream(u64);

    impl Stream {
        fn next(&mut self) -> f32 {
            self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
        }

        fn point(&mut self, centre: Vec3A, size: f32) -> Vec3A {
            centre + Vec3A::new(self.next(), self.next(), self.next()) * size
        }
    }

    /// Small random triangles scattered through a cube of side `size` at
    /// `centre`, and the CWBVH obvhs builds over them.
    fn cwbvh(centre: Vec3A, size: f32, seed: u64) -> (Vec<Triangle>, CwBvh) {
        let mut s = Stream(seed);
        let tris: Vec<Triangle> = (0..3000)
            .map(|_| {
                let v0 = s.point(centre, size);
                Triangle {
                    v0,
                    v1: v0 + s.point(Vec3A::ZERO, size * 0.02),
                    v2: v0 + s.point(Vec3A::ZERO, size * 0.02),
                }
            })
            .collect();
        let bvh = build_cwbvh_from_tris(
            &tris,
            BvhBuildParams::medium_build(),
            &mut Default::default(),
        );
        (tris, bvh)
    }

    const SCENES: [(Vec3A, f32); 4] = [
        (Vec3A::ZERO, 1.0),
        (Vec3A::new(-0.5, -0.5, -0.5), 1.0),
        (Vec3A::new(1e4, -3e4, 7e3), 1e-2),
        (Vec3A::new(-1e-3, 2e-3, 0.0), 1e-4),
    ];

    /// Bounds of every triangle below child `c` of node `n`.
    fn child_bounds(bvh: &CwBvh, tris: &[Triangle], n: usize, c: usize) -> (Vec3A, Vec3A) {
        let node = &bvh.nodes[n];
        let (mut lo, mut hi) = (Vec3A::INFINITY, Vec3A::NEG_INFINITY);
        let mut add = |t: &Triangle| {
            for v in [t.v0, t.v1, t.v2] {
                lo = lo.min(v);
                hi = hi.max(v);
            }
        };
        if node.is_leaf(c) {
            let (first, count) = node.child_primitives(c);
            for p in first..first + count {
                add(&tris[bvh.primitive_indices[p as usize] as usize]);
            }
        } else {
            let child = node.child_node_index(c) as usize;
            for cc in 0..8 {
                if !bvh.nodes[child].is_child_empty(cc) {
                    let (l, h) = child_bounds(bvh, tris, child, cc);
                    add(&Triangle {
                        v0: l,
                        v1: h,
                        v2: l,
                    });
                }
            }
        }
        (lo, hi)
    }

    /// Every decoded child box contains all it bounds, and is no more than
    /// one quantization step (plus the widening) larger on any side.
    #[test]
    fn child_boxes_contain_their_triangles_and_are_tight() {
        for (k, &(centre, size)) in SCENES.iter().enumerate() {
            let (tris, bvh) = cwbvh(centre, size, k as u64);
            let wide = Bvh8::new(bvh.clone());
            for (n, node) in wide.nodes.iter().enumerate() {
                let step = bvh.nodes[n].compute_extent();
                for c in (0..8).filter(|&c| !node.is_empty(c)) {
                    let (lo, hi) = child_bounds(&bvh, &tris, n, c);
                    for a in 0..3 {
                        let (plo, phi) = (node.lo[a][c], node.hi[a][c]);
                        assert!(
                            plo <= lo[a] && phi >= hi[a],
                            "scene {k} node {n} child {c} axis {a}: [{plo}, {phi}] misses [{}, {}]",
                            lo[a],
                            hi[a]
                        );
                        let slack = step[a] + 4.0 * f32::EPSILON * lo[a].abs().max(hi[a].abs());
                        assert!(
                            lo[a] - plo <= slack && phi - hi[a] <= slack,
                            "scene {k} node {n} child {c} axis {a}: loose"
                        );
                    }
                }
            }
        }
    }

    /// The child metadata decodes as obvhs decodes it: the same child
    /// nodes, leaf ranges and, for every subset of children and every
    /// octant, the same hit mask as `CwBvhNode::intersect_ray` assembles.
    #[test]
    fn metadata_decodes_as_obvhs() {
        let (_, bvh) = cwbvh(Vec3A::ZERO, 1.0, 7);
        let wide = Bvh8::new(bvh.clone());
        for (node, cw) in wide.nodes.iter().zip(&bvh.nodes) {
            for c in 0..8 {
                assert_eq!(node.is_empty(c), cw.is_child_empty(c));
                assert_eq!(node.occupied() >> c & 1 == 0, cw.is_child_empty(c));
                assert_eq!(node.is_leaf(c), cw.is_leaf(c));
                if cw.is_child_empty(c) {
                } else if cw.is_leaf(c) {
                    assert_eq!(node.child_primitives(c), cw.child_primitives(c));
                } else {
                    assert_eq!(node.child_node_index(c), cw.child_node_index(c));
                }
            }
            for oct in 0..8u32 {
                let oct_inv4 = (7 - oct) * 0x0101_0101;
                let (bits8, index8) = cw.get_child_and_index_bits(oct_inv4);
                for children in 0..=255u8 {
                    let mut want = 0;
                    for c in (0..8).filter(|c| children & (1 << c) != 0) {
                        want |= obvhs::cwbvh::node::extract_byte64(bits8, c)
                            << obvhs::cwbvh::node::extract_byte64(index8, c);
                    }
                    assert_eq!(node.hit_mask(children, oct_inv4), want);
                }
            }
        }
    }

    /// The node test never culls a box that an f64 slab test, exact for
    /// these planes, finds the ray entering within its range.
    #[test]
    fn node_test_is_conservative_against_f64_slabs() {
        for (k, &(centre, size)) in SCENES.iter().enumerate() {
            let (_, bvh) = cwbvh(centre, size, 100 + k as u64);
            let wide = Bvh8::new(bvh);
            let mut s = Stream(k as u64);
            let mut tested = 0;
            for _ in 0..2000 {
                let o = s.point(centre - Vec3A::splat(size), 3.0 * size);
                let mut d = s.point(Vec3A::splat(-0.5), 1.0);
                match (s.next() * 4.0) as u32 {
                    // Axis-parallel rays, some lying in a plane.
                    0 => d.x = 0.0,
                    1 => d.y = -0.0,
                    // Rays at a child box's corner: they graze it, where
                    // rounding decides.
                    _ => {
                        let n = &wide.nodes[(s.next() * wide.nodes.len() as f32) as usize];
                        let c = (s.next() * 8.0) as usize;
                        if !n.is_empty(c) {
                            let corner = |a: usize, s: &mut Stream| {
                                if s.next() < 0.5 {
                                    n.lo[a][c]
                                } else {
                                    n.hi[a][c]
                                }
                            };
                            let target =
                                Vec3A::new(corner(0, &mut s), corner(1, &mut s), corner(2, &mut s));
                            d = target - o;
                        }
                    }
                }
                let t_max = if s.next() < 0.5 {
                    f32::INFINITY
                } else {
                    s.next() * 4.0 * size
                };
                let ray = BoxRay::new(o, d, t_max);
                for node in &wide.nodes {
                    let got = node.children_hit(Baseline, &ray);
                    for c in (0..8).filter(|&c| node.is_empty(c)) {
                        assert_eq!(got & (1 << c), 0, "scene {k}: an empty slot is hit");
                    }
                    for c in (0..8).filter(|&c| !node.is_empty(c)) {
                        let (mut near, mut far) = (0.0f64, t_max as f64);
                        for a in 0..3 {
                            let (oa, da) = (o[a] as f64, d[a] as f64);
                            let (lo, hi) = (node.lo[a][c] as f64, node.hi[a][c] as f64);
                            if da == 0.0 {
                                if oa < lo || oa > hi {
                                    far = -1.0;
                                }
                            } else {
                                let (t0, t1) = ((lo - oa) / da, (hi - oa) / da);
                                near = near.max(t0.min(t1));
                                far = far.min(t0.max(t1));
                            }
                        }
                        if near <= far {
                            tested += 1;
                            assert!(
                                got & (1 << c) != 0,
                                "scene {k}: ray {o} {d} culls a box it enters at t = {near}"
                            );
                        }
                    }
                }
            }
            assert!(tested > 1000, "scene {k}: only {tested} boxes entered");
        }
    }

    /// The interval test keeps every child that one of its rays hits, on
    /// packets that share an octant: spread or shared origins, rays lying
    /// in child planes, zero and subnormal direction components.
    #[test]
    fn interval_test_keeps_every_child_a_lane_hits() {
        for (k, &(centre, size)) in SCENES.iter().enumerate() {
            let (_, bvh) = cwbvh(centre, size, 200 + k as u64);
            let wide = Bvh8::new(bvh);
            let mut s = Stream(50 + k as u64);
            let (mut kept, mut culled) = (0u64, 0u64);
            for _ in 0..1500 {
                let base_o = s.point(centre - Vec3A::splat(size), 3.0 * size);
                let base_d = s.point(Vec3A::splat(-0.5), 1.0);
                let spread = [0.0, 1e-3, 0.1][(s.next() * 3.0) as usize];
                let plane_node = &wide.nodes[(s.next() * wide.nodes.len() as f32) as usize];
                let plane_child = (s.next() * 8.0) as usize;
                let mut o = [[0.0f32; 8]; 3];
                let mut inv = [[0.0f32; 8]; 3];
                let mut t_max = [0.0f32; 8];
                let mut negative = [false; 3];
                let mut rays = Vec::new();
                for i in 0..8 {
                    let mut jitter = |scale: f32| (s.point(Vec3A::ZERO, 1.0) - 0.5) * scale;
                    let mut oi = base_o + jitter(spread * size);
                    let mut di = base_d + jitter(spread);
                    for a in 0..3 {
                        // One sign per axis, as the walk requires.
                        di[a] = di[a].abs().copysign(base_d[a]);
                    }
                    match (s.next() * 6.0) as u32 {
                        // In a face plane of a child, flat along that axis
                        // or nearly so (a subnormal inverts to infinity).
                        0 | 1 if !plane_node.is_empty(plane_child) => {
                            let a = (s.next() * 3.0) as usize;
                            oi[a] = if s.next() < 0.5 {
                                plane_node.lo[a][plane_child]
                            } else {
                                plane_node.hi[a][plane_child]
                            };
                            // (A zero is +0.0 to the box test: positive.)
                            di[a] = if base_d[a] < 0.0 {
                                -1e-40
                            } else {
                                [0.0, 1e-40][(s.next() * 2.0) as usize]
                            };
                        }
                        _ => {}
                    }
                    let ti = if s.next() < 0.3 {
                        f32::INFINITY
                    } else {
                        s.next() * 4.0 * size
                    };
                    let ray = BoxRay::new(oi, di, ti);
                    for a in 0..3 {
                        o[a][i] = oi[a];
                        inv[a][i] = ray.inv_dir[a];
                    }
                    t_max[i] = ti;
                    rays.push(ray);
                }
                for a in 0..3 {
                    negative[a] = inv[a][0] < 0.0;
                    assert!(inv[a].iter().all(|&v| (v < 0.0) == negative[a]));
                }
                let interval = RayInterval::new(Baseline, &o, &inv, 0xff, negative);
                let t_all = t_max.iter().fold(0.0f32, |a, &b| a.max(b));
                for node in &wide.nodes {
                    let rows = node.oriented_rows(&negative);
                    let got = children_hit_interval(Baseline, &rows, &interval, t_all);
                    let want = rays
                        .iter()
                        .fold(0, |m, r| m | node.children_hit(Baseline, r));
                    assert_eq!(
                        want & !got,
                        0,
                        "scene {k}: the interval drops children {:08b}",
                        want & !got
                    );
                    kept += want.count_ones() as u64;
                    culled += (!got).count_ones() as u64;
                }
            }
            // It tests something: children hit, and others culled.
            assert!(
                kept > 1000 && culled > 10 * kept,
                "scene {k}: {kept} kept, {culled} culled"
            );
        }
    }
}
