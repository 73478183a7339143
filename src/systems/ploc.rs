//! The binary BVH: PLOC, parallel locally ordered clustering (Meister
//! and Bittner 2018), over the primitives' boxes.
//!
//! It is obvhs' `PlocBuilder` algorithm, made node for node: the same
//! Morton codes, search, costs, tie-breaks and node layout, so the tree is
//! the one obvhs makes from the primitives in Morton order. One thing is
//! defined where obvhs leaves it to its sort: primitives with equal codes
//! (the two triangles of a quad share a box, so real meshes have them)
//! keep their input order, where obvhs' unstable sort leaves them in an
//! order of its own. `tests/ploc.rs` holds the tree to obvhs' on every
//! preset's parameters. What differs is how the work is laid out:
//!
//! - **Morton codes by radix.** The 63-bit codes are sorted a byte at a
//!   time, most significant first, the buckets on the workers.
//! - **Nodes by coordinate.** The nodes of a pass are kept as six arrays
//!   of box coordinates and one of node references, not as 48-byte nodes.
//! - **Costs by offset.** A pass's search computes, for each offset `k` up
//!   to the search distance, the merge cost of every node of a block with
//!   the node `k` ahead, as one vectorised loop; then each node takes the
//!   cheapest of its costs with the nodes behind and ahead, eight nodes at
//!   a time. obvhs walks node by node, one box union at a time.
//! - **Merges in parallel.** Each pass's merges are counted per chunk
//!   first, so that the chunks write their nodes side by side.

use std::mem;

use glam::Vec3A;
use obvhs::Boundable;
use obvhs::aabb::Aabb;
use obvhs::bvh2::node::Bvh2Node;
use obvhs::bvh2::{Bvh2, DEFAULT_MAX_STACK_DEPTH};
use obvhs::ploc::morton::{morton_encode_u64_unorm, morton_encode_u128_unorm};
use obvhs::ploc::{PlocSearchDistance, SortPrecision};
use rayon::prelude::*;

use crate::geom::prefetch;
use crate::geom::simd::Level;

/// Nodes per block of the search: a block's cost rows (search distance
/// times this, plus the distance, floats) stay in the L1 and L2 caches.
const BLOCK: usize = 256;
/// Nodes per parallel task, about, in blocks.
const TASK_BLOCKS: usize = 32;
/// Below this many nodes a pass runs on the calling thread.
const PARALLEL_NODES: usize = 16 << 10;

/// The binary BVH of `primitives` by PLOC, as obvhs'
/// `PlocBuilder::build` makes it from primitives in Morton order (see the
/// module's notes on equal codes): `indices` name the input primitive each
/// of `primitives` stands for, `distance` and `precision` are the search
/// distance and the Morton code width, and the first
/// `search_depth_threshold` passes pair each node with one neighbour only.
///
/// Runs the build for the level the CPU allows ([`Level::active`]).
pub fn build<T: Boundable>(
    primitives: &[T],
    indices: Vec<u32>,
    distance: PlocSearchDistance,
    precision: SortPrecision,
    search_depth_threshold: usize,
) -> Bvh2 {
    build_unless_crowded(
        primitives,
        indices,
        distance,
        precision,
        search_depth_threshold,
        None,
    )
    .expect("no limit on shared codes")
}

/// [`build`], unless more than `max` (where given) primitives share a
/// Morton code (as repeats of one box do), which it reports with `None`
/// once the codes are sorted, before building anything.
pub fn build_unless_crowded<T: Boundable>(
    primitives: &[T],
    indices: Vec<u32>,
    distance: PlocSearchDistance,
    precision: SortPrecision,
    search_depth_threshold: usize,
    max: Option<usize>,
) -> Option<Bvh2> {
    let args = (primitives, indices, precision, search_depth_threshold);
    build_in(args, distance, max, Level::active())
}

