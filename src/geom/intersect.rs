//! Ray/shape intersection in a shape's local frame.
//!
//! Every test takes a ray `o + t d` (`d` need not be unit length: instance
//! transforms preserve `t`), returns the nearest `t` in `(0, t_max)` or
//! `None`, and never reports a hit for NaN or infinite input. Spawned rays
//! start from origins that robust offsets (see [`super::offset`]) have already
//! moved off their surface, so no test uses a scale-dependent epsilon.

use glam::{DVec3, Vec3A};

use super::float::{difference_of_products, finite_by_difference, gamma};
use super::simd::Simd;

/// Sphere of `radius` centred at the local origin.
///
/// Solved in f64 with the cancellation-free form of the quadratic (Haines et
/// al., Ray Tracing Gems ch. 7): the discriminant comes from the squared
/// distance between the centre and the ray's closest point, so rays that
/// start far from a small sphere keep their precision.
#[inline(always)]
pub fn sphere(o: Vec3A, d: Vec3A, radius: f32, t_max: f32) -> Option<f32> {
    let o = DVec3::new(o.x as f64, o.y as f64, o.z as f64);
    let d = DVec3::new(d.x as f64, d.y as f64, d.z as f64);
    let r = radius as f64;
    let a = d.length_squared();
    if !(a > 0.0) || !a.is_finite() || !o.is_finite() {
        return None;
    }
    let b = -o.dot(d); // b' = -(o . d); roots are (b' +- sqrt(disc)) / a
    let closest = o + (b / a) * d;
    let disc = a * (r * r - closest.length_squared());
    if !(disc >= 0.0) {
        return None;
    }
    let sq = disc.sqrt();
    let q = if b >= 0.0 { b + sq } else { b - sq };
    let c = o.length_squared() - r * r;
    let (mut t0, mut t1) = (c / q, q / a);
    if q == 0.0 {
        // Ray from the centre straight out: both roots from the second form.
        t0 = (b - sq) / a;
        t1 = (b + sq) / a;
    }
    if t0 > t1 {
        std::mem::swap(&mut t0, &mut t1);
    }
    let t_max = t_max as f64;
    let t = if t0 > 0.0 { t0 } else { t1 };
    (t > 0.0 && t < t_max).then_some(t as f32)
}

/// [`sphere`]'s answers for the `lanes` (a bit mask) of eight local rays
/// in structure-of-arrays form (`o[axis][lane]`), lane `i` within
/// `t_max[i]`: the lanes hit, and their `t`.
///
/// Every lane runs [`sphere`]'s f64 arithmetic, operation for operation,
/// in loops over the lanes that compile to four-wide f64 instructions
/// under the AVX2 + FMA dispatch; so each lane's answer is [`sphere`]'s,
/// bit for bit. Where none of `lanes` reaches the sphere (the
/// discriminant), the square root and the divisions are skipped. Where
/// `q == 0` (`b == 0` and a zero discriminant: a ray along the tangent
/// plane at its origin, which lies on the sphere), [`sphere`] takes both
/// roots from the second form, `0 / a`, and misses; this form's `c / q`
/// is then `0 / 0` and its `q / a` zero, and it misses too, so that
/// branch is left out. `t` is meaningful only for the lanes hit.
#[inline(always)]
pub fn sphere8(
    isa: impl Simd,
    o: &[[f32; 8]; 3],
    d: &[[f32; 8]; 3],
    lanes: u8,
    radius: f32,
    t_max: &[f32; 8],
) -> (u8, [f32; 8]) {
    let r = radius as f64;
    let mut ok = [0i32; 8];
    let (mut a, mut b, mut disc) = ([0.0f64; 8], [0.0f64; 8], [0.0f64; 8]);
    for i in 0..8 {
        let (ox, oy, oz) = (o[0][i] as f64, o[1][i] as f64, o[2][i] as f64);
        let (dx, dy, dz) = (d[0][i] as f64, d[1][i] as f64, d[2][i] as f64);
        a[i] = dx * dx + dy * dy + dz * dz;
        let finite = |x: f64| x.abs() < f64::INFINITY;
        b[i] = -(ox * dx + oy * dy + oz * dz);
        let s = b[i] / a[i];
        let (cx, cy, cz) = (ox + s * dx, oy + s * dy, oz + s * dz);
        disc[i] = a[i] * (r * r - (cx * cx + cy * cy + cz * cz));
        // `&` rather than `&&`: every lane's tests, without branches.
        let reach = (a[i] > 0.0)
            & finite_by_difference(a[i])
            & finite(ox)
            & finite(oy)
            & finite(oz)
            & (disc[i] >= 0.0);
        ok[i] = -(reach as i32);
    }
    let reach = isa.sign_mask(&ok) & lanes;
    let mut out = [0.0f32; 8];
    if reach == 0 {
        return (0, out);
    }
    let (mut t0, mut t1) = ([0.0f64; 8], [0.0f64; 8]);
    for i in 0..8 {
        let (ox, oy, oz) = (o[0][i] as f64, o[1][i] as f64, o[2][i] as f64);
        let sq = disc[i].sqrt();
        let q = if b[i] >= 0.0 { b[i] + sq } else { b[i] - sq };
        let c = (ox * ox + oy * oy + oz * oz) - r * r;
        t0[i] = c / q;
        t1[i] = q / a[i];
    }
    for i in 0..8 {
        let (t0, t1) = if t0[i] > t1[i] {
            (t1[i], t0[i])
        } else {
            (t0[i], t1[i])
        };
        let t = if t0 > 0.0 { t0 } else { t1 };
        ok[i] &= -(((t > 0.0) & (t < t_max[i] as f64)) as i32);
        out[i] = t as f32;
    }
    (isa.sign_mask(&ok) & reach, out)
}

/// Rectangle `|x| <= hx, |z| <= hz` in the local plane `y = 0`.
#[inline(always)]
pub fn quad(o: Vec3A, d: Vec3A, hx: f32, hz: f32, t_max: f32) -> Option<f32> {
    let t = plane(o, d, t_max)?;
    let p = o + t * d;
    (p.x.abs() <= hx && p.z.abs() <= hz).then_some(t)
}

