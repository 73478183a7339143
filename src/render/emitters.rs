//! Area lights at a lit hit (CONVENTIONS.md, "Emissive surfaces are area
//! lights"): the exact unoccluded irradiance, and shadow rays that weigh it
//! by visibility.
//!
//! For each area light j the hit gets `E_j = sum_t Le_t * F_t`, `F_t` the
//! exact projected solid angle of emitter t above the horizon
//! (`geom::irradiance`: Lambert's polygon formula, the sphere-cap formula).
//! Visibility comes from `light_samples` shadow rays, combined with `E_j`
//! as a ratio estimator (Heitz, Hill and McGuire 2018): sample i, drawn with
//! density p_i, has unshadowed weight `r_i = f_i / p_i` (f the Lambert
//! integrand), and carries `E_j * r_i / sum_k r_k` if it is unoccluded. A
//! point that sees all of the light gets exactly `E_j`, one that sees none
//! gets 0, whatever the sample count; only penumbrae are estimated.
//!
//! Samples pick an emitter with probability proportional to its exact
//! contribution `Le_t F_t`, then a direction uniformly in its solid angle
//! (Arvo's spherical triangles, a sphere's cone), on a stratified pattern
//! seeded by the hit itself, so images do not depend on threads or tiles.
//!
//! Bounded cost: each light's emitters sit in a small BVH. A node whose
//! box lies below the hit's horizon is pruned exactly. A light whose bound
//! `B_j` (its largest radiance times the solid angle of its bounding
//! sphere) is below `cutoff * sum_k B_k / lights`, or a node below
//! `cutoff * B_j * node size / light size`, is skipped: the skipped light is
//! at most `cutoff` of the bound on the hit's area lighting for the lights
//! and again for the nodes, so at most `2 cutoff` of it in all (`cutoff`
//! is `min_weight`, 1e-4 by default). Shadow rays stay `light_samples` per
//! light whatever its number of triangles.

use std::f64::consts::PI;

use glam::{DVec3, Vec3, Vec3A};

use super::scene::{AreaEstimator, AreaLight, EmitterNode, EmitterShape, RenderScene};
use super::shade::{SHADOW_END, ShadowQuery};
use super::stats::RenderStats;
use crate::geom::irradiance;
use crate::geom::offset::offset_ray_origin;
use crate::geom::sampling::{self, SphericalTriangle, hash};

/// One worker's reusable buffers for area lights (nothing is allocated per
/// hit once they have grown).
#[derive(Debug, Default)]
pub struct AreaScratch {
    /// Per area light: its bound at the hit.
    bounds: Vec<f64>,
    /// The emitters that contribute.
    emitters: Vec<Gathered>,
    /// Samples before their weights are normalised.
    samples: Vec<Pending>,
    /// The last hit's shadow queries ([`area_light_queries`]).
    queries: Vec<ShadowQuery>,
}

impl AreaScratch {
    /// The shadow queries [`area_light_queries`] made for the last hit, in
    /// order.
    #[inline]
    pub fn queries(&self) -> &[ShadowQuery] {
        &self.queries
    }
}

/// An emitter, or a flat patch of them, that lights the hit.
#[derive(Clone, Copy, Debug)]
struct Gathered {
    /// An emitter, or with `patch` a node whose patch is seen whole.
    index: u32,
    patch: bool,
    /// Its exact projected solid angle at the hit.
    f: f64,
    /// The running sum of selection weights, this one's included.
    cumulative: f64,
    /// Its spherical triangle, prepared the first time a sample lands on it.
    prepared: Option<Option<SphericalTriangle>>,
}

#[derive(Clone, Copy, Debug)]
struct Pending {
    dir: Vec3A,
    t_max: f32,
    /// `f / p`, 0 when the direction is below the horizon.
    ratio: f64,
    /// Whether a shadow ray can leave the surface that way.
    above: bool,
}