/// [`build`] in the build for `level`, or the highest level below it that
/// the CPU runs, whatever `WAVETRACE_SIMD` says (public, so tests can hold
/// the builds to the same tree).
pub fn build_at<T: Boundable>(
    level: Level,
    primitives: &[T],
    indices: Vec<u32>,
    distance: PlocSearchDistance,
    precision: SortPrecision,
    search_depth_threshold: usize,
) -> Bvh2 {
    let args = (primitives, indices, precision, search_depth_threshold);
    build_in(args, distance, None, level).expect("no limit on shared codes")
}

fn build_in<T: Boundable>(
    args: Args<T>,
    distance: PlocSearchDistance,
    max: Option<usize>,
    level: Level,
) -> Option<Bvh2> {
    let args = (args.0, args.1, args.2, args.3, max, level);
    match distance {
        PlocSearchDistance::Minimum => ploc::<1, T>(args),
        PlocSearchDistance::VeryLow => ploc::<2, T>(args),
        PlocSearchDistance::Low => ploc::<6, T>(args),
        PlocSearchDistance::Medium => ploc::<14, T>(args),
        PlocSearchDistance::High => ploc::<24, T>(args),
        PlocSearchDistance::VeryHigh => ploc::<32, T>(args),
    }
}

/// The primitives, their indices, the code width and the depth of the
/// one-neighbour passes.
type Args<'a, T> = (&'a [T], Vec<u32>, SortPrecision, usize);

/// Runs `f` in the build for `level`, at most AVX2 (the AVX-512 build was
/// no faster: see [`Level::Avx512`]), through
/// [`with_isa!`](crate::with_isa!); the arithmetic is the same in every build, since nothing is fused. Only
/// what is inlined into the build's function is built for its level: `f`
/// is an `#[inline(always)]` closure calling `#[inline(always)]`
/// functions (a closure with the work in its body was compiled on its
/// own, for the baseline, and its selection loop stayed scalar).
#[inline(always)]
fn in_simd<R>(level: Level, f: impl FnOnce() -> R) -> R {
    crate::with_isa!(level, at_most_avx2, |_isa| f())
}

/// A pass's nodes, by coordinate: box minima and maxima per axis, and
/// each node's reference (`prim_count << 32 | first_index`, as a
/// [`Bvh2Node`] has them).
#[derive(Default)]
struct Nodes {
    lo: [Vec<f32>; 3],
    hi: [Vec<f32>; 3],
    refs: Vec<u64>,
}

/// A window of [`Nodes`] to write.
struct NodesMut<'a> {
    lo: [&'a mut [f32]; 3],
    hi: [&'a mut [f32]; 3],
    refs: &'a mut [u64],
}

impl Nodes {
    fn zeroed(n: usize) -> Self {
        let v = || vec![0.0f32; n];
        Nodes {
            lo: [v(), v(), v()],
            hi: [v(), v(), v()],
            refs: vec![0; n],
        }
    }

    #[inline(always)]
    fn node(&self, i: usize) -> Bvh2Node {
        let r = self.refs[i];
        Bvh2Node::new(self.aabb(i), (r >> 32) as u32, r as u32)
    }

    #[inline(always)]
    fn aabb(&self, i: usize) -> Aabb {
        let [lx, ly, lz] = &self.lo;
        let [hx, hy, hz] = &self.hi;
        Aabb {
            min: Vec3A::new(lx[i], ly[i], lz[i]),
            max: Vec3A::new(hx[i], hy[i], hz[i]),
        }
    }

    /// The windows of `self` of the given lengths, in order from the
    /// start.
    fn split(&mut self, lens: &[usize]) -> Vec<NodesMut<'_>> {
        let [lx, ly, lz] = &mut self.lo;
        let [hx, hy, hz] = &mut self.hi;
        let mut lo = [split(lx, lens), split(ly, lens), split(lz, lens)].map(Vec::into_iter);
        let mut hi = [split(hx, lens), split(hy, lens), split(hz, lens)].map(Vec::into_iter);
        split(&mut self.refs, lens)
            .into_iter()
            .map(|refs| NodesMut {
                lo: lo.each_mut().map(|l| l.next().unwrap()),
                hi: hi.each_mut().map(|h| h.next().unwrap()),
                refs,
            })
            .collect()
    }
}

