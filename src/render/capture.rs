//! Frozen ray sets: every ray a real render traces, recorded by wave kind,
//! for benchmarks that time one kind of query on its own.

use glam::Vec3;

use super::rays::{RayBatch, RayKind, ShadowBatch, Wave};
use super::scene::RenderScene;
use super::stats::RenderStats;
use super::waves::{WaveObserver, Workspace, render_tile_observed};
use crate::settings::RenderSettings;

/// The rays of one frame, by kind.
#[derive(Default)]
pub struct CapturedRays {
    pub camera: RayBatch,
    pub reflection: RayBatch,
    pub refraction: RayBatch,
    pub shadow: RayBatch,
}

impl WaveObserver for CapturedRays {
    fn wave(&mut self, wave: &Wave) {
        for i in 0..wave.len() {
            let dst = match wave.paths.kind[i] {
                RayKind::Camera => &mut self.camera,
                RayKind::Reflection => &mut self.reflection,
                RayKind::Refraction => &mut self.refraction,
            };
            dst.push(
                wave.rays.origin(i),
                wave.rays.direction(i),
                wave.rays.t_max[i],
            );
        }
    }
    fn shadows(&mut self, shadows: &ShadowBatch) {
        let r = &shadows.rays;
        for i in 0..r.len() {
            self.shadow.push(r.origin(i), r.direction(i), r.t_max[i]);
        }
    }
}

/// Renders the frame tile by tile on this thread, recording every ray.
pub fn capture_rays(scene: &RenderScene, settings: &RenderSettings) -> CapturedRays {
    let mut captured = CapturedRays::default();
    let side = super::tile_side(settings) as usize;
    let k = settings.grid_size() as usize;
    let mut ws = Workspace::new(side * side * k * k);
    let mut stats = RenderStats::default();
    for tile in super::tiles(settings) {
        let mut block = vec![Vec3::ZERO; (tile.width * tile.height) as usize];
        render_tile_observed(
            scene,
            settings,
            tile,
            &mut ws,
            &mut block,
            &mut stats,
            Some(&mut captured),
        );
    }
    captured
}
