//! Ray queries against a `RenderScene`: closest hit and any hit (shadows),
//! through obvhs' CWBVH traversal (TLAS over instances, a BLAS per mesh)
//! with this crate's own primitive tests, one ray at a time here and eight
//! at a time in [`packet`].
//!
//! The closest hit does not depend on the order in which a traversal meets
//! the primitives, so the single-ray and packet kernels (which visit nodes
//! in different orders) agree on every ray: hits are ranked by `t`, then by
//! instance, then by primitive index (see [`better`]), and every cut-off
//! that culls boxes or rejects a primitive early is loose enough never to
//! drop a hit that ties the best so far (see [`cull`], [`local_bound`]).

/// Defines a kernel once per instruction-set level ([`Level`]) over one
/// `#[inline(always)]` body `$imp`: `$name`, which runs the build for the
/// level the CPU allows ([`Level::active`]: AVX-512, else AVX2 with FMA,
/// else the baseline); and `$at`, the build for a given level (or the
/// highest below it that the CPU runs), public so that tests can hold
/// the builds to the same answers. `$imp` takes the build's instruction
/// set ([`crate::geom::simd::Simd`]) before its arguments.
///
/// [`Level`]: crate::geom::simd::Level
/// [`Level::active`]: crate::geom::simd::Level::active
macro_rules! dispatched {
    (
        $(#[$doc:meta])*
        $vis:vis fn $name:ident / $at:ident
            ($($arg:ident: $ty:ty),* $(,)?) $(-> $ret:ty)? => $imp:path
    ) => {
        $(#[$doc])*
        #[inline]
        $vis fn $name($($arg: $ty),*) $(-> $ret)? {
            $at($crate::geom::simd::Level::active(), $($arg),*)
        }

        #[doc = concat!("[`", stringify!($name), "`](fn@", stringify!($name), ") built for `level`, or for the highest level below it that the CPU runs, whatever `WAVETRACE_SIMD` says.")]
        $vis fn $at(level: $crate::geom::simd::Level, $($arg: $ty),*) $(-> $ret)? {
            $crate::with_isa!(level, |isa| $imp(isa, $($arg),*))
        }
    };
}

pub mod node;
pub mod packet;

use glam::{UVec2, Vec3A};
use obvhs::traverse;

use super::scene::{Blas, Instance, InstanceShape, RenderScene};
use super::surface::{alpha, triangle_attributes};
use crate::geom::intersect;
use crate::geom::simd::Simd;
use crate::material::AlphaMode;

/// A closest hit. `instance == NO_HIT` is a miss.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    pub t: f32,
    pub instance: u32,
    /// Triangle index in the BLAS's primitive order (0 for analytic shapes).
    pub prim: u32,
    /// Barycentric weights of vertices 1 and 2 (triangles). A sphere's,
    /// quad's or plane's hit has `v = 0` and keeps in `u` the parameter
    /// shift of the ray's move into the instance's frame
    /// ([`RayTransform::ray`](crate::geom::offset::RayTransform::ray)), so
    /// that hit reconstruction can make the same move without computing it
    /// again.
    pub u: f32,
    pub v: f32,
}

pub const NO_HIT: u32 = u32::MAX;

impl Hit {
    pub const MISS: Hit = Hit {
        t: f32::INFINITY,
        instance: NO_HIT,
        prim: 0,
        u: 0.0,
        v: 0.0,
    };
    #[inline]
    pub fn is_hit(&self) -> bool {
        self.instance != NO_HIT
    }
}

#[inline]
fn valid_ray(o: Vec3A, d: Vec3A) -> bool {
    o.is_finite() && d.is_finite() && d != Vec3A::ZERO
}

/// A ray prepared for conservative box tests.
///
/// obvhs' stock CWBVH node test clamps `1/d` at `1/f32::EPSILON` (so rays
/// within ~1e-7 of axis-parallel, e.g. grazing a floor, see boxes in the
/// wrong place), starts every slab at an absolute `t = 1e-4` (so geometry
/// closer than that is missed, whatever the scene's scale), orders slabs by
/// `d < 0` while inverting `-0.0` to `-inf`, and does not widen the slab
/// interval for rounding. [`node::Node8::children_hit`] fixes all four, and
/// keeps a box whose face plane an axis-parallel ray lies in.
#[derive(Clone, Copy, Debug)]
pub struct BoxRay {
    pub origin: Vec3A,
    /// `1 / d`. A zero component (made `+0.0`) gives `+inf`, so that axis's
    /// slab is all or nothing: `(plane - o) * inf` is `-inf` or `+inf`, or
    /// NaN for a ray lying in the plane, which the slab test ignores (see
    /// [`node::min`]), the face counting as part of the box.
    pub inv_dir: Vec3A,
    /// Direction with `-0.0` made `+0.0`, for the traversal order.
    pub dir: Vec3A,
    pub t_max: f32,
}

impl BoxRay {
    #[inline(always)]
    pub fn new(o: Vec3A, d: Vec3A, t_max: f32) -> Self {
        let dir = d + Vec3A::ZERO;
        Self {
            origin: o,
            inv_dir: dir.recip(),
            dir,
            t_max,
        }
    }
}

/// Whether a hit at `t` with tie-break key `key` beats the best so far,
/// `(best_t, best_key)`: nearer, or as near with a smaller key. A search
/// that starts at `(t_max, 0)` accepts only `t < t_max`.
#[inline(always)]
pub fn better<K: PartialOrd>(t: f32, key: K, best_t: f32, best_key: K) -> bool {
    t < best_t || (t == best_t && key < best_key)
}

/// The far end of box culling and of a primitive test's own early-out for
/// a closest-hit search whose best is `t`: slightly beyond it, so that a
/// box or triangle whose computed distance ties `t` (or lies an ulp or two
/// above it through the rounding of box planes) is still tested and ranked
/// by [`better`] instead of being dropped by the order of traversal.
#[inline(always)]
pub fn cull(t: f32) -> f32 {
    const SLACK: f32 = 1.0 + 1.0 / 4096.0;
    t * SLACK
}

/// A local-space bound for an instance whose ray was shifted by `dt`
/// (see `transform_ray`): every local `t` with `fl(t + dt) <= best` is at
/// most this, so an instance is never cut short of a hit that could still
/// tie the best.
#[inline(always)]
pub fn local_bound(best: f32, dt: f32) -> f32 {
    (best - dt) + (best.abs() + dt.abs()) * (8.0 * f32::EPSILON) + f32::MIN_POSITIVE
}

/// The tie-break key of a hit on primitive `prim` of instance `instance`.
#[inline(always)]
pub fn hit_key(instance: u32, prim: u32) -> u64 {
    ((instance as u64) << 32) | prim as u64
}

/// Closest triangle of `blas` along a local ray, `t < t_max`, or `None`.
#[inline]
pub fn blas_closest(
    isa: impl Simd,
    blas: &Blas,
    o: Vec3A,
    d: Vec3A,
    t_max: f32,
) -> Option<(f32, u32, f32, f32)> {
    blas_closest_by(isa, blas, o, d, t_max, |_| true)
}

/// A triangle hit, for deciding whether it counts.
#[derive(Clone, Copy, Debug)]
pub struct TriangleHit {
    pub prim: u32,
    /// Whether the ray meets the triangle's counter-clockwise side.
    pub front: bool,
    /// Barycentric weights of vertices 1 and 2.
    pub b1: f32,
    pub b2: f32,
}

/// [`blas_closest`] counting only the hits `accept` allows: of those, the
/// nearest, and of equally near ones the lowest primitive index.
#[inline(always)]
fn blas_closest_by(
    isa: impl Simd,
    blas: &Blas,
    o: Vec3A,
    d: Vec3A,
    t_max: f32,
    accept: impl Fn(TriangleHit) -> bool,
) -> Option<(f32, u32, f32, f32)> {
    let mut ray = BoxRay::new(o, d, cull(t_max));
    let (mut best_t, mut best_prim) = (t_max, 0);
    let mut best = None;
    let mut state = blas.bvh.new_traversal(ray.dir);
    let mut node;
    traverse!(
        blas.bvh,
        node,
        state,
        node.hits_prefetch(isa, &blas.bvh.nodes, &ray, state.oct_inv4),
        {
            let prim = state.primitive_id;
            let [p0, p1, p2] = blas.triangles[prim as usize];
            if let Some(h) = intersect::triangle(o, d, p0, p1, p2, ray.t_max)
                && better(h.t, prim, best_t, best_prim)
                && accept(TriangleHit {
                    prim,
                    front: d.dot((p1 - p0).cross(p2 - p0)) <= 0.0,
                    b1: h.b1,
                    b2: h.b2,
                })
            {
                (best_t, best_prim) = (h.t, prim);
                ray.t_max = cull(h.t);
                best = Some((h.t, prim, h.b1, h.b2));
            }
        }
    );
    best
}

/// Whether a hit on a triangle of mesh instance `inst` counts: not on the
/// back of a single-sided material (`shadow` rays see both sides), and not
/// where a masked material's alpha is below its cutoff (for every ray).
#[inline]
fn counts(scene: &RenderScene, inst: &Instance, blas: &Blas, h: TriangleHit, shadow: bool) -> bool {
    let slot = blas.slots.as_ref().map_or(0, |s| s[h.prim as usize]);
    let m = scene.material_slots[(inst.materials + slot.min(inst.material_count - 1)) as usize];
    let m = &scene.materials[m as usize];
    if !shadow && !h.front && m.culls_back_faces() {
        return false;
    }
    match m.alpha_mode {
        AlphaMode::Mask { cutoff } => {
            let a = triangle_attributes(blas, h.prim, h.b1, h.b2);
            alpha(m, &a.uv, a.color.map_or(1.0, |c| c.w)) >= cutoff
        }
        _ => true,
    }
}

/// Whether any triangle of `blas` is hit before `t_max`.
#[inline]
pub fn blas_any(isa: impl Simd, blas: &Blas, o: Vec3A, d: Vec3A, t_max: f32) -> bool {
    blas_any_by(isa, blas, o, d, t_max, |_| true)
}

/// [`blas_any`] counting only the hits `accept` allows.
#[inline(always)]
fn blas_any_by(
    isa: impl Simd,
    blas: &Blas,
    o: Vec3A,
    d: Vec3A,
    t_max: f32,
    accept: impl Fn(TriangleHit) -> bool,
) -> bool {
    let ray = BoxRay::new(o, d, t_max);
    let mut state = blas.bvh.new_traversal(ray.dir);
    let mut node;
    let mut hit = false;
    'search: {
        traverse!(
            blas.bvh,
            node,
            state,
            node.hits_prefetch(isa, &blas.bvh.nodes, &ray, state.oct_inv4),
            {
                let [p0, p1, p2] = blas.triangles[state.primitive_id as usize];
                if let Some(h) = intersect::triangle(o, d, p0, p1, p2, t_max)
                    && accept(TriangleHit {
                        prim: state.primitive_id,
                        front: true,
                        b1: h.b1,
                        b2: h.b2,
                    })
                {
                    hit = true;
                    break 'search;
                }
            }
        );
    }
    hit
}