/// The infinite local plane `y = 0`.
#[inline(always)]
pub fn plane(o: Vec3A, d: Vec3A, t_max: f32) -> Option<f32> {
    // The sign of t is exact: a spawned origin is strictly off the plane.
    let t = -o.y / d.y;
    (t > 0.0 && t < t_max && t.is_finite() && o.x.is_finite() && o.z.is_finite() && d.is_finite())
        .then_some(t)
}

/// [`plane`]'s answers for the `lanes` (a bit mask) of eight local rays
/// in structure-of-arrays form, lane `i` within `t_max[i]`: the lanes hit,
/// and their `t`, each [`plane`]'s bit for bit (the same operations lane
/// by lane, in one loop that compiles to eight-wide instructions).
#[inline(always)]
pub fn plane8(
    isa: impl Simd,
    o: &[[f32; 8]; 3],
    d: &[[f32; 8]; 3],
    lanes: u8,
    t_max: &[f32; 8],
) -> (u8, [f32; 8]) {
    let mut ok = [0i32; 8];
    let mut out = [0.0f32; 8];
    for i in 0..8 {
        let finite = |x: f32| x.abs() < f32::INFINITY;
        let t = -o[1][i] / d[1][i];
        let hit = (t > 0.0)
            & (t < t_max[i])
            & finite_by_difference(t)
            & finite(o[0][i])
            & finite(o[2][i])
            & finite(d[0][i])
            & finite(d[1][i])
            & finite(d[2][i]);
        ok[i] = -(hit as i32);
        out[i] = t;
    }
    (isa.sign_mask(&ok) & lanes, out)
}

/// [`quad`]'s answers for eight local rays, as [`plane8`] gives
/// [`plane`]'s.
#[inline(always)]
pub fn quad8(
    isa: impl Simd,
    o: &[[f32; 8]; 3],
    d: &[[f32; 8]; 3],
    lanes: u8,
    hx: f32,
    hz: f32,
    t_max: &[f32; 8],
) -> (u8, [f32; 8]) {
    let (found, t) = plane8(isa, o, d, lanes, t_max);
    let mut inside = [0i32; 8];
    for i in 0..8 {
        let (px, pz) = (o[0][i] + t[i] * d[0][i], o[2][i] + t[i] * d[2][i]);
        inside[i] = -(((px.abs() <= hx) & (pz.abs() <= hz)) as i32);
    }
    (isa.sign_mask(&inside) & found, t)
}

/// A triangle hit: distance and barycentric weights of the three vertices.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleHit {
    pub t: f32,
    pub b0: f32,
    pub b1: f32,
    pub b2: f32,
}

/// Watertight ray/triangle intersection (Woop, Benthin and Wald 2013, in the
/// form of pbrt-v4's `IntersectTriangle`): the triangle is translated to the
/// ray origin, permuted so the ray's dominant axis is z, and sheared so the
/// ray is +z. The 2D edge functions are then exact in sign up to the shared
/// rounding of each vertex, so two triangles sharing an edge never both miss
/// a ray through that edge. An edge value of exactly zero is recomputed in
/// f64. Degenerate triangles (zero area, NaN vertices) never report a hit,
/// and `t` is accepted only once it exceeds its own error bound.
#[inline(always)]
pub fn triangle(
    o: Vec3A,
    d: Vec3A,
    p0: Vec3A,
    p1: Vec3A,
    p2: Vec3A,
    t_max: f32,
) -> Option<TriangleHit> {
    triangle_sheared(o, Shear::new(d), p0, p1, p2, t_max)
}

/// The per-ray part of [`triangle`]: the ray's dominant axis becomes z,
/// and the shear that makes the ray `+z`.
#[derive(Clone, Copy, Debug, Default)]
pub struct Shear {
    /// The dominant axis (0, 1 or 2); x and y are the next two, cyclically.
    pub kz: u32,
    pub sx: f32,
    pub sy: f32,
    pub sz: f32,
}

impl Shear {
    #[inline(always)]
    pub fn new(d: Vec3A) -> Self {
        let ad = d.abs();
        let kz = if ad.x > ad.y {
            if ad.x > ad.z { 0 } else { 2 }
        } else if ad.y > ad.z {
            1
        } else {
            2
        };
        let (kx, ky) = cyclic(kz);
        let sz = 1.0 / d[kz];
        Self {
            kz: kz as u32,
            sx: -d[kx] * sz,
            sy: -d[ky] * sz,
            sz,
        }
    }
}

/// The two axes after `kz`, cyclically.
#[inline(always)]
fn cyclic(kz: usize) -> (usize, usize) {
    let kx = if kz == 2 { 0 } else { kz + 1 };
    let ky = if kx == 2 { 0 } else { kx + 1 };
    (kx, ky)
}

