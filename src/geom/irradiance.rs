//! Exact unoccluded irradiance from uniformly emitting shapes, in f64.
//!
//! Each function returns the irradiance per unit radiance, E / Le, at a
//! point with unit normal `n`: the projected solid angle of the part of the
//! shape above the point's horizon, the integral of max(0, n . w) over it.
//! Positions are relative to the point. f64 because the polygon formula sums
//! terms of size ~ (extent / distance) whose total is ~ (extent / distance)^2:
//! a far polygon cancels away most of the digits.

use std::f64::consts::PI;

use glam::DVec3;

/// The angle between unit vectors `a` and `b`, accurate at every size (the
/// arc cosine of a dot product is not, near 0 and pi).
#[inline]
pub fn angle_between(a: DVec3, b: DVec3) -> f64 {
    a.cross(b).length().atan2(a.dot(b))
}

/// Lambert's formula (1760) for a polygon: with the vertices `v` (relative
/// to the point) clipped to the half-space `n . w >= 0`,
/// `E / Le = 1/2 sum_i angle(v_i, v_i+1) n . normalize(v_i x v_i+1)`.
/// The polygon emits toward the point only from its front side: `v` must
/// be counter-clockwise as seen from the point (the caller checks the side);
/// the result is then non-negative.
pub fn polygon(n: DVec3, v: &[DVec3]) -> f64 {
    // Clipping a convex polygon of k vertices by a plane gives at most k + 1.
    const MAX: usize = 8;
    debug_assert!(v.len() < MAX);
    let mut clipped = [DVec3::ZERO; MAX];
    let mut count = 0;
    for i in 0..v.len() {
        let (a, b) = (v[i], v[(i + 1) % v.len()]);
        let (da, db) = (n.dot(a), n.dot(b));
        if da >= 0.0 {
            clipped[count] = a;
            count += 1;
        }
        if (da >= 0.0) != (db >= 0.0) {
            // The edge crosses the horizon: keep the point on it.
            let t = da / (da - db);
            clipped[count] = a + (b - a) * t;
            count += 1;
        }
    }
    if count < 3 {
        return 0.0;
    }
    let mut sum = 0.0;
    for i in 0..count {
        sum += edge(n, clipped[i], clipped[(i + 1) % count]);
    }
    (-0.5 * sum).max(0.0)
}

/// One edge's term of Lambert's sum, `angle(a, b) n . normalize(a x b)`:
/// a polygon's `E / Le` is -1/2 the sum over its edges wound
/// counter-clockwise as seen from the point. The terms of an edge shared by
/// two such polygons cancel.
#[inline]
pub fn edge(n: DVec3, a: DVec3, b: DVec3) -> f64 {
    let c = a.cross(b);
    let len = c.length();
    if len > 0.0 {
        len.atan2(a.dot(b)) * n.dot(c) / len
    } else {
        0.0
    }
}

