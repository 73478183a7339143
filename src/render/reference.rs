//! A plain recursive Whitted integrator: the same shading rules as the wave
//! loop, evaluated depth-first, one pixel at a time. It exists to check the
//! wave loop; it is not a fast path.

use glam::{Vec3, Vec3A};

use super::camera;
use super::film::Film;
use super::scene::RenderScene;
use super::shade::{ShadowQuery, shade, surface};
use super::stats::RenderStats;
use super::trace::{intersect, occluded};
use crate::settings::RenderSettings;

/// Radiance along `o + t d` for a ray of `depth` whose path weight is
/// `weight` (used only for the same culling rule as the wave loop).
pub fn radiance(
    scene: &RenderScene,
    settings: &RenderSettings,
    o: Vec3A,
    d: Vec3A,
    depth: u32,
    weight: Vec3,
    stats: &mut RenderStats,
) -> Vec3 {
    let hit = intersect(scene, o, d, f32::INFINITY);
    if !hit.is_hit() {
        return scene.background;
    }
    let s = surface(scene, o, d, &hit);
    let mut queries: Vec<ShadowQuery> = Vec::new();
    let shaded = shade(scene, d, &s, stats, |q| queries.push(q));
    let mut l = shaded.local;
    for q in queries {
        if !occluded(scene, q.origin, q.dir, q.t_max) {
            l += q.contribution;
        }
    }
    for ray in [shaded.reflected, shaded.refracted].into_iter().flatten() {
        let w = weight * ray.weight;
        if depth + 1 > settings.max_depth || w.max_element() < settings.cull_threshold() {
            continue;
        }
        l += ray.weight * radiance(scene, settings, ray.origin, ray.dir, depth + 1, w, stats);
    }
    l
}

/// Renders a whole frame with [`radiance`], single-threaded.
pub fn render_recursive(scene: &RenderScene, settings: &RenderSettings) -> Film {
    let mut film = Film::new(settings.width, settings.height);
    let k = settings.grid_size();
    let n = (k * k) as f32;
    let inv_w = 1.0 / settings.width as f32;
    let inv_h = 1.0 / settings.height as f32;
    let mut stats = RenderStats::default();
    for y in 0..settings.height {
        for x in 0..settings.width {
            let mut sum = Vec3::ZERO;
            for b in 0..k {
                for a in 0..k {
                    let (fx, fy) = camera::sample_position(x, y, a, b, k);
                    let d = camera::direction(&scene.camera, fx, fy, inv_w, inv_h);
                    let w = Vec3::splat(1.0 / n);
                    sum += radiance(scene, settings, Vec3A::ZERO, d, 0, w, &mut stats) / n;
                }
            }
            film.set(x, y, sum);
        }
    }
    film
}