/// [`triangle`] for a ray whose [`Shear`] is already known.
#[inline(always)]
pub fn triangle_sheared(
    o: Vec3A,
    shear: Shear,
    p0: Vec3A,
    p1: Vec3A,
    p2: Vec3A,
    t_max: f32,
) -> Option<TriangleHit> {
    let (kz, (kx, ky)) = (shear.kz as usize, cyclic(shear.kz as usize));
    let permute = |p: Vec3A| {
        let p = p - o;
        Vec3A::new(p[kx], p[ky], p[kz])
    };
    let (mut p0t, mut p1t, mut p2t) = (permute(p0), permute(p1), permute(p2));
    let (sx, sy, sz) = (shear.sx, shear.sy, shear.sz);
    p0t.x += sx * p0t.z;
    p0t.y += sy * p0t.z;
    p1t.x += sx * p1t.z;
    p1t.y += sy * p1t.z;
    p2t.x += sx * p2t.z;
    p2t.y += sy * p2t.z;

    let mut e0 = difference_of_products(p1t.x, p2t.y, p1t.y, p2t.x);
    let mut e1 = difference_of_products(p2t.x, p0t.y, p2t.y, p0t.x);
    let mut e2 = difference_of_products(p0t.x, p1t.y, p0t.y, p1t.x);
    if e0 == 0.0 || e1 == 0.0 || e2 == 0.0 {
        let edge = |ax: f32, ay: f32, bx: f32, by: f32| {
            (ax as f64 * by as f64 - ay as f64 * bx as f64) as f32
        };
        e0 = edge(p1t.x, p1t.y, p2t.x, p2t.y);
        e1 = edge(p2t.x, p2t.y, p0t.x, p0t.y);
        e2 = edge(p0t.x, p0t.y, p1t.x, p1t.y);
    }
    if (e0 < 0.0 || e1 < 0.0 || e2 < 0.0) && (e0 > 0.0 || e1 > 0.0 || e2 > 0.0) {
        return None;
    }
    let det = e0 + e1 + e2;
    // Also rejects NaN: a NaN det fails `det.abs() > 0`.
    if !(det.abs() > 0.0) || !det.is_finite() {
        return None;
    }

    p0t.z *= sz;
    p1t.z *= sz;
    p2t.z *= sz;
    let t_scaled = e0 * p0t.z + e1 * p1t.z + e2 * p2t.z;
    if det < 0.0 && (t_scaled >= 0.0 || t_scaled < t_max * det) {
        return None;
    }
    if det > 0.0 && (t_scaled <= 0.0 || t_scaled > t_max * det) {
        return None;
    }

    let inv_det = 1.0 / det;
    let t = t_scaled * inv_det;

    // Conservative check that t is positive. t is a convex combination of
    // the vertices' sheared z, so when every vertex is in front of the
    // origin by more than their rounding error, it is. Otherwise (a triangle
    // through the origin's plane: where self-intersection lives) use
    // pbrt-v4's bound (section 6.8.4), which also charges the edge functions'
    // error. That bound alone grows without limit as det shrinks, and so
    // rejects true hits on rays through a vertex: a leak the first test
    // avoids.
    let max_zt = p0t.z.abs().max(p1t.z.abs()).max(p2t.z.abs());
    let delta_z = gamma(3) * max_zt;
    let min_zt = p0t.z.min(p1t.z).min(p2t.z);
    if !(min_zt > delta_z) {
        let max_xt = p0t.x.abs().max(p1t.x.abs()).max(p2t.x.abs());
        let max_yt = p0t.y.abs().max(p1t.y.abs()).max(p2t.y.abs());
        let delta_x = gamma(5) * (max_xt + max_zt);
        let delta_y = gamma(5) * (max_yt + max_zt);
        let delta_e = 2.0 * (gamma(2) * max_xt * max_yt + delta_y * max_xt + delta_x * max_yt);
        let max_e = e0.abs().max(e1.abs()).max(e2.abs());
        let delta_t =
            3.0 * (gamma(3) * max_e * max_zt + delta_e * max_zt + delta_z * max_e) * inv_det.abs();
        if !(t > delta_t) {
            return None;
        }
    }
    if !t.is_finite() {
        return None;
    }
    Some(TriangleHit {
        t,
        b0: e0 * inv_det,
        b1: e1 * inv_det,
        b2: e2 * inv_det,
    })
}

/// Eight rays in structure-of-arrays lanes, for [`triangle8`].
#[derive(Clone, Copy, Debug, Default)]
pub struct Rays8 {
    pub o: [[f32; 8]; 3],
    pub d: [[f32; 8]; 3],
    pub kz: [u32; 8],
    pub sx: [f32; 8],
    pub sy: [f32; 8],
    pub sz: [f32; 8],
}

impl Rays8 {
    /// Puts ray `o + t d` in lane `i`: one lane of [`set8`](Self::set8),
    /// and what the tests hold it to.
    #[cfg(test)]
    #[inline(always)]
    pub fn set(&mut self, i: usize, o: Vec3A, d: Vec3A) {
        let s = Shear::new(d);
        for a in 0..3 {
            self.o[a][i] = o[a];
            self.d[a][i] = d[a];
        }
        (self.kz[i], self.sx[i], self.sy[i], self.sz[i]) = (s.kz, s.sx, s.sy, s.sz);
    }

    /// Puts ray `(o[..][i], d[..][i])` in each lane `i` whose `keep[i]` is
    /// all ones, as the one-lane `set` (the tests' reference) puts it, bit
    /// for bit, and zero in
    /// each lane whose `keep[i]` is zero (every field as in
    /// `Rays8::default()`): [`Shear::new`]'s choice of axis as selects, so
    /// that the eight lanes run as vector code.
    #[inline(always)]
    pub fn set8(&mut self, o: &[[f32; 8]; 3], d: &[[f32; 8]; 3], keep: &[u32; 8]) {
        let sel = |x: f32, i: usize| kept(x, keep[i]);
        for i in 0..8 {
            let (dx, dy, dz) = (d[0][i], d[1][i], d[2][i]);
            let (ax, ay, az) = (dx.abs(), dy.abs(), dz.abs());
            let (x_max, y_max) = ((ax > ay) & (ax > az), !(ax > ay) & (ay > az));
            // The dominant axis's component, and the next two's, cyclically.
            let (dk, dkx, dky) = if x_max {
                (dx, dy, dz)
            } else if y_max {
                (dy, dz, dx)
            } else {
                (dz, dx, dy)
            };
            let kz = if x_max {
                0
            } else if y_max {
                1
            } else {
                2
            };
            let sz = 1.0 / dk;
            self.kz[i] = kz & keep[i];
            self.sx[i] = sel(-dkx * sz, i);
            self.sy[i] = sel(-dky * sz, i);
            self.sz[i] = sel(sz, i);
            for a in 0..3 {
                self.o[a][i] = sel(o[a][i], i);
                self.d[a][i] = sel(d[a][i], i);
            }
        }
    }

    #[inline(always)]
    pub fn origin(&self, i: usize) -> Vec3A {
        Vec3A::new(self.o[0][i], self.o[1][i], self.o[2][i])
    }

    #[inline(always)]
    pub fn dir(&self, i: usize) -> Vec3A {
        Vec3A::new(self.d[0][i], self.d[1][i], self.d[2][i])
    }

    #[inline(always)]
    fn shear(&self, i: usize) -> Shear {
        Shear {
            kz: self.kz[i],
            sx: self.sx[i],
            sy: self.sy[i],
            sz: self.sz[i],
        }
    }
}

