//! The breadth-first Whitted wave loop of one tile.
//!
//! camera rays -> loop { intersect -> shade -> shadow any-hit (point-like
//! lights, then area lights) -> next wave }
//!
//! Waves and opaque shadow batches are traced eight consecutive rays at a
//! time, as packets (`trace::packet`).
//!
//! Whitted's model is linear in the reflected and refracted radiance, so the
//! recursion flattens into independent weighted rays: each hit adds
//! `weight * local` to its pixel and spawns children of weight
//! `weight * kr` and `weight * kt`. Contributions reach the tile's pixels in
//! a fixed order (wave by wave, ray by ray), so an image is bit-identical
//! whatever the number of threads.

use glam::{Vec3, Vec3A};

use super::camera;
use super::emitters::AreaScratch;
use super::rays::{Path, RayBatch, RayKind, ShadowBatch, Wave, get8};
use super::scene::RenderScene;
use super::shade::{Secondary, ShadowQuery, SpawnRules, Spawned, shade, visibility};
use super::shade8::{LANES, Shaded8, frame_shades_in_lanes, lane_material, shade8};
use super::stats::RenderStats;
use super::surface::surface;
use super::tiles::Tile;
use super::trace::packet::{self, PacketStacks, intersect_batch, occluded_batch};
use super::trace::{Hit, NO_HIT};
use crate::geom::simd::{Level, Simd};
use crate::settings::RenderSettings;

/// One worker's buffers, reused tile after tile.
pub struct Workspace {
    current: Wave,
    next: Wave,
    /// The current wave's hits, index-aligned with it.
    hits: Vec<Hit>,
    shadows: ShadowBatch,
    /// Shadow rays toward area lights: a wave of their own.
    area_shadows: ShadowBatch,
    area: AreaScratch,
    stacks: PacketStacks,
}

impl Workspace {
    pub fn new(rays_per_tile: usize) -> Self {
        Self {
            current: Wave::with_capacity(rays_per_tile),
            next: Wave::with_capacity(rays_per_tile),
            hits: Vec::with_capacity(rays_per_tile),
            shadows: ShadowBatch::with_capacity(rays_per_tile),
            area_shadows: ShadowBatch::default(),
            area: AreaScratch::default(),
            stacks: PacketStacks::default(),
        }
    }
}

/// Sees each wave before it is traced and each batch of shadow rays, for
/// tools that record rays (benchmarks' frozen ray sets). Called once per
/// wave, never per ray.
pub trait WaveObserver {
    fn wave(&mut self, wave: &Wave);
    fn shadows(&mut self, shadows: &ShadowBatch);
}

/// The observer of an ordinary render: sees nothing, costs nothing.
pub struct NoObserver;

impl WaveObserver for NoObserver {
    #[inline(always)]
    fn wave(&mut self, _: &Wave) {}
    #[inline(always)]
    fn shadows(&mut self, _: &ShadowBatch) {}
}

/// What the wave loop reads: the frame's render data and settings.
#[derive(Clone, Copy)]
pub struct Context<'a> {
    pub scene: &'a RenderScene,
    pub settings: &'a RenderSettings,
}

/// Renders `tile` on the regular k x k sub-pixel grid into `out`
/// (row-major, `tile.width * tile.height`), showing every wave to
/// `observer`.
pub fn render_tile(
    ctx: Context,
    tile: Tile,
    ws: &mut Workspace,
    out: &mut [Vec3],
    stats: &mut RenderStats,
    observer: &mut impl WaveObserver,
) {
    out.fill(Vec3::ZERO);
    let k = ctx.settings.grid_size();
    let weight = 1.0 / (k * k) as f32;
    let mut stages = Stages::new(ctx, weight, out, stats);
    stages.trace_samples(Grid::new(tile, k), weight, ws, observer);
    for p in out.iter_mut() {
        if !p.is_finite() {
            stats.non_finite_pixels += 1;
            *p = Vec3::ZERO;
        }
    }
}

/// Traces camera rays through film points `(fx, fy)` (in pixels) and runs
/// the wave loop until every queue is empty; each sample adds
/// `weight * radiance` to `out[slot]`. Rays are culled below
/// `min_weight * weight`, so `min_weight` is relative to one sample.
pub fn trace_samples(
    ctx: Context,
    samples: impl IntoIterator<Item = (f32, f32, u32)>,
    weight: f32,
    ws: &mut Workspace,
    out: &mut [Vec3],
    stats: &mut RenderStats,
) {
    let samples = Samples(samples.into_iter());
    Stages::new(ctx, weight, out, stats).trace_samples(samples, weight, ws, &mut NoObserver);
}

