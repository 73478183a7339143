//! Structure-of-arrays ray batches: what a wave is made of.
//!
//! A ray's geometry is kept in columns, which the packets load eight rays
//! at a time; what it carries back to its pixel is one record a ray
//! ([`Path`], [`ShadowPath`]), which only the shading stage reads, whole.
//!
//! A batch is a set of columns with one length. Its columns are storage
//! that only grows, all of one batch to the same size, so that a `push`
//! checks the room once for the whole batch and then writes each column
//! at that index without a bounds check of its own (`put`'s safety
//! contract); `clear` resets the length and touches no column. The columns
//! are read through slices of the batch's length. The wave loop allocates
//! nothing once its buffers have grown to the tile's working set.
//!
//! With a `Vec` push per column (thirteen capacity checks and length
//! updates a secondary ray), a render of the classic scene (320x180, 9
//! spp, 1 thread) took 1.372 G instructions under callgrind; with one
//! room check it took 1.319 G (3.8% fewer; glass_floor at 4 spp: 2.3%
//! fewer), 0.2% of it the reads' checks against the batch's length. With
//! bounds-checked writes instead of `put` it took 1.378 G, more than the
//! pushes.

use glam::{Vec3, Vec3A};

/// The size a column grows to from `len` entries: at least double.
#[inline]
fn grown(len: usize) -> usize {
    (2 * len).max(64)
}

/// Column `c`'s entries `first..first + n` (`n <= 8`) as eight lanes, zero
/// past `n`: `put8`'s reverse, a full group read as one fixed-size block
/// (vector moves; a slice copy of run-time length is a call to `memcpy`).
#[inline(always)]
pub fn get8(c: &[f32], first: usize, n: usize) -> [f32; 8] {
    let mut lanes = [0.0; 8];
    if n == 8 {
        lanes.copy_from_slice(&c[first..first + 8]);
    } else {
        lanes[..n].copy_from_slice(&c[first..first + n]);
    }
    lanes
}

/// Writes the first `n` (at most eight) of `v` to `c[first..]`: a full
/// group as one fixed-size block (vector moves; a copy or fill of run-time
/// length is a call to `memcpy` or `memset`).
#[inline(always)]
fn put8<T: Copy>(c: &mut [T], first: usize, n: usize, v: &[T; 8]) {
    if n == 8 {
        c[first..first + 8].copy_from_slice(v);
    } else {
        c[first..first + n].copy_from_slice(&v[..n]);
    }
}

/// The geometry of a set of rays.
#[derive(Clone, Debug, Default)]
pub struct RayBatch {
    len: usize,
    ox: Vec<f32>,
    oy: Vec<f32>,
    oz: Vec<f32>,
    dx: Vec<f32>,
    dy: Vec<f32>,
    dz: Vec<f32>,
    t_max: Vec<f32>,
}

impl RayBatch {
    pub fn with_capacity(n: usize) -> Self {
        let mut batch = Self::default();
        batch.grow_to(n);
        batch
    }
    #[inline]
    pub fn len(&self) -> usize {
        self.len
    }
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    #[inline]
    pub fn clear(&mut self) {
        self.len = 0;
    }
    /// Rays the columns hold room for.
    #[inline(always)]
    fn room(&self) -> usize {
        self.ox.len()
    }
    /// Grows every column to `cap` entries.
    fn grow_to(&mut self, cap: usize) {
        for c in [
            &mut self.ox,
            &mut self.oy,
            &mut self.oz,
            &mut self.dx,
            &mut self.dy,
            &mut self.dz,
            &mut self.t_max,
        ] {
            c.resize(cap, 0.0);
        }
    }
    /// Writes ray `i`.
    ///
    /// # Safety
    /// `i < self.room()`: every column is that long, since only `grow_to`
    /// changes their length and it sizes them all alike.
    #[inline(always)]
    unsafe fn put(&mut self, i: usize, o: Vec3A, d: Vec3A, t_max: f32) {
        debug_assert!(i < self.room());
        // SAFETY: the caller's `i < room`, and every column is `room` long.
        unsafe {
            *self.ox.get_unchecked_mut(i) = o.x;
            *self.oy.get_unchecked_mut(i) = o.y;
            *self.oz.get_unchecked_mut(i) = o.z;
            *self.dx.get_unchecked_mut(i) = d.x;
            *self.dy.get_unchecked_mut(i) = d.y;
            *self.dz.get_unchecked_mut(i) = d.z;
            *self.t_max.get_unchecked_mut(i) = t_max;
        }
    }
    /// Always inlined: the shading stage, which spawns rays, left pushes
    /// out of line, a call per ray.
    #[inline(always)]
    pub fn push(&mut self, o: Vec3A, d: Vec3A, t_max: f32) {
        let i = self.len;
        if i == self.room() {
            self.grow_to(grown(i));
        }
        // SAFETY: `i < room`, grown just above where it was not.
        unsafe { self.put(i, o, d, t_max) };
        self.len = i + 1;
    }
    /// Ray `i`'s origin; panics past the batch's length, as a `Vec` would
    /// (the columns' room beyond it holds stale rays).
    #[inline]
    pub fn origin(&self, i: usize) -> Vec3A {
        assert!(i < self.len, "ray {i} of a batch of {}", self.len);
        Vec3A::new(self.ox[i], self.oy[i], self.oz[i])
    }
    /// Ray `i`'s direction; panics past the batch's length.
    #[inline]
    pub fn direction(&self, i: usize) -> Vec3A {
        assert!(i < self.len, "ray {i} of a batch of {}", self.len);
        Vec3A::new(self.dx[i], self.dy[i], self.dz[i])
    }
    /// Each ray's far bound.
    #[inline]
    pub fn t_max(&self) -> &[f32] {
        &self.t_max[..self.len]
    }
    /// The origins' columns, x, y and z, one value a ray.
    #[inline]
    pub fn origins(&self) -> [&[f32]; 3] {
        [
            &self.ox[..self.len],
            &self.oy[..self.len],
            &self.oz[..self.len],
        ]
    }
    /// The directions' columns.
    #[inline]
    pub fn directions(&self) -> [&[f32]; 3] {
        [
            &self.dx[..self.len],
            &self.dy[..self.len],
            &self.dz[..self.len],
        ]
    }
}

