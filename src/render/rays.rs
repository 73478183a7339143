//! Structure-of-arrays ray batches: what a wave is made of.
//!
//! Each batch is a set of columns, filled by `push` into capacity reserved
//! once per worker, and emptied by `clear`: the wave loop allocates nothing
//! once its buffers have grown to the tile's working set.

use glam::{Vec3, Vec3A};

/// The geometry of a set of rays.
#[derive(Clone, Debug, Default)]
pub struct RayBatch {
    pub ox: Vec<f32>,
    pub oy: Vec<f32>,
    pub oz: Vec<f32>,
    pub dx: Vec<f32>,
    pub dy: Vec<f32>,
    pub dz: Vec<f32>,
    pub t_max: Vec<f32>,
}

impl RayBatch {
    pub fn with_capacity(n: usize) -> Self {
        let col = || Vec::with_capacity(n);
        Self {
            ox: col(),
            oy: col(),
            oz: col(),
            dx: col(),
            dy: col(),
            dz: col(),
            t_max: col(),
        }
    }
    #[inline]
    pub fn len(&self) -> usize {
        self.ox.len()
    }
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.ox.is_empty()
    }
    pub fn clear(&mut self) {
        for c in [
            &mut self.ox,
            &mut self.oy,
            &mut self.oz,
            &mut self.dx,
            &mut self.dy,
            &mut self.dz,
            &mut self.t_max,
        ] {
            c.clear();
        }
    }
    /// Always inlined: the shading stage, which spawns rays, left it out of
    /// line, a call per ray (this and [`PathBatch::push`] inlined: 2.4%
    /// fewer instructions in a render of the classic scene).
    #[inline(always)]
    pub fn push(&mut self, o: Vec3A, d: Vec3A, t_max: f32) {
        self.ox.push(o.x);
        self.oy.push(o.y);
        self.oz.push(o.z);
        self.dx.push(d.x);
        self.dy.push(d.y);
        self.dz.push(d.z);
        self.t_max.push(t_max);
    }
    #[inline]
    pub fn origin(&self, i: usize) -> Vec3A {
        Vec3A::new(self.ox[i], self.oy[i], self.oz[i])
    }
    #[inline]
    pub fn direction(&self, i: usize) -> Vec3A {
        Vec3A::new(self.dx[i], self.dy[i], self.dz[i])
    }
}

/// Which wave a ray belongs to, for statistics.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum RayKind {
    Camera = 0,
    Reflection = 1,
    Refraction = 2,
}

/// What a ray carries back to its pixel.
#[derive(Clone, Debug, Default)]
pub struct PathBatch {
    /// Pixel index within the tile.
    pub pixel: Vec<u32>,
    pub weight_r: Vec<f32>,
    pub weight_g: Vec<f32>,
    pub weight_b: Vec<f32>,
    pub depth: Vec<u8>,
    pub kind: Vec<RayKind>,
}

impl PathBatch {
    pub fn with_capacity(n: usize) -> Self {
        Self {
            pixel: Vec::with_capacity(n),
            weight_r: Vec::with_capacity(n),
            weight_g: Vec::with_capacity(n),
            weight_b: Vec::with_capacity(n),
            depth: Vec::with_capacity(n),
            kind: Vec::with_capacity(n),
        }
    }
    pub fn clear(&mut self) {
        self.pixel.clear();
        self.weight_r.clear();
        self.weight_g.clear();
        self.weight_b.clear();
        self.depth.clear();
        self.kind.clear();
    }
    /// Always inlined, as [`RayBatch::push`].
    #[inline(always)]
    pub fn push(&mut self, pixel: u32, weight: Vec3, depth: u8, kind: RayKind) {
        self.pixel.push(pixel);
        self.weight_r.push(weight.x);
        self.weight_g.push(weight.y);
        self.weight_b.push(weight.z);
        self.depth.push(depth);
        self.kind.push(kind);
    }
    #[inline]
    pub fn weight(&self, i: usize) -> Vec3 {
        Vec3::new(self.weight_r[i], self.weight_g[i], self.weight_b[i])
    }
}

/// A wave: rays and what they carry, index-aligned.
#[derive(Clone, Debug, Default)]
pub struct Wave {
    pub rays: RayBatch,
    pub paths: PathBatch,
}

impl Wave {
    pub fn with_capacity(n: usize) -> Self {
        Self {
            rays: RayBatch::with_capacity(n),
            paths: PathBatch::with_capacity(n),
        }
    }
    pub fn len(&self) -> usize {
        self.rays.len()
    }
    pub fn is_empty(&self) -> bool {
        self.rays.is_empty()
    }
    pub fn clear(&mut self) {
        self.rays.clear();
        self.paths.clear();
    }
}

/// What the intersect stage fills in, index-aligned with a wave.
#[derive(Clone, Debug, Default)]
pub struct HitBatch {
    pub t: Vec<f32>,
    /// `u32::MAX` for a miss.
    pub instance: Vec<u32>,
    pub prim: Vec<u32>,
    pub u: Vec<f32>,
    pub v: Vec<f32>,
}

impl HitBatch {
    pub fn with_capacity(n: usize) -> Self {
        Self {
            t: Vec::with_capacity(n),
            instance: Vec::with_capacity(n),
            prim: Vec::with_capacity(n),
            u: Vec::with_capacity(n),
            v: Vec::with_capacity(n),
        }
    }

    /// Sizes every column for `n` hits, for the intersect stage to fill by
    /// index (the new entries' values are placeholders).
    pub fn resize(&mut self, n: usize) {
        self.t.resize(n, 0.0);
        self.instance.resize(n, 0);
        self.prim.resize(n, 0);
        self.u.resize(n, 0.0);
        self.v.resize(n, 0.0);
    }
}

/// Shadow rays: an unoccluded one adds its contribution to its pixel.
#[derive(Clone, Debug, Default)]
pub struct ShadowBatch {
    pub rays: RayBatch,
    pub contribution: Vec<Vec3>,
    pub pixel: Vec<u32>,
}

impl ShadowBatch {
    pub fn with_capacity(n: usize) -> Self {
        Self {
            rays: RayBatch::with_capacity(n),
            contribution: Vec::with_capacity(n),
            pixel: Vec::with_capacity(n),
        }
    }
    pub fn clear(&mut self) {
        self.rays.clear();
        self.contribution.clear();
        self.pixel.clear();
    }
}