impl NodesMut<'_> {
    #[inline(always)]
    fn set(&mut self, i: usize, b: &Aabb, refs: u64) {
        for a in 0..3 {
            self.lo[a][i] = b.min[a];
            self.hi[a][i] = b.max[a];
        }
        self.refs[i] = refs;
    }
}

/// Consecutive windows of `v` of the given lengths, from its start.
fn split<'a, T>(mut v: &'a mut [T], lens: &[usize]) -> Vec<&'a mut [T]> {
    lens.iter()
        .map(|&n| {
            let (head, tail) = mem::take(&mut v).split_at_mut(n);
            v = tail;
            head
        })
        .collect()
}

/// A node reference: a leaf of one primitive or an inner node.
#[inline(always)]
fn reference(prim_count: u32, first_index: u32) -> u64 {
    (prim_count as u64) << 32 | first_index as u64
}

/// `Aabb::union`'s lane operations (SSE `minps` and `maxps`: the second
/// operand where the two compare equal or either is NaN).
#[inline(always)]
fn min(a: f32, b: f32) -> f32 {
    if a < b { a } else { b }
}

#[inline(always)]
fn max(a: f32, b: f32) -> f32 {
    if a > b { a } else { b }
}

/// `a.union(b).half_area()`, in `Aabb::half_area`'s order of operations.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn union_half_area(
    alx: f32,
    aly: f32,
    alz: f32,
    ahx: f32,
    ahy: f32,
    ahz: f32,
    blx: f32,
    bly: f32,
    blz: f32,
    bhx: f32,
    bhy: f32,
    bhz: f32,
) -> f32 {
    let dx = max(ahx, bhx) - min(alx, blx);
    let dy = max(ahy, bhy) - min(aly, bly);
    let dz = max(ahz, bhz) - min(alz, blz);
    (dx + dy) * dz + dx * dy
}

/// `costs[t]` = the merge cost of nodes `j + t` and `j + t + k`, for
/// `t < costs.len()`; every node named must exist.
#[inline(always)]
fn cost_row(n: &Nodes, j: usize, k: usize, costs: &mut [f32]) {
    let len = costs.len();
    if len == 0 {
        return;
    }
    let [lx, ly, lz] = &n.lo;
    let [hx, hy, hz] = &n.hi;
    let (alx, aly, alz) = (&lx[j..j + len], &ly[j..j + len], &lz[j..j + len]);
    let (ahx, ahy, ahz) = (&hx[j..j + len], &hy[j..j + len], &hz[j..j + len]);
    let b = j + k..j + k + len;
    let (blx, bly, blz) = (&lx[b.clone()], &ly[b.clone()], &lz[b.clone()]);
    let (bhx, bhy, bhz) = (&hx[b.clone()], &hy[b.clone()], &hz[b]);
    for t in 0..len {
        costs[t] = union_half_area(
            alx[t], aly[t], alz[t], ahx[t], ahy[t], ahz[t], blx[t], bly[t], blz[t], bhx[t], bhy[t],
            bhz[t],
        );
    }
}

