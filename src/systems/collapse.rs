//! The BVH build's last step, for [`super::accel`]: a binary BVH
//! ([`super::ploc`], then [`super::reinsertion`]) collapsed to the
//! compressed eight-wide BVH that [`crate::render::scene::Bvh8`] decodes,
//! on the rayon workers.
//!
//! It makes exactly the tree obvhs' `bvh2_to_cwbvh` makes: the cost model
//! and dynamic programme of Ylitie, Karras and Laine 2017 ("Efficient
//! incoherent ray traversal on GPUs through compressed wide BVHs"), the
//! same decisions, child order, quantisation, node order and primitive
//! order, bit for bit (a test holds it to that). obvhs runs it on one
//! thread, and it took 45% of the 940k-triangle build. Here the cost pass
//! runs on both halves of the top of the tree at once, and the layout
//! pass, knowing each subtree's node and primitive counts beforehand,
//! writes disjoint slices of the output side by side. Each task's serial
//! walk runs in a build for AVX2 and FMA where the CPU has them; the
//! arithmetic is the same (nothing is fused), and so is the tree.

use std::sync::atomic::{AtomicU64, Ordering::Relaxed};

use glam::Vec3A;
use obvhs::bvh2::Bvh2;
use obvhs::cwbvh::CwBvh;
use obvhs::cwbvh::node::CwBvhNode;
use obvhs::splits::split_aabbs_preset;
use obvhs::triangle::Triangle;
use obvhs::{Boundable, BvhBuildParams};
use rayon::prelude::*;

use crate::geom::prefetch;
use crate::geom::simd::Level;

/// Builds the eight-wide BVH of `primitives` as obvhs'
/// `build_cwbvh` does (PLOC, reinsertion, collapse), with the collapse
/// in parallel.
pub fn build_bvh8<T: Boundable>(primitives: &[T], params: BvhBuildParams) -> CwBvh {
    collapse(&build_bvh2(primitives, params), params.max_prims_per_leaf)
}

/// The binary BVH the collapse starts from: PLOC ([`super::ploc`]) over
/// `primitives` (one to a leaf), then reinsertion ([`super::reinsertion`]).
pub fn build_bvh2<T: Boundable>(primitives: &[T], params: BvhBuildParams) -> Bvh2 {
    binary(
        primitives,
        (0..primitives.len() as u32).collect(),
        params,
        false,
    )
}

/// [`build_bvh8`], unless more than `max` primitives share a Morton code
/// (as repeats of one box do: see `accel`'s duplicate check), which it
/// reports with `None` before building.
pub fn build_bvh8_unless_crowded<T: Boundable>(
    primitives: &[T],
    params: BvhBuildParams,
    max: usize,
) -> Option<CwBvh> {
    let indices = (0..primitives.len() as u32).collect();
    let bvh2 = binary_in(primitives, indices, params, false, Some(max))?;
    Some(collapse(&bvh2, params.max_prims_per_leaf))
}

/// PLOC over `primitives`, whose `indices` name the input primitive each
/// stands for, then reinsertion.
fn binary<T: Boundable>(
    primitives: &[T],
    indices: Vec<u32>,
    params: BvhBuildParams,
    spatial_splits: bool,
) -> Bvh2 {
    binary_in(primitives, indices, params, spatial_splits, None).expect("no limit on shared codes")
}

/// [`binary`], unless more than `max` primitives share a Morton code.
fn binary_in<T: Boundable>(
    primitives: &[T],
    indices: Vec<u32>,
    params: BvhBuildParams,
    spatial_splits: bool,
    max: Option<usize>,
) -> Option<Bvh2> {
    let mut bvh2 = super::ploc::build_unless_crowded(
        primitives,
        indices,
        params.ploc_search_distance,
        params.sort_precision,
        params.search_depth_threshold,
        max,
    )?;
    bvh2.uses_spatial_splits = spatial_splits;
    super::reinsertion::optimize(&mut bvh2, params.reinsertion_batch_ratio);
    Some(bvh2)
}

