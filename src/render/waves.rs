//! The breadth-first Whitted wave loop of one tile.
//!
//! camera rays -> loop { intersect -> shade -> shadow any-hit -> next wave }
//!
//! Whitted's model is linear in the reflected and refracted radiance, so the
//! recursion flattens into independent weighted rays: each hit adds
//! `weight * local` to its pixel and spawns children of weight
//! `weight * kr` and `weight * kt`. Contributions reach the tile's pixels in
//! a fixed order (wave by wave, ray by ray), so an image is bit-identical
//! whatever the number of threads.

use glam::{Vec3, Vec3A};

use super::camera;
use super::rays::{HitBatch, RayKind, ShadowBatch, Wave};
use super::scene::RenderScene;
use super::shade::{Secondary, shade, surface};
use super::stats::RenderStats;
use super::trace::{Hit, intersect, occluded};
use crate::settings::RenderSettings;

/// A rectangle of pixels.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Tile {
    pub x0: u32,
    pub y0: u32,
    pub width: u32,
    pub height: u32,
}

/// One worker's buffers, reused tile after tile.
pub struct Workspace {
    current: Wave,
    next: Wave,
    hits: HitBatch,
    shadows: ShadowBatch,
}

impl Workspace {
    pub fn new(rays_per_tile: usize) -> Self {
        Self {
            current: Wave::with_capacity(rays_per_tile),
            next: Wave::with_capacity(rays_per_tile),
            hits: HitBatch::with_capacity(rays_per_tile),
            shadows: ShadowBatch::with_capacity(rays_per_tile),
        }
    }
}

/// Tile side for `k x k` samples per pixel: about a thousand camera rays.
pub fn tile_size(k: u32) -> u32 {
    (32 / k).max(4)
}

/// Sees each wave before it is traced and each batch of shadow rays, for
/// tools that record rays (benchmarks' frozen ray sets). Called once per
/// wave, never per ray.
pub trait WaveObserver {
    fn wave(&mut self, wave: &Wave);
    fn shadows(&mut self, shadows: &ShadowBatch);
}

/// Renders `tile` on the regular k x k sub-pixel grid into `out`
/// (row-major, `tile.width * tile.height`).
pub fn render_tile(
    scene: &RenderScene,
    settings: &RenderSettings,
    tile: Tile,
    ws: &mut Workspace,
    out: &mut [Vec3],
    stats: &mut RenderStats,
) {
    render_tile_observed(scene, settings, tile, ws, out, stats, None);
}

/// [`render_tile`], showing every wave to `observer`.
#[allow(clippy::too_many_arguments)]
pub fn render_tile_observed(
    scene: &RenderScene,
    settings: &RenderSettings,
    tile: Tile,
    ws: &mut Workspace,
    out: &mut [Vec3],
    stats: &mut RenderStats,
    observer: Option<&mut dyn WaveObserver>,
) {
    out.fill(Vec3::ZERO);
    let k = settings.grid_size();
    let samples = (0..tile.height).flat_map(move |y| {
        (0..tile.width).flat_map(move |x| {
            (0..k * k).map(move |ab| {
                let (fx, fy) = camera::sample_position(tile.x0 + x, tile.y0 + y, ab % k, ab / k, k);
                (fx, fy, y * tile.width + x)
            })
        })
    });
    let weight = 1.0 / (k * k) as f32;
    trace_samples_observed(scene, settings, samples, weight, ws, out, stats, observer);
    for p in out.iter_mut() {
        if !p.is_finite() {
            stats.non_finite_pixels += 1;
            *p = Vec3::ZERO;
        }
    }
}

/// Traces camera rays through film points `(fx, fy)` (in pixels) and runs
/// the wave loop until every queue is empty; each sample adds
/// `weight * radiance` to `out[slot]`. Rays are culled below
/// `min_weight * weight`, so `min_weight` is relative to one sample.
pub fn trace_samples(
    scene: &RenderScene,
    settings: &RenderSettings,
    samples: impl IntoIterator<Item = (f32, f32, u32)>,
    weight: f32,
    ws: &mut Workspace,
    out: &mut [Vec3],
    stats: &mut RenderStats,
) {
    trace_samples_observed(scene, settings, samples, weight, ws, out, stats, None);
}

