//! Direction sampling toward area lights, in f64, and the deterministic
//! sample pattern.
//!
//! - [`spherical_triangle`]: uniform in solid angle over a spherical
//!   triangle (Arvo 1995, "Stratified sampling of spherical triangles", in
//!   the robust form of pbrt-v4's `SampleSphericalTriangle`).
//! - [`cone`]: uniform in solid angle inside a cone (a sphere light).
//! - [`hash`]/[`unit`](fn@unit): a stateless integer hash, so a hit's samples depend
//!   only on the hit, never on the thread or tile order.

use std::f64::consts::PI;

use glam::DVec3;

/// A direction sampled uniformly in solid angle, and that solid angle.
#[derive(Clone, Copy, Debug)]
pub struct DirectionSample {
    pub dir: DVec3,
    pub solid_angle: f64,
}

/// The solid angle of the spherical triangle of unit vectors `a`, `b`, `c`
/// (Van Oosterom and Strackee 1983: accurate for tiny triangles, where the
/// angle excess `alpha + beta + gamma - pi` cancels).
pub fn triangle_solid_angle(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let num = a.dot(b.cross(c)).abs();
    let den = 1.0 + a.dot(b) + b.dot(c) + c.dot(a);
    2.0 * num.atan2(den)
}

/// `v - (v . w) w`, normalised: the part of `v` orthogonal to unit `w`.
fn orthogonal(v: DVec3, w: DVec3) -> DVec3 {
    (v - w * v.dot(w)).normalize_or_zero()
}

/// A spherical triangle prepared for sampling: what Arvo's method needs
/// that does not depend on the sample, computed once per point and
/// triangle.
#[derive(Clone, Copy, Debug)]
pub struct SphericalTriangle {
    a: DVec3,
    b: DVec3,
    /// The unit direction in the plane of a and c, orthogonal to a.
    c_perp: DVec3,
    cos_alpha: f64,
    sin_alpha: f64,
    cos_c: f64,
    pub solid_angle: f64,
}

impl SphericalTriangle {
    /// The spherical triangle that the triangle `v` (relative to the point)
    /// subtends; `None` when it subtends no solid angle (seen edge-on, or
    /// degenerate).
    pub fn new(v: [DVec3; 3]) -> Option<Self> {
        let [a, b, c] = v.map(|p| p.normalize_or_zero());
        let solid_angle = triangle_solid_angle(a, b, c);
        if !(solid_angle > 0.0) {
            return None;
        }
        let n_ab = a.cross(b).normalize_or_zero();
        let n_ca = c.cross(a).normalize_or_zero();
        let c_perp = orthogonal(c, a);
        if n_ab == DVec3::ZERO || n_ca == DVec3::ZERO || c_perp == DVec3::ZERO {
            return None;
        }
        // The spherical angle at a, from its sides' plane normals (no trig).
        Some(Self {
            a,
            b,
            c_perp,
            cos_alpha: n_ab.dot(-n_ca).clamp(-1.0, 1.0),
            sin_alpha: n_ab.cross(-n_ca).length(),
            cos_c: a.dot(b),
            solid_angle,
        })
    }

    /// The direction at `u` in [0, 1)^2, uniform in solid angle.
    pub fn sample(&self, u: [f64; 2]) -> Option<DVec3> {
        let (a, b) = (self.a, self.b);
        let (cos_alpha, sin_alpha) = (self.cos_alpha, self.sin_alpha);
        // Sample the sub-triangle area A' = u0 A, as an angle sum A' + pi.
        let (sin_ap, cos_ap) = (PI + u[0] * self.solid_angle).sin_cos();
        let sin_phi = sin_ap * cos_alpha - cos_ap * sin_alpha;
        let cos_phi = cos_ap * cos_alpha + sin_ap * sin_alpha;
        let k1 = cos_phi + cos_alpha;
        let k2 = sin_phi - sin_alpha * self.cos_c;
        let cos_bp = ((k2 + (k2 * cos_phi - k1 * sin_phi) * cos_alpha)
            / ((k2 * sin_phi + k1 * cos_phi) * sin_alpha))
            .clamp(-1.0, 1.0);
        let sin_bp = (1.0 - cos_bp * cos_bp).max(0.0).sqrt();
        // c' on the arc from a to c, then the direction on the arc from b
        // to c'.
        let cp = a * cos_bp + self.c_perp * sin_bp;
        let cos_theta = 1.0 - u[1] * (1.0 - cp.dot(b));
        let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
        let dir = (b * cos_theta + orthogonal(cp, b) * sin_theta).normalize();
        dir.is_finite().then_some(dir)
    }
}

/// Samples the spherical triangle that the triangle `v` (relative to the
/// point) subtends, uniformly in solid angle, at `u` in [0, 1)^2.
pub fn spherical_triangle(v: [DVec3; 3], u: [f64; 2]) -> Option<DirectionSample> {
    let t = SphericalTriangle::new(v)?;
    Some(DirectionSample {
        dir: t.sample(u)?,
        solid_angle: t.solid_angle,
    })
}