/// Eight lanes' [`TriangleHit`]s, field by field: how [`triangle8`] hands
/// them back, as its loop computes them (gathering them into eight
/// structures had cost 4% of the shared primary rays' walk).
#[derive(Clone, Copy, Debug, Default)]
pub struct TriangleHits8 {
    pub t: [f32; 8],
    pub b0: [f32; 8],
    pub b1: [f32; 8],
    pub b2: [f32; 8],
}

impl TriangleHits8 {
    /// Lane `i`'s hit.
    #[inline(always)]
    pub fn lane(&self, i: usize) -> TriangleHit {
        TriangleHit {
            t: self.t[i],
            b0: self.b0[i],
            b1: self.b1[i],
            b2: self.b2[i],
        }
    }

    /// Puts `h` in lane `i`.
    #[inline(always)]
    fn set(&mut self, i: usize, h: TriangleHit) {
        (self.t[i], self.b0[i], self.b1[i], self.b2[i]) = (h.t, h.b0, h.b1, h.b2);
    }
}

/// [`triangle`]'s answers for one triangle and the `lanes` (a bit mask) of
/// `rays`, lane `i` within `t_max[i]`: the lanes hit, and their hits
/// (meaningful only in those lanes).
///
/// Every lane runs [`triangle`]'s arithmetic, operation for operation, in
/// a loop over the lanes that compiles to eight-wide instructions under the
/// AVX2 + FMA dispatch; the rare lanes that take one of its slow paths (an
/// edge function of exactly zero, a triangle through the origin's plane)
/// are finished by [`triangle_sheared`] itself. So each lane's answer is
/// [`triangle`]'s, bit for bit.
#[inline(always)]
pub fn triangle8(
    isa: impl Simd,
    rays: &Rays8,
    lanes: u8,
    p0: Vec3A,
    p1: Vec3A,
    p2: Vec3A,
    t_max: &[f32; 8],
) -> (u8, TriangleHits8) {
    let mut out = TriangleHits8::default();
    if lanes.count_ones() == 1 {
        // One lane (a packet's lane walked on alone): the one-ray test.
        let i = lanes.trailing_zeros() as usize;
        return match triangle_sheared(rays.origin(i), rays.shear(i), p0, p1, p2, t_max[i]) {
            Some(h) => {
                out.set(i, h);
                (lanes, out)
            }
            None => (0, out),
        };
    }
    // First the edge functions, in every lane; then, unless every lane
    // is clearly outside the triangle, the rest of the test. On the shared
    // rays, every lane is outside in 50% of the calls for primary rays
    // (434,570 of 864,843) and 65% for shadow rays (677,514 of 1,039,207),
    // and stopping there cut their walks by 3.0% and 2.4% of instructions.
    let sel = |c: bool, a: f32, b: f32| if c { a } else { b };
    let mut e = [[0.0f32; 8]; 3];
    let mut z = [[0.0f32; 8]; 3];
    let mut live = [0i32; 8];
    let mut exact_zero = [false; 8];
    for i in 0..8 {
        let k = rays.kz[i];
        let (x0, x1) = (k == 0, k == 1);
        // (v[kx], v[ky], v[kz]) of v = p - o.
        let permute = |p: Vec3A| {
            let v = [p.x - rays.o[0][i], p.y - rays.o[1][i], p.z - rays.o[2][i]];
            (
                sel(x0, v[1], sel(x1, v[2], v[0])),
                sel(x0, v[2], sel(x1, v[0], v[1])),
                sel(x0, v[0], sel(x1, v[1], v[2])),
            )
        };
        let (mut ax, mut ay, az) = permute(p0);
        let (mut bx, mut by, bz) = permute(p1);
        let (mut cx, mut cy, cz) = permute(p2);
        let (sx, sy) = (rays.sx[i], rays.sy[i]);
        ax += sx * az;
        ay += sy * az;
        bx += sx * bz;
        by += sy * bz;
        cx += sx * cz;
        cy += sy * cz;
        let e0 = difference_of_products(bx, cy, by, cx);
        let e1 = difference_of_products(cx, ay, cy, ax);
        let e2 = difference_of_products(ax, by, ay, bx);
        exact_zero[i] = e0 == 0.0 || e1 == 0.0 || e2 == 0.0;
        let outside = (e0 < 0.0 || e1 < 0.0 || e2 < 0.0) && (e0 > 0.0 || e1 > 0.0 || e2 > 0.0);
        live[i] = -((exact_zero[i] || !outside) as i32);
        (e[0][i], e[1][i], e[2][i]) = (e0, e1, e2);
        (z[0][i], z[1][i], z[2][i]) = (az, bz, cz);
    }
    if isa.sign_mask(&live) & lanes == 0 {
        return (0, out);
    }
    let mut hit = [0i32; 8];
    let mut slow = [0i32; 8];
    for i in 0..8 {
        let (e0, e1, e2) = (e[0][i], e[1][i], e[2][i]);
        let exact_zero = exact_zero[i];
        // Outside where not live. A lane with an edge function of exactly
        // zero is live whether or not it is outside: it goes the slow way
        // (`slow` below) and is never a fast hit, so `outside` does not
        // matter there.
        let outside = live[i] == 0;
        let det = e0 + e1 + e2;
        let degenerate = !(det.abs() > 0.0) || !(det.abs() < f32::INFINITY);
        let sz = rays.sz[i];
        let (az, bz, cz) = (z[0][i] * sz, z[1][i] * sz, z[2][i] * sz);
        let t_scaled = e0 * az + e1 * bz + e2 * cz;
        let limit = t_max[i] * det;
        let behind_or_far = (det < 0.0 && (t_scaled >= 0.0 || t_scaled < limit))
            || (det > 0.0 && (t_scaled <= 0.0 || t_scaled > limit));
        let inv_det = 1.0 / det;
        let ti = t_scaled * inv_det;
        let abs_max = |a: f32, b: f32| if a.abs() > b.abs() { a.abs() } else { b.abs() };
        let max_zt = abs_max(abs_max(az, bz), cz);
        let delta_z = gamma(3) * max_zt;
        let min = |a: f32, b: f32| if a < b { a } else { b };
        let min_zt = min(min(az, bz), cz);
        // A NaN z also goes the slow way: the scalar test's `max` and
        // `min` skip NaN where these would not.
        let near_origin = !(min_zt > delta_z) || az.is_nan() || bz.is_nan() || cz.is_nan();
        let rejected = outside || degenerate || behind_or_far;
        let finite = ti.abs() < f32::INFINITY;
        slow[i] = -((exact_zero || (!rejected && near_origin)) as i32);
        hit[i] = -((!exact_zero && !rejected && !near_origin && finite) as i32);
        out.t[i] = ti;
        out.b0[i] = e0 * inv_det;
        out.b1[i] = e1 * inv_det;
        out.b2[i] = e2 * inv_det;
    }
    let slow = isa.sign_mask(&slow) & lanes;
    let mut found = isa.sign_mask(&hit) & lanes & !slow;
    let mut rest = slow;
    while rest != 0 {
        let i = rest.trailing_zeros() as usize;
        rest &= rest - 1;
        if let Some(h) = triangle_sheared(rays.origin(i), rays.shear(i), p0, p1, p2, t_max[i]) {
            out.set(i, h);
            found |= 1 << i;
        }
    }
    (found, out)
}

