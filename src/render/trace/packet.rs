//! Eight rays at a time: packet traversal of the same BVHs ([`Bvh8`]) that
//! the single-ray kernels walk, for every wave.
//!
//! A packet is eight consecutive rays of a wave in structure-of-arrays
//! lanes with an active mask (Wald, Slusallek, Benthin and Wagner 2001;
//! Embree's packet kernels). Each node is fetched once per packet instead
//! of once per ray, and each child box is tested against all eight lanes at
//! once (the lane loop compiles to one AVX2 or AVX-512 instruction per
//! step under the runtime dispatch, to two SSE ones in the baseline
//! build); when the lanes share a direction octant, each axis's entry plane is the same for all of
//! them, and a node with four or more children is first tested against
//! the lanes as one interval of origins and inverse directions (Boulos et
//! al. 2007), eight children at once, so that only the children it may
//! enter are tested lane by lane. A child is visited with the lanes that
//! hit it: for closest hits nearest first by the leading lane's entry
//! distance, and a stacked node is re-culled against each lane's current
//! best on the way out; for any hits in the node's child order, as
//! Embree's any-hit traversal takes them (see `any_hit`), and a lane
//! leaves the packet when its query is answered. Triangles, spheres,
//! quads and planes are tested eight lanes at a time with the one-ray
//! tests' arithmetic per lane ([`intersect::triangle8`],
//! [`intersect::sphere8`], [`intersect::quad8`], [`intersect::plane8`]),
//! and a packet enters an instance placed by a translation eight lanes at
//! once ([`RayTransform::ray8`]), so a lane's hits are the single-ray
//! kernel's hits, bit for bit. A tree of one node (a TLAS over a few
//! instances, a small mesh) is not walked: its leaf children are tested
//! against the lanes and visited in order.
//!
//! [`RayTransform::ray8`]: crate::geom::offset::RayTransform::ray8
//!
//! Rays that part ways leave the packet: a node that at most
//! `LANE_WALK_MAX` (one) lane reaches is walked by that lane alone, with the
//! one-ray node test over eight children at once (Benthin, Wald, Woop,
//! Ernst and Mark 2012). So coherent rays (camera rays of neighbouring
//! pixels, shadow rays toward one light) share the whole walk, and
//! incoherent ones share only the top of the tree. Where the meshes are
//! too large for the caches ([`RenderScene::lane_walks_together`]), the
//! lanes of a packet that does not share an octant walk their subtrees once
//! the packet is done, all together, one node of each in turn, so that
//! their cache misses overlap (`walk_lanes`); a lane's leaves are
//! prefetched and tested at its next turn, and closest-hit lanes walk a
//! BLAS that way from its root. Closest hits do not
//! depend on traversal order (see the parent module), so how the lanes
//! travel never changes a hit, only the time it takes.

use std::ops::Range;

use glam::Vec3A;

use super::node::{Bvh8, F8, Node8, RayInterval, WIDEN_FAR, children_hit_interval, max, min};
use super::{BoxRay, Hit, TriangleHit, better, counts, cull, hit_key, local_bound};
use crate::geom::intersect::{self, Rays8};
use crate::geom::offset::Rays8Moved;
use crate::geom::prefetch;
use crate::geom::simd::{Level, Simd};
use crate::render::rays::{RayBatch, get8};
use crate::render::scene::{Blas, Instance, InstanceShape, RenderScene};

/// Rays per packet.
pub const LANES: usize = 8;

/// The lanes in `mask`, lowest first.
#[inline(always)]
fn lanes(mask: u8) -> Bits {
    Bits(mask as u32)
}

/// The set bits of a mask, lowest first ([`lanes`]): a plain iterator
/// over a 32-bit word. Counted on the shared shadow rays, the walk takes
/// 2% fewer instructions with it than with `std::iter::from_fn` over the
/// byte.
struct Bits(u32);

impl Iterator for Bits {
    type Item = usize;

    #[inline(always)]
    fn next(&mut self) -> Option<usize> {
        if self.0 == 0 {
            return None;
        }
        // A lane below eight, as the compiler can then see: the lane
        // arrays' bounds checks go.
        let i = (self.0.trailing_zeros() & 7) as usize;
        self.0 &= self.0 - 1;
        Some(i)
    }
}

/// Eight rays prepared for box tests, as [`BoxRay`] prepares one.
#[derive(Clone, Copy, Default)]
struct Packet {
    /// Origins, directions and triangle-test shears.
    r: Rays8,
    inv: [F8; 3],
    /// Per lane, the far end of box culling.
    cull: F8,
    /// Whether every active lane's `inv` has one sign per axis, and which
    /// axes are negative: then each axis's entry plane is the same for all
    /// lanes (see [`Packet::orient`]).
    uniform: bool,
    negative: [bool; 3],
    /// Where `uniform`, the lanes `orient` saw as an interval, once a node
    /// has asked for it.
    interval: Option<RayInterval>,
    oriented: u8,
}

impl Packet {
    /// Makes this the packet of the `lanes` of `moved` (an instance's
    /// local rays), each prepared for box and triangle tests as [`BoxRay`]
    /// and [`Rays8::set8`] prepare one ray, with a zero `cull`, and every
    /// other lane zero; oriented. The lanes are prepared eight at a time,
    /// the others cleared by a bit mask, which is returned (all ones in the
    /// `lanes`, zero in the others). Built in place: returned by value, the
    /// packet was copied out by a call to `memcpy` at every mesh instance a
    /// packet entered.
    #[inline(always)]
    fn enter(&mut self, isa: impl Simd, moved: &Rays8Moved, lanes: u8) -> [u32; LANES] {
        const BIT: [u32; LANES] = [1, 2, 4, 8, 16, 32, 64, 128];
        let keep: [u32; LANES] = std::array::from_fn(|i| {
            if lanes as u32 & BIT[i] != 0 {
                u32::MAX
            } else {
                0
            }
        });
        self.r.set8(&moved.o, &moved.d, &keep);
        for (inv, d) in self.inv.iter_mut().zip(&moved.d) {
            // `BoxRay::new`: a zero component made +0.0, then inverted.
            *inv = masked(d.map(|x| 1.0 / (x + 0.0)), &keep);
        }
        self.cull = [0.0; LANES];
        self.orient(isa, lanes);
        keep
    }