/// Film points `(fx, fy)` (in pixels) and the slots their samples add to,
/// handed to the wave loop eight at a time.
trait SampleSource {
    /// Puts the next samples, up to eight, in the first lanes; returns how
    /// many (0 once there are none left).
    fn fill(&mut self, fx: &mut [f32; 8], fy: &mut [f32; 8], slots: &mut [u32; 8]) -> usize;
}

/// The samples of an iterator.
struct Samples<I>(I);

impl<I: Iterator<Item = (f32, f32, u32)>> SampleSource for Samples<I> {
    #[inline(always)]
    fn fill(&mut self, fx: &mut [f32; 8], fy: &mut [f32; 8], slots: &mut [u32; 8]) -> usize {
        let mut n = 0;
        for (x, y, slot) in self.0.by_ref().take(8) {
            (fx[n], fy[n], slots[n]) = (x, y, slot);
            n += 1;
        }
        n
    }
}

/// The pixels a tile's camera rays are taken in, as blocks of this many
/// pixels across and down, for a `k x k` grid on a tile `width` pixels
/// wide: so that each full packet's eight rays are the samples of a
/// compact patch of the film. At one sample a pixel, 4 x 2 pixels rather
/// than 8 x 1 along a row; with more, a pixel's samples fill its packets,
/// and the tile is taken row by row (a block is a row: each pixel then
/// costs the grid one step, as before there were blocks, where blocks of
/// one pixel had cost the classic scene 0.4% more instructions).
fn pixel_block(k: u32, width: u32) -> (u32, u32) {
    if k == 1 { (4, 2) } else { (width, 1) }
}

/// A tile's samples on the regular k x k sub-pixel grid, pixel by pixel in
/// [`pixel_block`]s (the blocks row by row, a block's pixels row by row,
/// cut at the tile's edges), each pixel's samples row by row:
/// [`camera::sample_position`]'s points, counted out directly (with
/// `1 / k` once) rather than through nested iterators. What a row of a
/// pixel's samples shares (the pixel's `x` as a float, the row's `fy`,
/// the slot) is worked out once a row, by the same operations as
/// [`camera::grid_position`]'s, so to the same bits: worked out for every
/// sample, it was 0.9% of the classic scene's instructions (320x180, 9 spp,
/// 1 thread: 649.1 M in all, against 643.3 M). A pixel's samples come in
/// the same order whatever the blocks, and each pixel sums only its own,
/// so the order of the pixels changes no pixel's bits.
struct Grid {
    tile: Tile,
    k: u32,
    inv_k: f32,
    /// The block's size, and the corner and far ends (cut at the tile's
    /// edges) of the current one.
    block: (u32, u32),
    x0: u32,
    y0: u32,
    x1: u32,
    y1: u32,
    /// The next sample: pixel `(x, y)` of the tile, sub-sample `(a, b)`.
    x: u32,
    y: u32,
    a: u32,
    b: u32,
    /// The pixel's `x` as a float, its row's `fy` and its slot.
    px: f32,
    fy: f32,
    slot: u32,
}

impl Grid {
    fn new(tile: Tile, k: u32) -> Self {
        let block = pixel_block(k, tile.width);
        let mut grid = Self {
            tile,
            k,
            inv_k: 1.0 / k as f32,
            block,
            x0: 0,
            y0: 0,
            x1: block.0.min(tile.width),
            y1: block.1.min(tile.height),
            x: 0,
            // An empty tile or grid has no samples.
            y: if tile.width == 0 || k == 0 {
                tile.height
            } else {
                0
            },
            a: 0,
            b: 0,
            px: 0.0,
            fy: 0.0,
            slot: 0,
        };
        grid.row();
        grid
    }

    /// Works out what the samples of row `b` of pixel `(x, y)` share.
    #[inline(always)]
    fn row(&mut self) {
        let (tile, inv_k) = (self.tile, self.inv_k);
        self.px = (tile.x0 + self.x) as f32;
        self.fy = camera::grid_coordinate((tile.y0 + self.y) as f32, self.b, inv_k);
        self.slot = self.y * tile.width + self.x;
    }