/// `x` where `keep` is all ones, `+0.0` where it is zero: how a lane
/// outside a packet's mask is cleared without a branch.
#[inline(always)]
pub fn kept(x: f32, keep: u32) -> f32 {
    f32::from_bits(x.to_bits() & keep)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::simd::{Baseline, Level};
    use glam::vec3a;

    /// The levels above the baseline that this CPU runs: the eight-lane
    /// tests hold each one's build to the baseline's, bit for bit.
    fn simd_levels() -> impl Iterator<Item = Level> {
        Level::ALL
            .into_iter()
            .filter(|&l| l > Level::Baseline && l <= Level::supported())
    }

    const INF: f32 = f32::INFINITY;

    #[test]
    fn sphere_hit_from_outside_is_near_root() {
        let t = sphere(vec3a(0.0, 0.0, -5.0), vec3a(0.0, 0.0, 1.0), 1.0, INF).unwrap();
        assert_eq!(t, 4.0);
        // Off-axis: distance to the chord, x = 0.6 gives z = -0.8.
        let t = sphere(vec3a(0.6, 0.0, -5.0), vec3a(0.0, 0.0, 1.0), 1.0, INF).unwrap();
        assert!((t - 4.2).abs() < 1e-6);
    }

    #[test]
    fn sphere_hit_from_inside_is_far_root() {
        let t = sphere(Vec3A::ZERO, vec3a(0.0, 1.0, 0.0), 2.0, INF).unwrap();
        assert_eq!(t, 2.0);
        let t = sphere(vec3a(0.0, 0.5, 0.0), vec3a(0.0, -1.0, 0.0), 1.0, INF).unwrap();
        assert!((t - 1.5).abs() < 1e-6);
    }

    #[test]
    fn sphere_misses_behind_beside_and_beyond_tmax() {
        let d = vec3a(0.0, 0.0, 1.0);
        assert!(sphere(vec3a(0.0, 0.0, 5.0), d, 1.0, INF).is_none()); // behind
        assert!(sphere(vec3a(1.0001, 0.0, -5.0), d, 1.0, INF).is_none()); // beside
        assert!(sphere(vec3a(0.0, 0.0, -5.0), d, 1.0, 3.9).is_none()); // t_max
    }

    #[test]
    fn sphere_grazing_ray_touches_once() {
        let t = sphere(vec3a(1.0, 0.0, -5.0), vec3a(0.0, 0.0, 1.0), 1.0, INF).unwrap();
        assert!((t - 5.0).abs() < 1e-4);
    }

    #[test]
    fn sphere_unnormalised_direction_keeps_parameter() {
        // d twice as long: the hit at distance 4 is at t = 2.
        let t = sphere(vec3a(0.0, 0.0, -5.0), vec3a(0.0, 0.0, 2.0), 1.0, INF).unwrap();
        assert_eq!(t, 2.0);
    }

    #[test]
    fn sphere_rejects_nan() {
        assert!(sphere(vec3a(f32::NAN, 0.0, -5.0), Vec3A::Z, 1.0, INF).is_none());
        assert!(sphere(vec3a(0.0, 0.0, -5.0), vec3a(0.0, f32::NAN, 1.0), 1.0, INF).is_none());
        assert!(sphere(vec3a(0.0, 0.0, -5.0), Vec3A::ZERO, 1.0, INF).is_none());
    }

    #[test]
    fn quad_hits_inside_misses_outside() {
        let d = vec3a(0.0, -1.0, 0.0);
        assert_eq!(quad(vec3a(0.5, 2.0, -0.9), d, 1.0, 1.0, INF), Some(2.0));
        assert_eq!(quad(vec3a(1.0, 2.0, 0.0), d, 1.0, 1.0, INF), Some(2.0)); // on the edge
        assert!(quad(vec3a(1.01, 2.0, 0.0), d, 1.0, 1.0, INF).is_none());
        assert!(quad(vec3a(0.0, 2.0, 2.0), d, 1.0, 3.0, INF).is_some());
        // From below (two-sided geometry), and parallel rays miss.
        assert_eq!(quad(vec3a(0.0, -3.0, 0.0), -d, 1.0, 1.0, INF), Some(3.0));
        assert!(quad(vec3a(0.0, 0.0, -5.0), Vec3A::Z, 1.0, 1.0, INF).is_none());
        // Oblique: 45 degrees from (0, 1, -2) lands at z = -1.
        let t = quad(vec3a(0.0, 1.0, -2.0), vec3a(0.0, -1.0, 1.0), 1.0, 1.0, INF).unwrap();
        assert_eq!(t, 1.0);
    }

    #[test]
    fn plane_hits_anywhere_and_respects_tmax() {
        let d = vec3a(0.3, -1.0, 0.2);
        assert_eq!(plane(vec3a(1e5, 4.0, -1e5), d, INF), Some(4.0));
        assert!(plane(vec3a(0.0, 4.0, 0.0), d, 3.0).is_none());
        assert!(plane(vec3a(0.0, 4.0, 0.0), -d, INF).is_none());
        assert!(plane(vec3a(0.0, 4.0, 0.0), vec3a(1.0, 0.0, 0.0), INF).is_none());
    }

    fn tri() -> (Vec3A, Vec3A, Vec3A) {
        (
            vec3a(0.0, 0.0, 0.0),
            vec3a(1.0, 0.0, 0.0),
            vec3a(0.0, 1.0, 0.0),
        )
    }

    #[test]
    fn triangle_hit_gives_barycentrics() {
        let (a, b, c) = tri();
        let h = triangle(vec3a(0.25, 0.5, 2.0), vec3a(0.0, 0.0, -1.0), a, b, c, INF).unwrap();
        assert_eq!(h.t, 2.0);
        assert!((h.b0 - 0.25).abs() < 1e-6);
        assert!((h.b1 - 0.25).abs() < 1e-6);
        assert!((h.b2 - 0.5).abs() < 1e-6);
        // Back face too (culling is the shader's business, not the test's).
        let h = triangle(vec3a(0.25, 0.5, -2.0), vec3a(0.0, 0.0, 1.0), a, b, c, INF).unwrap();
        assert_eq!(h.t, 2.0);
    }

    #[test]
    fn triangle_misses_outside_behind_and_parallel() {
        let (a, b, c) = tri();
        let down = vec3a(0.0, 0.0, -1.0);
        assert!(triangle(vec3a(0.6, 0.6, 2.0), down, a, b, c, INF).is_none());
        assert!(triangle(vec3a(0.2, 0.2, -2.0), down, a, b, c, INF).is_none());
        assert!(triangle(vec3a(0.2, 0.2, 2.0), down, a, b, c, 1.5).is_none());
        assert!(triangle(vec3a(-1.0, 0.2, 0.0), Vec3A::X, a, b, c, INF).is_none());
    }

    #[test]
    fn shared_edge_is_watertight() {
        // Two triangles sharing the diagonal of the unit square; rays exactly
        // through the diagonal must hit one of them.
        let (a, b, c, d) = (
            vec3a(0.0, 0.0, 0.0),
            vec3a(1.0, 0.0, 0.0),
            vec3a(1.0, 1.0, 0.0),
            vec3a(0.0, 1.0, 0.0),
        );
        for i in 1..1000 {
            let s = i as f32 / 1000.0;
            // Straight down onto the diagonal point (s, s, 0), and tilted so
            // the ray crosses the diagonal at other parameters.
            for dir in [
                vec3a(0.0, 0.0, -1.0),
                vec3a(0.3, -0.3, -1.0),
                vec3a(-0.21, 0.21, -1.0),
            ] {
                let o = vec3a(s, s, 0.0) - 3.0 * dir;
                let h1 = triangle(o, dir, a, b, c, INF);
                let h2 = triangle(o, dir, a, c, d, INF);
                assert!(h1.is_some() || h2.is_some(), "leak at s = {s}, dir {dir}");
            }
        }
    }

    #[test]
    fn ray_through_a_vertex_is_not_rejected_by_the_t_bound() {
        // Found by the closed-mesh stress test (a UV sphere at scale 1e-4):
        // the ray passes within rounding of the last vertex, so det is ~1e-15
        // and pbrt-v4's t error bound alone (2.7e-4) exceeded the true
        // t = 1.26e-4, and no triangle around the vertex reported the hit.
        let o = vec3a(-7.3118795e-6, 2.1779779e-5, -3.0598974e-5);
        let d = vec3a(-0.047926854, -0.96966887, 0.2396773);
        let p0 = vec3a(-2.6190808e-5, -9.774548e-5, -2.289673e-12);
        let p1 = vec3a(-1.2475746e-5, -9.558031e-5, -1.6424641e-6);
        let p2 = vec3a(-1.343057e-5, -0.000102015205, -1.1741377e-12);
        let h = triangle(o, d, p0, p1, p2, INF).expect("hit at the vertex");
        assert!((h.t - 1.2597e-4).abs() < 1e-8, "{}", h.t);
    }

    #[test]
    fn degenerate_triangles_never_hit() {
        let o = vec3a(0.5, 0.0, 2.0);
        let d = vec3a(0.0, 0.0, -1.0);
        let z = Vec3A::ZERO;
        let x = Vec3A::X;
        assert!(triangle(o, d, z, x, 2.0 * x, INF).is_none()); // collinear
        assert!(triangle(o, d, x, x, x, INF).is_none()); // a point
        let nan = vec3a(f32::NAN, 0.0, 0.0);
        assert!(triangle(o, d, z, x, nan, INF).is_none());
        assert!(triangle(o, vec3a(f32::NAN, 0.0, -1.0), z, x, Vec3A::Y, INF).is_none());
        assert!(triangle(o, Vec3A::ZERO, z, x, Vec3A::Y, INF).is_none());
    }

    /// A deterministic stream of test inputs (hashes of a running state).
    struct Stream(u32);

    impl Stream {
        fn next(&mut self) -> u32 {
            self.0 = crate::geom::sampling::hash(self.0);
            self.0
        }

        /// Uniform in [-1, 1].
        fn unit(&mut self) -> f32 {
            self.next() as f32 / u32::MAX as f32 * 2.0 - 1.0
        }
    }

    /// `Rays8::set8` puts each kept lane as `set` puts it, bit for bit, and
    /// leaves every other lane as `Rays8::default()` has it: directions
    /// with ties between their largest components, zeros of either sign,
    /// infinities, NaNs and random bit patterns.
    #[test]
    fn set8_puts_lanes_as_set_does() {
        let mut rng = Stream(0x2545_f491);
        let special = [0.0, -0.0, 1.0, -1.0, 0.5, -0.5, INF, -INF, f32::NAN, 1e-40];
        let pick = |r: &mut Stream| match r.next() % 4 {
            0 => special[(r.next() % special.len() as u32) as usize],
            1 => f32::from_bits(r.next()),
            _ => r.unit() * 4.0,
        };
        let fields = |r: &Rays8, i: usize| {
            let b = |v: &[[f32; 8]; 3]| v.map(|c| c[i].to_bits());
            (
                b(&r.o),
                b(&r.d),
                r.kz[i],
                [r.sx[i], r.sy[i], r.sz[i]].map(f32::to_bits),
            )
        };
        for case in 0..20_000 {
            let (mut o, mut d) = ([[0.0f32; 8]; 3], [[0.0f32; 8]; 3]);
            for i in 0..8 {
                for a in 0..3 {
                    o[a][i] = pick(&mut rng);
                    d[a][i] = pick(&mut rng);
                }
            }
            let lanes = (rng.next() & 0xff) as u8;
            let keep = std::array::from_fn(|i| if lanes & (1 << i) != 0 { u32::MAX } else { 0 });
            let (mut want, mut got) = (Rays8::default(), Rays8::default());
            for i in 0..8 {
                if lanes & (1 << i) != 0 {
                    let v = |c: &[[f32; 8]; 3]| vec3a(c[0][i], c[1][i], c[2][i]);
                    want.set(i, v(&o), v(&d));
                }
            }
            got.set8(&o, &d, &keep);
            for i in 0..8 {
                assert_eq!(fields(&got, i), fields(&want, i), "case {case} lane {i}");
            }
        }
    }

    /// `triangle8` against `triangle`, lane by lane, bit for bit, on
    /// packets built to reach every path: random rays and triangles of
    /// mixed dominant axes, rays through integer-grid vertices and edges
    /// (edge functions of exactly zero), triangles through the origin's
    /// plane, degenerate and NaN triangles, and finite `t_max`.
    #[test]
    fn eight_lanes_agree_with_one_ray_bit_for_bit() {
        let mut rng = Stream(0x9e37_79b9);
        let bits = |h: Option<TriangleHit>| {
            h.map(|h| {
                (
                    h.t.to_bits(),
                    h.b0.to_bits(),
                    h.b1.to_bits(),
                    h.b2.to_bits(),
                )
            })
        };
        let mut paths = [0usize; 4];
        for case in 0..20_000 {
            let kind = case % 5;
            let v = |r: &mut Stream| vec3a(r.unit(), r.unit(), r.unit());
            let (mut p0, mut p1, mut p2) = (v(&mut rng), v(&mut rng), v(&mut rng));
            if kind == 1 {
                // Integer grid: rays below aim at vertices and edges.
                (p0, p1, p2) = (
                    vec3a(0.0, 0.0, 0.0),
                    vec3a(1.0, 0.0, 0.0),
                    vec3a(0.0, 1.0, 0.0),
                );
            } else if kind == 2 {
                (p1, p2) = (p0 + (p1 - p0) * 0.5, p0 + (p1 - p0) * 0.25);
            } else if kind == 3 {
                p2.y = f32::NAN;
            }
            let mut rays = Rays8::default();
            let mut t_max = [INF; 8];
            for (i, t) in t_max.iter_mut().enumerate() {
                let o = match kind {
                    1 => vec3a(
                        (rng.next() % 3) as f32 * 0.5,
                        (rng.next() % 3) as f32 * 0.5,
                        2.0,
                    ),
                    // Origins on the triangle's plane region: the slow path.
                    4 => p0 * 0.3 + p1 * 0.3 + p2 * 0.4 + v(&mut rng) * 1e-6,
                    _ => v(&mut rng) * 3.0,
                };
                let d = if kind == 1 {
                    vec3a(0.0, 0.0, -1.0)
                } else {
                    (p0 * 0.2 + p1 * 0.3 + p2 * 0.5 - o + v(&mut rng) * 0.5).normalize()
                };
                rays.set(i, o, d);
                if rng.next().is_multiple_of(4) {
                    *t = rng.unit().abs() * 4.0;
                }
            }
            let lanes = (rng.next() & 0xff) as u8 | 1;
            let (found, hits) = triangle8(Baseline, &rays, lanes, p0, p1, p2, &t_max);
            for level in simd_levels() {
                let wide = crate::with_isa!(level, |isa| triangle8(
                    isa, &rays, lanes, p0, p1, p2, &t_max
                ));
                assert_eq!(wide.0, found, "{level:?}, case {case}");
                for i in 0..8 {
                    if found & (1 << i) != 0 {
                        let (wide, h) = (wide.1.lane(i), hits.lane(i));
                        assert_eq!(bits(Some(wide)), bits(Some(h)), "{level:?}, case {case}");
                    }
                }
            }
            for (i, &t) in t_max.iter().enumerate() {
                if lanes & (1 << i) == 0 {
                    assert_eq!(found & (1 << i), 0);
                    continue;
                }
                let single = triangle(rays.origin(i), rays.dir(i), p0, p1, p2, t);
                let packet = (found & (1 << i) != 0).then_some(hits.lane(i));
                assert_eq!(bits(packet), bits(single), "case {case} lane {i}");
                paths[kind.min(3)] += single.is_some() as usize;
            }
        }
        // The hitting cases were reached (the NaN case never hits).
        assert!(
            paths[0] > 1000 && paths[1] > 1000 && paths[2] == 0,
            "{paths:?}"
        );
    }

    /// `sphere8` against `sphere`, lane by lane, bit for bit: rays from
    /// outside, inside and the centre, tangent and missing rays, finite
    /// `t_max`, non-unit directions, NaN and infinite input.
    #[test]
    fn sphere_eight_lanes_agree_with_one_ray_bit_for_bit() {
        let mut rng = Stream(0x1234_5678);
        let mut hits = 0;
        for case in 0..20_000 {
            let radius = 0.1 + rng.unit().abs() * 3.0;
            let mut o = [[0.0f32; 8]; 3];
            let mut d = [[0.0f32; 8]; 3];
            let mut t_max = [INF; 8];
            for i in 0..8 {
                let k = (case + i) % 8;
                let mut oi = vec3a(rng.unit(), rng.unit(), rng.unit())
                    * [0.5, 2.0, 6.0, 100.0][k % 4]
                    * radius;
                let mut di =
                    vec3a(rng.unit(), rng.unit(), rng.unit()) * (0.01 + rng.unit().abs() * 3.0);
                match k {
                    4 => oi = Vec3A::ZERO,
                    5 => di = (vec3a(0.0, radius, 0.0) - oi) * 1.7,
                    6 => t_max[i] = rng.unit().abs() * 4.0 * radius,
                    // Tangent at the origin, on the sphere: q == 0.
                    3 if case % 4 == 0 => {
                        oi = vec3a(radius, 0.0, 0.0);
                        di = vec3a(0.0, 1.0 + rng.unit().abs(), 0.0);
                    }
                    7 if case % 16 == 0 => oi.x = [f32::NAN, INF][case % 32 / 16],
                    _ => {}
                }
                for a in 0..3 {
                    o[a][i] = oi[a];
                    d[a][i] = di[a];
                }
            }
            let lanes = (rng.next() & 0xff) as u8 | 1;
            let (found, t) = sphere8(Baseline, &o, &d, lanes, radius, &t_max);
            for level in simd_levels() {
                let wide =
                    crate::with_isa!(level, |isa| sphere8(isa, &o, &d, lanes, radius, &t_max));
                assert_eq!(wide.0, found, "{level:?}, case {case}");
                for (i, ti) in t.iter().enumerate() {
                    if found & (1 << i) != 0 {
                        assert_eq!(wide.1[i].to_bits(), ti.to_bits(), "{level:?}, case {case}");
                    }
                }
            }
            for (i, ti) in t.iter().enumerate() {
                let oi = vec3a(o[0][i], o[1][i], o[2][i]);
                let di = vec3a(d[0][i], d[1][i], d[2][i]);
                let single = sphere(oi, di, radius, t_max[i]).map(f32::to_bits);
                let packet = (found & (1 << i) != 0).then_some(ti.to_bits());
                if lanes & (1 << i) != 0 {
                    assert_eq!(packet, single, "case {case} lane {i}");
                    hits += single.is_some() as usize;
                } else {
                    assert_eq!(packet, None);
                }
            }
        }
        assert!(hits > 10_000, "{hits}");
    }

    /// `plane8` and `quad8` (every level's build) against `plane` and
    /// `quad`, lane by lane, bit for bit: rays toward and away from the
    /// plane, parallel to it, in it, from behind, through the rectangle's
    /// edges, finite `t_max`, NaN and infinite input.
    #[test]
    fn plane_and_quad_eight_lanes_agree_with_one_ray_bit_for_bit() {
        let mut rng = Stream(0x0bad_cafe);
        let (mut plane_hits, mut quad_hits, mut quad_misses) = (0, 0, 0);
        for case in 0..20_000 {
            let (hx, hz) = (0.1 + rng.unit().abs() * 5.0, 0.1 + rng.unit().abs() * 5.0);
            let mut o = [[0.0f32; 8]; 3];
            let mut d = [[0.0f32; 8]; 3];
            let mut t_max = [INF; 8];
            for i in 0..8 {
                let k = (case + i) % 8;
                let mut oi = vec3a(rng.unit() * 8.0, rng.unit() * 4.0, rng.unit() * 8.0);
                let mut di = vec3a(rng.unit(), rng.unit(), rng.unit());
                match k {
                    0 => di.y = 0.0,
                    1 => (oi.y, di.y) = (0.0, -0.0),
                    2 => t_max[i] = rng.unit().abs() * 6.0,
                    3 => {
                        // Aimed at a corner or an edge of the rectangle.
                        let target =
                            vec3a(hx * rng.unit().signum(), 0.0, hz * (case % 3) as f32 / 2.0);
                        di = target - oi;
                    }
                    4 if case % 8 == 0 => oi.z = [f32::NAN, INF, -INF][case % 24 / 8],
                    5 if case % 8 == 0 => di.x = [f32::NAN, INF, -INF][case % 24 / 8],
                    _ => {}
                }
                for a in 0..3 {
                    o[a][i] = oi[a];
                    d[a][i] = di[a];
                }
            }
            let lanes = (rng.next() & 0xff) as u8 | 1;
            let (pf, pt) = plane8(Baseline, &o, &d, lanes, &t_max);
            let (qf, qt) = quad8(Baseline, &o, &d, lanes, hx, hz, &t_max);
            for level in simd_levels() {
                let (wp, wq) = crate::with_isa!(level, |isa| (
                    plane8(isa, &o, &d, lanes, &t_max),
                    quad8(isa, &o, &d, lanes, hx, hz, &t_max)
                ));
                assert_eq!(wp.0, pf, "{level:?}, case {case}");
                assert_eq!(wq.0, qf, "{level:?}, case {case}");
                for i in 0..8 {
                    if pf & (1 << i) != 0 {
                        assert_eq!(wp.1[i].to_bits(), pt[i].to_bits(), "{level:?}, case {case}");
                    }
                    if qf & (1 << i) != 0 {
                        assert_eq!(wq.1[i].to_bits(), qt[i].to_bits(), "{level:?}, case {case}");
                    }
                }
            }
            for i in 0..8 {
                let oi = vec3a(o[0][i], o[1][i], o[2][i]);
                let di = vec3a(d[0][i], d[1][i], d[2][i]);
                let on = lanes & (1 << i) != 0;
                let single_plane = plane(oi, di, t_max[i]).filter(|_| on).map(f32::to_bits);
                let single_quad = quad(oi, di, hx, hz, t_max[i])
                    .filter(|_| on)
                    .map(f32::to_bits);
                let packet_plane = (pf & (1 << i) != 0).then_some(pt[i].to_bits());
                let packet_quad = (qf & (1 << i) != 0).then_some(qt[i].to_bits());
                assert_eq!(packet_plane, single_plane, "case {case} lane {i}");
                assert_eq!(packet_quad, single_quad, "case {case} lane {i}");
                plane_hits += single_plane.is_some() as u32;
                quad_hits += single_quad.is_some() as u32;
                quad_misses += (single_plane.is_some() && single_quad.is_none()) as u32;
            }
        }
        assert!(plane_hits > 10_000 && quad_hits > 5_000 && quad_misses > 5_000);
    }
}