/// The lit hit: position and error bound, normals facing the viewer, the
/// viewing direction, and its material's response.
#[derive(Clone, Copy, Debug)]
pub struct LitHit {
    pub p: Vec3A,
    pub p_err: Vec3A,
    pub ng: Vec3A,
    pub ns: Vec3A,
    /// The incoming ray's unit direction.
    pub d: Vec3A,
    /// `kd * albedo / pi`.
    pub diffuse: Vec3,
    pub specular: f32,
    pub shininess: f32,
    /// Blended coverage (1 for opaque surfaces).
    pub coverage: f32,
}

/// The hit's own seed for the sample pattern: a hash of where it is and
/// where the ray came from.
fn seed(h: &LitHit) -> u32 {
    let mut s = 0x2545_f491;
    for v in [h.p, h.d] {
        for c in v.to_array() {
            s = hash(s ^ c.to_bits());
        }
    }
    s
}

/// An upper bound on a node's projected solid angle at `x` (normal `n`):
/// 0 below the horizon, else that of its box's bounding sphere.
fn node_bound(node: &EmitterNode, x: DVec3, n: DVec3) -> f64 {
    let (lo, hi) = (node.min.as_dvec3() - x, node.max.as_dvec3() - x);
    // The box corner furthest along n: below the horizon, so is the box.
    let far = DVec3::select(n.cmpge(DVec3::ZERO), hi, lo);
    if n.dot(far) <= 0.0 {
        return 0.0;
    }
    let c = (lo + hi) * 0.5;
    let r2 = (hi - lo).length_squared() * 0.25;
    let d2 = c.length_squared();
    let omega = if d2 <= r2 {
        PI
    } else {
        let sin2 = r2 / d2;
        (2.0 * PI * sin2 / (1.0 + (1.0 - sin2).sqrt())).min(PI)
    };
    omega * node.radiance_max as f64
}

/// The exact projected solid angle of `shape` at `x`, front side only.
fn exact(shape: &EmitterShape, x: DVec3, n: DVec3) -> f64 {
    match *shape {
        EmitterShape::Triangle(v) => {
            let v = v.map(|p| p.as_dvec3() - x);
            let front = (v[1] - v[0]).cross(v[2] - v[0]);
            // The point must lie on the emitting side.
            if front.dot(v[0]) >= 0.0 {
                return 0.0;
            }
            irradiance::polygon(n, &v)
        }
        EmitterShape::Sphere { center, radius } => {
            irradiance::sphere(n, center.as_dvec3() - x, radius as f64)
        }
    }
}

/// A direction toward emitter `g` from `x`, its solid angle, and the
/// distance to the emitter along it.
fn sample(
    area: &super::scene::AreaLights,
    g: &mut Gathered,
    x: DVec3,
    u: [f64; 2],
) -> Option<(DVec3, f64, f64)> {
    match area.emitters[g.index as usize].shape {
        EmitterShape::Triangle(v) => {
            let v = v.map(|p| p.as_dvec3() - x);
            let t = (*g.prepared.get_or_insert_with(|| SphericalTriangle::new(v)))?;
            let dir = t.sample(u)?;
            let front = (v[1] - v[0]).cross(v[2] - v[0]);
            let dist = v[0].dot(front) / dir.dot(front);
            (dist > 0.0 && dist.is_finite()).then_some((dir, t.solid_angle, dist))
        }
        EmitterShape::Sphere { center, radius } => {
            let c = center.as_dvec3() - x;
            let r = radius as f64;
            let s = sampling::cone(c, r, u)?;
            let b = s.dir.dot(c);
            let disc = (b * b - (c.length_squared() - r * r)).max(0.0);
            Some((s.dir, s.solid_angle, b - disc.sqrt()))
        }
    }
}

