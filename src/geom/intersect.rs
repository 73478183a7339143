//! Ray/shape intersection in a shape's local frame.
//!
//! Every test takes a ray `o + t d` (`d` need not be unit length: instance
//! transforms preserve `t`), returns the nearest `t` in `(0, t_max)` or
//! `None`, and never reports a hit for NaN or infinite input. Spawned rays
//! start from origins that robust offsets (see [`super::offset`]) have already
//! moved off their surface, so no test uses a scale-dependent epsilon.

use glam::{DVec3, Vec3A};

use super::float::{difference_of_products, gamma};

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
    let mut p0t = p0 - o;
    let mut p1t = p1 - o;
    let mut p2t = p2 - o;

    let ad = d.abs();
    let kz = if ad.x > ad.y {
        if ad.x > ad.z { 0 } else { 2 }
    } else if ad.y > ad.z {
        1
    } else {
        2
    };
    let kx = if kz == 2 { 0 } else { kz + 1 };
    let ky = if kx == 2 { 0 } else { kx + 1 };
    let dp = Vec3A::new(d[kx], d[ky], d[kz]);
    p0t = Vec3A::new(p0t[kx], p0t[ky], p0t[kz]);
    p1t = Vec3A::new(p1t[kx], p1t[ky], p1t[kz]);
    p2t = Vec3A::new(p2t[kx], p2t[ky], p2t[kz]);

    let sz = 1.0 / dp.z;
    let sx = -dp.x * sz;
    let sy = -dp.y * sz;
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

#[cfg(test)]
mod tests {
    use super::*;
    use glam::vec3a;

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
}