    /// Records whether the `active` lanes share a direction octant (as
    /// the box test sees it: by the sign of `inv`, where `-0.0` counts as
    /// positive).
    #[inline(always)]
    fn orient(&mut self, isa: impl Simd, active: u8) {
        let lead = active.trailing_zeros() as usize % LANES;
        self.uniform = true;
        for a in 0..3 {
            let neg = self.inv[a].map(|x| -x);
            // The lanes with inv < 0 (inv is never zero or NaN: a zero
            // direction component is made +0.0, its inverse +inf).
            let m = !isa.le_mask(&neg, &[0.0; LANES]);
            self.negative[a] = self.inv[a][lead] < 0.0;
            let want = if self.negative[a] { active } else { 0 };
            self.uniform &= m & active == want;
        }
        self.interval = None;
        self.oriented = active;
    }

    /// The lanes `orient` saw as an interval (they share an octant).
    #[inline(always)]
    fn interval(&mut self, isa: impl Simd) -> &RayInterval {
        // Not `get_or_insert_with`: its closure was left out of line, and
        // so built for the baseline CPU.
        match &mut self.interval {
            Some(interval) => interval,
            empty => empty.insert(RayInterval::new(
                isa,
                &self.r.o,
                &self.inv,
                self.oriented,
                self.negative,
            )),
        }
    }

    #[inline(always)]
    fn origin(&self, i: usize) -> Vec3A {
        self.r.origin(i)
    }

    #[inline(always)]
    fn dir(&self, i: usize) -> Vec3A {
        self.r.dir(i)
    }
}

/// A node waiting on the stack, with the lanes that hit its box and where
/// each entered it.
#[derive(Clone, Copy)]
struct Entry {
    node: u32,
    lanes: u8,
    t_near: F8,
}

/// One walk's stacks: the packet's, that of a lane walked on alone (where
/// the lane enters a node, the node), and one per lane for the subtrees
/// handed over to walk once the packet is done.
#[derive(Default)]
struct Stack {
    packet: Vec<Entry>,
    lane: Vec<(f32, u32)>,
    lanes: [Vec<(f32, u32)>; LANES],
}

/// Traversal stacks, reused packet after packet (one for the TLAS, one for
/// the BLAS below it): the kernels allocate nothing once they have grown.
#[derive(Default)]
pub struct PacketStacks {
    tlas: Stack,
    blas: Stack,
}

/// A node reached by at most this many lanes is walked by each of them
/// alone, with the one-ray node test (eight children at once), instead of
/// the packet's (eight lanes at once, child by child): the switch of
/// Benthin, Wald, Woop, Ernst and Mark 2012, "Combining single and packet
/// ray tracing for arbitrary ray distributions". One rather than two: the
/// shared primary rays took 1.7% fewer instructions (0.977 -> 0.961 G) and
/// 1.03x less time, shadow and incoherent rays the same time. Embree's
/// hybrid kernels, for packets of eight rays over eight-wide nodes, switch
/// at seven lanes or fewer (its `switchThreshold`); here three and seven
/// made the shared primary and shadow rays 1.1x and 1.4x slower.
const LANE_WALK_MAX: u32 = 1;

/// A node with at least this many children is first tested against the
/// packet as one interval (where the lanes share an octant): that test
/// costs about two children's lane-by-lane tests, and pays where it can
/// cull several children. Two rather than four cut the shared shadow
/// rays' walk by 2% (1111.5 -> 1087.5 M instructions) but cost the
/// renders 7% and 4% (the classic scene 533.0 -> 570.8 M, glass_floor
/// 645.5 -> 669.7 M), where a TLAS node over two or three instances
/// rarely culls any.
const INTERVAL_MIN_CHILDREN: u32 = 4;

/// The lanes whose ray hits child `c` of `boxes`, and where each enters it:
/// the slab test of [`Node8::children_hit`], lane by lane. `rows` are the
/// node's [`Node8::oriented_rows`] for the packet's octant (read where its lanes
/// share one).
#[inline(always)]
fn child_lanes(
    isa: impl Simd,
    boxes: &Node8,
    rows: &[[&F8; 3]; 2],
    c: usize,
    rays: &Packet,
    t_near: &mut F8,
) -> u8 {
    let mut t_far = [0.0f32; LANES];
    if rays.uniform {
        // Every lane enters through the same plane of each axis.
        let near_plane: [f32; 3] = std::array::from_fn(|a| rows[0][a][c]);
        let far_plane: [f32; 3] = std::array::from_fn(|a| rows[1][a][c]);
        for i in 0..LANES {
            let mut near = 0.0f32;
            let mut far = f32::INFINITY;
            for a in 0..3 {
                near = max((near_plane[a] - rays.r.o[a][i]) * rays.inv[a][i], near);
                far = min((far_plane[a] - rays.r.o[a][i]) * rays.inv[a][i], far);
            }
            t_near[i] = near;
            t_far[i] = min(far * WIDEN_FAR, rays.cull[i]);
        }
    } else {
        for i in 0..LANES {
            let mut near = 0.0f32;
            let mut far = f32::INFINITY;
            for a in 0..3 {
                let (lo, hi) = (boxes.lo[a][c], boxes.hi[a][c]);
                let (np, fp) = if rays.inv[a][i] < 0.0 {
                    (hi, lo)
                } else {
                    (lo, hi)
                };
                near = max((np - rays.r.o[a][i]) * rays.inv[a][i], near);
                far = min((fp - rays.r.o[a][i]) * rays.inv[a][i], far);
            }
            t_near[i] = near;
            t_far[i] = min(far * WIDEN_FAR, rays.cull[i]);
        }
    }
    isa.le_mask(t_near, &t_far)
}

/// The greatest of `cull` and zero, NaN lanes (which enter no box) left
/// out: a NaN is made zero first, and the rest is a tree of maxima, three
/// vector steps rather than eight dependent ones.
#[inline(always)]
fn widest(cull: &F8) -> f32 {
    let c = cull.map(|x| max(x, 0.0));
    let m4: [f32; 4] = std::array::from_fn(|i| max(c[i], c[i + 4]));
    let m2: [f32; 2] = std::array::from_fn(|i| max(m4[i], m4[i + 2]));
    max(m2[0], m2[1])
}

