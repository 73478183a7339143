//! Systems: plain functions over hecs queries, run once per frame in this
//! fixed order by [`run_frame_systems`]:
//!
//! 0. [`animate::animate`] (sequences and `--frame`): keyframe tracks -> components
//! 1. [`transforms::propagate_transforms`]: `Transform` + `Parent` -> `GlobalTransform`
//! 2. [`accel::sync_accel`]: a BLAS per mesh (built once, cached), a TLAS over instances
//! 3. [`plan::plan_frame`]: which waves, lights and kernels this frame needs
//! 4. [`extract::extract`]: World -> [`RenderScene`]

pub mod accel;
pub mod animate;
pub mod extract;
pub mod plan;
pub mod transforms;

use crate::render::scene::RenderScene;
use crate::scene::Scene;

pub use accel::AccelStats;

/// Runs the frame systems in order and returns what the renderer reads.
pub fn run_frame_systems(scene: &mut Scene) -> (RenderScene, AccelStats) {
    transforms::propagate_transforms(&mut scene.world);
    let origin = extract::frame_origin(&scene.world);
    let params = scene.settings.bvh_quality.params();
    let accel = accel::sync_accel(&mut scene.world, origin, params);
    let plan = plan::plan_frame(&scene.world);
    let stats = accel.stats;
    (extract::extract(scene, accel, plan, origin), stats)
}
