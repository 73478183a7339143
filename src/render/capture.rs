//! Frozen ray sets: every ray a real render traces, recorded by wave kind,
//! for benchmarks that time one kind of query on its own.

use glam::Vec3;

use super::rays::{RayBatch, RayKind, ShadowBatch, Wave};
use super::scene::RenderScene;
use super::stats::RenderStats;
use super::tiles::{rays_per_tile, tiles};
use super::waves::{Context, WaveObserver, Workspace, render_tile};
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
            let dst = match wave.paths()[i].kind {
                RayKind::Camera => &mut self.camera,
                RayKind::Reflection => &mut self.reflection,
                RayKind::Refraction => &mut self.refraction,
            };
            dst.push(
                wave.rays().origin(i),
                wave.rays().direction(i),
                wave.rays().t_max()[i],
            );
        }
    }
    fn shadows(&mut self, shadows: &ShadowBatch) {
        let r = shadows.rays();
        for i in 0..r.len() {
            self.shadow.push(r.origin(i), r.direction(i), r.t_max()[i]);
        }
    }
}

/// Renders the frame tile by tile on this thread, recording every ray.
pub fn capture_rays(scene: &RenderScene, settings: &RenderSettings) -> CapturedRays {
    let mut captured = CapturedRays::default();
    let mut ws = Workspace::new(rays_per_tile(settings));
    let mut stats = RenderStats::default();
    let ctx = Context { scene, settings };
    for tile in tiles(settings) {
        let mut block = vec![Vec3::ZERO; (tile.width * tile.height) as usize];
        render_tile(ctx, tile, &mut ws, &mut block, &mut stats, &mut captured);
    }
    captured
}