/// What a walk does at a primitive. A trait rather than a closure: its
/// `#[inline(always)]` method is inlined into the dispatching function, so
/// it is compiled with that function's target features (a closure the
/// optimiser keeps out of line would be built for the baseline CPU).
trait Leaf {
    /// With `DEFER`, the most lanes that may reach a node for it to be
    /// handed to their walks together ([`walk_lanes`]).
    const DEFER_MAX: u32 = LANE_WALK_MAX;

    /// Whether the walk answers an any-hit query. Its lanes' `cull` then
    /// stays as it was set (only finished lanes leave), so a stacked node
    /// needs no re-cull on the way out, and the walk takes a node's
    /// children in their order rather than by distance ([`any_hit`]); a
    /// closest-hit walk takes the nearest first, so that the hits it finds
    /// narrow the rest.
    const ANY_HIT: bool = false;

    /// Visits primitive slot `prim` (an index into the BVH's primitive
    /// order) with the `lanes` whose ray reached it; may lower lanes'
    /// `cull` (closest hit); returns the lanes that are finished (any hit).
    fn visit(&mut self, isa: impl Simd, prim: u32, lanes: u8, rays: &mut Packet) -> u8;

    /// Asks for what visiting slot `prim` will read (nothing, unless
    /// overridden).
    #[inline(always)]
    fn prefetch(&self, _prim: u32) {}
}

/// Walks `bvh` with the packet's `active` lanes, handing each primitive
/// slot the lanes reach to `leaf`.
///
/// A node that at most `LANE_WALK_MAX` lanes reach is walked by each of
/// them alone: at once, or with `DEFER` once the packet is done, all such
/// lanes together (`walk_lanes`).
#[inline(always)]
fn walk<const DEFER: bool>(
    isa: impl Simd,
    bvh: &Bvh8,
    rays: &mut Packet,
    mut active: u8,
    stack: &mut Stack,
    leaf: &mut impl Leaf,
) {
    if bvh.nodes.is_empty() {
        return;
    }
    if bvh.nodes.len() == 1 {
        // A tree of one node (a TLAS over a few instances, a small mesh):
        // its children, all leaves, are tested against the lanes and
        // visited in order, with no stack, no interval and no lane walked
        // alone.
        let node = &bvh.nodes[0];
        let rows = node.oriented_rows(&rays.negative);
        for c in lanes(node.occupied()) {
            let mut t_near = [0.0f32; LANES];
            let hit = child_lanes(isa, node, &rows, c, rays, &mut t_near) & active;
            if hit != 0 {
                active = visit_leaf(isa, node, c, hit, active, rays, leaf);
                if active == 0 {
                    return;
                }
            }
        }
        return;
    }
    let Stack {
        packet: stack,
        lane: lane_stack,
        lanes: lane_stacks,
    } = stack;
    stack.clear();
    // With `DEFER`, the lanes with subtrees handed over.
    let mut alone = 0u8;
    let alone_max = if DEFER {
        defer_max(leaf)
    } else {
        LANE_WALK_MAX
    };
    stack.push(Entry {
        node: 0,
        lanes: active,
        t_near: [f32::NEG_INFINITY; LANES],
    });
    let any = any_hit(leaf);
    // An any-hit walk's culls never change: their widest is taken once
    // (the shared shadow rays' walk 883.3 -> 858.2 M instructions).
    let any_far = widest(&rays.cull);
    while let Some(e) = stack.pop() {
        // A closest-hit lane may have found a hit nearer than the node
        // since it was pushed; an any-hit lane's `cull` has not changed.
        let m = if any {
            e.lanes & active
        } else {
            e.lanes & active & isa.le_mask(&e.t_near, &rays.cull)
        };
        if m == 0 {
            continue;
        }
        if m.count_ones() <= alone_max {
            if DEFER {
                for i in lanes(m) {
                    if alone & (1 << i) == 0 {
                        lane_stacks[i].clear();
                    }
                    lane_stacks[i].push((e.t_near[i], e.node));
                }
                alone |= m;
                continue;
            }
            for i in lanes(m) {
                if active & (1 << i) != 0 {
                    active &= !walk_lane(isa, bvh, rays, i, e.node, lane_stack, leaf);
                }
            }
            if active == 0 {
                return;
            }
            continue;
        }
        let node = &bvh.nodes[e.node as usize];
        // Lanes that share an octant first test the children as one
        // interval, and then only the children it may enter lane by lane.
        let occupied = node.occupied();
        let rows = node.oriented_rows(&rays.negative);
        let candidates = if rays.uniform && occupied.count_ones() >= INTERVAL_MIN_CHILDREN {
            let far = if any { any_far } else { widest(&rays.cull) };
            children_hit_interval(isa, &rows, rays.interval(isa), far) & occupied
        } else {
            occupied
        };
        // The inner children hit go on the stack as they are found, each
        // with its leading lane's entry distance in `keys`, and are then
        // put in order there: no lists of them to fill first (clearing
        // those for each node had been 4% of the classic scene's
        // closest-hit packet instructions, where the one TLAS node has
        // only leaves).
        let base = stack.len();
        let mut keys = [0.0f32; 8];
        let mut n = 0;
        for c in lanes(candidates) {
            let mut t_near = [0.0f32; LANES];
            let hit = child_lanes(isa, node, &rows, c, rays, &mut t_near) & m & active;
            if hit == 0 {
                continue;
            }
            if node.is_leaf(c) {
                active = visit_leaf(isa, node, c, hit, active, rays, leaf);
                if active == 0 {
                    return;
                }
            } else {
                keys[n] = t_near[hit.trailing_zeros() as usize];
                let child = node.child_node_index(c);
                prefetch(&bvh.nodes[child as usize]);
                stack.push(Entry {
                    node: child,
                    lanes: hit,
                    t_near,
                });
                n += 1;
            }
        }
        // Far to near, so that the nearest child is walked first (an
        // any-hit walk leaves them as they are).
        if any {
            continue;
        }
        far_to_near(&mut keys[..n], &mut stack[base..]);
    }
    if DEFER && alone & active != 0 {
        walk_lanes(isa, bvh, rays, alone & active, lane_stacks, leaf);
    }
}