    /// Moves on to the next pixel: along the block's row, then down the
    /// block, then to the next block (past the last, `y` is the tile's
    /// height).
    #[inline(always)]
    fn next_pixel(&mut self) {
        self.x += 1;
        if self.x < self.x1 {
            return;
        }
        self.x = self.x0;
        self.y += 1;
        if self.y < self.y1 {
            return;
        }
        let (tile, (w, h)) = (self.tile, self.block);
        self.x0 += w;
        if self.x0 >= tile.width {
            self.x0 = 0;
            self.y0 += h;
        }
        (self.x, self.y) = (self.x0, self.y0);
        self.x1 = (self.x0 + w).min(tile.width);
        self.y1 = (self.y0 + h).min(tile.height);
    }
}

impl SampleSource for Grid {
    #[inline(always)]
    fn fill(&mut self, fx: &mut [f32; 8], fy: &mut [f32; 8], slots: &mut [u32; 8]) -> usize {
        let (tile, k, inv_k) = (self.tile, self.k, self.inv_k);
        let mut n = 0;
        while n < 8 && self.y < tile.height {
            fx[n] = camera::grid_coordinate(self.px, self.a, inv_k);
            fy[n] = self.fy;
            slots[n] = self.slot;
            n += 1;
            self.a += 1;
            if self.a == k {
                self.a = 0;
                self.b += 1;
                if self.b == k {
                    self.b = 0;
                    self.next_pixel();
                }
                self.row();
            }
        }
        n
    }
}

/// The stages of one run of the loop, and where they add their results.
struct Stages<'a> {
    scene: &'a RenderScene,
    settings: &'a RenderSettings,
    rules: SpawnRules,
    out: &'a mut [Vec3],
    stats: &'a mut RenderStats,
}

impl<'a> Stages<'a> {
    fn new(ctx: Context<'a>, weight: f32, out: &'a mut [Vec3], stats: &'a mut RenderStats) -> Self {
        Self {
            scene: ctx.scene,
            settings: ctx.settings,
            rules: SpawnRules::for_sample(ctx.settings, weight),
            out,
            stats,
        }
    }

    fn trace_samples(
        &mut self,
        samples: impl SampleSource,
        weight: f32,
        ws: &mut Workspace,
        observer: &mut impl WaveObserver,
    ) {
        self.camera_wave(samples, weight, &mut ws.current);
        while !ws.current.is_empty() {
            self.stats.waves += 1;
            observer.wave(&ws.current);
            self.intersect(&ws.current, &mut ws.hits, &mut ws.stacks);
            self.shade(ws);
            observer.shadows(&ws.shadows);
            self.shadow(&ws.shadows, &mut ws.stacks);
            if !ws.area_shadows.is_empty() {
                observer.shadows(&ws.area_shadows);
                self.area_shadow(&ws.area_shadows);
            }
            std::mem::swap(&mut ws.current, &mut ws.next);
            ws.next.clear();
        }
    }

    /// Makes `wave` the camera rays of `samples`, of path weight `weight`,
    /// eight at a time ([`camera::directions8`]). Runs the build for the
    /// level the CPU allows ([`Level::active`]), at most AVX2 (its AVX-512
    /// build was no faster: see [`Level::Avx512`]), as [`Stages::shade`]
    /// does, with the sample source and the ray generation inlined into it: the
    /// same operations, so the same bits (eight lanes a vector instruction
    /// rather than four; 643.3 M instructions in all against 639.2 M, AVX2
    /// against the baseline).
    fn camera_wave(&self, samples: impl SampleSource, weight: f32, wave: &mut Wave) {
        crate::with_isa!(Level::active(), at_most_avx2, |_isa| self
            .camera_wave_in(samples, weight, wave))
    }

    /// [`Stages::camera_wave`]'s body, for every build.
    #[inline(always)]
    fn camera_wave_in(&self, mut samples: impl SampleSource, weight: f32, wave: &mut Wave) {
        let inv_w = 1.0 / self.settings.width as f32;
        let inv_h = 1.0 / self.settings.height as f32;
        let sample_weight = Vec3::splat(weight);
        let camera = &self.scene.camera;
        wave.clear();
        let (mut fx, mut fy, mut slots) = ([0.0; 8], [0.0; 8], [0; 8]);
        loop {
            let n = samples.fill(&mut fx, &mut fy, &mut slots);
            if n == 0 {
                break;
            }
            let d = camera::directions8(camera, &fx, &fy, inv_w, inv_h);
            wave.camera8(&d, &slots[..n], sample_weight);
        }
    }

