//! Whitted shading at one hit (CONVENTIONS.md, "The Whitted model"):
//!
//! `L = Le + ka albedo Ia + sum_j [kd albedo/pi E_j vis_j + highlight_j]
//!      + kr L(reflected) + kt L(refracted)`
//!
//! [`shade`] computes the local terms, emits one shadow query per light that
//! can contribute, and returns the weighted reflection and refraction rays.
//! The wave loop and the recursive reference integrator both call it, so they
//! differ only in how they order the work.

use std::f32::consts::FRAC_1_PI;

use glam::{Vec2, Vec3, Vec3A};

use super::scene::{InstanceShape, RenderLight, RenderScene};
use super::stats::RenderStats;
use super::trace::Hit;
use crate::geom::float::gamma;
use crate::geom::offset::{offset_ray_origin, transform_point_with_error, transform_ray};
use crate::geom::optics::{fresnel_dielectric, reflect, refract};
use crate::scene::components::{Albedo, Material};

/// A surface point in render space.
#[derive(Clone, Copy, Debug)]
pub struct Surface {
    pub p: Vec3A,
    /// Absolute error bound of `p`, per axis.
    pub p_err: Vec3A,
    /// Unit geometric normal: outward for spheres, +y for quads and planes,
    /// counter-clockwise for triangles.
    pub ng: Vec3A,
    /// Unit shading normal, in `ng`'s hemisphere.
    pub ns: Vec3A,
    pub material: u32,
    /// Texture coordinates, sets 0 and 1 (zero where the mesh has none).
    pub uv: [Vec2; 2],
    /// Vertex colour (white where the mesh has none).
    pub color: Vec3,
}

/// Reconstructs the surface point of `hit` for the ray `o + t d`.
pub fn surface(scene: &RenderScene, o: Vec3A, d: Vec3A, hit: &Hit) -> Surface {
    let inst = &scene.instances[hit.instance as usize];
    let (ol, dl, dt) = transform_ray(&inst.to_local, o, d);
    let tl = hit.t - dt;
    let mut slot = 0;
    let mut uv = [Vec2::ZERO; 2];
    let mut color = Vec3::ONE;
    let (pl, err_l, ngl, nsl) = match inst.shape {
        InstanceShape::Sphere { radius } => {
            let p = ol + tl * dl;
            // Re-project onto the sphere: the error is then a few ulps of |p|.
            let p = p * (radius / p.length());
            (p, gamma(5) * p.abs(), p, p)
        }
        InstanceShape::Quad { .. } | InstanceShape::Plane => {
            let mut p = ol + tl * dl;
            let err = gamma(5) * (ol.abs() + (tl * dl).abs());
            p.y = 0.0;
            (p, Vec3A::new(err.x, 0.0, err.z), Vec3A::Y, Vec3A::Y)
        }
        InstanceShape::Mesh(m) => {
            let blas = &scene.meshes[m as usize];
            let [p0, p1, p2] = blas.triangles[hit.prim as usize];
            let (b1, b2) = (hit.u, hit.v);
            let b0 = 1.0 - b1 - b2;
            let p = b0 * p0 + b1 * p1 + b2 * p2;
            let err = gamma(7) * ((b0 * p0).abs() + (b1 * p1).abs() + (b2 * p2).abs());
            let ng = (p1 - p0).cross(p2 - p0);
            let prim = hit.prim as usize;
            for (set, uvs) in uv.iter_mut().zip(&blas.uvs) {
                if let Some(t) = uvs {
                    let [a, b, c] = t[prim];
                    *set = b0 * a + b1 * b + b2 * c;
                }
            }
            if let Some(c) = &blas.colors {
                let [a, b, cc] = c[prim];
                color = b0 * a + b1 * b + b2 * cc;
            }
            if let Some(s) = &blas.slots {
                slot = s[prim];
            }
            let ns = match &blas.normals {
                Some(normals) => {
                    let [n0, n1, n2] = normals[hit.prim as usize];
                    let n = b0 * n0 + b1 * n1 + b2 * n2;
                    // Zero or NaN vertex normals fall back to the geometric one.
                    if n.length_squared() > 0.0 && n.is_finite() {
                        n
                    } else {
                        ng
                    }
                }
                None => ng,
            };
            (p, err, ng, ns)
        }
    };
    let (p, p_err) = transform_point_with_error(&inst.to_world, pl, err_l);
    let ng = (inst.normal_to_world * ngl).normalize_or_zero();
    let mut ns = (inst.normal_to_world * nsl).normalize_or_zero();
    if ns == Vec3A::ZERO {
        ns = ng;
    } else if ns.dot(ng) < 0.0 {
        ns = -ns;
    }
    Surface {
        p,
        p_err,
        ng,
        ns,
        material: scene.material_slots
            [(inst.materials + slot.min(inst.material_count - 1)) as usize],
        uv,
        color,
    }
}

/// The material's albedo at a surface point: its colour or checker, times
/// its texture and the vertex colour.
#[inline]
pub fn albedo(scene: &RenderScene, m: &Material, s: &Surface) -> Vec3 {
    let mut a = base_albedo(scene, m, s.p) * s.color;
    if let Some(t) = &m.albedo_texture {
        a *= t.sample(&s.uv);
    }
    a
}

#[inline]
fn base_albedo(scene: &RenderScene, m: &Material, p: Vec3A) -> Vec3 {
    match m.albedo {
        Albedo::Solid(c) => c,
        Albedo::Checker { size, a, b } => {
            // World coordinates in f64: the checker is anchored to the world.
            let x = scene.origin.x + p.x as f64;
            let z = scene.origin.z + p.z as f64;
            let cell = (x / size).floor() as i64 + (z / size).floor() as i64;
            if cell.rem_euclid(2) == 0 { a } else { b }
        }
    }
}

