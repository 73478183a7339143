//! Systems: plain functions over hecs queries, run once per frame in this
//! fixed order by [`run_frame_systems`]:
//!
//! 0. [`pose`]: [`animate::animate`] at the scene's frame (keyframe tracks
//!    -> components), after aiming, once, what a glTF file on its own left
//!    to aim ([`place::aim_once`], at the animation's first frame)
//! 1. [`transforms::propagate_transforms`]: `Transform` + `Parent` -> `GlobalTransform`
//! 2. [`place::place_on_nodes`]: lights and cameras on glTF nodes follow their nodes
//! 3. [`accel::sync_accel`]: a BLAS per mesh (built once, cached), a TLAS over instances
//! 4. [`plan::plan_frame`]: which waves, lights and kernels this frame needs
//! 5. [`extract::extract`]: World -> [`RenderScene`], the render data
//!
//! Systems read and write the world (`crate::scene`) and produce render
//! data (`crate::render::scene`); they never trace a ray.

pub mod accel;
pub mod animate;
pub mod collapse;
pub mod extract;
pub mod place;
pub mod plan;
pub mod ploc;
pub mod reinsertion;
pub mod transforms;

use crate::render::scene::RenderScene;
use crate::scene::Scene;

pub use accel::AccelStats;
pub use plan::FramePlan;

/// What the frame systems produce.
pub struct FrameSystems {
    /// What the renderer reads.
    pub render: RenderScene,
    pub accel: AccelStats,
    /// What the planner decided, for the summary.
    pub plan: FramePlan,
}

/// Poses the scene at its frame (`Scene::frame`; a scene without one stays
/// as loaded). Returns whether anything moved, so a sequence can reuse the
/// previous frame when nothing did.
pub fn pose(scene: &mut Scene) -> bool {
    let world = &mut scene.world;
    if place::needs_aiming(world) {
        if let Some(a) = &scene.animation {
            animate::animate(world, a, a.time_of(a.frames.0));
        }
        transforms::propagate_transforms(world);
        place::place_on_nodes(world);
        place::aim_once(world);
    }
    match (&scene.animation, scene.frame) {
        (Some(a), Some(frame)) => animate::animate(world, a, a.time_of(frame)),
        _ => false,
    }
}

/// Runs the frame systems in order.
pub fn run_frame_systems(scene: &mut Scene) -> FrameSystems {
    pose(scene);
    transforms::propagate_transforms(&mut scene.world);
    place::place_on_nodes(&mut scene.world);
    let origin = extract::frame_origin(&scene.world);
    let params = scene.settings.bvh_quality.params();
    let accel = accel::sync_accel(&mut scene.world, origin, params);
    let plan = plan::plan_frame(&scene.world);
    let stats = accel.stats;
    FrameSystems {
        render: extract::extract(scene, accel, &plan, origin),
        accel: stats,
        plan,
    }
}