    fn intersect(&mut self, wave: &Wave, hits: &mut Vec<Hit>, stacks: &mut PacketStacks) {
        // Every ray's hit is written in place, in order, as one record, a
        // packet's hits at once.
        hits.resize(wave.len(), Hit::MISS);
        let hits = &mut hits[..];
        self.stats.camera_rays += wave.count(RayKind::Camera);
        self.stats.reflection_rays += wave.count(RayKind::Reflection);
        self.stats.refraction_rays += wave.count(RayKind::Refraction);
        intersect_batch(
            self.scene,
            wave.rays(),
            0..wave.len(),
            stacks,
            #[inline(always)]
            |first, h| match <&[Hit; packet::LANES]>::try_from(h) {
                // A full packet as one fixed-size block (a copy of run-time
                // length is a call to `memcpy`).
                Ok(h) => hits[first..first + packet::LANES].copy_from_slice(h),
                Err(_) => hits[first..first + h.len()].copy_from_slice(h),
            },
        );
    }

    /// Shades every hit of the current wave (`ws.hits` its hits): local
    /// terms to the pixels, shadow queries to `ws.shadows` and
    /// `ws.area_shadows`, admitted secondary rays to `ws.next`. Runs the
    /// build for the level the CPU allows ([`Level::active`]), at most AVX2
    /// (the AVX-512 build was slower: see [`Level::Avx512`]), with
    /// [`surface`] and [`shade`] inlined into it: the same operations,
    /// none fused (the compiler never contracts `a * b + c`), so the same
    /// bits, in fewer instructions (classic scene, 320x180, 9 spp:
    /// 724.4 M against 686.0 M in all, the baseline against AVX2). Each
    /// build comes in two, with and without the paths a plain frame does
    /// not take ([`shade`]'s `PLAIN`, chosen by
    /// [`RenderScene::plain_shading`](super::scene::RenderScene::plain_shading)).
    fn shade(&mut self, ws: &mut Workspace) {
        if self.scene.plain_shading {
            crate::with_isa!(Level::active(), at_most_avx2, |isa| self
                .shade_in::<true>(isa, ws))
        } else {
            crate::with_isa!(Level::active(), at_most_avx2, |isa| self
                .shade_in::<false>(isa, ws))
        }
    }

    /// [`Stages::shade`]'s body, for every build. The hits are taken
    /// eight at a time: where lanes can shade the hits of the instance the
    /// group's first hit is on ([`lane_material`]), those of the group that
    /// are on it are shaded at once ([`shade8`]), and the others one by one
    /// ([`surface`], [`shade`]). Each hit's results then reach its pixel and
    /// the next batches in the group's order, so the waves and the pixels'
    /// sums are the ones the one-by-one shading makes.
    #[inline(always)]
    fn shade_in<const PLAIN: bool>(&mut self, isa: impl Simd, ws: &mut Workspace) {
        let Workspace {
            current: wave,
            next,
            hits,
            shadows,
            area_shadows,
            area,
            ..
        } = ws;
        let wave = &*wave;
        shadows.clear();
        area_shadows.clear();
        let scene = self.scene;
        // Every column cut to the wave's length, so that no read in the
        // loop needs a bounds check of its own.
        let n = wave.len();
        let paths = wave.paths();
        let ([ox, oy, oz], [dx, dy, dz]) = (wave.rays().origins(), wave.rays().directions());
        let hits = &hits[..n];
        let in_lanes = PLAIN && frame_shades_in_lanes(scene);
        let mut shaded = Shaded8::default();
        for first in (0..n).step_by(LANES) {
            let len = (n - first).min(LANES);
            let group = &hits[first..first + len];
            let together = if in_lanes {
                shade_group_in_lanes(isa, scene, group, first, wave.rays(), &mut shaded)
            } else {
                0
            };
            for (j, hit) in group.iter().enumerate() {
                let i = first + j;
                let Path {
                    weight,
                    pixel,
                    depth,
                    ..
                } = paths[i];
                if hit.instance == NO_HIT {
                    self.out[pixel as usize] += weight * scene.background;
                    continue;
                }
                let rules = &self.rules;
                let o = Vec3A::new(ox[i], oy[i], oz[i]);
                let d = Vec3A::new(dx[i], dy[i], dz[i]);
                let lanes = together & (1 << j) != 0;
                // The closures in argument position, where they can be
                // marked to be inlined: a closure left out of line is
                // built for the baseline CPU, whatever `isa` is (one
                // unrelated change to the crate once left these out, and
                // the classic scene took 14% more instructions).
                let local = shade_hit::<PLAIN>(
                    isa,
                    scene,
                    (&shaded, lanes, j),
                    (o, d, hit),
                    self.stats,
                    area,
                    #[inline(always)]
                    |q: ShadowQuery| {
                        let batch = if q.area {
                            &mut *area_shadows
                        } else {
                            &mut *shadows
                        };
                        batch.push(q.origin, q.dir, q.t_max, weight * q.contribution, pixel);
                    },
                    #[inline(always)]
                    |stats: &mut RenderStats, spawned, ray: Secondary| {
                        let kind = match spawned {
                            Spawned::Reflected => RayKind::Reflection,
                            Spawned::Refracted | Spawned::Passed => RayKind::Refraction,
                        };
                        if let Some(weight) = rules.admit(&ray, depth as u32, weight, stats) {
                            let path = Path {
                                weight,
                                pixel,
                                depth: depth + 1,
                                kind,
                            };
                            next.push(ray.origin, ray.dir, f32::INFINITY, path);
                        }
                    },
                );
                self.out[pixel as usize] += weight * local;
            }
        }
    }