/// A shadow query: if `origin + t dir` is unoccluded for `t < t_max`, the
/// light adds `contribution`.
#[derive(Clone, Copy, Debug)]
pub struct ShadowQuery {
    pub origin: Vec3A,
    pub dir: Vec3A,
    pub t_max: f32,
    pub contribution: Vec3,
}

/// A reflected or refracted ray and its weight relative to the parent.
#[derive(Clone, Copy, Debug)]
pub struct Secondary {
    pub origin: Vec3A,
    pub dir: Vec3A,
    pub weight: Vec3,
}

/// What one hit produces besides its shadow queries.
#[derive(Clone, Copy, Debug)]
pub struct Shaded {
    /// Emission and ambient terms.
    pub local: Vec3,
    pub reflected: Option<Secondary>,
    pub refracted: Option<Secondary>,
}

/// Relative shortening of a shadow ray towards a point light, so it stops
/// just before the light (a light is not a surface; this is not a
/// self-intersection epsilon).
const SHADOW_END: f32 = 1.0 - 1e-4;

/// Shades a hit of the unit-direction ray `d`. Calls `shadow` once per light
/// that can contribute, in light order.
#[inline]
pub fn shade(
    scene: &RenderScene,
    d: Vec3A,
    s: &Surface,
    stats: &mut RenderStats,
    mut shadow: impl FnMut(ShadowQuery),
) -> Shaded {
    let m = &scene.materials[s.material as usize];
    let front = d.dot(s.ng) < 0.0;
    // Normals facing the side the ray arrived from (two-sided shading).
    let (ng, ns) = if front { (s.ng, s.ns) } else { (-s.ng, -s.ns) };

    let mut local = match &m.emission_texture {
        Some(t) if m.emits() => m.emission * t.sample(&s.uv),
        _ => m.emission,
    };
    let lit = m.is_lit() && scene.plan.shadow_wave;
    let needs_albedo = lit || (m.ambient > 0.0 && scene.ambient_light != Vec3::ZERO);
    let base = if needs_albedo {
        albedo(scene, m, s)
    } else {
        Vec3::ZERO
    };
    if m.ambient > 0.0 {
        local += m.ambient * base * scene.ambient_light;
    }

    if lit {
        let diffuse = m.diffuse * FRAC_1_PI * base;
        for light in &scene.lights {
            let (wi, t_max, dir, e) = match *light {
                RenderLight::Directional {
                    to_light,
                    irradiance,
                } => (to_light, f32::INFINITY, to_light, irradiance),
                RenderLight::Point {
                    position,
                    intensity,
                } => {
                    let v = position - s.p;
                    let r2 = v.length_squared();
                    (v * r2.sqrt().recip(), SHADOW_END, v, intensity / r2)
                }
                RenderLight::Spot {
                    position,
                    direction,
                    intensity,
                    cos_inner,
                    cos_outer,
                } => {
                    let v = position - s.p;
                    let r2 = v.length_squared();
                    let wi = v * r2.sqrt().recip();
                    let c = direction.dot(-wi);
                    let f = ((c - cos_outer) / (cos_inner - cos_outer)).clamp(0.0, 1.0);
                    if f == 0.0 {
                        stats.shadow_skipped_dark += 1;
                        continue;
                    }
                    (wi, SHADOW_END, v, intensity * (f * f / r2))
                }
            };
            let cos = ns.dot(wi);
            if cos <= 0.0 || ng.dot(wi) <= 0.0 {
                stats.shadow_skipped_behind += 1;
                continue;
            }
            let mut contribution = diffuse * e * cos;
            if m.specular > 0.0 {
                let h = (wi - d).normalize();
                contribution += m.specular * ns.dot(h).max(0.0).powf(m.shininess) * e;
            }
            if contribution.max_element() <= 0.0 {
                stats.shadow_skipped_dark += 1;
                continue;
            }
            shadow(ShadowQuery {
                origin: offset_ray_origin(s.p, s.p_err, s.ng, wi),
                dir,
                t_max,
                contribution,
            });
        }
    }

    let mut kr = m.reflect;
    let mut kt = m.transmit;
    let mut refracted_dir = None;
    if m.fresnel || m.transmits() {
        // Entering through the outward normal's side, or leaving.
        let eta = if front { 1.0 / m.ior } else { m.ior };
        refracted_dir = if m.transmits() {
            refract(d, ns, eta)
        } else {
            None
        };
        if m.transmits() && refracted_dir.is_none() {
            // Total internal reflection: kt's share is reflected (with
            // Fresnel on, F = 1 and the reflection is the tint alone).
            stats.total_internal_reflections += 1;
            if !m.fresnel {
                kr += kt;
            }
            kt = Vec3::ZERO;
        } else if m.fresnel {
            let f = fresnel_dielectric(-d.dot(ns), eta);
            kr *= f;
            kt *= 1.0 - f;
        }
    }
    let reflected = (kr != Vec3::ZERO).then(|| {
        let r = reflect(d, ns);
        Secondary {
            origin: offset_ray_origin(s.p, s.p_err, s.ng, r),
            dir: r,
            weight: kr,
        }
    });
    let refracted = refracted_dir
        .filter(|_| kt != Vec3::ZERO)
        .map(|t| Secondary {
            origin: offset_ray_origin(s.p, s.p_err, s.ng, t),
            dir: t,
            weight: kt,
        });
    Shaded {
        local,
        reflected,
        refracted,
    }
}
