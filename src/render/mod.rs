//! Rendering a frame from a [`RenderScene`]: tiles ([`tiles`](mod@tiles)) on rayon
//! workers, each run through the breadth-first wave loop ([`waves`]) in its
//! own buffers, into a [`Film`].
//!
//! Render reads the render data ([`scene`]) and the shared leaves
//! (`crate::geom`, `crate::material`, `crate::light`, `crate::settings`)
//! only: never the scene description or the ECS world.
//!
//! - [`rays`]: structure-of-arrays batches; [`camera`]: camera rays
//! - [`trace`]: closest-hit and any-hit queries through the BVHs
//! - [`surface`]: hit reconstruction; [`shade`]: Whitted's local terms and
//!   the secondary rays a hit spawns; [`shade8`]: both for eight hits at
//!   once
//! - [`waves`]: the wave loop; [`adaptive`]: Whitted's adaptive
//!   anti-aliasing on top of it; [`reference`](mod@reference): the recursive integrator
//!   that checks it; [`capture`]: frozen ray sets for benchmarks
//! - [`film`], [`stats`]: what a frame produces

pub mod adaptive;
pub mod camera;
pub mod capture;
pub mod emitters;
pub mod film;
pub mod rays;
pub mod reference;
pub mod scene;
pub mod shade;
pub mod shade8;
pub mod stats;
pub mod surface;
pub mod tiles;
pub mod trace;
pub mod waves;

use std::sync::{Mutex, PoisonError};

use glam::Vec3;
use rayon::prelude::*;

use crate::settings::RenderSettings;
use adaptive::{AdaptiveWorkspace, render_tile_adaptive};
use film::Film;
use scene::RenderScene;
use stats::RenderStats;
use tiles::{rays_per_tile, tiles};
use waves::{Context, NoObserver, Workspace, render_tile};

/// Renders a frame on the current rayon pool. `progress` is called once per
/// finished tile with the number of tiles done so far in that call (1).
///
/// Every tile is a job of its own, so a worker that runs out of tiles can
/// take any tile not yet started: with rayon's default split into a few
/// long jobs, one worker rendered alone for the last 2 of 9 s of
/// glass_floor at 1080p. Each worker keeps one workspace, and one tile's
/// buffer, for all its tiles, and copies each tile into the film as soon
/// as it is done: every pixel is written once, by its tile, so the order
/// the tiles finish in changes nothing. (Copied in after the last tile,
/// the tiles of a 1920x1080 frame had taken 8-37 ms on one thread.)
pub fn render_frame(
    scene: &RenderScene,
    settings: &RenderSettings,
    progress: &(dyn Fn(u64) + Sync),
) -> (Film, RenderStats) {
    let ctx = Context { scene, settings };
    let rays = rays_per_tile(settings);
    let workers = rayon::current_num_threads();
    let workspaces: Vec<Mutex<(Workspace, AdaptiveWorkspace, Vec<Vec3>)>> = (0..workers)
        .map(|_| {
            Mutex::new((
                Workspace::new(rays),
                AdaptiveWorkspace::default(),
                Vec::new(),
            ))
        })
        .collect();
    let frame = Mutex::new((
        Film::new(settings.width, settings.height),
        RenderStats::default(),
    ));
    tiles(settings)
        .par_iter()
        .with_max_len(1)
        .for_each(|&tile| {
            // Only this worker takes this lock: it is never contended.
            let worker = rayon::current_thread_index().unwrap_or(0) % workers;
            let mut guard = workspaces[worker]
                .lock()
                .unwrap_or_else(PoisonError::into_inner);
            let (ws, aws, block) = &mut *guard;
            // Cleared by the tile's render before it adds to it.
            block.resize((tile.width * tile.height) as usize, Vec3::ZERO);
            let mut stats = RenderStats::default();
            match settings.adaptive {
                None => render_tile(ctx, tile, ws, block, &mut stats, &mut NoObserver),
                Some(a) => render_tile_adaptive(ctx, a, tile, (ws, aws), block, &mut stats),
            }
            {
                let mut frame = frame.lock().unwrap_or_else(PoisonError::into_inner);
                let (film, total) = &mut *frame;
                film.blit(tile.x0, tile.y0, tile.width, block);
                *total += stats;
            }
            progress(1);
        });
    frame.into_inner().unwrap_or_else(PoisonError::into_inner)
}