    fn shadow(&mut self, shadows: &ShadowBatch, stacks: &mut PacketStacks) {
        let rays = shadows.rays();
        self.stats.shadow_rays += rays.len() as u64;
        if self.scene.transmissive_shadows {
            self.stats.shadow_occluded += self.attenuated(shadows);
            return;
        }
        let (out, stats) = (&mut *self.out, &mut *self.stats);
        let paths = shadows.paths();
        occluded_batch(
            self.scene,
            rays,
            0..rays.len(),
            stacks,
            #[inline(always)]
            |j, blocked| {
                if blocked {
                    stats.shadow_occluded += 1;
                } else {
                    let lit = paths[j];
                    out[lit.pixel as usize] += lit.contribution;
                }
            },
        );
    }

    /// The area-light shadow wave.
    fn area_shadow(&mut self, shadows: &ShadowBatch) {
        self.stats.area_shadow_rays += shadows.len() as u64;
        self.stats.area_shadow_occluded += self.attenuated(shadows);
    }

    /// Adds each shadow ray's contribution times its [`visibility`];
    /// returns how many were blocked.
    fn attenuated(&mut self, shadows: &ShadowBatch) -> u64 {
        let rays = shadows.rays();
        let mut blocked = 0;
        for j in 0..rays.len() {
            let v = visibility(
                self.scene,
                rays.origin(j),
                rays.direction(j),
                rays.t_max()[j],
            );
            if v == Vec3::ZERO {
                blocked += 1;
            } else {
                let lit = shadows.paths()[j];
                self.out[lit.pixel as usize] += lit.contribution * v;
            }
        }
        blocked
    }
}

/// One hit of a shading group, shaded: lane `j` of `shaded` handed on
/// where `lanes` says the group's lanes shaded it ([`Shaded8::hand_on`]),
/// or else the hit of ray `o + t d` reconstructed and shaded on its own
/// ([`shade`]); `shadow` and `spawn` take its shadow queries and
/// secondary rays.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn shade_hit<const PLAIN: bool>(
    isa: impl Simd,
    scene: &RenderScene,
    (shaded, lanes, j): (&Shaded8, bool, usize),
    (o, d, hit): (Vec3A, Vec3A, &Hit),
    stats: &mut RenderStats,
    area: &mut AreaScratch,
    shadow: impl FnMut(ShadowQuery),
    spawn: impl FnMut(&mut RenderStats, Spawned, Secondary),
) -> Vec3 {
    if lanes {
        shaded.hand_on(j, stats, shadow, spawn)
    } else {
        let s = surface(scene, o, d, hit);
        shade::<PLAIN>(isa, scene, d, &s, stats, area, shadow, spawn)
    }
}