/// Builds the eight-wide BVH of `triangles` as obvhs'
/// `build_cwbvh_from_tris` does, spatial pre-splits included where
/// `params` asks for them, with the collapse in parallel.
pub fn build_bvh8_from_tris(triangles: &[Triangle], params: BvhBuildParams) -> CwBvh {
    if !params.pre_split {
        return build_bvh8(triangles, params);
    }
    let mut largest_half_area = 0.0f32;
    let mut avg_area = 0.0;
    let mut aabbs: Vec<_> = triangles
        .iter()
        .map(|tri| {
            let aabb = tri.aabb();
            let half_area = aabb.half_area();
            largest_half_area = half_area.max(largest_half_area);
            avg_area += half_area;
            aabb
        })
        .collect();
    let mut indices: Vec<u32> = (0..triangles.len() as u32).collect();
    avg_area /= triangles.len() as f32;
    split_aabbs_preset(
        &mut aabbs,
        &mut indices,
        triangles,
        avg_area,
        largest_half_area,
    );
    let bvh2 = binary(&aabbs, indices, params, true);
    collapse(&bvh2, params.max_prims_per_leaf)
}

/// The cost of testing a primitive, against 1 for a node (obvhs' value).
const PRIM_COST: f32 = 0.3;
/// 1 / 255: the eight-bit child planes' scale.
const DENOM: f32 = 1.0 / 255.0;
/// Binary nodes per task of the cost pass, about: it forks at the levels
/// above, so a small tree is collapsed without forking at all.
const COST_TASK_NODES: usize = 16 << 10;
/// Wide nodes per task of the layout pass, about.
const LAYOUT_TASK_NODES: usize = 256;
/// An empty child slot.
const EMPTY: u32 = u32::MAX;

#[derive(Clone, Copy, PartialEq, Eq)]
enum Kind {
    Leaf = 0,
    Internal = 1,
    Distribute = 2,
}

/// How binary node `n` spends `i + 1` of its parent's slots (entry `i` of
/// the cost table, the cost itself aside): as a leaf, as a wide node, or
/// by handing `left + 1` slots to its first child and `right + 1` to its
/// second.
#[derive(Clone, Copy)]
struct Decision {
    kind: Kind,
    left: u8,
    right: u8,
}

impl Decision {
    /// One byte: the kind in bits 6-7, the two slot counts (0..=6) in bits
    /// 3-5 and 0-2.
    fn pack(self) -> u8 {
        (self.kind as u8) << 6 | self.left << 3 | self.right
    }

    fn unpack(bits: u8) -> Self {
        Self {
            kind: match bits >> 6 {
                0 => Kind::Leaf,
                1 => Kind::Internal,
                _ => Kind::Distribute,
            },
            left: bits >> 3 & 7,
            right: bits & 7,
        }
    }
}

/// What the cost pass hands a node's parent: the cost table proper, and
/// the counts the layout needs.
struct Costs {
    /// The best cost with `i + 1` slots.
    cost: [f32; 7],
    /// The wide nodes the node's parent holds through it when it hands
    /// the node `i + 1` slots: those below its children where it hands
    /// them on, itself and those below it where it is a wide node, none
    /// where it is a leaf.
    held: [u32; 7],
    /// Primitives under the node.
    prims: u32,
}

/// The collapse's tables, one entry per binary node: the seven decisions
/// (7 bytes of a `u64`), and the primitives and wide nodes under it. Each
/// is written by the one task that owns its node's subtree and read only
/// after that task has joined, so relaxed atomics suffice; they make the
/// shared tables safe Rust at the cost of plain loads and stores. The
/// costs themselves go from child to parent by value.
struct Collapse<'a> {
    bvh2: &'a Bvh2,
    max_prims_per_leaf: u32,
    /// The level whose build the serial passes run.
    level: Level,
    /// Levels of the binary tree the cost pass forks at (two tasks each).
    cost_forks: u32,
    /// Levels of the wide tree the layout pass forks at (up to eight).
    layout_forks: u32,
    decisions: Vec<AtomicU64>,
    /// Primitives (low half) and wide nodes below the node as a wide node
    /// (high half).
    counts: Vec<AtomicU64>,
}