#[allow(clippy::too_many_arguments)]
fn trace_samples_observed(
    scene: &RenderScene,
    settings: &RenderSettings,
    samples: impl IntoIterator<Item = (f32, f32, u32)>,
    weight: f32,
    ws: &mut Workspace,
    out: &mut [Vec3],
    stats: &mut RenderStats,
    mut observer: Option<&mut dyn WaveObserver>,
) {
    let inv_w = 1.0 / settings.width as f32;
    let inv_h = 1.0 / settings.height as f32;
    let sample_weight = Vec3::splat(weight);
    let cull = settings.min_weight * weight;

    ws.current.clear();
    for (fx, fy, slot) in samples {
        let d = camera::direction(&scene.camera, fx, fy, inv_w, inv_h);
        ws.current.rays.push(Vec3A::ZERO, d, f32::INFINITY);
        ws.current
            .paths
            .push(slot, sample_weight, 0, RayKind::Camera);
    }

    while !ws.current.is_empty() {
        stats.waves += 1;
        let Workspace {
            current,
            next,
            hits,
            shadows,
        } = ws;
        if let Some(o) = observer.as_deref_mut() {
            o.wave(current);
        }
        intersect_stage(scene, current, hits, stats);
        shade_stage(
            scene, settings, cull, current, hits, next, shadows, out, stats,
        );
        if let Some(o) = observer.as_deref_mut() {
            o.shadows(shadows);
        }
        shadow_stage(scene, shadows, out, stats);
        std::mem::swap(&mut ws.current, &mut ws.next);
        ws.next.clear();
    }
}

fn intersect_stage(scene: &RenderScene, wave: &Wave, hits: &mut HitBatch, stats: &mut RenderStats) {
    hits.clear();
    let rays = &wave.rays;
    for i in 0..wave.len() {
        match wave.paths.kind[i] {
            RayKind::Camera => stats.camera_rays += 1,
            RayKind::Reflection => stats.reflection_rays += 1,
            RayKind::Refraction => stats.refraction_rays += 1,
        }
        let h = intersect(scene, rays.origin(i), rays.direction(i), rays.t_max[i]);
        hits.t.push(h.t);
        hits.instance.push(h.instance);
        hits.prim.push(h.prim);
        hits.u.push(h.u);
        hits.v.push(h.v);
    }
}

/// What rules a secondary ray out.
#[derive(Clone, Copy)]
struct SpawnRules {
    max_depth: u32,
    /// Path weight below which a ray is culled.
    cull: f32,
}

/// Queues a secondary ray unless depth or weight rules it out.
#[inline]
#[allow(clippy::too_many_arguments)]
fn spawn(
    next: &mut Wave,
    rules: SpawnRules,
    ray: Option<Secondary>,
    kind: RayKind,
    pixel: u32,
    parent_weight: Vec3,
    depth: u8,
    stats: &mut RenderStats,
) {
    let Some(ray) = ray else { return };
    if depth as u32 + 1 > rules.max_depth {
        stats.culled_depth += 1;
        return;
    }
    let weight = parent_weight * ray.weight;
    if weight.max_element() < rules.cull {
        stats.culled_weight += 1;
        return;
    }
    next.rays.push(ray.origin, ray.dir, f32::INFINITY);
    next.paths.push(pixel, weight, depth + 1, kind);
}

#[allow(clippy::too_many_arguments)]
fn shade_stage(
    scene: &RenderScene,
    settings: &RenderSettings,
    cull: f32,
    wave: &Wave,
    hits: &HitBatch,
    next: &mut Wave,
    shadows: &mut ShadowBatch,
    out: &mut [Vec3],
    stats: &mut RenderStats,
) {
    shadows.clear();
    let rules = SpawnRules {
        max_depth: settings.max_depth,
        cull,
    };
    for i in 0..wave.len() {
        let pixel = wave.paths.pixel[i];
        let weight = wave.paths.weight(i);
        if hits.instance[i] == super::trace::NO_HIT {
            out[pixel as usize] += weight * scene.background;
            continue;
        }
        let hit = Hit {
            t: hits.t[i],
            instance: hits.instance[i],
            prim: hits.prim[i],
            u: hits.u[i],
            v: hits.v[i],
        };
        let o = wave.rays.origin(i);
        let d = wave.rays.direction(i);
        let s = surface(scene, o, d, &hit);
        let shaded = shade(scene, d, &s, stats, |q| {
            shadows.rays.push(q.origin, q.dir, q.t_max);
            shadows.contribution.push(weight * q.contribution);
            shadows.pixel.push(pixel);
        });
        out[pixel as usize] += weight * shaded.local;
        let depth = wave.paths.depth[i];
        spawn(
            next,
            rules,
            shaded.reflected,
            RayKind::Reflection,
            pixel,
            weight,
            depth,
            stats,
        );
        spawn(
            next,
            rules,
            shaded.refracted,
            RayKind::Refraction,
            pixel,
            weight,
            depth,
            stats,
        );
    }
}

fn shadow_stage(
    scene: &RenderScene,
    shadows: &ShadowBatch,
    out: &mut [Vec3],
    stats: &mut RenderStats,
) {
    let rays = &shadows.rays;
    stats.shadow_rays += rays.len() as u64;
    for j in 0..rays.len() {
        if occluded(scene, rays.origin(j), rays.direction(j), rays.t_max[j]) {
            stats.shadow_occluded += 1;
        } else {
            out[shadows.pixel[j] as usize] += shadows.contribution[j];
        }
    }
}