/// Shades in lanes ([`shade8`], into `shaded`) the hits of `group`, the
/// hits of `rays` from `first` on, that are on the instance of its first
/// hit, where lanes can shade that instance's hits ([`lane_material`]) and
/// at least [`LANES_TOGETHER_MIN`] of the group are on it; returns those
/// hits' bits, zero where it shaded none.
#[inline(always)]
fn shade_group_in_lanes(
    isa: impl Simd,
    scene: &RenderScene,
    group: &[Hit],
    first: usize,
    rays: &RayBatch,
    shaded: &mut Shaded8,
) -> u8 {
    let Some(lead) = group.iter().find(|h| h.instance != NO_HIT) else {
        return 0;
    };
    let ii = lead.instance;
    let Some(m) = lane_material(scene, ii) else {
        return 0;
    };
    let mut together = 0u8;
    for (j, h) in group.iter().enumerate() {
        together |= ((h.instance == ii) as u8) << j;
    }
    if together.count_ones() < LANES_TOGETHER_MIN {
        return 0;
    }
    let ([ox, oy, oz], [dx, dy, dz]) = (rays.origins(), rays.directions());
    let column = |c: &[f32]| get8(c, first, group.len());
    let o = [column(ox), column(oy), column(oz)];
    let d = [column(dx), column(dy), column(dz)];
    let (mut t, mut shift) = ([0.0; LANES], [0.0; LANES]);
    for (j, h) in group.iter().enumerate() {
        (t[j], shift[j]) = (h.t, h.u);
    }
    let inst = &scene.instances[ii as usize];
    shade8(isa, scene, inst, m, &o, &d, &t, &shift, shaded);
    together
}

/// The fewest hits of a group on one instance for them to be shaded at
/// once: the eight lanes cost the same however few of them count, about
/// as much as two hits shaded one by one. (Callgrind, 320x180: with 1, 2
/// and 4, the classic scene at 9 spp took 533.0, 532.8 and 533.1 M
/// instructions, glass_floor at 4 spp 643.9, 643.2 and 642.4 M.)
const LANES_TOGETHER_MIN: u32 = 2;

#[cfg(test)]
mod tests {
    use super::*;

    /// Every sample a source hands out, in order.
    fn drain(mut source: impl SampleSource) -> Vec<(u32, u32, u32)> {
        let (mut fx, mut fy, mut slots) = ([0.0; 8], [0.0; 8], [0; 8]);
        let mut all = Vec::new();
        loop {
            let n = source.fill(&mut fx, &mut fy, &mut slots);
            assert!(n <= 8);
            if n == 0 {
                return all;
            }
            for j in 0..n {
                all.push((fx[j].to_bits(), fy[j].to_bits(), slots[j]));
            }
        }
    }

    /// The grid gives `camera::sample_position`'s points, bit for bit, in
    /// the order of the nested loops (blocks of pixels, 4 x 2 at one sample
    /// a pixel and single pixels otherwise, in rows cut at the tile's
    /// edges; a block's pixels in rows; each pixel's grid row by row), with
    /// each sample's slot in the tile.
    #[test]
    fn grid_is_the_nested_loops_of_sample_positions() {
        let tiles = [
            Tile {
                x0: 0,
                y0: 0,
                width: 5,
                height: 3,
            },
            Tile {
                x0: 37,
                y0: 1021,
                width: 16,
                height: 16,
            },
            Tile {
                x0: 8,
                y0: 2,
                width: 7,
                height: 5,
            },
            Tile {
                x0: 3,
                y0: 4,
                width: 1,
                height: 1,
            },
            Tile {
                x0: 3,
                y0: 4,
                width: 0,
                height: 2,
            },
            Tile {
                x0: 3,
                y0: 4,
                width: 2,
                height: 0,
            },
        ];
        for tile in tiles {
            for k in 0..=4 {
                let (bw, bh) = if k == 1 { (4, 2) } else { (1, 1) };
                let mut want = Vec::new();
                for (by, bx) in (0..tile.height.div_ceil(bh))
                    .flat_map(|by| (0..tile.width.div_ceil(bw)).map(move |bx| (by, bx)))
                {
                    let rows = by * bh..((by + 1) * bh).min(tile.height);
                    let columns = bx * bw..((bx + 1) * bw).min(tile.width);
                    for (y, x) in rows.flat_map(|y| columns.clone().map(move |x| (y, x))) {
                        for ab in 0..k * k {
                            let (fx, fy) = camera::sample_position(
                                tile.x0 + x,
                                tile.y0 + y,
                                ab % k,
                                ab / k,
                                k,
                            );
                            want.push((fx.to_bits(), fy.to_bits(), y * tile.width + x));
                        }
                    }
                }
                assert_eq!(drain(Grid::new(tile, k)), want, "{tile:?}, k = {k}");
                let listed = want
                    .iter()
                    .map(|&(x, y, s)| (f32::from_bits(x), f32::from_bits(y), s));
                assert_eq!(drain(Samples(listed)), want, "{tile:?}, k = {k}");
            }
        }
    }
}