/// The PLOC build proper (see [`build`] and [`build_unless_crowded`]),
/// with search distance `S`.
fn ploc<const S: usize, T: Boundable>(
    (primitives, indices, precision, search_depth_threshold, max, level): (
        &[T],
        Vec<u32>,
        SortPrecision,
        usize,
        Option<usize>,
        Level,
    ),
) -> Option<Bvh2> {
    assert!(S < i8::MAX as usize);
    let n = primitives.len();
    if n == 0 {
        let mut bvh = Bvh2::zeroed(0);
        bvh.primitive_indices = indices;
        return Some(bvh);
    }
    let order = morton_order(primitives, precision, max)?;
    let mut bvh = Bvh2::zeroed(n);
    bvh.primitive_indices = indices;
    let mut cur = Nodes::zeroed(n);
    let mut next = Nodes::zeroed(n);
    {
        let lens = chunk_lens(n, BLOCK * TASK_BLOCKS);
        let prim_indices = &bvh.primitive_indices;
        let fill = |(c, mut w): (usize, NodesMut)| {
            let start = c * BLOCK * TASK_BLOCKS;
            let order = &order[start..start + w.refs.len()];
            for t in 0..order.len() {
                // The primitives are read in Morton order, from all over.
                if let Some(&ahead) = order.get(t + 16) {
                    prefetch(&primitives[ahead as usize]);
                }
                let p = order[t] as usize;
                w.set(t, &primitives[p].aabb(), reference(1, prim_indices[p]));
            }
        };
        let windows = cur.split(&lens);
        if n < PARALLEL_NODES {
            windows.into_iter().enumerate().for_each(fill);
        } else {
            windows.into_par_iter().enumerate().for_each(fill);
        }
    }
    drop(order);

    let mut merge = vec![0i8; n];
    let mut count = n;
    let mut insert = bvh.nodes.len();
    let mut depth = 0;
    while count > 1 {
        let merge = &mut merge[..count];
        if S == 1 || depth < search_depth_threshold {
            pair_with_next(&cur, merge, level);
        } else {
            search::<S>(&cur, merge, level);
        }
        let written = merge_pass(&cur, merge, &mut next, &mut bvh.nodes[..insert]);
        insert -= 2 * (count - written);
        count = written;
        mem::swap(&mut cur, &mut next);
        depth += 1;
    }
    debug_assert_eq!(insert, 1);
    bvh.nodes[0] = cur.node(0);
    bvh.max_depth = DEFAULT_MAX_STACK_DEPTH.max(depth + 1);
    bvh.children_are_ordered_after_parents = true;
    Some(bvh)
}

/// Lengths of the chunks of `n` items, `chunk` to a chunk but the last.
fn chunk_lens(n: usize, chunk: usize) -> Vec<usize> {
    (0..n.div_ceil(chunk))
        .map(|c| chunk.min(n - c * chunk))
        .collect()
}

/// Runs `f` over `items`, on the workers where there are enough nodes.
fn for_each<I: Send>(nodes: usize, items: Vec<I>, f: impl Fn(I) + Sync + Send) {
    if nodes < PARALLEL_NODES {
        items.into_iter().for_each(f);
    } else {
        items.into_par_iter().for_each(f);
    }
}

/// The pairing of obvhs' first passes: node `i` pairs with node `i - 1`
/// where merging with it costs less than with node `i + 1`, and otherwise
/// with node `i + 1`; the last node pairs with the one before.
fn pair_with_next(cur: &Nodes, merge: &mut [i8], level: Level) {
    let count = merge.len();
    let task = BLOCK * TASK_BLOCKS;
    let chunks: Vec<_> = merge.chunks_mut(task).enumerate().collect();
    for_each(count, chunks, |(c, out)| {
        in_simd(
            level,
            #[inline(always)]
            || pair_chunk(cur, count, c * task, out),
        )
    });
}

/// [`pair_with_next`] for the nodes from `a` on that `out` covers, of
/// `count`.
#[inline(always)]
fn pair_chunk(cur: &Nodes, count: usize, a: usize, out: &mut [i8]) {
    let mut costs = [0.0f32; BLOCK + 1];
    for (b, out) in out.chunks_mut(BLOCK).enumerate() {
        let a = a + b * BLOCK;
        // costs[t] is the cost of nodes a + t - 1 and a + t.
        let len = out.len().min(count - 1 - a);
        costs[0] = f32::INFINITY;
        let (j, first) = if a == 0 { (0, 1) } else { (a - 1, 0) };
        cost_row(cur, j, 1, &mut costs[first..len + 1]);
        for t in 0..len {
            out[t] = if costs[t] < costs[t + 1] { -1 } else { 1 };
        }
        if len < out.len() {
            out[len] = -1;
        }
    }
}

