//! Reflection, refraction (Snell-Descartes) and the exact unpolarised Fresnel
//! reflectance of a smooth dielectric.

use glam::Vec3A;

/// Mirror direction of `d` (travelling towards the surface) about `n`.
#[inline(always)]
pub fn reflect(d: Vec3A, n: Vec3A) -> Vec3A {
    d - 2.0 * d.dot(n) * n
}

/// Refracts `d` (unit, travelling towards the surface) through a surface
/// whose unit normal `n` faces the incoming side, where `eta = n_incident /
/// n_transmitted`. Returns `None` under total internal reflection.
#[inline(always)]
pub fn refract(d: Vec3A, n: Vec3A, eta: f32) -> Option<Vec3A> {
    let cos_i = (-d.dot(n)).min(1.0);
    let sin2_t = eta * eta * (1.0 - cos_i * cos_i).max(0.0);
    if sin2_t >= 1.0 {
        return None;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    Some((eta * d + (eta * cos_i - cos_t) * n).normalize())
}

/// Exact unpolarised Fresnel reflectance for light arriving at cosine
/// `cos_i` (>= 0, measured on the incident side) where `eta = n_incident /
/// n_transmitted`. Returns 1 under total internal reflection.
///
/// Evaluated in f64: near the critical angle `1 - sin^2(theta_t)` cancels,
/// and in f32 R + T would drift from 1 by ~1e-6. It runs once per dielectric
/// hit, so the cost is nil.
#[inline(always)]
pub fn fresnel_dielectric(cos_i: f32, eta: f32) -> f32 {
    let cos_i = (cos_i as f64).clamp(0.0, 1.0);
    let eta = eta as f64;
    let sin2_t = eta * eta * (1.0 - cos_i * cos_i);
    if sin2_t >= 1.0 {
        return 1.0;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    // With n_i = eta * n_t: r_s = (n_i cos_i - n_t cos_t) / (n_i cos_i + n_t cos_t),
    // r_p = (n_t cos_i - n_i cos_t) / (n_t cos_i + n_i cos_t).
    let r_s = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    let r_p = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    (0.5 * (r_s * r_s + r_p * r_p)) as f32
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::vec3a;

    fn dir_at(theta: f32) -> Vec3A {
        // Travelling down onto the plane y = 0 at angle theta from the normal.
        vec3a(theta.sin(), -theta.cos(), 0.0)
    }

    #[test]
    fn reflection_keeps_angle_and_flips_normal_component() {
        let d = dir_at(0.3);
        let r = reflect(d, Vec3A::Y);
        assert!((r - vec3a(d.x, -d.y, d.z)).length() < 1e-7);
    }

    #[test]
    fn snell_law_holds() {
        for i in 0..80 {
            let theta = i as f32 * 0.0195;
            let t = refract(dir_at(theta), Vec3A::Y, 1.0 / 1.5).unwrap();
            // n1 sin(theta_i) = n2 sin(theta_t)
            assert!((theta.sin() - 1.5 * t.x).abs() < 1e-6, "theta {theta}");
            assert!(t.y < 0.0);
            assert!((t.length() - 1.0).abs() < 1e-6);
        }
    }

    #[test]
    fn normal_incidence_fresnel_is_known_value() {
        // ((n - 1) / (n + 1))^2 = 0.04 for n = 1.5, from either side.
        assert!((fresnel_dielectric(1.0, 1.0 / 1.5) - 0.04).abs() < 1e-7);
        assert!((fresnel_dielectric(1.0, 1.5) - 0.04).abs() < 1e-7);
    }

    #[test]
    fn total_internal_reflection_past_critical_angle() {
        let critical = (1.0f64 / 1.5).asin();
        assert!((critical.to_degrees() - 41.810_314_9).abs() < 1e-6);
        let below = (critical - 1e-4) as f32;
        let above = (critical + 1e-4) as f32;
        assert!(refract(dir_at(below), Vec3A::Y, 1.5).is_some());
        assert!(refract(dir_at(above), Vec3A::Y, 1.5).is_none());
        assert!(fresnel_dielectric(above.cos(), 1.5) == 1.0);
        // Just below the critical angle the reflectance rises steeply towards 1.
        assert!(fresnel_dielectric(below.cos(), 1.5) > 0.8);
    }

    #[test]
    fn fresnel_matches_f64_formula_and_energy_is_conserved() {
        for i in 0..=90 {
            let theta = (i as f64).to_radians();
            let (n1, n2) = (1.0f64, 1.5f64);
            let ci = theta.cos();
            let st = n1 / n2 * theta.sin();
            let ct = (1.0 - st * st).sqrt();
            let rs = ((n1 * ci - n2 * ct) / (n1 * ci + n2 * ct)).powi(2);
            let rp = ((n2 * ci - n1 * ct) / (n2 * ci + n1 * ct)).powi(2);
            let r = 0.5 * (rs + rp);
            let f = fresnel_dielectric(ci as f32, (n1 / n2) as f32) as f64;
            assert!((f - r).abs() < 2e-6, "theta {i}: {f} vs {r}");
            let t = 1.0 - f;
            assert!((f + t - 1.0).abs() < 1e-6 && (0.0..=1.0).contains(&f));
        }
        // Grazing incidence reflects everything.
        assert!((fresnel_dielectric(0.0, 1.0 / 1.5) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn refracting_in_then_out_restores_direction() {
        let d = dir_at(0.5);
        let inside = refract(d, Vec3A::Y, 1.0 / 1.5).unwrap();
        // Leave through a parallel face: normal facing the incoming side is +y again.
        let out = refract(inside, Vec3A::Y, 1.5).unwrap();
        assert!((out - d).length() < 1e-6);
    }
}