/// Visits the primitives of leaf child `c` of `node` with the lanes of
/// `hit` that are still `active`; returns the lanes left active.
#[inline(always)]
fn visit_leaf(
    isa: impl Simd,
    node: &Node8,
    c: usize,
    hit: u8,
    mut active: u8,
    rays: &mut Packet,
    leaf: &mut impl Leaf,
) -> u8 {
    let (first, count) = node.child_primitives(c);
    for p in first..first + count {
        let reach = hit & active;
        if reach == 0 {
            break;
        }
        active &= !leaf.visit(isa, p, reach, rays);
    }
    active
}

/// `L::DEFER_MAX` of `leaf`'s type.
#[inline(always)]
fn defer_max<L: Leaf>(_: &L) -> u32 {
    L::DEFER_MAX
}

/// `L::ANY_HIT` of `leaf`'s type: whether the walk takes a node's
/// children unsorted, the last child hit first (the order in which they
/// come off the stack), as Embree's any-hit traversal
/// (`traverseAnyHit`) does. Which lanes are blocked does not depend on
/// the order, only the work does, and no one order wins everywhere.
/// Counted with callgrind on the shared rays' any-hit walks, in millions
/// of instructions (the two sets marked * are the shared shadow rays'
/// origins toward other lights, at (-2, -3, -2.5) and (-2.5, 1, 2)):
///
/// | children taken | shadow | *opposite | *side | incoherent |
/// |---|---|---|---|---|
/// | nearest first (closest hit's order) | 1110.1 | 857.5 | 905.3 | 4066.0 |
/// | farthest first | 899.8 | 784.1 | 905.7 | 4314.7 |
/// | unsorted, last child first (kept) | 883.3 | 796.3 | 882.6 | 3909.1 |
/// | unsorted, first child first | 1024.4 | 790.6 | 859.5 | 4100.3 |
///
/// (The other orders were scratch builds. Leaving out the re-cull alone
/// gave 1103.8 M on the shadow rays.)
/// A shadow ray leaves a surface, and the boxes around its origin, which
/// it enters at distance zero, hold that surface, which does not block
/// it, and are the dearest to walk: nearest first walks them before
/// anything that could block the ray.
#[inline(always)]
fn any_hit<L: Leaf>(_: &L) -> bool {
    L::ANY_HIT
}

/// What one step of a lane's walk on its own did.
#[derive(Clone, Copy, PartialEq)]
enum Step {
    /// Walked (or culled) the node on top of its stack; the lane goes on.
    Walked,
    /// The lane's stack is empty: its walk is over.
    Done,
    /// `leaf` finished the lane.
    Finished,
}

/// The leaves one step of a lane's walk found and prefetched, for the
/// lane's next step to visit ([`lane_step`] with `DEFER_LEAVES`).
#[derive(Clone, Copy, Default)]
struct Leaves {
    /// First slot and slot count of each.
    slots: [(u32, u32); 8],
    len: usize,
}

/// Where a lane walking on its own is, besides its stack: its ray, as the
/// one-ray node test takes it, and the leaves its last step left.
#[derive(Clone, Copy)]
struct Lane {
    ray: BoxRay,
    leaves: Leaves,
}

impl Lane {
    /// Lane `i` of `rays`, starting.
    #[inline(always)]
    fn new(rays: &Packet, i: usize) -> Self {
        Self {
            ray: BoxRay::new(rays.origin(i), rays.dir(i), rays.cull[i]),
            leaves: Leaves::default(),
        }
    }
}

/// One step of lane `i`'s walk on its own, where `lane` says: the node on
/// top of its `stack`, tested with the one-ray node test over its eight
/// children; its leaves visited, its inner children pushed far to near
/// (so the nearest is walked first; in their order for an any-hit walk,
/// [`any_hit`]) and their nodes prefetched.
///
/// With `DEFER_LEAVES`, the leaves are prefetched and left in
/// `lane.leaves`, and visited by the lane's next step before it pops: the
/// lane makes the same triangle tests with the same `cull`, in the same
/// order, and only the other lanes' steps run in between, which gives the
/// triangles time to arrive.
#[inline(always)]
fn lane_step<const DEFER_LEAVES: bool>(
    isa: impl Simd,
    bvh: &Bvh8,
    rays: &mut Packet,
    i: usize,
    lane: &mut Lane,
    stack: &mut Vec<(f32, u32)>,
    leaf: &mut impl Leaf,
) -> Step {
    let Lane { ray, leaves } = lane;
    if DEFER_LEAVES {
        // Emptied before they are visited, in place: taking a copy of the
        // slots (`mem::take`) had cost the shared incoherent rays' walks 3%
        // of their instructions (closest 4629.7 against 4493.8 M).
        let found = std::mem::replace(&mut leaves.len, 0);
        for &(first, count) in &leaves.slots[..found] {
            for p in first..first + count {
                if leaf.visit(isa, p, 1 << i, rays) != 0 {
                    return Step::Finished;
                }
            }
        }
    }
    let Some((t, n)) = stack.pop() else {
        return Step::Done;
    };
    if t > rays.cull[i] {
        return Step::Walked;
    }
    let node = &bvh.nodes[n as usize];
    ray.t_max = rays.cull[i];
    let (hit, t_near) = node.children_entered(isa, ray);
    let (mut keys, mut inner) = ([0.0f32; 8], [0u32; 8]);
    let mut k = 0;
    for c in lanes(hit) {
        if node.is_leaf(c) {
            let (first, count) = node.child_primitives(c);
            if DEFER_LEAVES {
                for p in first..first + count {
                    leaf.prefetch(p);
                }
                leaves.slots[leaves.len] = (first, count);
                leaves.len += 1;
                continue;
            }
            for p in first..first + count {
                if leaf.visit(isa, p, 1 << i, rays) != 0 {
                    return Step::Finished;
                }
            }
        } else {
            let child = node.child_node_index(c);
            prefetch(&bvh.nodes[child as usize]);
            (keys[k], inner[k]) = (t_near[c], child);
            k += 1;
        }
    }
    // Far to near, as `walk` puts a packet's children.
    if !any_hit(leaf) {
        far_to_near(&mut keys[..k], &mut inner[..k]);
    }
    stack.extend(keys[..k].iter().copied().zip(inner[..k].iter().copied()));
    Step::Walked
}