/// The search of obvhs' later passes: `merge[i]` is the offset from node
/// `i` to the node within `S` of it that it costs least to merge with,
/// the furthest ahead of those that cost the same (obvhs scans them in
/// order, keeping the last at most the cheapest yet); 0 where no cost
/// compares (NaN boxes).
fn search<const S: usize>(cur: &Nodes, merge: &mut [i8], level: Level) {
    let count = merge.len();
    let task = BLOCK * TASK_BLOCKS;
    let chunks: Vec<_> = merge.chunks_mut(task).enumerate().collect();
    for_each(count, chunks, |(c, out)| {
        in_simd(
            level,
            #[inline(always)]
            || search_chunk::<S>(cur, count, c * task, out),
        )
    });
}

/// [`search`] for the nodes from `a` on that `out` covers, of `count`.
#[inline(always)]
fn search_chunk<const S: usize>(cur: &Nodes, count: usize, a: usize, out: &mut [i8]) {
    // rows[k - 1][r]: the cost of nodes a - S + r and a - S + r + k, NaN
    // where either does not exist (NaN is never the cheapest).
    let width = BLOCK + S;
    let mut rows = vec![f32::NAN; S * width];
    for (b, out) in out.chunks_mut(BLOCK).enumerate() {
        let a = a + b * BLOCK;
        let len = out.len();
        for k in 1..=S {
            let row = &mut rows[(k - 1) * width..][..len + S];
            // Node a - S + r exists from r = S - a on; node a - S + r + k
            // exists below r = count - k + S - a.
            let r0 = S.saturating_sub(a);
            let r1 = (count + S).saturating_sub(a + k).clamp(r0, len + S);
            row[..r0].fill(f32::NAN);
            row[r1..].fill(f32::NAN);
            cost_row(cur, a + r0 - S, k, &mut row[r0..r1]);
        }
        for t0 in (0..len).step_by(8) {
            let mut best = [f32::INFINITY; 8];
            let mut offset = [0i32; 8];
            // The nodes behind, furthest first (node i - k is at
            // r = i - a + S - k of row k), then the nodes ahead, nearest
            // first (node i + k is at r = i - a + S of row k).
            let behind = (1..=S).rev().map(|k| (t0 + S - k, -(k as i32), k));
            let ahead = (1..=S).map(|k| (t0 + S, k as i32, k));
            for (r, o, k) in behind.chain(ahead) {
                let row: &[f32; 8] = rows[(k - 1) * width + r..][..8].try_into().unwrap();
                for l in 0..8 {
                    let better = row[l] <= best[l];
                    best[l] = if better { row[l] } else { best[l] };
                    offset[l] = if better { o } else { offset[l] };
                }
            }
            for (o, &off) in out[t0..].iter_mut().zip(&offset) {
                *o = off as i8;
            }
        }
    }
}