/// Makes the area-light shadow queries of `hit`, one per ray, lights in
/// order, into `scratch` ([`AreaScratch::queries`]).
///
/// They are listed rather than handed to a closure: a closure passed by
/// reference to a function that is not inlined has to live in memory, and
/// the shading loop then read what it holds (the batches it pushes to)
/// from there again and again. Listing them took 2% off the classic
/// scene's instructions, though it has no area light at all.
pub fn area_light_queries(
    scene: &RenderScene,
    hit: &LitHit,
    stats: &mut RenderStats,
    scratch: &mut AreaScratch,
) {
    let mut queries = std::mem::take(&mut scratch.queries);
    queries.clear();
    let shadow = &mut |q| queries.push(q);
    let area = &scene.area_lights;
    let x = hit.p.as_dvec3();
    let n = hit.ns.as_dvec3();
    scratch.bounds.clear();
    let mut total = 0.0;
    for light in &area.lights {
        let b = node_bound(&area.nodes[light.root as usize], x, n);
        scratch.bounds.push(b);
        total += b;
    }
    let light_cut = area.cutoff as f64 * total / area.lights.len() as f64;
    let seed = seed(hit);
    for (j, light) in area.lights.iter().enumerate() {
        let seed = hash(seed ^ (j as u32).wrapping_add(1));
        if area.estimator == AreaEstimator::AreaSampling {
            area_sampling(scene, light, hit, seed, shadow);
            continue;
        }
        let b = scratch.bounds[j];
        if b <= 0.0 {
            stats.area_skipped_behind += 1;
            continue;
        }
        if b < light_cut {
            stats.area_skipped_negligible += 1;
            continue;
        }
        let irradiance = gather(scene, light, b, x, n, stats, scratch);
        if irradiance.max_element() <= 0.0 {
            stats.area_skipped_behind += 1;
            continue;
        }
        trace_samples(scene, light, hit, irradiance, seed, scratch, shadow);
    }
    scratch.queries = queries;
}

/// The projected solid angle of a flat patch at `x` when the point sees it
/// whole (in front of every triangle, all of it above the horizon): the
/// boundary's Lambert sum. `None` when it does not: the caller descends.
fn whole_patch(
    patch: &super::scene::FlatPatch,
    node: &EmitterNode,
    edges: &[[Vec3A; 2]],
    x: DVec3,
    n: DVec3,
) -> Option<f64> {
    let front = patch.normal.as_dvec3().dot(x) - patch.plane_max as f64;
    if front <= patch.margin as f64 {
        return None;
    }
    // The box corner lowest along n must be above the horizon.
    let (lo, hi) = (node.min.as_dvec3() - x, node.max.as_dvec3() - x);
    if n.dot(DVec3::select(n.cmpge(DVec3::ZERO), lo, hi)) <= 0.0 {
        return None;
    }
    let mut sum = 0.0;
    for [a, b] in &edges[patch.edges as usize..(patch.edges + patch.edge_count) as usize] {
        sum += irradiance::edge(n, a.as_dvec3() - x, b.as_dvec3() - x);
    }
    Some((-0.5 * sum).max(0.0))
}

/// Walks `light`'s tree and lists the emitters that light `x`, with their
/// exact projected solid angles; returns the exact unoccluded irradiance.
fn gather(
    scene: &RenderScene,
    light: &AreaLight,
    bound: f64,
    x: DVec3,
    n: DVec3,
    stats: &mut RenderStats,
    scratch: &mut AreaScratch,
) -> DVec3 {
    let area = &scene.area_lights;
    let node_cut = area.cutoff as f64 * bound / light.size as f64;
    scratch.emitters.clear();
    let mut irradiance = DVec3::ZERO;
    let mut selection = 0.0;
    // A median-split tree over at most 2^32 emitters is < 40 levels deep.
    let mut stack = [0u32; 64];
    stack[0] = light.root;
    let mut top = 1;
    while top > 0 {
        top -= 1;
        let index = stack[top];
        let node = &area.nodes[index as usize];
        let b = node_bound(node, x, n);
        if b <= 0.0 {
            continue;
        }
        if b < node_cut * node.size as f64 {
            stats.area_skipped_negligible += 1;
            continue;
        }
        if let Some(patch) = &node.flat
            && let Some(f) = whole_patch(patch, node, &area.edges, x, n)
        {
            if f > 0.0 {
                let le = patch.radiance.as_dvec3();
                irradiance += le * f;
                selection += le.element_sum() * f;
                scratch.emitters.push(Gathered {
                    index,
                    patch: true,
                    f,
                    cumulative: selection,
                    prepared: None,
                });
            }
            continue;
        }
        if node.count == 0 {
            // The first child is the next node, the second `first`; the
            // first is walked first.
            stack[top] = node.first;
            stack[top + 1] = index + 1;
            top += 2;
            continue;
        }
        for i in node.first..node.first + node.count {
            let e = &area.emitters[i as usize];
            let f = exact(&e.shape, x, n);
            if f > 0.0 {
                let le = e.radiance.as_dvec3();
                irradiance += le * f;
                selection += le.element_sum() * f;
                scratch.emitters.push(Gathered {
                    index: i,
                    patch: false,
                    f,
                    cumulative: selection,
                    prepared: None,
                });
            }
        }
    }
    irradiance
}