/// Puts `items` in descending order of their `keys` (the children a walk
/// pushes, by entry distance, so that the nearest is popped first): a
/// stable insertion sort of both at once, which for at most eight keys
/// (never NaN: a hit child's entry distance) beats the library's sorts:
/// `sort_unstable_by` with `total_cmp` took 4.4% more of the shared
/// incoherent rays' closest-hit instructions (5108.6 against 4884.6 M).
#[inline(always)]
fn far_to_near<T>(keys: &mut [f32], items: &mut [T]) {
    debug_assert_eq!(keys.len(), items.len(), "a key for each item");
    for a in 1..keys.len() {
        let mut b = a;
        while b > 0 && keys[b - 1] < keys[b] {
            keys.swap(b - 1, b);
            items.swap(b - 1, b);
            b -= 1;
        }
    }
}

/// Walks the subtree at `root` with lane `i` alone, as [`walk`] walks it
/// with a packet; returns the lane's bit if `leaf` finished it.
#[inline(always)]
fn walk_lane(
    isa: impl Simd,
    bvh: &Bvh8,
    rays: &mut Packet,
    i: usize,
    root: u32,
    stack: &mut Vec<(f32, u32)>,
    leaf: &mut impl Leaf,
) -> u8 {
    let mut lane = Lane::new(rays, i);
    stack.clear();
    stack.push((f32::NEG_INFINITY, root));
    loop {
        match lane_step::<false>(isa, bvh, rays, i, &mut lane, stack, leaf) {
            Step::Walked => {}
            Step::Done => return 0,
            Step::Finished => return 1 << i,
        }
    }
}

/// Walks each lane of `pending` on alone through the subtrees on its stack
/// in `stacks`, as [`walk_lane`] walks one, one node of each lane in turn.
/// A lane's walk is a chain of dependent loads (a node's children are
/// known only once it has arrived), and taking the lanes in turn gives the
/// nodes one lane prefetches the other lanes' steps to arrive in, so that
/// several cache misses overlap instead of one. Each lane still visits its
/// own nodes in its own order, and its hits do not depend on how its steps
/// interleave with the others'.
#[inline(always)]
fn walk_lanes(
    isa: impl Simd,
    bvh: &Bvh8,
    rays: &mut Packet,
    mut pending: u8,
    stacks: &mut [Vec<(f32, u32)>; LANES],
    leaf: &mut impl Leaf,
) {
    let mut walks: [Lane; LANES] = std::array::from_fn(|i| Lane::new(rays, i));
    while pending != 0 {
        for i in lanes(pending) {
            let step = lane_step::<true>(isa, bvh, rays, i, &mut walks[i], &mut stacks[i], leaf);
            if step != Step::Walked {
                pending &= !(1 << i);
            }
        }
    }
}

/// Each lane's closest accepted triangle within a BLAS, ranked as
/// `super::blas_closest_by` ranks one ray's (so each lane gets that
/// function's answer).
struct ClosestTriangles<'a, A> {
    blas: &'a Blas,
    accept: A,
    /// The lane's limit until it finds a triangle.
    t: F8,
    prim: [u32; LANES],
    b1: F8,
    b2: F8,
    found: u8,
}

impl<'a, A: Fn(TriangleHit) -> bool> ClosestTriangles<'a, A> {
    /// Searches `blas` for the `active` lanes of local rays `rays`, lane `i`
    /// within `bound[i]`.
    #[inline(always)]
    fn search<const DEFER: bool>(
        isa: impl Simd,
        blas: &'a Blas,
        rays: &mut Packet,
        active: u8,
        bound: &F8,
        stack: &mut Stack,
        accept: A,
    ) -> Self {
        let mut s = Self {
            blas,
            accept,
            t: *bound,
            prim: [0; LANES],
            b1: [0.0; LANES],
            b2: [0.0; LANES],
            found: 0,
        };
        rays.cull = bound.map(cull);
        walk::<DEFER>(isa, &blas.bvh, rays, active, stack, &mut s);
        s
    }
}

impl<A: Fn(TriangleHit) -> bool> Leaf for ClosestTriangles<'_, A> {
    /// Closest-hit lanes of mixed octants walk a large BLAS together from
    /// its root: measured on the shared incoherent rays, 1.1x as fast as
    /// handing over only the nodes at most two lanes reach (the switch for
    /// every walk then). (Any-hit lanes, which
    /// stop at their first hit, gain from the packet's top levels.)
    const DEFER_MAX: u32 = LANES as u32;

    #[inline(always)]
    fn prefetch(&self, prim: u32) {
        prefetch(&self.blas.triangles[prim as usize]);
    }

    #[inline(always)]
    fn visit(&mut self, isa: impl Simd, prim: u32, hit: u8, rays: &mut Packet) -> u8 {
        let [p0, p1, p2] = self.blas.triangles[prim as usize];
        let (found, hits) = intersect::triangle8(isa, &rays.r, hit, p0, p1, p2, &rays.cull);
        for i in lanes(found) {
            let h = hits.lane(i);
            if better(h.t, prim, self.t[i], self.prim[i])
                && (self.accept)(TriangleHit {
                    prim,
                    front: rays.dir(i).dot((p1 - p0).cross(p2 - p0)) <= 0.0,
                    b1: h.b1,
                    b2: h.b2,
                })
            {
                self.t[i] = h.t;
                self.prim[i] = prim;
                self.b1[i] = h.b1;
                self.b2[i] = h.b2;
                self.found |= 1 << i;
                rays.cull[i] = cull(h.t);
            }
        }
        0
    }
}

