//! wavetrace: a data-oriented Whitted ray tracer.
//!
//! # The flow of one frame
//!
//! ```text
//! scene file (RON, glTF)
//!   -> scene::   load: parse, validate, spawn entities into a hecs World   (once)
//!   -> systems:: pose, propagate_transforms, place, sync_accel, plan,
//!                extract -> RenderScene                                   (every frame)
//!   -> render::  tiles on rayon, breadth-first waves -> Film
//!   -> image_io:: PNG / EXR / HDR, or sequence:: one file per frame
//! ```
//!
//! # Module map
//!
//! | module | stage | what is in it |
//! |---|---|---|
//! | [`scene`] | load | RON schema, validation and error locations; glTF import; OBJ and PLY; limits on loaded values; ECS components; animation data |
//! | [`systems`] | per frame | animate, transforms, place (lights and cameras on nodes), accel (BVHs), plan, extract |
//! | [`render`] | trace | render data ([`render::scene`]), rays, trace, surface, shade (one hit, or eight at once), the wave loop, the reference integrator, film |
//! | [`image_io`] | write | image files, image comparison |
//! | [`sequence`] | write | animations: frame paths, ranges, shards, the sequence loop |
//! | [`sweep`] | measure | time against error over quality knobs |
//! | [`budget`] | before rendering | a frame's memory, estimated and checked against what is available |
//! | [`alloc`] | process | the allocator the binary installs: large blocks on transparent huge pages, kept for reuse |
//! | [`geom`], [`material`], [`light`], [`color`], [`settings`], [`error`] | shared leaves | intersection and robust offsets; materials and textures; punctual lights; sRGB; render settings; the error type |
//!
//! # Layering: dependencies point one way
//!
//! Scene description and components -> systems -> render data -> render
//! -> output. A module imports only from its own layer, the layers before
//! it, and the shared leaves:
//!
//! - `scene` never imports `systems`, `render` or `image_io`: loading
//!   builds the world and nothing else; it runs no system.
//! - `systems` read and write the world and produce render data
//!   (`render::scene`); they import nothing else of `render`, and no output.
//! - `render` never imports `scene` or `systems`: the hot loops see only
//!   `RenderScene`, which carries only what they read.
//! - `image_io` imports the film, never the scene or the systems.
//! - The shared leaves import no layer at all.
//!
//! `tests/layering.rs` fails the build's tests when a forbidden `use`
//! appears. The top level (this file, [`frame`], [`sequence`], [`sweep`],
//! [`budget`])
//! ties the layers together.
//!
//! ```no_run
//! let mut scene = wavetrace::load_scene(std::path::Path::new("scenes/whitted.ron"))?;
//! let frame = wavetrace::render_scene(&mut scene, &|_| {});
//! wavetrace::image_io::write_image(
//!     &frame.film,
//!     std::path::Path::new("whitted.png"),
//!     wavetrace::image_io::OutputFormat::Png8,
//!     wavetrace::settings::Look::PLAIN,
//! )?;
//! # Ok::<(), wavetrace::Error>(())
//! ```

// `!(x > 0.0)` is how this crate rejects NaN along with the out-of-range
// values: the negation is deliberate, not a style slip.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod alloc;
pub mod bench_rays;
pub mod budget;
pub mod color;
pub mod error;
pub mod frame;
pub mod geom;
pub mod image_io;
pub mod light;
pub mod material;
pub mod render;
pub mod scene;
pub mod sequence;
pub mod settings;
pub mod sweep;
pub mod systems;

use std::time::Instant;

pub use error::{Error, Result};
pub use frame::{Frame, Integrator};
pub use render::film::Film;
pub use render::stats::RenderStats;
pub use scene::{Scene, load_scene, load_scene_with_animation, parse_scene};
pub use settings::RenderSettings;
pub use systems::AccelStats;

/// Runs the frame systems and renders the scene with its settings on the
/// current rayon pool. `progress` is called with 1 per finished tile; see
/// [`tile_count`].
pub fn render_scene(scene: &mut Scene, progress: &(dyn Fn(u64) + Sync)) -> Frame {
    frame_with(scene, Integrator::Waves, |rs, settings| {
        render::render_frame(rs, settings, progress)
    })
}

/// Renders the scene with the recursive reference integrator (see
/// [`render::reference`]) on the current rayon pool, with the scene's
/// settings as they are: see [`RenderSettings::reference`] for the
/// reference preset. `progress` gets 1 per finished row.
pub fn render_scene_reference(scene: &mut Scene, progress: &(dyn Fn(u64) + Sync)) -> Frame {
    frame_with(scene, Integrator::Reference, |rs, settings| {
        render::reference::render_recursive(rs, settings, progress)
    })
}

/// Poses the scene at `frame` of its animation (the frame systems do it
/// again, at no cost, before the next render) and returns whether anything
/// moved since the last pose.
pub fn pose_frame(scene: &mut Scene, frame: u32) -> bool {
    scene.frame = Some(frame);
    systems::pose(scene)
}

/// Runs the frame systems, then `integrate`, timing both.
fn frame_with(
    scene: &mut Scene,
    integrator: Integrator,
    integrate: impl FnOnce(&render::scene::RenderScene, &RenderSettings) -> (Film, RenderStats),
) -> Frame {
    let start = Instant::now();
    let systems = systems::run_frame_systems(scene);
    let systems_time = start.elapsed();
    let start = Instant::now();
    let (film, stats) = integrate(&systems.render, &scene.settings);
    Frame {
        film,
        stats,
        accel: systems.accel,
        plan: systems.plan,
        settings: scene.settings,
        integrator,
        threads: rayon::current_num_threads(),
        systems_time,
        render_time: start.elapsed(),
    }
}

/// How many tiles (progress steps) a frame with `settings` has.
pub fn tile_count(settings: &RenderSettings) -> u64 {
    render::tiles::tiles(settings).len() as u64
}