/// Draws `light_samples` directions over the gathered emitters, and emits a
/// shadow query for each that leaves the surface, weighted by the ratio
/// estimator.
fn trace_samples(
    scene: &RenderScene,
    light: &AreaLight,
    hit: &LitHit,
    irradiance: DVec3,
    seed: u32,
    scratch: &mut AreaScratch,
    shadow: &mut impl FnMut(ShadowQuery),
) {
    let area = &scene.area_lights;
    let x = hit.p.as_dvec3();
    let n = hit.ns.as_dvec3();
    let ng = hit.ng.as_dvec3();
    let total = scratch.emitters.last().map_or(0.0, |e| e.cumulative);
    let count = area.samples.max(1);
    scratch.samples.clear();
    let mut sum = 0.0;
    for i in 0..count {
        let [u0, u1] = sampling::stratified(i, count, seed);
        // The emitter: by its share of the light, u0 remapped within it.
        let target = u0 * total;
        let k = scratch
            .emitters
            .partition_point(|e| e.cumulative <= target)
            .min(scratch.emitters.len() - 1);
        let previous = if k == 0 {
            0.0
        } else {
            scratch.emitters[k - 1].cumulative
        };
        let g = &mut scratch.emitters[k];
        let f = g.f;
        let weight = g.cumulative - previous;
        let mut u0 = ((target - previous) / weight).clamp(0.0, 1.0 - f64::EPSILON);
        // In a patch: a triangle by area, u0 remapped again; p gains the
        // factor A_t / A_patch.
        let mut area_share = 1.0;
        let mut entry = *g;
        if g.patch {
            let node = &area.nodes[g.index as usize];
            let (start, end) = (node.start as usize, (node.start + node.size) as usize);
            // `area_sums` run over the light's emitters from `light.first`.
            let base = if start == light.first as usize {
                0.0
            } else {
                area.area_sums[start - 1]
            };
            let sums = &area.area_sums[start..end];
            let patch_area = sums[sums.len() - 1] - base;
            let target = base + (u0 as f32) * patch_area;
            let t = sums.partition_point(|&a| a <= target).min(sums.len() - 1);
            let below = if t == 0 { base } else { sums[t - 1] };
            let a_t = sums[t] - below;
            u0 = (((target - below) / a_t) as f64).clamp(0.0, 1.0 - f64::EPSILON);
            area_share = (a_t / patch_area) as f64;
            entry = Gathered {
                index: (start + t) as u32,
                patch: false,
                f,
                cumulative: g.cumulative,
                prepared: None,
            };
        }
        let sampled = sample(area, if g.patch { &mut entry } else { g }, x, [u0, u1]);
        let Some((dir, solid_angle, t)) = sampled else {
            continue;
        };
        let cos = n.dot(dir);
        if cos <= 0.0 {
            continue;
        }
        // f / p, f = sum(Le) cos and p = (weight / total) (A_t / A_patch) /
        // solid_angle.
        let ratio = cos * solid_angle * total / (f * area_share);
        sum += ratio;
        scratch.samples.push(Pending {
            dir: dir.as_vec3a(),
            t_max: (t * SHADOW_END as f64) as f32,
            ratio,
            above: ng.dot(dir) > 0.0,
        });
    }
    if sum <= 0.0 {
        return;
    }
    let e = irradiance.as_vec3() * hit.coverage;
    for p in &scratch.samples {
        if !p.above {
            continue;
        }
        let share = (p.ratio / sum) as f32;
        let mut response = hit.diffuse;
        if hit.specular > 0.0 {
            let h = (p.dir - hit.d).normalize();
            response += hit.specular * hit.ns.dot(h).max(0.0).powf(hit.shininess);
        }
        let contribution = response * e * share;
        if contribution.max_element() <= 0.0 {
            continue;
        }
        shadow(ShadowQuery {
            origin: offset_ray_origin(hit.p, hit.p_err, hit.ng, p.dir),
            dir: p.dir,
            t_max: p.t_max,
            contribution,
            area: true,
        });
    }
}

