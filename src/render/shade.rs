//! Whitted shading at one hit (CONVENTIONS.md, "The Whitted model"):
//!
//! `L = Le + ka albedo Ia + sum_j [kd albedo/pi E_j vis_j + highlight_j]
//!      + kr L(reflected) + kt L(refracted)`
//!
//! [`shade`] computes the local terms, emits one shadow query per light that
//! can contribute (and `light_samples` per area light, `render::emitters`),
//! and then the weighted reflection and refraction rays. [`visibility`]
//! answers a shadow query, opaque or (opted in) through transmissive
//! surfaces.
//! The wave loop and the recursive reference integrator both call it, so they
//! differ only in how they order the work.

use std::f32::consts::FRAC_1_PI;

use glam::{Vec3, Vec3A};

use super::emitters::{AreaScratch, LitHit, area_light_queries};
use super::scene::{RenderLight, RenderScene};
use super::stats::RenderStats;
use super::surface::{Surface, albedo, alpha, surface};
use super::trace::{intersect, occluded};
use crate::geom::offset::{RayOrigins, offset_ray_origin};
use crate::geom::optics::{fresnel_dielectric, reflect, refract};
use crate::geom::simd::Simd;
use crate::material::AlphaMode;
use crate::settings::RenderSettings;

/// A shadow query: if `origin + t dir` is unoccluded for `t < t_max`, the
/// light adds `contribution`.
#[derive(Clone, Copy, Debug)]
pub struct ShadowQuery {
    pub origin: Vec3A,
    pub dir: Vec3A,
    pub t_max: f32,
    pub contribution: Vec3,
    /// Toward an area light (counted apart from point-like lights).
    pub area: bool,
}

/// A reflected or refracted ray and its weight relative to the parent.
#[derive(Clone, Copy, Debug)]
pub struct Secondary {
    pub origin: Vec3A,
    pub dir: Vec3A,
    pub weight: Vec3,
}

/// What rules a secondary ray out, the same for the wave loop and the
/// recursive reference: a depth beyond `max_depth`, or a path weight below
/// `cull` in every channel.
#[derive(Clone, Copy, Debug)]
pub struct SpawnRules {
    pub max_depth: u32,
    pub cull: f32,
}

impl SpawnRules {
    /// The rules for paths that start with weight `sample_weight` (a
    /// sample's share of its pixel): `min_weight` is relative to a sample.
    pub fn for_sample(settings: &RenderSettings, sample_weight: f32) -> Self {
        Self {
            max_depth: settings.max_depth,
            cull: settings.min_weight * sample_weight,
        }
    }

    /// The path weight of `ray`, spawned by a ray at `depth` of path weight
    /// `parent`, or `None` (counted in `stats`) when the rules rule it out.
    #[inline]
    pub fn admit(
        &self,
        ray: &Secondary,
        depth: u32,
        parent: Vec3,
        stats: &mut RenderStats,
    ) -> Option<Vec3> {
        if depth + 1 > self.max_depth {
            stats.culled_depth += 1;
            return None;
        }
        let weight = parent * ray.weight;
        if weight.max_element() < self.cull {
            stats.culled_weight += 1;
            return None;
        }
        Some(weight)
    }
}

/// Which of a hit's secondary rays [`shade`] spawns.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Spawned {
    Reflected,
    Refracted,
    /// Through a blended surface: the unbent continuation of the ray, with
    /// weight 1 - alpha (traced in the refraction wave).
    Passed,
}

/// Relative shortening of a shadow ray towards a point light, so it stops
/// just before the light (a light is not a surface; this is not a
/// self-intersection epsilon).
pub(super) const SHADOW_END: f32 = 1.0 - 1e-4;

