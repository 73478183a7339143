//! Floating-point error bounds on hit points, and ray origins offset past
//! them (pbrt-v4 sections 6.8.5-6.8.6).
//!
//! A computed hit point `p` lies within `p_err` (per axis, absolute) of the
//! true surface. Moving it along the geometric normal by `dot(|n|, p_err)` and
//! rounding away from the surface puts a spawned ray's origin strictly on the
//! requested side, whatever the scene's scale.

use glam::{Affine3A, Vec3A};

use super::float::gamma;

/// Transforms `p` (with absolute error `p_err`) by `m`, returning the point
/// and a conservative bound on its new absolute error.
#[inline(always)]
pub fn transform_point_with_error(m: &Affine3A, p: Vec3A, p_err: Vec3A) -> (Vec3A, Vec3A) {
    let q = m.transform_point3a(p);
    let ax = m.matrix3.x_axis.abs();
    let ay = m.matrix3.y_axis.abs();
    let az = m.matrix3.z_axis.abs();
    let abs_mul = |v: Vec3A| ax * v.x + ay * v.y + az * v.z;
    let err =
        (gamma(3) + 1.0) * abs_mul(p_err) + gamma(3) * (abs_mul(p.abs()) + m.translation.abs());
    (q, err)
}

/// Transforms a ray by `m` and moves its origin forward to the edge of the
/// transform's rounding error, so a ray that starts just off a surface in one
/// frame is still off it in the other (pbrt-v4's `Transform::operator()(Ray)`).
/// Returns the new origin, direction and the parameter shift `dt`: a hit at
/// `t` on the transformed ray is at `t + dt` on the original one.
#[inline(always)]
pub fn transform_ray(m: &Affine3A, o: Vec3A, d: Vec3A) -> (Vec3A, Vec3A, f32) {
    let (o2, o_err) = transform_point_with_error(m, o, Vec3A::ZERO);
    let d2 = m.transform_vector3a(d);
    let len2 = d2.length_squared();
    if len2 > 0.0 {
        let dt = d2.abs().dot(o_err) / len2;
        (o2 + d2 * dt, d2, dt)
    } else {
        (o2, d2, 0.0)
    }
}

/// The origin for a ray leaving hit point `p` (error `p_err`, geometric
/// normal `n`) in direction `w`: offset to the side of the surface that `w`
/// points into, and rounded away from the surface.
#[inline(always)]
pub fn offset_ray_origin(p: Vec3A, p_err: Vec3A, n: Vec3A, w: Vec3A) -> Vec3A {
    let dist = n.abs().dot(p_err);
    let mut offset = dist * n;
    if w.dot(n) < 0.0 {
        offset = -offset;
    }
    let mut po = p + offset;
    for i in 0..3 {
        if offset[i] > 0.0 {
            po[i] = po[i].next_up();
        } else if offset[i] < 0.0 {
            po[i] = po[i].next_down();
        }
    }
    po
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{Quat, Vec3, vec3a};

    #[test]
    fn offset_is_on_requested_side_finite_and_moved() {
        let n = vec3a(0.3, 0.8, -0.52).normalize();
        for e in -30..=30 {
            let s = 10f32.powi(e);
            let p = vec3a(1.3, -0.7, 2.9) * s;
            let err = p.abs() * gamma(5);
            for w in [n, -n] {
                let po = offset_ray_origin(p, err, n, w);
                assert!(po.is_finite(), "scale 1e{e}");
                assert_ne!(po, p, "scale 1e{e}");
                // Measured in f64, the offset point is on w's side of the
                // plane through p, beyond the error box.
                let dp: Vec3 = (po - p).into();
                let side = dp.as_dvec3().dot(Vec3::from(n).as_dvec3());
                assert!(side * w.dot(n) as f64 > 0.0, "scale 1e{e}");
            }
        }
    }

    #[test]
    fn transform_error_bounds_cover_the_exact_point() {
        let m = Affine3A::from_scale_rotation_translation(
            Vec3::new(3.0, 0.5, 7.0),
            Quat::from_euler(glam::EulerRot::XYZ, 0.3, -1.1, 2.0),
            Vec3::new(1234.5, -77.25, 98765.0),
        );
        let p = vec3a(0.123, -4.56, 7.89);
        let (q, err) = transform_point_with_error(&m, p, Vec3A::ZERO);
        // Exact in f64 from the same f32 matrix entries.
        let md = glam::DMat3::from_cols(
            Vec3::from(m.matrix3.x_axis).as_dvec3(),
            Vec3::from(m.matrix3.y_axis).as_dvec3(),
            Vec3::from(m.matrix3.z_axis).as_dvec3(),
        );
        let exact = md * Vec3::from(p).as_dvec3() + Vec3::from(m.translation).as_dvec3();
        let diff = (Vec3::from(q).as_dvec3() - exact).abs();
        let e = Vec3::from(err).as_dvec3();
        assert!(
            diff.x <= e.x && diff.y <= e.y && diff.z <= e.z,
            "{diff} vs {e}"
        );
    }
}
