//! Colour encoding: the standard sRGB transfer curve, both ways. A shared
//! leaf: image output encodes with it, texture import decodes with it.

/// The standard sRGB transfer curve (linear -> encoded), input clamped to [0, 1].
#[inline]
pub fn srgb_encode(x: f32) -> f32 {
    let x = x.clamp(0.0, 1.0);
    if x <= 0.003_130_8 {
        12.92 * x
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    }
}

/// Inverse of [`srgb_encode`] on [0, 1].
#[inline]
pub fn srgb_decode(v: f32) -> f32 {
    if v <= 0.040_45 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_curve_known_points() {
        assert_eq!(srgb_encode(0.0), 0.0);
        assert!((srgb_encode(1.0) - 1.0).abs() < 1e-6);
        // 18% grey encodes to about 0.4614 (118/255).
        assert!((srgb_encode(0.18) - 0.461_356).abs() < 1e-4);
        assert!((srgb_encode(0.002) - 0.02584).abs() < 1e-6); // linear toe
        for i in 0..=100 {
            let x = i as f32 / 100.0;
            assert!((srgb_decode(srgb_encode(x)) - x).abs() < 1e-5);
        }
        assert_eq!(srgb_encode(7.0), srgb_encode(1.0)); // clamped
    }
}