/// The lanes that some accepted triangle of a BLAS blocks before their
/// `t_max`.
struct AnyTriangle<'a, A> {
    blas: &'a Blas,
    accept: A,
    t_max: F8,
    blocked: u8,
}

impl<'a, A: Fn(TriangleHit) -> bool> AnyTriangle<'a, A> {
    /// Searches `blas` for the `active` lanes of local rays `rays`.
    #[inline(always)]
    fn search<const DEFER: bool>(
        isa: impl Simd,
        blas: &'a Blas,
        rays: &mut Packet,
        active: u8,
        t_max: F8,
        stack: &mut Stack,
        accept: A,
    ) -> u8 {
        let mut s = Self {
            blas,
            accept,
            t_max,
            blocked: 0,
        };
        rays.cull = t_max;
        walk::<DEFER>(isa, &blas.bvh, rays, active, stack, &mut s);
        s.blocked
    }
}

impl<A: Fn(TriangleHit) -> bool> Leaf for AnyTriangle<'_, A> {
    const ANY_HIT: bool = true;

    #[inline(always)]
    fn prefetch(&self, prim: u32) {
        prefetch(&self.blas.triangles[prim as usize]);
    }

    #[inline(always)]
    fn visit(&mut self, isa: impl Simd, prim: u32, hit: u8, rays: &mut Packet) -> u8 {
        let [p0, p1, p2] = self.blas.triangles[prim as usize];
        let mut done = 0;
        let (found, hits) = intersect::triangle8(isa, &rays.r, hit, p0, p1, p2, &self.t_max);
        for i in lanes(found) {
            let h = hits.lane(i);
            if (self.accept)(TriangleHit {
                prim,
                front: true,
                b1: h.b1,
                b2: h.b2,
            }) {
                done |= 1 << i;
            }
        }
        self.blocked |= done;
        done
    }
}

/// `x` in the lanes whose `keep` is all ones, `+0.0` in those where it is
/// zero ([`intersect::kept`], lane by lane).
#[inline(always)]
fn masked(x: F8, keep: &[u32; LANES]) -> F8 {
    std::array::from_fn(|i| intersect::kept(x[i], keep[i]))
}

/// Up to eight rays of `rays` from `first` (`n` of them) as the packet of
/// render-space rays `p`, every field of it written (the packet is reused
/// from group to group: built in place, it is not copied out as a return
/// value); returns the lanes that hold a traceable ray
/// ([`valid_ray`](super::valid_ray)'s test, lane by lane). Each such lane
/// holds the ray and its inverse direction and bound, as [`BoxRay::new`]
/// prepares one ray's (without the triangle shear: render-space
/// rays meet no triangle, which meshes test in their own frame), and every
/// other lane is zero. The columns are copied, and the lanes tested and
/// prepared, eight at a time: the other lanes are cleared by a bit mask
/// rather than a branch, so that the loops run as vector code.
#[inline(always)]
fn load(isa: impl Simd, p: &mut Packet, rays: &RayBatch, first: usize, n: usize) -> u8 {
    let (o, d) = (rays.origins(), rays.directions());
    let t = get8(rays.t_max(), first, n);
    for a in 0..3 {
        p.r.o[a] = get8(o[a], first, n);
        p.r.d[a] = get8(d[a], first, n);
    }
    let mut valid = [0i32; LANES];
    for (i, v) in valid.iter_mut().enumerate() {
        let finite = |x: f32| x.abs() < f32::INFINITY;
        let (o, d) = (&p.r.o, &p.r.d);
        // `&` rather than `&&`: every lane's tests, without branches.
        let ok = finite(o[0][i])
            & finite(o[1][i])
            & finite(o[2][i])
            & finite(d[0][i])
            & finite(d[1][i])
            & finite(d[2][i])
            & !((d[0][i] == 0.0) & (d[1][i] == 0.0) & (d[2][i] == 0.0));
        *v = -(ok as i32);
    }
    let active = isa.sign_mask(&valid) & ((1u16 << n) - 1) as u8;
    // All ones in an active lane, zero in the others: `x & keep` is `x`
    // there and `+0.0` elsewhere. The lanes' flags are that already (the
    // lanes past `n` hold a zero direction, so they are not valid): taken
    // from the bits of `active` instead, they would be extracted one at a
    // time.
    let keep: [u32; LANES] = valid.map(|v| v as u32);
    let sel = |x: f32, i: usize| intersect::kept(x, keep[i]);
    for a in 0..3 {
        for i in 0..LANES {
            let d = p.r.d[a][i];
            p.r.o[a][i] = sel(p.r.o[a][i], i);
            p.r.d[a][i] = sel(d, i);
            // `BoxRay::new`: a zero component made +0.0, then inverted.
            p.inv[a][i] = sel(1.0 / (d + 0.0), i);
        }
    }
    p.cull = masked(t, &keep);
    (p.r.kz, p.r.sx, p.r.sy, p.r.sz) = ([0; LANES], [0.0; LANES], [0.0; LANES], [0.0; LANES]);
    p.orient(isa, active);
    active
}

/// Which of the `lanes` of render-space packet `world` hit the analytic
/// instance `inst` (a sphere, quad or plane; a mesh instance has none of
/// these hits), each within what ranks no worse than a hit at `t[i]`, and
/// each one's render-space `t`: lane for lane [`intersect_instance`](super::intersect_instance)'s
/// answer, bit for bit, from the same transform
/// ([`RayTransform::ray8`](crate::geom::offset::RayTransform::ray8)), bound
/// and shape test ([`intersect::sphere8`], [`intersect::quad8`],
/// [`intersect::plane8`]), eight lanes at once; and each lane's parameter
/// shift, which the hit keeps (see [`Hit::u`]).
#[inline(always)]
fn analytic_hits(
    isa: impl Simd,
    inst: &Instance,
    world: &Packet,
    lanes: u8,
    t: &F8,
) -> (u8, F8, F8) {
    let local = inst.to_local.ray8(&world.r.o, &world.r.d);
    let bound: F8 = std::array::from_fn(|i| local_bound(t[i], local.dt[i]));
    let (o, d) = (&local.o, &local.d);
    let (found, t_local) = match inst.shape {
        InstanceShape::Sphere { radius } => intersect::sphere8(isa, o, d, lanes, radius, &bound),
        InstanceShape::Quad { half_x, half_z } => {
            intersect::quad8(isa, o, d, lanes, half_x, half_z, &bound)
        }
        InstanceShape::Plane => intersect::plane8(isa, o, d, lanes, &bound),
        InstanceShape::Mesh(_) => (0, [0.0; LANES]),
    };
    (
        found,
        std::array::from_fn(|i| t_local[i] + local.dt[i]),
        local.dt,
    )
}

