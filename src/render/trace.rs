//! Ray queries against a `RenderScene`: closest hit and any hit (shadows),
//! through obvhs' CWBVH traversal (TLAS over instances, a BLAS per mesh)
//! with this crate's own primitive tests.

use glam::{UVec2, Vec3A};
use obvhs::ray::Ray;
use obvhs::traverse;

use super::scene::{Blas, Instance, InstanceShape, RenderScene};
use crate::geom::intersect;
use crate::geom::offset::transform_ray;

/// A closest hit. `instance == NO_HIT` is a miss.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    pub t: f32,
    pub instance: u32,
    /// Triangle index in the BLAS's primitive order (0 for analytic shapes).
    pub prim: u32,
    /// Barycentric weights of vertices 1 and 2 (triangles only).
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

/// The obvhs ray for a traversal. obvhs orders each slab by
/// `direction < 0.0` but inverts the direction with the sign of `-0.0`, so a
/// negative-zero component inverts that slab and the box is missed: adding
/// `+0.0` turns every `-0.0` into `+0.0` and changes nothing else.
#[inline(always)]
fn bvh_ray(o: Vec3A, d: Vec3A, t_max: f32) -> Ray {
    Ray::new(o, d + Vec3A::ZERO, 0.0, t_max)
}

/// Closest triangle of `blas` along a local ray, or `None`.
#[inline]
fn blas_closest(blas: &Blas, o: Vec3A, d: Vec3A, t_max: f32) -> Option<(f32, u32, f32, f32)> {
    let mut ray = bvh_ray(o, d, t_max);
    let mut best = None;
    let mut state = blas.bvh.new_traversal(ray.direction);
    let mut node;
    traverse!(
        blas.bvh,
        node,
        state,
        node.intersect_ray(&ray, state.oct_inv4),
        {
            let [p0, p1, p2] = blas.triangles[state.primitive_id as usize];
            if let Some(h) = intersect::triangle(o, d, p0, p1, p2, ray.tmax) {
                ray.tmax = h.t;
                best = Some((h.t, state.primitive_id, h.b1, h.b2));
            }
        }
    );
    best
}

/// Whether any triangle of `blas` is hit before `t_max`.
#[inline]
fn blas_any(blas: &Blas, o: Vec3A, d: Vec3A, t_max: f32) -> bool {
    let ray = bvh_ray(o, d, t_max);
    let mut state = blas.bvh.new_traversal(ray.direction);
    let mut node;
    let mut hit = false;
    'search: {
        traverse!(
            blas.bvh,
            node,
            state,
            node.intersect_ray(&ray, state.oct_inv4),
            {
                let [p0, p1, p2] = blas.triangles[state.primitive_id as usize];
                if intersect::triangle(o, d, p0, p1, p2, t_max).is_some() {
                    hit = true;
                    break 'search;
                }
            }
        );
    }
    hit
}

/// Intersects one instance; returns (t, prim, u, v) in render space if it
/// is hit before `t_max`.
#[inline]
fn intersect_instance(
    scene: &RenderScene,
    inst: &Instance,
    o: Vec3A,
    d: Vec3A,
    t_max: f32,
) -> Option<(f32, u32, f32, f32)> {
    let (ol, dl, dt) = transform_ray(&inst.to_local, o, d);
    let tl_max = t_max - dt;
    let local = match inst.shape {
        InstanceShape::Sphere { radius } => {
            intersect::sphere(ol, dl, radius, tl_max).map(|t| (t, 0, 0.0, 0.0))
        }
        InstanceShape::Quad { half_x, half_z } => {
            intersect::quad(ol, dl, half_x, half_z, tl_max).map(|t| (t, 0, 0.0, 0.0))
        }
        InstanceShape::Plane => intersect::plane(ol, dl, tl_max).map(|t| (t, 0, 0.0, 0.0)),
        InstanceShape::Mesh(m) => blas_closest(&scene.meshes[m as usize], ol, dl, tl_max),
    };
    local
        .map(|(t, p, u, v)| (t + dt, p, u, v))
        .filter(|h| h.0 < t_max)
}

#[inline]
fn occludes_instance(scene: &RenderScene, inst: &Instance, o: Vec3A, d: Vec3A, t_max: f32) -> bool {
    match inst.shape {
        InstanceShape::Mesh(m) => {
            let (ol, dl, dt) = transform_ray(&inst.to_local, o, d);
            blas_any(&scene.meshes[m as usize], ol, dl, t_max - dt)
        }
        _ => intersect_instance(scene, inst, o, d, t_max).is_some(),
    }
}

/// The closest hit along `o + t d`, `0 < t < t_max`.
pub fn intersect(scene: &RenderScene, o: Vec3A, d: Vec3A, t_max: f32) -> Hit {
    let mut hit = Hit::MISS;
    if !valid_ray(o, d) {
        return hit;
    }
    let mut best = t_max;
    let mut record = |i: u32, h: Option<(f32, u32, f32, f32)>, best: &mut f32| {
        if let Some((t, prim, u, v)) = h {
            *best = t;
            hit = Hit {
                t,
                instance: i,
                prim,
                u,
                v,
            };
        }
    };
    for i in scene.bounded_count..scene.instances.len() as u32 {
        let h = intersect_instance(scene, &scene.instances[i as usize], o, d, best);
        record(i, h, &mut best);
    }
    let tlas = &scene.tlas;
    let mut ray = bvh_ray(o, d, best);
    let mut state = tlas.new_traversal(ray.direction);
    let mut node;
    traverse!(
        tlas,
        node,
        state,
        node.intersect_ray(&ray, state.oct_inv4),
        {
            let i = tlas.primitive_indices[state.primitive_id as usize];
            let h = intersect_instance(scene, &scene.instances[i as usize], o, d, ray.tmax);
            record(i, h, &mut ray.tmax);
        }
    );
    hit
}

/// Whether anything blocks `o + t d` for `0 < t < t_max` (an any-hit query).
pub fn occluded(scene: &RenderScene, o: Vec3A, d: Vec3A, t_max: f32) -> bool {
    if !valid_ray(o, d) {
        // A ray that cannot be traced delivers no light.
        return true;
    }
    for inst in &scene.instances[scene.bounded_count as usize..] {
        if occludes_instance(scene, inst, o, d, t_max) {
            return true;
        }
    }
    let tlas = &scene.tlas;
    let ray = bvh_ray(o, d, t_max);
    let mut state = tlas.new_traversal(ray.direction);
    let mut node;
    let mut blocked = false;
    'search: {
        traverse!(
            tlas,
            node,
            state,
            node.intersect_ray(&ray, state.oct_inv4),
            {
                let i = tlas.primitive_indices[state.primitive_id as usize];
                if occludes_instance(scene, &scene.instances[i as usize], o, d, t_max) {
                    blocked = true;
                    break 'search;
                }
            }
        );
    }
    blocked
}