/// Which wave a ray belongs to, for statistics.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[repr(u8)]
pub enum RayKind {
    #[default]
    Camera = 0,
    Reflection = 1,
    Refraction = 2,
}

/// What a ray carries back to its pixel, beside its geometry: one record a
/// ray, since the shading stage reads all of it at every hit and writes all
/// of it for every ray it spawns. (As six columns, a push wrote six and a
/// hit read five, each through its own column's pointer: the classic
/// scene, 320x180, 9 spp, 1 thread, took 638.7 M instructions against
/// 623.1 M with one record; glass_floor at 4 spp 723.2 M against 709.5 M.)
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Path {
    /// The path's weight: what the ray's radiance is worth to its pixel.
    pub weight: Vec3,
    /// Pixel index within the tile.
    pub pixel: u32,
    /// 0 for a camera ray, one more per bounce.
    pub depth: u8,
    pub kind: RayKind,
}

/// A wave: rays and what they carry, index-aligned, of one length.
#[derive(Clone, Debug, Default)]
pub struct Wave {
    rays: RayBatch,
    /// Of the rays' room, as their columns.
    paths: Vec<Path>,
    /// How many of the rays are of each kind (indexed by `RayKind as
    /// usize`), counted as they are added: one increment a push, where
    /// counting the kind column at every wave, a `match` a ray, had been
    /// 1.3% of the classic scene's instructions.
    counts: [u64; 3],
}

impl Wave {
    pub fn with_capacity(n: usize) -> Self {
        let mut wave = Self::default();
        wave.grow_to(n);
        wave
    }
    #[inline]
    pub fn len(&self) -> usize {
        self.rays.len
    }
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.rays.is_empty()
    }
    #[inline]
    pub fn clear(&mut self) {
        self.rays.clear();
        self.counts = [0; 3];
    }
    fn grow_to(&mut self, cap: usize) {
        self.rays.grow_to(cap);
        self.paths.resize(cap, Path::default());
    }
    /// How many of the wave's rays are of `kind`.
    #[inline]
    pub fn count(&self, kind: RayKind) -> u64 {
        self.counts[kind as usize]
    }
    /// Adds a ray and what it carries. Always inlined, as
    /// [`RayBatch::push`].
    #[inline(always)]
    pub fn push(&mut self, o: Vec3A, d: Vec3A, t_max: f32, path: Path) {
        let i = self.rays.len;
        if i == self.rays.room() {
            self.grow_to(grown(i));
        }
        debug_assert!(i < self.paths.len());
        // SAFETY: `i` is below the rays' room, grown just above where it
        // was not, and `grow_to` sizes the paths to the same.
        unsafe {
            self.rays.put(i, o, d, t_max);
            *self.paths.get_unchecked_mut(i) = path;
        }
        self.rays.len = i + 1;
        self.counts[path.kind as usize] += 1;
    }
    /// Adds camera rays: one from the camera's origin (the render space's)
    /// in direction `(d[0][i], d[1][i], d[2][i])` for each `pixels[i]`
    /// (at most eight), unbounded, of `weight` and depth 0, each column
    /// written as one block (`put8`).
    #[inline(always)]
    pub fn camera8(&mut self, d: &[[f32; 8]; 3], pixels: &[u32], weight: Vec3) {
        let n = pixels.len().min(8);
        let first = self.rays.len;
        if first + n > self.rays.room() {
            self.grow_to(grown(first + n));
        }
        let r = &mut self.rays;
        for (c, d) in [&mut r.dx, &mut r.dy, &mut r.dz].into_iter().zip(d) {
            put8(c, first, n, d);
        }
        for c in [&mut r.ox, &mut r.oy, &mut r.oz] {
            put8(c, first, n, &[0.0; 8]);
        }
        put8(&mut r.t_max, first, n, &[f32::INFINITY; 8]);
        let paths = std::array::from_fn(|i| Path {
            weight,
            pixel: pixels.get(i).copied().unwrap_or(0),
            depth: 0,
            kind: RayKind::Camera,
        });
        put8(&mut self.paths, first, n, &paths);
        r.len = first + n;
        self.counts[RayKind::Camera as usize] += n as u64;
    }
    /// The rays. Private, with the shadow batch's, so that rays are added
    /// only with what they carry: every column of a batch has the same
    /// room, which its `push` relies on.
    #[inline]
    pub fn rays(&self) -> &RayBatch {
        &self.rays
    }
    /// What each ray carries.
    #[inline]
    pub fn paths(&self) -> &[Path] {
        &self.paths[..self.len()]
    }
}