/// The instance layer of a closest-hit packet: each lane's best hit so
/// far, ranked as `super::Best` ranks one ray's.
struct ClosestInstances<'a, const DEFER: bool> {
    scene: &'a RenderScene,
    stack: &'a mut Stack,
    /// The lane's limit until it hits something.
    t: F8,
    key: [u64; LANES],
    hits: [Hit; LANES],
}

impl<const DEFER: bool> ClosestInstances<'_, DEFER> {
    /// Takes instance `inst`'s hit `h` for lane `i` if it ranks better, and
    /// narrows the lane's culling to it.
    #[inline(always)]
    fn offer(&mut self, i: usize, inst: u32, h: Option<(f32, u32, f32, f32)>, world: &mut Packet) {
        let Some((t, prim, u, v)) = h else {
            return;
        };
        let key = hit_key(inst, prim);
        if better(t, key, self.t[i], self.key[i]) {
            self.t[i] = t;
            self.key[i] = key;
            self.hits[i] = Hit {
                t,
                instance: inst,
                prim,
                u,
                v,
            };
            world.cull[i] = cull(t);
        }
    }
}

impl<const DEFER: bool> ClosestInstances<'_, DEFER> {
    /// Offers each of the `hit` lanes its closest hit on instance `ii`
    /// (bounded or not).
    #[inline(always)]
    fn visit_instance(&mut self, isa: impl Simd, ii: u32, hit: u8, world: &mut Packet) {
        let scene = self.scene;
        let inst = &scene.instances[ii as usize];
        let m = match inst.shape {
            InstanceShape::Mesh(m) => m,
            _ => {
                let (found, t, dt) = analytic_hits(isa, inst, world, hit, &self.t);
                for i in lanes(found) {
                    self.offer(i, ii, Some((t[i], 0, dt[i], 0.0)), world);
                }
                return;
            }
        };
        let blas = &scene.meshes[m as usize];
        let moved = inst.to_local.ray8(&world.r.o, &world.r.d);
        let mut local = Packet::default();
        let keep = local.enter(isa, &moved, hit);
        let bound = masked(
            std::array::from_fn(|i| local_bound(self.t[i], moved.dt[i])),
            &keep,
        );
        let stack = &mut *self.stack;
        let (t, prim, b1, b2, found) = if inst.filtered {
            let f =
                ClosestTriangles::search::<DEFER>(isa, blas, &mut local, hit, &bound, stack, |h| {
                    counts(scene, inst, blas, h, false)
                });
            (f.t, f.prim, f.b1, f.b2, f.found)
        } else {
            let f = ClosestTriangles::search::<DEFER>(
                isa,
                blas,
                &mut local,
                hit,
                &bound,
                stack,
                |_| true,
            );
            (f.t, f.prim, f.b1, f.b2, f.found)
        };
        for i in lanes(found) {
            let t = t[i] + moved.dt[i];
            self.offer(i, ii, Some((t, prim[i], b1[i], b2[i])), world);
        }
    }
}

impl<const DEFER: bool> Leaf for ClosestInstances<'_, DEFER> {
    #[inline(always)]
    fn visit(&mut self, isa: impl Simd, p: u32, hit: u8, world: &mut Packet) -> u8 {
        self.visit_instance(
            isa,
            self.scene.tlas.primitive_indices[p as usize],
            hit,
            world,
        );
        0
    }
}

/// The closest hits of rays `first..first + n` (`n <= 8`) as one packet.
#[inline(always)]
fn intersect_packet<const DEFER: bool>(
    isa: impl Simd,
    scene: &RenderScene,
    world: &mut Packet,
    active: u8,
    stacks: &mut PacketStacks,
) -> [Hit; LANES] {
    let mut best = ClosestInstances::<DEFER> {
        scene,
        stack: &mut stacks.blas,
        t: world.cull,
        key: [0; LANES],
        hits: [Hit::MISS; LANES],
    };
    // The instances outside the TLAS (infinite planes) first.
    for ii in scene.bounded_count..scene.instances.len() as u32 {
        best.visit_instance(isa, ii, active, world);
    }
    // Every lane at once: an inactive lane was loaded with a zero bound,
    // which no hit lowered, and `cull(0) = 0` leaves it as it is.
    world.cull = best.t.map(cull);
    walk::<false>(isa, &scene.tlas, world, active, &mut stacks.tlas, &mut best);
    best.hits
}

/// The instance layer of an any-hit packet.
struct AnyInstance<'a, const DEFER: bool> {
    scene: &'a RenderScene,
    stack: &'a mut Stack,
    t_max: F8,
    blocked: u8,
}

impl<const DEFER: bool> AnyInstance<'_, DEFER> {
    /// Which of the `hit` lanes instance `inst` (bounded or not) blocks;
    /// records them in `blocked`.
    #[inline(always)]
    fn visit_instance(
        &mut self,
        isa: impl Simd,
        inst: &Instance,
        hit: u8,
        world: &mut Packet,
    ) -> u8 {
        let scene = self.scene;
        let m = match inst.shape {
            InstanceShape::Mesh(m) => m,
            _ => {
                let (found, t, _) = analytic_hits(isa, inst, world, hit, &self.t_max);
                let mut before = [0i32; LANES];
                for (b, (t, t_max)) in before.iter_mut().zip(t.iter().zip(&self.t_max)) {
                    *b = -((t < t_max) as i32);
                }
                let done = found & isa.sign_mask(&before);
                self.blocked |= done;
                return done;
            }
        };
        let blas = &scene.meshes[m as usize];
        let moved = inst.to_local.ray8(&world.r.o, &world.r.d);
        let mut local = Packet::default();
        let keep = local.enter(isa, &moved, hit);
        let tl = masked(std::array::from_fn(|i| self.t_max[i] - moved.dt[i]), &keep);
        let stack = &mut *self.stack;
        let done = if inst.filtered {
            AnyTriangle::search::<DEFER>(isa, blas, &mut local, hit, tl, stack, |h| {
                counts(scene, inst, blas, h, true)
            })
        } else {
            AnyTriangle::search::<DEFER>(isa, blas, &mut local, hit, tl, stack, |_| true)
        };
        self.blocked |= done;
        done
    }
}