/// The baseline estimator: `light_samples` points uniform over the light's
/// area (a sphere's whole surface), each adding `Le cos cos' A / (r^2 n)`
/// if unoccluded; no exact term.
fn area_sampling(
    scene: &RenderScene,
    light: &AreaLight,
    hit: &LitHit,
    seed: u32,
    shadow: &mut impl FnMut(ShadowQuery),
) {
    let area = &scene.area_lights;
    let first = light.first as usize;
    let sums = &area.area_sums[first..first + light.size as usize];
    let total = *sums.last().expect("a light has an emitter");
    let count = area.samples.max(1);
    let x = hit.p.as_dvec3();
    for i in 0..count {
        let [u0, u1] = sampling::stratified(i, count, seed);
        let target = (u0 as f32) * total;
        let k = sums.partition_point(|&s| s <= target).min(sums.len() - 1);
        let e = &area.emitters[first + k];
        let below = if k == 0 { 0.0 } else { sums[k - 1] };
        let a = ((target - below) / (sums[k] - below)).clamp(0.0, 1.0) as f64;
        let (q, normal) = match e.shape {
            EmitterShape::Triangle([p0, p1, p2]) => {
                // Uniform on the triangle: the square-root warp.
                let s = a.sqrt();
                let (b1, b2) = (1.0 - s, u1 * s);
                let [p0, p1, p2] = [p0, p1, p2].map(|p| p.as_dvec3());
                let q = p0 * b1 + p1 * (1.0 - b1 - b2) + p2 * b2;
                (q, (p1 - p0).cross(p2 - p0).normalize())
            }
            EmitterShape::Sphere { center, radius } => {
                let z = 1.0 - 2.0 * a;
                let r = (1.0 - z * z).max(0.0).sqrt();
                let phi = 2.0 * PI * u1;
                let n = DVec3::new(r * phi.cos(), z, r * phi.sin());
                (center.as_dvec3() + n * radius as f64, n)
            }
        };
        let v = q - x;
        let r2 = v.length_squared();
        let w = v / r2.sqrt();
        let (cos, cos_l) = (hit.ns.as_dvec3().dot(w), -normal.dot(w));
        if cos <= 0.0 || cos_l <= 0.0 || hit.ng.as_dvec3().dot(w) <= 0.0 {
            continue;
        }
        let dir = w.as_vec3a();
        let e_i = e.radiance * (cos * cos_l * total as f64 / (r2 * count as f64)) as f32;
        let mut response = hit.diffuse;
        if hit.specular > 0.0 {
            let h = (dir - hit.d).normalize();
            response += hit.specular * hit.ns.dot(h).max(0.0).powf(hit.shininess);
        }
        shadow(ShadowQuery {
            origin: offset_ray_origin(hit.p, hit.p_err, hit.ng, dir),
            dir,
            t_max: (r2.sqrt() * SHADOW_END as f64) as f32,
            contribution: response * e_i * hit.coverage,
            area: true,
        });
    }
}