/// One pass's merges, as obvhs makes them: a node and the node it names
/// merge where that node names it back, into a parent whose children are
/// written below the end of `nodes`, the pair's later node first; the
/// parents and the nodes left unpaired go to `next` in order. Returns how
/// many nodes `next` holds.
fn merge_pass(cur: &Nodes, merge: &[i8], next: &mut Nodes, nodes: &mut [Bvh2Node]) -> usize {
    let count = merge.len();
    let partner = |i: usize| (i as isize + merge[i] as isize) as usize;
    let task = BLOCK * TASK_BLOCKS;
    let lens = chunk_lens(count, task);
    // Per chunk: the nodes it passes on, and its merges.
    let counts: Vec<(usize, usize)> = {
        let count_chunk = |c: usize| {
            let (mut kept, mut merges) = (0, 0);
            for i in c * task..c * task + lens[c] {
                let p = partner(i);
                if partner(p) != i {
                    kept += 1;
                } else if p < i {
                    merges += 1;
                }
            }
            (kept + merges, merges)
        };
        if count < PARALLEL_NODES {
            (0..lens.len()).map(count_chunk).collect()
        } else {
            (0..lens.len()).into_par_iter().map(count_chunk).collect()
        }
    };
    let written: usize = counts.iter().map(|c| c.0).sum();
    let merges: usize = counts.iter().map(|c| c.1).sum();
    // The chunks' windows of `nodes`: the first chunk's merges the
    // highest.
    let end = nodes.len();
    let low = end - 2 * merges;
    let mut child_lens: Vec<usize> = counts.iter().rev().map(|c| 2 * c.1).collect();
    let mut child_windows = split(&mut nodes[low..], &child_lens);
    child_windows.reverse();
    child_lens.reverse();
    let mut base = end;
    let child_starts: Vec<usize> = child_lens
        .iter()
        .map(|&l| {
            base -= l;
            base
        })
        .collect();
    let next_lens: Vec<usize> = counts.iter().map(|c| c.0).collect();
    let jobs: Vec<_> = next
        .split(&next_lens)
        .into_iter()
        .zip(child_windows)
        .zip(child_starts)
        .enumerate()
        .collect();
    for_each(count, jobs, |(c, ((mut out, children), start))| {
        let mut o = 0;
        let mut w = children.len();
        for i in c * task..c * task + lens[c] {
            let p = partner(i);
            if partner(p) != i {
                out.set(o, &cur.aabb(i), cur.refs[i]);
                o += 1;
            } else if p < i {
                w -= 2;
                let (left, right) = (cur.node(i), cur.node(p));
                children[w] = left;
                children[w + 1] = right;
                let parent = left.aabb().union(right.aabb());
                out.set(o, &parent, reference(0, (start + w) as u32));
                o += 1;
            }
        }
        debug_assert_eq!((o, w), (out.refs.len(), 0));
    });
    written
}

/// The primitives in Morton order of their box centres, within the
/// bounds of all the boxes, as obvhs orders them (equal codes in input
/// order); `None` where more than `max` share a code.
fn morton_order<T: Boundable>(
    primitives: &[T],
    precision: SortPrecision,
    max: Option<usize>,
) -> Option<Vec<u32>> {
    let bounds = primitives
        .par_iter()
        .with_min_len(4096)
        .fold(Aabb::empty, |mut b, p| {
            let a = p.aabb();
            b.extend(a.min);
            b.extend(a.max);
            b
        })
        .reduce(Aabb::empty, |a, b| a.union(&b));
    // Finite boxes (the scene's limits) have finite merge costs, so every
    // node finds a partner to compare.
    assert!(
        bounds.min.is_finite() && bounds.max.is_finite(),
        "PLOC over boxes that are not finite"
    );
    let scale = 1.0 / bounds.diagonal().as_dvec3();
    let offset = -bounds.min.as_dvec3() * scale;
    let centre = |p: &T| p.aabb().center().as_dvec3() * scale + offset;
    match precision {
        SortPrecision::U64 => {
            let keys: Vec<(u64, u32)> = primitives
                .par_iter()
                .with_min_len(4096)
                .enumerate()
                .map(|(i, p)| (morton_encode_u64_unorm(centre(p)), i as u32))
                .collect();
            indices(radix_sort(keys), max)
        }
        SortPrecision::U128 => {
            // The same order by a comparison sort: by code, then index.
            let mut keys: Vec<(u128, u32)> = primitives
                .par_iter()
                .with_min_len(4096)
                .enumerate()
                .map(|(i, p)| (morton_encode_u128_unorm(centre(p)), i as u32))
                .collect();
            keys.par_sort_unstable();
            indices(keys, max)
        }
    }
}

/// The indices of `sorted` (codes in order, each with its primitive's
/// index), or `None` where more than `max` share a code: in order, a run of
/// more than `max` holds two keys `max` apart with one code.
fn indices<C: PartialEq + Send + Sync>(
    sorted: Vec<(C, u32)>,
    max: Option<usize>,
) -> Option<Vec<u32>> {
    if let Some(max) = max
        && sorted.par_windows(max + 1).any(|w| w[0].0 == w[max].0)
    {
        return None;
    }
    Some(
        sorted
            .into_par_iter()
            .with_min_len(4096)
            .map(|k| k.1)
            .collect(),
    )
}