impl<const DEFER: bool> Leaf for AnyInstance<'_, DEFER> {
    const ANY_HIT: bool = true;

    #[inline(always)]
    fn visit(&mut self, isa: impl Simd, p: u32, hit: u8, world: &mut Packet) -> u8 {
        let scene = self.scene;
        let inst = &scene.instances[scene.tlas.primitive_indices[p as usize] as usize];
        self.visit_instance(isa, inst, hit, world)
    }
}

/// Which of rays `first..first + n` (`n <= 8`) are occluded, as a mask, as
/// one packet.
#[inline(always)]
fn occluded_packet<const DEFER: bool>(
    isa: impl Simd,
    scene: &RenderScene,
    world: &mut Packet,
    valid: u8,
    n: usize,
    stacks: &mut PacketStacks,
) -> u8 {
    let mut any = AnyInstance::<DEFER> {
        scene,
        stack: &mut stacks.blas,
        t_max: world.cull,
        // A ray that cannot be traced delivers no light.
        blocked: ((1u16 << n) - 1) as u8 & !valid,
    };
    // The instances outside the TLAS (infinite planes) first.
    for inst in &scene.instances[scene.bounded_count as usize..] {
        let open = valid & !any.blocked;
        if open != 0 {
            any.visit_instance(isa, inst, open, world);
        }
    }
    let active = valid & !any.blocked;
    walk::<false>(isa, &scene.tlas, world, active, &mut stacks.tlas, &mut any);
    any.blocked
}

/// [`intersect_packet`] with the lanes' walks on their own taken all
/// together, built for `level` (the calling kernel's, or the highest below
/// it that the CPU runs): a function of its own, so that the coherent
/// packets' code, inlined into the batch loop, stays as it is.
fn intersect_packet_together_at(
    level: Level,
    scene: &RenderScene,
    world: &mut Packet,
    active: u8,
    stacks: &mut PacketStacks,
) -> [Hit; LANES] {
    crate::with_isa!(level, |isa| intersect_packet::<true>(
        isa, scene, world, active, stacks
    ))
}

/// [`occluded_packet`] with the lanes' walks on their own taken all
/// together, as [`intersect_packet_together_at`].
fn occluded_packet_together_at(
    level: Level,
    scene: &RenderScene,
    world: &mut Packet,
    valid: u8,
    n: usize,
    stacks: &mut PacketStacks,
) -> u8 {
    crate::with_isa!(level, |isa| occluded_packet::<true>(
        isa, scene, world, valid, n, stacks
    ))
}

/// `rays[range]` in groups of eight consecutive rays (fewer at the end):
/// `(first, n)`.
#[inline(always)]
fn groups(range: Range<usize>) -> impl Iterator<Item = (usize, usize)> {
    range
        .clone()
        .step_by(LANES)
        .map(move |first| (first, LANES.min(range.end - first)))
}

dispatched! {
    /// The closest hit of every ray of `rays[range]`, in order: each group
    /// of eight consecutive rays (fewer at the end) goes as a packet, and
    /// `out(first, hits)` receives the hits of rays `first..first +
    /// hits.len()` at once. The hits are
    /// [`super::intersect`](fn@super::intersect)'s, bit for bit.
    /// Dispatched at run time like it.
    pub fn intersect_batch / intersect_batch_at(
        scene: &RenderScene,
        rays: &RayBatch,
        range: Range<usize>,
        stacks: &mut PacketStacks,
        out: impl FnMut(usize, &[Hit]),
    ) => intersect_batch_impl
}

#[inline(always)]
fn intersect_batch_impl(
    isa: impl Simd,
    scene: &RenderScene,
    rays: &RayBatch,
    range: Range<usize>,
    stacks: &mut PacketStacks,
    mut out: impl FnMut(usize, &[Hit]),
) {
    let mut world = Packet::default();
    for (first, n) in groups(range) {
        let active = load(isa, &mut world, rays, first, n);
        // Rays that part ways walk the BLASes' lower levels lane by lane,
        // all lanes together (`walk_lanes`).
        let hits = if world.uniform || !scene.lane_walks_together {
            intersect_packet::<false>(isa, scene, &mut world, active, stacks)
        } else {
            intersect_packet_together_at(isa.level(), scene, &mut world, active, stacks)
        };
        out(first, &hits[..n]);
    }
}

dispatched! {
    /// Whether each ray of `rays[range]` is occluded, in order, through
    /// `out(i, blocked)`; grouped and dispatched like [`intersect_batch`], and
    /// [`super::occluded`]'s answers, ray for ray.
    pub fn occluded_batch / occluded_batch_at(
        scene: &RenderScene,
        rays: &RayBatch,
        range: Range<usize>,
        stacks: &mut PacketStacks,
        out: impl FnMut(usize, bool),
    ) => occluded_batch_impl
}

#[inline(always)]
fn occluded_batch_impl(
    isa: impl Simd,
    scene: &RenderScene,
    rays: &RayBatch,
    range: Range<usize>,
    stacks: &mut PacketStacks,
    mut out: impl FnMut(usize, bool),
) {
    let mut world = Packet::default();
    for (first, n) in groups(range) {
        let valid = load(isa, &mut world, rays, first, n);
        let blocked = if world.uniform || !scene.lane_walks_together {
            occluded_packet::<false>(isa, scene, &mut world, valid, n, stacks)
        } else {
            occluded_packet_together_at(isa.level(), scene, &mut world, valid, n, stacks)
        };
        for i in 0..n {
            out(first + i, blocked & (1 << i) != 0);
        }
    }
}