/// Collapses `bvh2` (one primitive per leaf) to the compressed wide BVH,
/// at most `max_prims_per_leaf` (clamped to 1..=3) primitives to a leaf:
/// the tree obvhs' `bvh2_to_cwbvh(bvh2, max_prims_per_leaf, true, false)`
/// makes.
///
/// Runs the build for the level the CPU allows ([`Level::active`]).
pub fn collapse(bvh2: &Bvh2, max_prims_per_leaf: u32) -> CwBvh {
    collapse_at(Level::active(), bvh2, max_prims_per_leaf)
}

/// [`collapse`] in the build for `level`, or the highest level below it
/// that the CPU runs, whatever `WAVETRACE_SIMD` says (public, so tests can
/// hold the builds to the same tree).
pub fn collapse_at(level: Level, bvh2: &Bvh2, max_prims_per_leaf: u32) -> CwBvh {
    let n = bvh2.nodes.len();
    if n == 0 {
        return CwBvh::default();
    }
    let table =
        || -> Vec<AtomicU64> { (0..n).into_par_iter().map(|_| AtomicU64::new(0)).collect() };
    let mut c = Collapse {
        bvh2,
        max_prims_per_leaf: max_prims_per_leaf.clamp(1, 3),
        level,
        cost_forks: (n / COST_TASK_NODES).checked_ilog2().unwrap_or(0),
        layout_forks: 0,
        decisions: table(),
        counts: table(),
    };
    let root = c.cost(0, 0);
    let wide = 1 + c.below(0);
    c.layout_forks = (wide / LAYOUT_TASK_NODES).checked_ilog(8).unwrap_or(0);
    let mut nodes = vec![CwBvhNode::default(); wide];
    let mut primitive_indices = vec![0u32; root.prims as usize];
    let (first, rest) = nodes.split_first_mut().expect("one node at least");
    let root = Job {
        node: 0,
        slot: first,
        below: rest,
        below_base: 1,
        prims: &mut primitive_indices,
        prim_base: 0,
    };
    c.layout(root, 0);
    CwBvh {
        nodes,
        primitive_indices,
        total_aabb: *bvh2.nodes[0].aabb(),
        exact_node_aabbs: None,
        uses_spatial_splits: bvh2.uses_spatial_splits,
    }
}