/// Intersects one instance; returns its closest (t, prim, u, v), `t` in
/// render space, if that can rank no worse than a hit at `t_max` (the
/// caller ranks it: the result may lie a little beyond `t_max`).
#[inline(always)]
fn intersect_instance(
    isa: impl Simd,
    scene: &RenderScene,
    inst: &Instance,
    o: Vec3A,
    d: Vec3A,
    t_max: f32,
) -> Option<(f32, u32, f32, f32)> {
    let (ol, dl, dt) = inst.to_local.ray(o, d);
    let tl_max = local_bound(t_max, dt);
    let local = match inst.shape {
        // An analytic shape's hit keeps the transform's shift in `u`.
        InstanceShape::Sphere { radius } => {
            intersect::sphere(ol, dl, radius, tl_max).map(|t| (t, 0, dt, 0.0))
        }
        InstanceShape::Quad { half_x, half_z } => {
            intersect::quad(ol, dl, half_x, half_z, tl_max).map(|t| (t, 0, dt, 0.0))
        }
        InstanceShape::Plane => intersect::plane(ol, dl, tl_max).map(|t| (t, 0, dt, 0.0)),
        InstanceShape::Mesh(m) => {
            let blas = &scene.meshes[m as usize];
            if inst.filtered {
                blas_closest_by(isa, blas, ol, dl, tl_max, |h| {
                    counts(scene, inst, blas, h, false)
                })
            } else {
                blas_closest(isa, blas, ol, dl, tl_max)
            }
        }
    };
    local.map(|(t, p, u, v)| (t + dt, p, u, v))
}

