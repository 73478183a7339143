//! Tile geometry: how a frame is cut into the rectangles that rayon
//! workers render, and how many rays a tile's buffers are sized for.

use crate::settings::RenderSettings;

/// A rectangle of pixels.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Tile {
    pub x0: u32,
    pub y0: u32,
    pub width: u32,
    pub height: u32,
}

/// Side of an adaptive tile, in pixels.
const ADAPTIVE_SIDE: u32 = 16;

/// Tile side in pixels: for `k x k` samples per pixel about a thousand
/// camera rays per tile; adaptive tiles are 16 pixels square.
pub fn tile_side(settings: &RenderSettings) -> u32 {
    match settings.adaptive {
        None => (32 / settings.grid_size()).max(4),
        Some(_) => ADAPTIVE_SIDE,
    }
}

/// Camera rays of a full tile on the regular grid: what a worker's wave
/// buffers are reserved for.
pub fn rays_per_tile(settings: &RenderSettings) -> usize {
    let side = tile_side(settings) as usize;
    let k = settings.grid_size() as usize;
    side * side * k * k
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tiles_cover_the_image_once() {
        let settings = RenderSettings {
            width: 70,
            height: 33,
            samples_per_pixel: 4,
            ..Default::default()
        };
        // k = 2: 16-pixel tiles, the last column and row cut short.
        assert_eq!(tile_side(&settings), 16);
        let tiles = tiles(&settings);
        assert_eq!(tiles.len(), 5 * 3);
        let area: u32 = tiles.iter().map(|t| t.width * t.height).sum();
        assert_eq!(area, 70 * 33);
        assert_eq!(
            tiles.last(),
            Some(&Tile {
                x0: 64,
                y0: 32,
                width: 6,
                height: 1
            })
        );
        assert_eq!(rays_per_tile(&settings), 16 * 16 * 4);
    }
}