/// A sphere of `radius` at `center` (relative to the point), emitting
/// outward; zero from inside it. Above the horizon it is pi sin^2(alpha)
/// cos(beta) (alpha the half-angle it subtends, beta the angle of its
/// centre from `n`); where the horizon cuts it, the closed form of the cut
/// cap (Snyder 1996, "Area light sources for real-time graphics"; the form
/// Lagarde and de Rousiers 2014 give for Frostbite's sphere lights).
pub fn sphere(n: DVec3, center: DVec3, radius: f64) -> f64 {
    let d2 = center.length_squared();
    if d2 <= radius * radius {
        return 0.0;
    }
    let d = d2.sqrt();
    let cos_beta = (n.dot(center) / d).clamp(-1.0, 1.0);
    let sin2_alpha = (radius * radius) / d2;
    let sin_alpha = sin2_alpha.sqrt();
    // Wholly above the horizon: beta + alpha <= pi / 2.
    if cos_beta >= sin_alpha {
        return PI * sin2_alpha * cos_beta;
    }
    // Wholly below: beta - alpha >= pi / 2.
    if cos_beta <= -sin_alpha {
        return 0.0;
    }
    let h = d / radius;
    let x = (h * h - 1.0).sqrt();
    let sin_beta = (1.0 - cos_beta * cos_beta).sqrt();
    // y = -x cot(beta), in [-1, 1] inside the horizon case.
    let y = (-x * cos_beta / sin_beta).clamp(-1.0, 1.0);
    let s = (1.0 - y * y).sqrt();
    let e =
        (cos_beta * y.acos() - x * sin_beta * s) / (PI * h * h) + (sin_beta * s / x).atan() / PI;
    (PI * e).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Projected solid angle of a parallelogram `o + s a + t b`, s, t in
    /// [0, 1], by f64 midpoint quadrature over its area.
    fn quadrature_parallelogram(n: DVec3, o: DVec3, a: DVec3, b: DVec3, steps: usize) -> f64 {
        let area = a.cross(b);
        let front = area.normalize();
        let da = area.length() / (steps * steps) as f64;
        let mut sum = 0.0;
        for i in 0..steps {
            for j in 0..steps {
                let p = o
                    + a * ((i as f64 + 0.5) / steps as f64)
                    + b * ((j as f64 + 0.5) / steps as f64);
                let r2 = p.length_squared();
                let w = p / r2.sqrt();
                // Emitted toward the point from the front side only.
                let cos_e = (-w).dot(front);
                if cos_e > 0.0 {
                    sum += n.dot(w).max(0.0) * cos_e / r2 * da;
                }
            }
        }
        sum
    }

    /// The same over a triangle, by midpoint quadrature on a subdivision.
    fn quadrature_triangle(n: DVec3, v: [DVec3; 3], steps: usize) -> f64 {
        let (e1, e2) = (v[1] - v[0], v[2] - v[0]);
        let area = e1.cross(e2);
        let front = area.normalize();
        let da = 0.5 * area.length() / (steps * steps) as f64;
        let mut sum = 0.0;
        let mut add = |u: f64, w: f64| {
            let p = v[0] + e1 * u + e2 * w;
            let r2 = p.length_squared();
            let dir = p / r2.sqrt();
            let cos_e = (-dir).dot(front);
            if cos_e > 0.0 {
                sum += n.dot(dir).max(0.0) * cos_e / r2 * da;
            }
        };
        let h = 1.0 / steps as f64;
        for i in 0..steps {
            for j in 0..steps - i {
                // Upright and inverted sub-triangles' centroids.
                add((i as f64 + 1.0 / 3.0) * h, (j as f64 + 1.0 / 3.0) * h);
                if i + j + 1 < steps {
                    add((i as f64 + 2.0 / 3.0) * h, (j as f64 + 2.0 / 3.0) * h);
                }
            }
        }
        sum
    }

    /// The form factor from a point to a parallel rectangle a x b at height
    /// c with a corner straight above it (Howell's catalogue, B-1 type),
    /// times pi.
    fn howell_corner(a: f64, b: f64, c: f64) -> f64 {
        let (x, y) = (a / c, b / c);
        let (sx, sy) = ((1.0 + x * x).sqrt(), (1.0 + y * y).sqrt());
        0.5 * (x / sx * (y / sx).atan() + y / sy * (x / sy).atan())
    }

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs().max(1e-300)
    }

    /// A square of side 2 s at height h above the origin, facing down,
    /// counter-clockwise as seen from below.
    fn square(s: f64, h: f64, shift: DVec3) -> [DVec3; 4] {
        [
            DVec3::new(-s, h, -s),
            DVec3::new(s, h, -s),
            DVec3::new(s, h, s),
            DVec3::new(-s, h, s),
        ]
        .map(|v| v + shift)
    }

    #[test]
    fn a_square_overhead_matches_howells_closed_form() {
        let n = DVec3::Y;
        for (s, h) in [(1.0, 1.0), (0.5, 3.0), (2.0, 0.1), (1e-3, 10.0), (1e3, 1.0)] {
            let v = square(s, h, DVec3::ZERO);
            // Four corner rectangles of s x s meet above the point.
            let expected = 4.0 * howell_corner(s, s, h);
            let got = polygon(n, &v);
            assert!(
                rel(got, expected) < 1e-9,
                "s {s} h {h}: {got} vs {expected}"
            );
            // Wound the other way it faces away: nothing.
            let mut back = v;
            back.reverse();
            assert_eq!(polygon(n, &back), 0.0);
        }
        // Off-centre: a corner above the point.
        let v = square(1.0, 2.0, DVec3::new(1.0, 0.0, 1.0));
        assert!(rel(polygon(n, &v), howell_corner(2.0, 2.0, 2.0)) < 1e-9);
    }

    #[test]
    fn tilted_and_horizon_cut_polygons_match_quadrature() {
        // A unit square, tilted, partly below the horizon of a tilted normal.
        let n = DVec3::new(0.3, 1.0, -0.2).normalize();
        let o = DVec3::new(-1.5, -0.4, -0.5);
        let a = DVec3::new(0.0, 1.2, 0.4);
        let b = DVec3::new(2.0, 0.1, 0.3);
        let v = [o, o + a, o + a + b, o + b];
        let q = quadrature_parallelogram(n, o, a, b, 2000);
        let got = polygon(n, &v);
        assert!(
            n.dot(o) < 0.0 && n.dot(o + a + b) > 0.0,
            "straddles the horizon"
        );
        assert!(rel(got, q) < 1e-5, "{got} vs {q}");
        // Wholly below the horizon.
        assert_eq!(polygon(DVec3::NEG_Y, &square(1.0, 1.0, DVec3::ZERO)), 0.0);
        // A triangle, partly below.
        let t = [
            DVec3::new(-1.0, -0.5, 1.0),
            DVec3::new(2.0, 1.5, 0.5),
            DVec3::new(0.5, 1.0, 3.0),
        ];
        let front = (t[1] - t[0]).cross(t[2] - t[0]);
        let t = if front.dot(t[0]) < 0.0 {
            t
        } else {
            [t[0], t[2], t[1]]
        };
        let n = DVec3::new(0.0, 1.0, 0.2).normalize();
        let q = quadrature_triangle(n, t, 3000);
        let got = polygon(n, &t);
        assert!(rel(got, q) < 1e-5, "{got} vs {q}");
    }

    /// Projected solid angle of a sphere by f64 quadrature over the
    /// directions of its cone.
    fn quadrature_sphere(n: DVec3, c: DVec3, r: f64, steps: usize) -> f64 {
        let d = c.length();
        let axis = c / d;
        let cos_max = (1.0 - r * r / (d * d)).sqrt();
        let t = if axis.x.abs() < 0.9 {
            DVec3::X
        } else {
            DVec3::Y
        };
        let u = axis.cross(t).normalize();
        let w = axis.cross(u);
        let mut sum = 0.0;
        for i in 0..steps {
            // Uniform in cos theta between cos_max and 1.
            let ct = 1.0 - (1.0 - cos_max) * (i as f64 + 0.5) / steps as f64;
            let st = (1.0 - ct * ct).sqrt();
            for j in 0..steps {
                let phi = 2.0 * PI * (j as f64 + 0.5) / steps as f64;
                let dir = axis * ct + (u * phi.cos() + w * phi.sin()) * st;
                sum += n.dot(dir).max(0.0);
            }
        }
        sum * 2.0 * PI * (1.0 - cos_max) / (steps * steps) as f64
    }

    #[test]
    fn a_sphere_matches_the_cap_formula_and_quadrature_across_the_horizon() {
        let r = 1.0;
        for d in [1.5, 3.0, 20.0] {
            for beta_deg in [0.0f64, 30.0, 60.0, 80.0, 90.0, 100.0, 115.0] {
                let b = beta_deg.to_radians();
                let n = DVec3::new(b.sin(), b.cos(), 0.0);
                let c = DVec3::new(0.0, d, 0.0);
                let got = sphere(n, c, r);
                let q = quadrature_sphere(n, c, r, 1500);
                let tol = if q < 1e-9 { 1e-12 } else { 1e-5 * q };
                assert!(
                    (got - q).abs() <= tol,
                    "d {d} beta {beta_deg}: {got} vs {q}"
                );
                let alpha = (r / d).asin();
                if b + alpha <= PI / 2.0 {
                    let exact = PI * (r / d).powi(2) * b.cos();
                    assert!(rel(got, exact) < 1e-12);
                }
            }
        }
        // Inside, or on, the sphere: nothing.
        assert_eq!(sphere(DVec3::Y, DVec3::new(0.0, 0.5, 0.0), 1.0), 0.0);
        assert_eq!(sphere(DVec3::Y, DVec3::new(0.0, 1.0, 0.0), 1.0), 0.0);
    }

    #[test]
    fn a_huge_close_square_approaches_the_whole_hemisphere() {
        // Almost the whole hemisphere: pi (projected solid angle) less the
        // strip near the horizon the square leaves open.
        let got = polygon(DVec3::Y, &square(1e4, 1.0, DVec3::ZERO));
        let expected = 4.0 * howell_corner(1e4, 1e4, 1.0);
        assert!(rel(got, expected) < 1e-9);
        assert!(got < PI && got > PI * (1.0 - 1e-3));
    }
}