#[inline(always)]
fn occludes_instance(
    isa: impl Simd,
    scene: &RenderScene,
    inst: &Instance,
    o: Vec3A,
    d: Vec3A,
    t_max: f32,
) -> bool {
    match inst.shape {
        InstanceShape::Mesh(m) => {
            let (ol, dl, dt) = inst.to_local.ray(o, d);
            let blas = &scene.meshes[m as usize];
            if inst.filtered {
                blas_any_by(isa, blas, ol, dl, t_max - dt, |h| {
                    counts(scene, inst, blas, h, true)
                })
            } else {
                blas_any(isa, blas, ol, dl, t_max - dt)
            }
        }
        _ => intersect_instance(isa, scene, inst, o, d, t_max).is_some_and(|h| h.0 < t_max),
    }
}

dispatched! {
    /// The closest hit along `o + t d`, `0 < t < t_max`.
    ///
    /// Runs the kernels compiled for AVX-512, or AVX2 and FMA, where the CPU
    /// has them (one binary: chosen at run time), else the baseline build.
    /// All compute the same correctly rounded operations (`mul_add` is one
    /// fused rounding in each, an instruction in the SIMD builds and a libm
    /// call in the baseline; nothing is contracted), so they give the same
    /// hit, bit for bit; `tests/robustness.rs` checks it on the stress suite.
    pub fn intersect / intersect_at
        (scene: &RenderScene, o: Vec3A, d: Vec3A, t_max: f32) -> Hit => intersect_impl
}