impl Collapse<'_> {
    #[inline(always)]
    fn decision(&self, node: usize, i: usize) -> Decision {
        Decision::unpack((self.decisions[node].load(Relaxed) >> (8 * i)) as u8)
    }

    #[inline(always)]
    fn prims(&self, node: usize) -> usize {
        self.counts[node].load(Relaxed) as u32 as usize
    }

    #[inline(always)]
    fn below(&self, node: usize) -> usize {
        (self.counts[node].load(Relaxed) >> 32) as usize
    }

    /// Fills the tables for the subtree at `node`, children first, and
    /// returns its costs and counts: forking over the top `cost_forks`
    /// levels, then level by level without recursion, since a binary tree
    /// can be as deep as it has leaves (10,000 nested triangles make one
    /// so).
    fn cost(&self, node: usize, depth: u32) -> Costs {
        let b = &self.bvh2.nodes[node];
        if b.is_leaf() || depth >= self.cost_forks {
            return self.cost_serial(node);
        }
        let (l, r) = (b.first_index as usize, b.first_index as usize + 1);
        let (cl, cr) = rayon::join(|| self.cost(l, depth + 1), || self.cost(r, depth + 1));
        self.combine(node, &cl, &cr)
    }

    /// Runs `f` (with everything it inlines) in the build for the
    /// collapse's level, at most AVX2 (the AVX-512 build was no faster: see
    /// [`Level::Avx512`]), through [`with_isa!`](crate::with_isa!): the
    /// same arithmetic in every build, since nothing here is fused.
    #[inline(always)]
    fn in_build<R>(&self, f: impl FnOnce() -> R) -> R {
        crate::with_isa!(self.level, at_most_avx2, |_isa| f())
    }

    /// [`Self::cost`] on one thread: the subtree's levels top down to list
    /// them, then bottom up for the costs.
    fn cost_serial(&self, root: usize) -> Costs {
        self.in_build(
            #[inline(always)]
            || self.cost_serial_impl(root),
        )
    }

    #[inline(always)]
    fn cost_serial_impl(&self, root: usize) -> Costs {
        /// How far ahead in a level its nodes are prefetched.
        const AHEAD: usize = 32;
        let nodes = &self.bvh2.nodes;
        // The subtree's nodes level by level, each level's in its parents'
        // order, first children first. A level's nodes are all known before
        // any of them is read, so their loads overlap; a depth-first walk
        // waits on each node to find its children (a quarter of the pass).
        let mut order = vec![root as u32];
        // Where each level starts in `order`, and where the last ends.
        let mut levels = vec![0];
        let mut start = 0;
        while start < order.len() {
            let end = order.len();
            levels.push(end);
            for p in start..end {
                if let Some(&ahead) = order.get(p + AHEAD) {
                    prefetch(&nodes[ahead as usize]);
                }
                let b = &nodes[order[p] as usize];
                if !b.is_leaf() {
                    order.extend([b.first_index, b.first_index + 1]);
                }
            }
            start = end;
        }
        // Then the levels bottom up: a level's inner nodes take their
        // children's costs from the level below in order, two each.
        let mut below: Vec<Costs> = Vec::new();
        let mut here = Vec::new();
        for level in levels.windows(2).rev() {
            here.clear();
            let mut next = below.iter();
            let level = &order[level[0]..level[1]];
            for (p, &node) in level.iter().enumerate() {
                if let Some(&ahead) = level.get(p + AHEAD) {
                    prefetch(&nodes[ahead as usize]);
                }
                let node = node as usize;
                if nodes[node].is_leaf() {
                    here.push(self.leaf(node));
                } else {
                    let cl = next.next().expect("first child's costs");
                    let cr = next.next().expect("second child's costs");
                    here.push(self.combine(node, cl, cr));
                }
            }
            std::mem::swap(&mut below, &mut here);
        }
        below.pop().expect("the root's costs")
    }

    /// The costs of binary leaf `node`, recorded.
    #[inline(always)]
    fn leaf(&self, node: usize) -> Costs {
        let b = &self.bvh2.nodes[node];
        assert_eq!(
            b.prim_count, 1,
            "the collapse expects one primitive per binary leaf"
        );
        let leaf = Decision {
            kind: Kind::Leaf,
            left: 0,
            right: 0,
        };
        self.decisions[node].store(u64::from_ne_bytes([leaf.pack(); 8]), Relaxed);
        self.counts[node].store(1, Relaxed);
        Costs {
            cost: [b.aabb().half_area() * b.prim_count as f32 * PRIM_COST; 7],
            held: [0; 7],
            prims: 1,
        }
    }

    /// The costs of inner binary node `node` from its children's `cl` and
    /// `cr`, recorded.
    #[inline(always)]
    fn combine(&self, node: usize, cl: &Costs, cr: &Costs) -> Costs {
        let b = &self.bvh2.nodes[node];
        let half_area = b.aabb().half_area();
        let prims = cl.prims + cr.prims;
        let mut cost = [0.0; 7];
        let mut decisions = [Decision {
            kind: Kind::Leaf,
            left: 0,
            right: 0,
        }; 7];

        // One slot: a leaf, or a wide node whose (up to eight) children
        // the two halves share. (Should every split cost infinity, which
        // the scene limits rule out, the first is taken, where obvhs'
        // would index past its table.)
        let cost_leaf = if prims <= self.max_prims_per_leaf {
            prims as f32 * half_area * PRIM_COST
        } else {
            f32::INFINITY
        };
        let (mut cost_distribute, mut left, mut right) = (f32::INFINITY, 0, 6);
        for k in 0..7 {
            let c = cl.cost[k] + cr.cost[6 - k];
            if c < cost_distribute {
                (cost_distribute, left, right) = (c, k as u8, 6 - k as u8);
            }
        }
        let cost_internal = cost_distribute + half_area;
        let kind = if cost_leaf < cost_internal {
            cost[0] = cost_leaf;
            Kind::Leaf
        } else {
            cost[0] = cost_internal;
            Kind::Internal
        };
        decisions[0] = Decision { kind, left, right };

        // i + 1 slots: the best of i slots, or the two halves side by side.
        for i in 1..7 {
            let mut best = None;
            cost[i] = cost[i - 1];
            for k in 0..i {
                let c = cl.cost[k] + cr.cost[i - k - 1];
                if c < cost[i] {
                    cost[i] = c;
                    best = Some((k as u8, (i - k - 1) as u8));
                }
            }
            decisions[i] = match best {
                Some((left, right)) => Decision {
                    kind: Kind::Distribute,
                    left,
                    right,
                },
                None => decisions[i - 1],
            };
        }

        // The wide nodes below each choice's children, from what each
        // child holds with the slots the choice gives it (carried up with
        // the costs rather than read back from the decision table: a tenth
        // of the pass).
        let mut below = [0; 7];
        for (b, d) in below.iter_mut().zip(&decisions) {
            *b = cl.held[d.left as usize] + cr.held[d.right as usize];
        }
        let held = std::array::from_fn(|i| match (decisions[i].kind, kind) {
            (Kind::Distribute, _) => below[i],
            (_, Kind::Internal) => 1 + below[0],
            _ => 0,
        });
        let decisions = u64::from_ne_bytes(std::array::from_fn(|i| {
            decisions.get(i).map_or(0, |d| d.pack())
        }));
        self.decisions[node].store(decisions, Relaxed);
        self.counts[node].store(prims as u64 | (below[0] as u64) << 32, Relaxed);
        Costs { cost, held, prims }
    }

    /// The children, at most eight, of the wide node made of binary node
    /// `node`, in obvhs' order (its subtree's first children first), into
    /// `out`; returns how many. Each child's node is prefetched as it is
    /// found, for [`Self::ordered_children`]'s centroids (which waited on
    /// them one by one, a fifth of the layout pass).
    #[inline(always)]
    fn children(&self, node: usize, out: &mut [u32; 8]) -> usize {
        let b = &self.bvh2.nodes[node];
        if b.is_leaf() {
            out[0] = node as u32;
            return 1;
        }
        // Binary nodes and the slots they spend, still to expand, the next
        // on top: each stands for one child at least, so eight suffice.
        let mut todo = [(0u32, 0u8); 8];
        let d = self.decision(node, 0);
        todo[0] = (b.first_index + 1, d.right);
        todo[1] = (b.first_index, d.left);
        let (mut pending, mut count) = (2, 0);
        while pending > 0 {
            pending -= 1;
            let (child, slots) = todo[pending];
            let d = self.decision(child as usize, slots as usize);
            if d.kind == Kind::Distribute {
                let first = self.bvh2.nodes[child as usize].first_index;
                todo[pending] = (first + 1, d.right);
                todo[pending + 1] = (first, d.left);
                pending += 2;
            } else {
                prefetch(&self.bvh2.nodes[child as usize]);
                out[count] = child;
                count += 1;
            }
        }
        count
    }

    /// The children of wide node `node`, each in the slot its centroid's
    /// direction from the node's centre gives it: obvhs' `order_children`,
    /// a greedy assignment that takes the cheapest free (child, slot) pair
    /// on the dot products first, ties to the lower child, then the lower
    /// slot. Each pair's key sorts as that order does (the cost's bits
    /// made monotonic, `-0.0` as `+0.0` since the two compare equal, then
    /// the child and the slot), so a step is a minimum over the children's
    /// cheapest free slots, each kept up to date as slots fill.
    #[inline(always)]
    fn ordered_children(&self, node: usize) -> [u32; 8] {
        let mut children = [EMPTY; 8];
        let count = self.children(node, &mut children);
        let p = self.bvh2.nodes[node].aabb().center();
        let mut key = [[u64::MAX; 8]; 8];
        for c in 0..count {
            let v = self.bvh2.nodes[children[c] as usize].aabb().center() - p;
            for (s, k) in key[c].iter_mut().enumerate() {
                let d = Vec3A::new(
                    if s & 0b100 != 0 { -1.0 } else { 1.0 },
                    if s & 0b010 != 0 { -1.0 } else { 1.0 },
                    if s & 0b001 != 0 { -1.0 } else { 1.0 },
                );
                let bits = (d.dot(v) + 0.0).to_bits();
                let monotonic = if bits >> 31 != 0 {
                    !bits
                } else {
                    bits | 1 << 31
                };
                *k = (monotonic as u64) << 32 | (c << 3 | s) as u64;
            }
        }
        let cheapest = |row: &[u64; 8], filled: u8| {
            (0..8)
                .filter(|s| filled & 1 << s == 0)
                .map(|s| row[s])
                .min()
                .unwrap_or(u64::MAX)
        };
        let mut best = key.map(|row| cheapest(&row, 0));
        let mut filled = 0u8;
        let mut ordered = [EMPTY; 8];
        for _ in 0..count {
            let k = best.into_iter().min().expect("eight rows");
            let (c, s) = ((k >> 3 & 7) as usize, (k & 7) as usize);
            ordered[s] = children[c];
            filled |= 1 << s;
            best[c] = u64::MAX;
            for (row, b) in key.iter().zip(&mut best) {
                if *b != u64::MAX && (*b & 7) as usize == s {
                    *b = cheapest(row, filled);
                }
            }
        }
        ordered
    }

    #[inline(always)]
    fn is_internal(&self, child: u32) -> bool {
        match self.decision(child as usize, 0).kind {
            Kind::Internal => true,
            Kind::Leaf => false,
            Kind::Distribute => unreachable!("a wide node's child is a leaf or a node"),
        }
    }

    /// Appends the primitives of the binary subtree at `node` (at most
    /// three) to `out` from `*at`, left to right.
    #[inline(always)]
    fn leaf_primitives(&self, node: usize, out: &mut [u32], at: &mut usize) {
        // Subtrees still to visit, the next on top: one primitive each at
        // least, so three suffice.
        let mut todo = [node as u32; 3];
        let mut pending = 1;
        while pending > 0 {
            pending -= 1;
            let b = &self.bvh2.nodes[todo[pending] as usize];
            if b.is_leaf() {
                out[*at] = self.bvh2.primitive_indices[b.first_index as usize];
                *at += 1;
            } else {
                todo[pending] = b.first_index + 1;
                todo[pending + 1] = b.first_index;
                pending += 2;
            }
        }
    }

    /// Lays out the subtree of `job`'s node: forking over the top
    /// `layout_forks` levels, then from a work list (jobs write disjoint
    /// slices, so their order is free).
    fn layout(&self, job: Job<'_>, depth: u32) {
        if depth < self.layout_forks {
            let mut jobs = Vec::new();
            self.layout_node(job, &mut jobs);
            jobs.into_par_iter().for_each(|j| self.layout(j, depth + 1));
        } else {
            self.layout_serial(job);
        }
    }

    /// Lays out the subtree of `job`'s node on one thread.
    fn layout_serial(&self, job: Job<'_>) {
        self.in_build(
            #[inline(always)]
            || self.layout_serial_impl(job),
        )
    }

    #[inline(always)]
    fn layout_serial_impl(&self, job: Job<'_>) {
        let mut jobs = vec![job];
        while let Some(j) = jobs.pop() {
            self.layout_node(j, &mut jobs);
        }
    }

    /// Lays out `job`'s wide node, and adds a job for each of its inner
    /// children to `jobs`.
    #[inline(always)]
    fn layout_node<'o>(&self, job: Job<'o>, jobs: &mut Vec<Job<'o>>) {
        let Job {
            node,
            slot,
            below,
            below_base,
            prims,
            prim_base,
        } = job;
        let aabb = self.bvh2.nodes[node].aabb();
        let e = ((aabb.max - aabb.min).max(Vec3A::splat(1e-20)) * DENOM)
            .log2()
            .ceil()
            .exp2();
        let rcp_e = 1.0 / e;
        let mut out = CwBvhNode {
            p: aabb.min.into(),
            e: [e.x, e.y, e.z].map(|c| (c.to_bits() >> 23) as u8),
            imask: 0,
            child_base_idx: below_base,
            primitive_base_idx: prim_base,
            ..CwBvhNode::default()
        };
        let children = self.ordered_children(node);
        let mut inner = [EMPTY; 8];
        let mut inner_count = 0;
        let mut leaf_prims = 0;
        for (i, &child) in children.iter().enumerate() {
            if child == EMPTY {
                continue;
            }
            let child_aabb = self.bvh2.nodes[child as usize].aabb();
            let lo = ((child_aabb.min - aabb.min) * rcp_e)
                .floor()
                .clamp(Vec3A::ZERO, Vec3A::splat(255.0));
            let hi = ((child_aabb.max - aabb.min) * rcp_e)
                .ceil()
                .clamp(Vec3A::ZERO, Vec3A::splat(255.0));
            (out.child_min_x[i], out.child_min_y[i], out.child_min_z[i]) =
                (lo.x as u8, lo.y as u8, lo.z as u8);
            (out.child_max_x[i], out.child_max_y[i], out.child_max_z[i]) =
                (hi.x as u8, hi.y as u8, hi.z as u8);
            if self.is_internal(child) {
                out.imask |= 1 << i;
                out.child_meta[i] = (24 + i as u8) | 0b0010_0000;
                inner[inner_count] = child;
                inner_count += 1;
                // What its layout will read first (a tenth of the pass).
                let g = self.bvh2.nodes[child as usize].first_index as usize;
                prefetch(&self.bvh2.nodes[g]);
                prefetch(&self.bvh2.nodes[g + 1]);
                prefetch(&self.decisions[g]);
                prefetch(&self.decisions[g + 1]);
            } else {
                let first = leaf_prims;
                self.leaf_primitives(child as usize, prims, &mut leaf_prims);
                // The three high bits count the leaf's primitives in unary.
                out.child_meta[i] = first as u8
                    | match leaf_prims - first {
                        1 => 0b0010_0000,
                        2 => 0b0110_0000,
                        3 => 0b1110_0000,
                        n => unreachable!("a leaf of {n} primitives"),
                    };
            }
        }
        *slot = out;

        // Split the output into the children's nodes and, per child, its
        // subtree's nodes and primitives.
        let (slots, mut rest) = below.split_at_mut(inner_count);
        let mut prim_rest = &mut prims[leaf_prims..];
        let mut rest_base = below_base + inner_count as u32;
        let mut prim_at = prim_base + leaf_prims as u32;
        let first_job = jobs.len();
        for (&child, slot) in inner[..inner_count].iter().zip(slots) {
            let c = child as usize;
            let (sub, tail) = rest.split_at_mut(self.below(c));
            let (sub_prims, prim_tail) = prim_rest.split_at_mut(self.prims(c));
            (rest, prim_rest) = (tail, prim_tail);
            let job = Job {
                node: c,
                slot,
                below_base: rest_base,
                prim_base: prim_at,
                below: sub,
                prims: sub_prims,
            };
            rest_base += job.below.len() as u32;
            prim_at += job.prims.len() as u32;
            jobs.push(job);
        }
        // The work list pops the first child next, as a recursion would.
        jobs[first_job..].reverse();
    }
}

/// One wide node for the layout to write: binary node `node` as the wide
/// node in `slot`, its descendants in `below` (index `below_base` on) and
/// its primitives in `prims` (index `prim_base` on).
struct Job<'o> {
    node: usize,
    slot: &'o mut CwBvhNode,
    below: &'o mut [CwBvhNode],
    below_base: u32,
    prims: &'o mut [u32],
    prim_base: u32,
}
