//! Whitted's (1980) adaptive anti-aliasing, breadth-first.
//!
//! A pixel starts as one square whose four corners are traced. A square
//! whose corner values differ by more than the threshold (max - min in any
//! channel) is split into four, down to `max_level` halvings; the others
//! contribute the mean of their corners, weighted by their area. Corners
//! live on a lattice of `2^max_level` points per pixel side and are cached,
//! so a corner shared by neighbouring squares (or pixels) is traced once
//! per tile. Each level's new corners are traced together as one batch of
//! waves, and squares are visited in a fixed order, so the result is
//! deterministic.

use std::collections::HashMap;

use glam::Vec3;

use super::stats::RenderStats;
use super::tiles::Tile;
use super::waves::{Context, Workspace, trace_samples};
use crate::settings::Adaptive;

/// Per-worker buffers, reused tile after tile.
#[derive(Default)]
pub struct AdaptiveWorkspace {
    corners: HashMap<u64, Vec3>,
    squares: Vec<Square>,
    next: Vec<Square>,
    pending: Vec<u64>,
    values: Vec<Vec3>,
}

/// A square of the lattice: top-left corner (i, j) and side, in lattice
/// units, and the tile pixel it belongs to.
#[derive(Clone, Copy)]
struct Square {
    i: u32,
    j: u32,
    size: u32,
    pixel: u32,
}

/// Renders `tile` adaptively into `out` (row-major).
pub fn render_tile_adaptive(
    ctx: Context,
    adaptive: Adaptive,
    tile: Tile,
    (ws, aws): (&mut Workspace, &mut AdaptiveWorkspace),
    out: &mut [Vec3],
    stats: &mut RenderStats,
) {
    out.fill(Vec3::ZERO);
    let res = 1u32 << adaptive.max_level;
    let stride = (tile.width * res + 1) as u64;
    let key = |i: u32, j: u32| j as u64 * stride + i as u64;
    aws.corners.clear();
    aws.squares.clear();
    for y in 0..tile.height {
        for x in 0..tile.width {
            aws.squares.push(Square {
                i: x * res,
                j: y * res,
                size: res,
                pixel: y * tile.width + x,
            });
        }
    }
    let inv_res = 1.0 / res as f32;
    let area_unit = inv_res * inv_res;

    for level in 0..=adaptive.max_level {
        // Trace the corners this level needs that are not cached yet.
        aws.pending.clear();
        for sq in &aws.squares {
            for (di, dj) in [(0, 0), (sq.size, 0), (0, sq.size), (sq.size, sq.size)] {
                let k = key(sq.i + di, sq.j + dj);
                if let std::collections::hash_map::Entry::Vacant(e) = aws.corners.entry(k) {
                    e.insert(Vec3::ZERO);
                    aws.pending.push(k);
                }
            }
        }
        aws.values.clear();
        aws.values.resize(aws.pending.len(), Vec3::ZERO);
        let samples = aws.pending.iter().enumerate().map(|(slot, &k)| {
            let (i, j) = ((k % stride) as u32, (k / stride) as u32);
            (
                tile.x0 as f32 + i as f32 * inv_res,
                tile.y0 as f32 + j as f32 * inv_res,
                slot as u32,
            )
        });
        trace_samples(ctx, samples, 1.0, ws, &mut aws.values, stats);
        for (&k, &v) in aws.pending.iter().zip(&aws.values) {
            let v = if v.is_finite() {
                v
            } else {
                stats.non_finite_pixels += 1;
                Vec3::ZERO
            };
            aws.corners.insert(k, v);
        }

        // Accept or split each square.
        aws.next.clear();
        for sq in &aws.squares {
            let c = [(0, 0), (sq.size, 0), (0, sq.size), (sq.size, sq.size)]
                .map(|(di, dj)| aws.corners[&key(sq.i + di, sq.j + dj)]);
            let lo = c[0].min(c[1]).min(c[2]).min(c[3]);
            let hi = c[0].max(c[1]).max(c[2]).max(c[3]);
            if level < adaptive.max_level && (hi - lo).max_element() > adaptive.threshold {
                let h = sq.size / 2;
                for (di, dj) in [(0, 0), (h, 0), (0, h), (h, h)] {
                    aws.next.push(Square {
                        i: sq.i + di,
                        j: sq.j + dj,
                        size: h,
                        pixel: sq.pixel,
                    });
                }
            } else {
                let area = (sq.size * sq.size) as f32 * area_unit;
                out[sq.pixel as usize] += (c[0] + c[1] + c[2] + c[3]) * (0.25 * area);
            }
        }
        if aws.next.is_empty() {
            break;
        }
        std::mem::swap(&mut aws.squares, &mut aws.next);
    }
}
