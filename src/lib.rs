//! wavetrace: a data-oriented Whitted ray tracer.
//!
//! The flow of one frame (see README.md):
//!
//! ```text
//! scene file (RON) --scene::load--> hecs World
//!   --systems (transforms, accel, plan, extract)--> RenderScene
//!   --render (tiles on rayon, breadth-first waves)--> Film --image_io--> PNG / EXR / HDR
//! ```
//!
//! ```no_run
//! let mut scene = wavetrace::load_scene(std::path::Path::new("scenes/whitted.ron"))?;
//! let frame = wavetrace::render_scene(&mut scene, &|_| {});
//! wavetrace::image_io::write_image(
//!     &frame.film,
//!     std::path::Path::new("whitted.png"),
//!     wavetrace::image_io::OutputFormat::Png8,
//!     1.0,
//! )?;
//! # Ok::<(), wavetrace::Error>(())
//! ```

// `!(x > 0.0)` is how this crate rejects NaN along with the out-of-range
// values: the negation is deliberate, not a style slip.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod error;
pub mod geom;
pub mod image_io;
pub mod render;
pub mod scene;
pub mod sequence;
pub mod settings;
pub mod sweep;
pub mod systems;

use std::time::{Duration, Instant};

pub use error::{Error, Result};
pub use render::film::Film;
pub use render::stats::RenderStats;
pub use scene::{Scene, load_scene, load_scene_with_animation, parse_scene};
pub use settings::RenderSettings;
pub use systems::AccelStats;

/// A rendered frame and what it cost.
pub struct Frame {
    pub film: Film,
    pub stats: RenderStats,
    pub accel: AccelStats,
    /// What the planner decided this frame needs.
    pub plan: systems::plan::FramePlan,
    /// Systems (transforms, BVH, plan, extract).
    pub systems_time: Duration,
    /// Tracing and shading.
    pub render_time: Duration,
}

/// Runs the frame systems and renders the scene with its settings on the
/// current rayon pool. `progress` is called with 1 per finished tile; see
/// [`tile_count`].
pub fn render_scene(scene: &mut Scene, progress: &(dyn Fn(u64) + Sync)) -> Frame {
    frame_with(scene, |rs, settings| {
        render::render_frame(rs, settings, progress)
    })
}

/// Renders the scene with the recursive reference integrator (see
/// [`render::reference`]) on the current rayon pool, with the scene's
/// settings as they are: see [`RenderSettings::reference`] for the
/// reference preset. `progress` gets 1 per finished row.
pub fn render_scene_reference(scene: &mut Scene, progress: &(dyn Fn(u64) + Sync)) -> Frame {
    frame_with(scene, |rs, settings| {
        render::reference::render_recursive(rs, settings, progress)
    })
}

/// Runs the frame systems, then `integrate`, timing both.
fn frame_with(
    scene: &mut Scene,
    integrate: impl FnOnce(&render::scene::RenderScene, &RenderSettings) -> (Film, RenderStats),
) -> Frame {
    let start = Instant::now();
    let (render_scene, accel) = systems::run_frame_systems(scene);
    let systems_time = start.elapsed();
    let start = Instant::now();
    let (film, stats) = integrate(&render_scene, &scene.settings);
    Frame {
        film,
        stats,
        accel,
        plan: render_scene.plan.clone(),
        systems_time,
        render_time: start.elapsed(),
    }
}

/// How many tiles (progress steps) a frame with `settings` has.
pub fn tile_count(settings: &RenderSettings) -> u64 {
    render::tiles(settings).len() as u64
}