/// Shades a hit of the unit-direction ray `d`; returns its emission and
/// ambient terms. Calls `shadow` once per light that can contribute, in
/// light order, then for each area light's samples; then `spawn` with each
/// secondary ray of nonzero weight (and `stats`, for the caller's spawn
/// rules), in the order reflected, refracted, passed. Handing the rays on
/// as they are made, rather than as a returned set of options, keeps the
/// wave loop from writing and reading back three rays per hit. Always
/// inlined, as [`surface`] is, for the shading stage's AVX2 build; `isa`
/// is the build's instruction set (a checker's floor is one instruction in
/// the AVX2 build).
///
/// With `PLAIN`, the paths for blended surfaces, textured emitters and
/// area lights are left out of the build, for frames that have none
/// ([`RenderScene::plain_shading`]): on those, the same answers. (Built
/// with them, the wave loop's shading stage took 4.5% more of the classic
/// scene's instructions, 3.6% more of glass_floor's, where the larger code
/// kept fewer values in registers.)
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn shade<const PLAIN: bool>(
    isa: impl Simd,
    scene: &RenderScene,
    d: Vec3A,
    s: &Surface,
    stats: &mut RenderStats,
    scratch: &mut AreaScratch,
    mut shadow: impl FnMut(ShadowQuery),
    mut spawn: impl FnMut(&mut RenderStats, Spawned, Secondary),
) -> Vec3 {
    debug_assert!(!PLAIN || scene.plain_shading);
    let m = &scene.materials[s.material as usize];
    let front = d.dot(s.ng) < 0.0;
    // Normals facing the side the ray arrived from (two-sided shading).
    let (ng, ns) = if front { (s.ng, s.ns) } else { (-s.ng, -s.ns) };

    // A blended surface covers `coverage` of the ray; the rest passes.
    let coverage = match m.alpha_mode {
        AlphaMode::Blend if !PLAIN => alpha(m, &s.uv, s.alpha).clamp(0.0, 1.0),
        _ => 1.0,
    };
    // Colours are worked in `Vec3A`, four lanes, one vector operation
    // each: the same per-channel rounding as `Vec3`'s three scalar ones.
    let lanes = Vec3A::from;
    // Emitters emit from their front side only (CONVENTIONS.md).
    let mut local = match &m.emission_texture {
        _ if !front => Vec3A::ZERO,
        Some(t) if !PLAIN && m.emits() => lanes(m.emission * t.sample(&s.uv)),
        _ => lanes(m.emission),
    };
    let area_lit = !PLAIN && !scene.area_lights.lights.is_empty();
    let lit = m.is_lit() && (scene.shadows || area_lit);
    let needs_albedo = lit || (m.ambient > 0.0 && scene.ambient_light != Vec3::ZERO);
    let base = if needs_albedo {
        lanes(albedo(isa, scene, m, s))
    } else {
        Vec3A::ZERO
    };
    if m.ambient > 0.0 {
        local += m.ambient * base * lanes(scene.ambient_light);
    }
    if coverage < 1.0 {
        local *= coverage;
    }

    let diffuse = m.diffuse * FRAC_1_PI * base;
    // Where the shadow and secondary rays leave from.
    let origins = RayOrigins::new(s.p, s.p_err, s.ng);
    if lit && scene.shadows {
        for light in &scene.lights {
            let (wi, t_max, dir, e) = match *light {
                RenderLight::Directional {
                    direction,
                    irradiance,
                } => (-direction, f32::INFINITY, -direction, lanes(irradiance)),
                RenderLight::Point {
                    position,
                    intensity,
                } => {
                    let v = position - s.p;
                    let r2 = v.length_squared();
                    (v * r2.sqrt().recip(), SHADOW_END, v, lanes(intensity) / r2)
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
                    (wi, SHADOW_END, v, lanes(intensity) * (f * f / r2))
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
            if coverage < 1.0 {
                contribution *= coverage;
            }
            // `Vec3`'s maximum: its comparisons, not SSE's `max`.
            if Vec3::from(contribution).max_element() <= 0.0 {
                stats.shadow_skipped_dark += 1;
                continue;
            }
            shadow(ShadowQuery {
                origin: origins.toward(wi),
                dir,
                t_max,
                contribution: contribution.into(),
                area: false,
            });
        }
    }
    if lit && area_lit {
        let hit = LitHit {
            p: s.p,
            p_err: s.p_err,
            ng,
            ns,
            d,
            diffuse: diffuse.into(),
            specular: m.specular,
            shininess: m.shininess,
            coverage,
        };
        area_light_queries(scene, &hit, stats, scratch);
        for &q in scratch.queries() {
            shadow(q);
        }
    }

    let mut kr = lanes(m.reflect);
    let mut kt = lanes(m.transmit);
    // `m.transmits()`, from the vector already loaded.
    let transmits = kt != Vec3A::ZERO;
    let mut refracted_dir = None;
    if m.fresnel || transmits {
        // Entering through the outward normal's side, or leaving.
        let eta = if front { 1.0 / m.ior } else { m.ior };
        refracted_dir = if transmits { refract(d, ns, eta) } else { None };
        if transmits && refracted_dir.is_none() {
            // Total internal reflection: kt's share is reflected (with
            // Fresnel on, F = 1 and the reflection is the tint alone).
            stats.total_internal_reflections += 1;
            if !m.fresnel {
                kr += kt;
            }
            kt = Vec3A::ZERO;
        } else if m.fresnel {
            let f = fresnel_dielectric(-d.dot(ns), eta);
            kr *= f;
            kt *= 1.0 - f;
        }
    }
    if coverage < 1.0 {
        kr *= coverage;
        kt *= coverage;
    }
    if kr != Vec3A::ZERO {
        let r = reflect(d, ns);
        let ray = Secondary {
            origin: origins.toward(r),
            dir: r,
            weight: kr.into(),
        };
        spawn(stats, Spawned::Reflected, ray);
    }
    if let Some(t) = refracted_dir.filter(|_| kt != Vec3A::ZERO) {
        let ray = Secondary {
            origin: origins.toward(t),
            dir: t,
            weight: kt.into(),
        };
        spawn(stats, Spawned::Refracted, ray);
    }
    if coverage < 1.0 {
        let ray = Secondary {
            origin: origins.toward(d),
            dir: d,
            weight: Vec3::splat(1.0 - coverage),
        };
        spawn(stats, Spawned::Passed, ray);
    }
    local.into()
}

/// Most surfaces a transmissive shadow ray crosses before it is taken as
/// blocked.
const MAX_CROSSINGS: u32 = 64;

/// What reaches the end of the shadow ray `origin + t dir`, `t < t_max`:
/// 1 where nothing is in the way, 0 where something blocks it. With
/// `transmissive_shadows`, a transmissive or blended surface lets through
/// its kt at the crossing angle (the tint times 1 - F, F the exact Fresnel
/// reflectance, 0 under total internal reflection) and a blended one also
/// its uncovered 1 - alpha; the ray goes on unbent.
pub fn visibility(scene: &RenderScene, origin: Vec3A, dir: Vec3A, t_max: f32) -> Vec3 {
    if !scene.transmissive_shadows {
        return if occluded(scene, origin, dir, t_max) {
            Vec3::ZERO
        } else {
            Vec3::ONE
        };
    }
    let unit = dir.normalize();
    let mut through = Vec3::ONE;
    let mut o = origin;
    let mut t_left = t_max;
    for _ in 0..MAX_CROSSINGS {
        let hit = intersect(scene, o, dir, t_left);
        if !hit.is_hit() {
            return through;
        }
        let s = surface(scene, o, dir, &hit);
        let m = &scene.materials[s.material as usize];
        let coverage = match m.alpha_mode {
            AlphaMode::Blend => alpha(m, &s.uv, s.alpha).clamp(0.0, 1.0),
            _ => 1.0,
        };
        let kt = if m.transmits() {
            let front = unit.dot(s.ng) < 0.0;
            let ns = if front { s.ns } else { -s.ns };
            let eta = if front { 1.0 / m.ior } else { m.ior };
            if refract(unit, ns, eta).is_none() {
                Vec3::ZERO
            } else if m.fresnel {
                m.transmit * (1.0 - fresnel_dielectric(-unit.dot(ns), eta))
            } else {
                m.transmit
            }
        } else {
            Vec3::ZERO
        };
        through *= Vec3::splat(1.0 - coverage) + coverage * kt;
        if through.max_element() <= 0.0 {
            return Vec3::ZERO;
        }
        o = offset_ray_origin(s.p, s.p_err, s.ng, dir);
        t_left -= hit.t;
        if t_left <= 0.0 {
            return through;
        }
    }
    Vec3::ZERO
}