#[inline(always)]
fn intersect_impl(isa: impl Simd, scene: &RenderScene, o: Vec3A, d: Vec3A, t_max: f32) -> Hit {
    if !valid_ray(o, d) {
        return Hit::MISS;
    }
    let mut best = Best::new(t_max);
    for i in scene.bounded_count..scene.instances.len() as u32 {
        let h = intersect_instance(isa, scene, &scene.instances[i as usize], o, d, best.hit.t);
        best.offer(i, h);
    }
    let tlas = &scene.tlas;
    let mut ray = BoxRay::new(o, d, cull(best.hit.t));
    let mut state = tlas.new_traversal(ray.dir);
    let mut node;
    traverse!(tlas, node, state, node.hits(isa, &ray, state.oct_inv4), {
        let i = tlas.primitive_indices[state.primitive_id as usize];
        let h = intersect_instance(isa, scene, &scene.instances[i as usize], o, d, best.hit.t);
        if best.offer(i, h) {
            ray.t_max = cull(best.hit.t);
        }
    });
    best.finish()
}

/// The best hit of a closest-hit search so far, ranked by [`better`].
#[derive(Clone, Copy)]
struct Best {
    /// `hit.t` is the search's limit until something is hit.
    hit: Hit,
    key: u64,
}

impl Best {
    #[inline(always)]
    fn new(t_max: f32) -> Self {
        Self {
            hit: Hit {
                t: t_max,
                ..Hit::MISS
            },
            key: 0,
        }
    }

    /// Takes instance `i`'s hit `h` if it ranks better; returns whether.
    #[inline(always)]
    fn offer(&mut self, i: u32, h: Option<(f32, u32, f32, f32)>) -> bool {
        let Some((t, prim, u, v)) = h else {
            return false;
        };
        let key = hit_key(i, prim);
        if !better(t, key, self.hit.t, self.key) {
            return false;
        }
        self.key = key;
        self.hit = Hit {
            t,
            instance: i,
            prim,
            u,
            v,
        };
        true
    }

    #[inline(always)]
    fn finish(self) -> Hit {
        if self.hit.is_hit() {
            self.hit
        } else {
            Hit::MISS
        }
    }
}

dispatched! {
    /// Whether anything blocks `o + t d` for `0 < t < t_max` (an any-hit
    /// query), dispatched like [`intersect`](fn@intersect).
    pub fn occluded / occluded_at
        (scene: &RenderScene, o: Vec3A, d: Vec3A, t_max: f32) -> bool => occluded_impl
}

#[inline(always)]
fn occluded_impl(isa: impl Simd, scene: &RenderScene, o: Vec3A, d: Vec3A, t_max: f32) -> bool {
    if !valid_ray(o, d) {
        // A ray that cannot be traced delivers no light.
        return true;
    }
    for inst in &scene.instances[scene.bounded_count as usize..] {
        if occludes_instance(isa, scene, inst, o, d, t_max) {
            return true;
        }
    }
    let tlas = &scene.tlas;
    let ray = BoxRay::new(o, d, t_max);
    let mut state = tlas.new_traversal(ray.dir);
    let mut node;
    let mut blocked = false;
    'search: {
        traverse!(tlas, node, state, node.hits(isa, &ray, state.oct_inv4), {
            let i = tlas.primitive_indices[state.primitive_id as usize];
            if occludes_instance(isa, scene, &scene.instances[i as usize], o, d, t_max) {
                blocked = true;
                break 'search;
            }
        });
    }
    blocked
}
