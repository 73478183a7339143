//! Rendering a frame from a `RenderScene`: tiles on rayon workers, each run
//! through the breadth-first wave loop in its own buffers.

pub mod adaptive;
pub mod camera;
pub mod capture;
pub mod film;
pub mod rays;
pub mod reference;
pub mod scene;
pub mod shade;
pub mod stats;
pub mod texture;
pub mod trace;
pub mod waves;

use glam::Vec3;
use rayon::prelude::*;

use crate::settings::RenderSettings;
use adaptive::{AdaptiveWorkspace, render_tile_adaptive};
use film::Film;
use scene::RenderScene;
use stats::RenderStats;
use waves::{Tile, Workspace, render_tile, tile_size};

/// Tile side in pixels: about a thousand camera rays per tile on the grid;
/// adaptive tiles are 16 pixels square.
pub fn tile_side(settings: &RenderSettings) -> u32 {
    match settings.adaptive {
        None => tile_size(settings.grid_size()),
        Some(_) => 16,
    }
}

/// The tiles covering the image, row-major.
pub fn tiles(settings: &RenderSettings) -> Vec<Tile> {
    let side = tile_side(settings);
    let mut out = Vec::new();
    for y0 in (0..settings.height).step_by(side as usize) {
        for x0 in (0..settings.width).step_by(side as usize) {
            out.push(Tile {
                x0,
                y0,
                width: side.min(settings.width - x0),
                height: side.min(settings.height - y0),
            });
        }
    }
    out
}

/// Renders a frame on the current rayon pool. `progress` is called once per
/// finished tile with the number of tiles done so far in that call (1).
pub fn render_frame(
    scene: &RenderScene,
    settings: &RenderSettings,
    progress: &(dyn Fn(u64) + Sync),
) -> (Film, RenderStats) {
    let tiles = tiles(settings);
    let side = tile_side(settings) as usize;
    let k = settings.grid_size() as usize;
    let rays_per_tile = side * side * k * k;
    let blocks: Vec<(Tile, Vec<Vec3>, RenderStats)> = tiles
        .par_iter()
        .map_init(
            || (Workspace::new(rays_per_tile), AdaptiveWorkspace::default()),
            |(ws, aws), &tile| {
                let mut block = vec![Vec3::ZERO; (tile.width * tile.height) as usize];
                let mut stats = RenderStats::default();
                match settings.adaptive {
                    None => render_tile(scene, settings, tile, ws, &mut block, &mut stats),
                    Some(a) => render_tile_adaptive(
                        scene, settings, a, tile, ws, aws, &mut block, &mut stats,
                    ),
                }
                progress(1);
                (tile, block, stats)
            },
        )
        .collect();
    let mut film = Film::new(settings.width, settings.height);
    let mut stats = RenderStats::default();
    for (tile, block, s) in blocks {
        film.blit(tile.x0, tile.y0, tile.width, &block);
        stats += s;
    }
    (film, stats)
}