/// A Morton code and the index of its primitive.
type Key = (u64, u32);

/// `keys` (63-bit codes, each with its primitive's index) in order of
/// code, equal codes in the order of `keys`.
fn radix_sort(mut keys: Vec<Key>) -> Vec<Key> {
    let mut tmp = vec![(0u64, 0u32); keys.len()];
    msd(&mut keys, &mut tmp, 56, false, true);
    keys
}

/// Buckets at most this long are sorted by insertion.
const INSERTION: usize = 48;

/// An MSD radix sort, a byte at a time from bit `shift` down, of `src`
/// (whose codes agree above bit `shift + 8`), into `dst` where `into_dst`
/// is set and otherwise back into `src`, the other serving as scratch.
/// Each pass is stable, so equal codes keep their order. The top pass's
/// buckets are sorted on the workers where `parallel` is set.
fn msd(src: &mut [Key], dst: &mut [Key], shift: i32, into_dst: bool, parallel: bool) {
    if src.len() <= INSERTION || shift < 0 {
        // Below the last byte the codes are equal, and in order already.
        insertion_sort(src);
        if into_dst {
            dst.copy_from_slice(src);
        }
        return;
    }
    let digit = |k: &Key| (k.0 >> shift) as u8 as usize;
    let mut starts = [0usize; 257];
    for k in src.iter() {
        starts[digit(k) + 1] += 1;
    }
    if starts.contains(&src.len()) {
        // One bucket: the next byte.
        return msd(src, dst, shift - 8, into_dst, parallel);
    }
    for b in 1..257 {
        starts[b] += starts[b - 1];
    }
    let mut at = starts;
    for &k in src.iter() {
        let b = &mut at[digit(&k)];
        dst[*b] = k;
        *b += 1;
    }
    // The buckets now lie in `dst`: sorting them from there into `src`
    // leaves the result in `src`, and the other way round.
    let sort = |(d, s): (&mut [Key], &mut [Key])| msd(d, s, shift - 8, !into_dst, false);
    let (mut d, mut s) = (dst, src);
    let mut jobs = Vec::new();
    for b in 0..256 {
        let len = starts[b + 1] - starts[b];
        if len == 0 {
            continue;
        }
        let (dh, dt) = mem::take(&mut d).split_at_mut(len);
        let (sh, st) = mem::take(&mut s).split_at_mut(len);
        (d, s) = (dt, st);
        if parallel {
            jobs.push((dh, sh));
        } else {
            sort((dh, sh));
        }
    }
    jobs.into_par_iter().for_each(sort);
}

fn insertion_sort(v: &mut [Key]) {
    for i in 1..v.len() {
        let k = v[i];
        let mut j = i;
        while j > 0 && v[j - 1] > k {
            v[j] = v[j - 1];
            j -= 1;
        }
        v[j] = k;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Random 63-bit codes, and codes of few values (long runs of equal
    /// codes, which keep their order): the order of a stable sort.
    #[test]
    fn radix_sort_sorts() {
        let mut x = 0x9e3779b97f4a7c15u64;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x >> 1
        };
        for (n, mask) in [(5000, u64::MAX), (20_000, 0x7000_0000_0000_0f03), (300, 3)] {
            let codes: Vec<u64> = (0..n).map(|_| next() & mask).collect();
            let keys = codes
                .iter()
                .enumerate()
                .map(|(i, &c)| (c, i as u32))
                .collect();
            let mut want: Vec<u32> = (0..n as u32).collect();
            want.sort_by_key(|&i| codes[i as usize]);
            let got: Vec<u32> = radix_sort(keys).iter().map(|k| k.1).collect();
            assert_eq!(got, want, "{n} codes under {mask:x}");
        }
    }
}