/// Samples the cone of directions from the point toward a sphere of
/// `radius` at `center` (relative to the point, outside it), uniformly in
/// solid angle.
pub fn cone(center: DVec3, radius: f64, u: [f64; 2]) -> Option<DirectionSample> {
    let d2 = center.length_squared();
    if d2 <= radius * radius {
        return None;
    }
    let axis = center / d2.sqrt();
    let sin2 = radius * radius / d2;
    let cos_max = (1.0 - sin2).sqrt();
    // 1 - cos_max without cancellation for far spheres.
    let one_minus = sin2 / (1.0 + cos_max);
    let cos_theta = 1.0 - u[0] * one_minus;
    let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
    let phi = 2.0 * PI * u[1];
    let t = if axis.x.abs() < 0.9 {
        DVec3::X
    } else {
        DVec3::Y
    };
    let e1 = axis.cross(t).normalize();
    let e2 = axis.cross(e1);
    let dir = axis * cos_theta + (e1 * phi.cos() + e2 * phi.sin()) * sin_theta;
    Some(DirectionSample {
        dir: dir.normalize(),
        solid_angle: 2.0 * PI * one_minus,
    })
}

/// A 32-bit integer hash with full avalanche (the `lowbias32` finaliser of
/// Wellons' hash prospector).
#[inline]
pub fn hash(mut x: u32) -> u32 {
    x ^= x >> 16;
    x = x.wrapping_mul(0x7feb_352d);
    x ^= x >> 15;
    x = x.wrapping_mul(0x846c_a68b);
    x ^= x >> 16;
    x
}

/// A number in [0, 1) from a hash, with 24 bits.
#[inline]
pub fn unit(h: u32) -> f64 {
    (h >> 8) as f64 * (1.0 / (1u32 << 24) as f64)
}

/// Sample `i` of `n` stratified over [0, 1)^2, jittered by `seed`: a k x k
/// grid when `n = k * k`, else n strata along the first coordinate with
/// the second jittered.
pub fn stratified(i: u32, n: u32, seed: u32) -> [f64; 2] {
    let h1 = hash(seed ^ i.wrapping_mul(0x9e37_79b9));
    let h2 = hash(h1 ^ 0x68e3_1da4);
    let (j1, j2) = (unit(h1), unit(h2));
    let k = n.isqrt();
    if k * k == n {
        let (a, b) = (i % k, i / k);
        [(a as f64 + j1) / k as f64, (b as f64 + j2) / k as f64]
    } else {
        [(i as f64 + j1) / n as f64, j2]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tri() -> [DVec3; 3] {
        [
            DVec3::new(-1.0, 2.0, -0.5),
            DVec3::new(1.5, 2.5, 0.0),
            DVec3::new(0.0, 1.5, 2.0),
        ]
    }

    /// Whether direction `w` from the origin passes through triangle `v`.
    fn through(v: [DVec3; 3], w: DVec3) -> bool {
        let n = (v[1] - v[0]).cross(v[2] - v[0]);
        let t = v[0].dot(n) / w.dot(n);
        if t <= 0.0 {
            return false;
        }
        let p = w * t;
        (0..3).all(|i| {
            let (a, b) = (v[i], v[(i + 1) % 3]);
            (b - a).cross(p - a).dot(n) >= -1e-9
        })
    }

    #[test]
    fn triangle_samples_fall_inside_and_are_uniform_in_solid_angle() {
        let v = tri();
        let k = 64;
        // The mean of a linear function of direction over the spherical
        // triangle: by stratified samples and by a fine reference.
        let f = |w: DVec3| 1.0 + w.x * 0.7 - w.z * 0.4;
        let mut mean = 0.0;
        for i in 0..k * k {
            let u = [
                ((i % k) as f64 + 0.5) / k as f64,
                ((i / k) as f64 + 0.5) / k as f64,
            ];
            let s = spherical_triangle(v, u).unwrap();
            assert!(through(v, s.dir), "sample {i} outside: {:?}", s.dir);
            mean += f(s.dir);
        }
        mean /= (k * k) as f64;
        // Reference: area quadrature weighted by the solid angle density.
        let (e1, e2) = (v[1] - v[0], v[2] - v[0]);
        let n = e1.cross(e2);
        let (mut num, mut den) = (0.0, 0.0);
        let m = 1500;
        for i in 0..m {
            for j in 0..m - i {
                let p = v[0]
                    + e1 * ((i as f64 + 1.0 / 3.0) / m as f64)
                    + e2 * ((j as f64 + 1.0 / 3.0) / m as f64);
                let r = p.length();
                let dw = (p / r).dot(n).abs() / (r * r);
                num += f(p / r) * dw;
                den += dw;
            }
        }
        let reference = num / den;
        assert!((mean - reference).abs() < 2e-4, "{mean} vs {reference}");
        let s = spherical_triangle(v, [0.3, 0.6]).unwrap();
        let [a, b, c] = v.map(|p| p.normalize());
        assert!((s.solid_angle - triangle_solid_angle(a, b, c)).abs() < 1e-15);
    }

    #[test]
    fn cone_samples_stay_in_the_cone() {
        let c = DVec3::new(3.0, 4.0, 0.0);
        let cos_max = (1.0f64 - 1.0 / 25.0).sqrt();
        for i in 0..100 {
            let s = cone(c, 1.0, stratified(i, 100, 7)).unwrap();
            assert!(s.dir.dot(c / 5.0) >= cos_max - 1e-12);
        }
        assert!(cone(c, 6.0, [0.5, 0.5]).is_none(), "inside the sphere");
    }

    #[test]
    fn stratified_samples_cover_each_stratum_once() {
        let mut seen = [false; 16];
        for i in 0..16 {
            let [x, y] = stratified(i, 16, 12345);
            let cell = (x * 4.0) as usize + 4 * (y * 4.0) as usize;
            assert!(!seen[cell]);
            seen[cell] = true;
        }
        let mut seen = [false; 5];
        for i in 0..5 {
            let [x, _] = stratified(i, 5, 99);
            seen[(x * 5.0) as usize] = true;
        }
        assert!(seen.iter().all(|&s| s));
    }
}