/// What a shadow ray brings to its pixel if nothing blocks it: one record
/// a ray, as a wave's [`Path`] (read together where the ray is unoccluded;
/// as two columns, the classic scene took 621.1 M instructions, against
/// 619.8 M; glass_floor 702.2 M against 700.3 M).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ShadowPath {
    pub contribution: Vec3,
    /// Pixel index within the tile.
    pub pixel: u32,
}

/// Shadow rays: an unoccluded one adds its contribution to its pixel.
#[derive(Clone, Debug, Default)]
pub struct ShadowBatch {
    rays: RayBatch,
    /// Of the rays' room, as their columns.
    paths: Vec<ShadowPath>,
}

impl ShadowBatch {
    pub fn with_capacity(n: usize) -> Self {
        let mut batch = Self::default();
        batch.grow_to(n);
        batch
    }
    #[inline]
    pub fn clear(&mut self) {
        self.rays.clear();
    }
    fn grow_to(&mut self, cap: usize) {
        self.rays.grow_to(cap);
        self.paths.resize(cap, ShadowPath::default());
    }
    /// Adds a shadow ray, what it brings and where. Always inlined, as
    /// [`RayBatch::push`].
    #[inline(always)]
    pub fn push(&mut self, o: Vec3A, d: Vec3A, t_max: f32, contribution: Vec3, pixel: u32) {
        let i = self.rays.len;
        if i == self.rays.room() {
            self.grow_to(grown(i));
        }
        debug_assert!(i < self.paths.len());
        // SAFETY: `i` is below the rays' room, grown just above where it
        // was not, and `grow_to` sizes the paths to the same.
        unsafe {
            self.rays.put(i, o, d, t_max);
            *self.paths.get_unchecked_mut(i) = ShadowPath {
                contribution,
                pixel,
            };
        }
        self.rays.len = i + 1;
    }
    /// The rays.
    #[inline]
    pub fn rays(&self) -> &RayBatch {
        &self.rays
    }
    #[inline]
    pub fn len(&self) -> usize {
        self.rays.len
    }
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.rays.is_empty()
    }
    /// What each ray brings to its pixel when unoccluded, and which.
    #[inline]
    pub fn paths(&self) -> &[ShadowPath] {
        &self.paths[..self.rays.len]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A cleared batch keeps its rays' storage, and reading one of them
    /// panics as reading past a `Vec` would.
    #[test]
    #[should_panic(expected = "ray 0 of a batch of 0")]
    fn a_cleared_batch_reads_no_stale_ray() {
        let mut rays = RayBatch::default();
        rays.push(Vec3A::ONE, Vec3A::X, 1.0);
        rays.clear();
        rays.origin(0);
    }

    /// A batch pushed past its room several times, cleared and refilled,
    /// reads back every column as a `Vec` per column would.
    #[test]
    fn batches_read_back_what_was_pushed() {
        let ray = |k: usize| {
            let f = k as f32;
            (
                Vec3A::new(f, f + 0.25, -f),
                Vec3A::new(1.0, f * 0.5, 2.0 - f),
                f * 3.0 + 1.0,
                k as u32 * 7,
                Vec3::new(f, 2.0 * f, 0.5),
                (k % 5) as u8,
                [RayKind::Camera, RayKind::Reflection, RayKind::Refraction][k % 3],
            )
        };
        let mut wave = Wave::with_capacity(3);
        let mut shadows = ShadowBatch::default();
        for round in 0..2 {
            wave.clear();
            shadows.clear();
            let n = 200 + 50 * round;
            for k in 0..n {
                let (o, d, t, p, w, depth, kind) = ray(k);
                let path = Path {
                    weight: w,
                    pixel: p,
                    depth,
                    kind,
                };
                wave.push(o, d, t, path);
                shadows.push(d, o, t + 1.0, w * 2.0, p + 1);
            }
            assert_eq!((wave.len(), shadows.rays.len()), (n, n));
            // Kinds cycle camera, reflection, refraction (`ray`), counted
            // afresh after the clear.
            let kinds = [RayKind::Camera, RayKind::Reflection, RayKind::Refraction];
            for (j, kind) in kinds.into_iter().enumerate() {
                assert_eq!(wave.count(kind), (n + 2 - j) as u64 / 3, "{kind:?}");
            }
            assert_eq!(wave.rays.t_max().len(), n);
            let lengths = |c: [&[f32]; 3]| c.map(<[f32]>::len);
            assert_eq!(lengths(wave.rays.origins()), [n; 3]);
            assert_eq!(lengths(wave.rays.directions()), [n; 3]);
            assert_eq!(wave.paths().len(), n);
            assert_eq!(shadows.paths().len(), n);
            for k in 0..n {
                let (o, d, t, p, w, depth, kind) = ray(k);
                assert_eq!(wave.rays.origin(k), o);
                assert_eq!(wave.rays.direction(k), d);
                let [ox, oy, oz] = wave.rays.origins();
                let [dx, dy, dz] = wave.rays.directions();
                assert_eq!(Vec3A::new(ox[k], oy[k], oz[k]), o);
                assert_eq!(Vec3A::new(dx[k], dy[k], dz[k]), d);
                assert_eq!(wave.rays.t_max()[k], t);
                let path = wave.paths()[k];
                assert_eq!((path.pixel, path.weight), (p, w));
                assert_eq!((path.depth, path.kind), (depth, kind));
                assert_eq!(shadows.rays.origin(k), d);
                assert_eq!(shadows.rays.direction(k), o);
                assert_eq!(shadows.rays.t_max()[k], t + 1.0);
                let lit = shadows.paths()[k];
                assert_eq!((lit.contribution, lit.pixel), (w * 2.0, p + 1));
            }
        }
        // The camera wave: its shared columns, of its length.
        let w = Vec3::splat(0.25);
        wave.clear();
        let d = [
            std::array::from_fn(|k| k as f32),
            [1.0; 8],
            std::array::from_fn(|k| -(k as f32)),
        ];
        // Ray `k` of `wave` is the camera ray of lane `lane` of `d`, for
        // pixel `k`.
        let camera_ray = |wave: &Wave, k: usize, lane: usize| {
            let lane = lane as f32;
            assert_eq!(wave.rays.origin(k), Vec3A::ZERO);
            assert_eq!(wave.rays.direction(k), Vec3A::new(lane, 1.0, -lane));
            assert_eq!(wave.rays.t_max()[k], f32::INFINITY);
            let path = wave.paths()[k];
            assert_eq!((path.pixel, path.depth, path.weight), (k as u32, 0, w));
            assert_eq!(path.kind, RayKind::Camera);
        };
        wave.camera8(&d, &[0, 1, 2], w);
        wave.camera8(&d, &[3, 4], w);
        assert_eq!(wave.len(), 5);
        assert_eq!(
            [RayKind::Camera, RayKind::Reflection, RayKind::Refraction].map(|k| wave.count(k)),
            [5, 0, 0]
        );
        for k in 0..5 {
            // Each call's lanes from the first, in order.
            camera_ray(&wave, k, if k < 3 { k } else { k - 3 });
        }
        // Full groups, over stale rays and past the room the wave had.
        let mut wave = Wave::default();
        for k in 0..100 {
            let path = Path {
                weight: Vec3::ONE,
                pixel: 7,
                depth: 3,
                kind: RayKind::Reflection,
            };
            wave.push(Vec3A::ONE, Vec3A::X, 1.0, path);
            assert_eq!(wave.len(), k + 1);
        }
        wave.clear();
        let pixels: Vec<u32> = (0..96).collect();
        for group in pixels.chunks(8) {
            wave.camera8(&d, group, w);
        }
        assert_eq!(wave.len(), 96);
        for k in 0..96 {
            camera_ray(&wave, k, k % 8);
        }
    }
}
