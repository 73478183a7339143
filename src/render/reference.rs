//! A plain recursive Whitted integrator: the same shading rules as the wave
//! loop, evaluated depth-first, one pixel at a time. It exists to check the
//! wave loop; it is not a fast path.

use glam::{Vec3, Vec3A};
use rayon::prelude::*;

use super::camera;
use super::emitters::AreaScratch;
use super::film::Film;
use super::scene::RenderScene;
use super::shade::{Secondary, ShadowQuery, SpawnRules, Spawned, shade, visibility};
use super::stats::RenderStats;
use super::surface::surface;
use super::trace::intersect;
use crate::geom::simd::Baseline;
use crate::settings::RenderSettings;

/// One worker's recursion: the frame, the culling rule, its statistics and
/// the area lights' reusable buffers.
pub struct Recursion<'a> {
    pub scene: &'a RenderScene,
    pub rules: SpawnRules,
    pub stats: &'a mut RenderStats,
    pub area: AreaScratch,
}

impl Recursion<'_> {
    /// Radiance along `o + t d` for a ray of `depth` whose path weight is
    /// `weight` (used only for `rules`, the wave loop's culling rule).
    pub fn radiance(&mut self, o: Vec3A, d: Vec3A, depth: u32, weight: Vec3) -> Vec3 {
        let scene = self.scene;
        let hit = intersect(scene, o, d, f32::INFINITY);
        if !hit.is_hit() {
            return scene.background;
        }
        let s = surface(scene, o, d, &hit);
        let mut queries: Vec<ShadowQuery> = Vec::new();
        // In `shade`'s order: reflected, refracted, passed.
        let mut spawned: [Option<(Spawned, Secondary)>; 3] = [None; 3];
        // Every path built in: the reference for the wave loop's plain
        // build too.
        let mut l = shade::<false>(
            Baseline,
            scene,
            d,
            &s,
            self.stats,
            &mut self.area,
            |q| queries.push(q),
            |_, kind, ray| spawned[kind as usize] = Some((kind, ray)),
        );
        for q in queries {
            let v = visibility(scene, q.origin, q.dir, q.t_max);
            let stats = &mut *self.stats;
            let (rays, occluded) = if q.area {
                (&mut stats.area_shadow_rays, &mut stats.area_shadow_occluded)
            } else {
                (&mut stats.shadow_rays, &mut stats.shadow_occluded)
            };
            *rays += 1;
            if v == Vec3::ZERO {
                *occluded += 1;
            } else {
                l += q.contribution * v;
            }
        }
        for (kind, ray) in spawned.into_iter().flatten() {
            let refracted = kind != Spawned::Reflected;
            let Some(w) = self.rules.admit(&ray, depth, weight, self.stats) else {
                continue;
            };
            if refracted {
                self.stats.refraction_rays += 1;
            } else {
                self.stats.reflection_rays += 1;
            }
            l += ray.weight * self.radiance(ray.origin, ray.dir, depth + 1, w);
        }
        l
    }
}

/// Renders a whole frame with [`Recursion::radiance`] on the k x k grid, rows in
/// parallel on the current rayon pool. `progress` gets 1 per finished row.
pub fn render_recursive(
    scene: &RenderScene,
    settings: &RenderSettings,
    progress: &(dyn Fn(u64) + Sync),
) -> (Film, RenderStats) {
    let k = settings.grid_size();
    let n = (k * k) as f32;
    let rules = SpawnRules::for_sample(settings, 1.0 / n);
    let inv_w = 1.0 / settings.width as f32;
    let inv_h = 1.0 / settings.height as f32;
    // One row per job, so that no worker idles at the end (as the wave
    // loop's tiles, see `render_frame`).
    let rows: Vec<(Vec<Vec3>, RenderStats)> = (0..settings.height)
        .into_par_iter()
        .with_max_len(1)
        .map(|y| {
            let mut stats = RenderStats::default();
            let mut walk = Recursion {
                scene,
                rules,
                stats: &mut stats,
                area: AreaScratch::default(),
            };
            let row = (0..settings.width)
                .map(|x| {
                    let mut sum = Vec3::ZERO;
                    for b in 0..k {
                        for a in 0..k {
                            let (fx, fy) = camera::sample_position(x, y, a, b, k);
                            let d = camera::direction(&scene.camera, fx, fy, inv_w, inv_h);
                            walk.stats.camera_rays += 1;
                            let w = Vec3::splat(1.0 / n);
                            sum += walk.radiance(Vec3A::ZERO, d, 0, w) / n;
                        }
                    }
                    if sum.is_finite() {
                        sum
                    } else {
                        walk.stats.non_finite_pixels += 1;
                        Vec3::ZERO
                    }
                })
                .collect();
            progress(1);
            (row, stats)
        })
        .collect();
    let mut film = Film::new(settings.width, settings.height);
    let mut stats = RenderStats::default();
    for (y, (row, s)) in rows.into_iter().enumerate() {
        film.blit(0, y as u32, settings.width, &row);
        stats += s;
    }
    (film, stats)
}
