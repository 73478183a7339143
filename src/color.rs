//! Colour encoding: the standard sRGB transfer curve both ways, and the
//! display transform of 8- and 16-bit images (exposure, then a tone curve).
//! A shared leaf: image output encodes with it, texture import decodes
//! with it, settings name its choices.

/// The linear scale applied before the tone curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Exposure {
    Fixed(f32),
    /// [`auto_exposure`] of the frame: the log-average luminance mapped to
    /// middle grey.
    Auto,
}

impl Default for Exposure {
    fn default() -> Self {
        Exposure::Fixed(1.0)
    }
}

/// The curve from exposed linear radiance to [0, 1] display values (before
/// the sRGB transfer curve), per channel.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize)]
pub enum Tonemap {
    /// `min(x, 1)`: what CONVENTIONS fixes for reference images.
    #[default]
    Clamp,
    /// `x / (1 + x)` (Reinhard et al. 2002, the simple operator).
    Reinhard,
    /// Narkowicz's (2015) fit of the ACES filmic curve:
    /// `x (2.51 x + 0.03) / (x (2.43 x + 0.59) + 0.14)`, clamped to [0, 1].
    Aces,
}

impl Tonemap {
    pub const ALL: [Tonemap; 3] = [Tonemap::Clamp, Tonemap::Reinhard, Tonemap::Aces];

    pub fn name(self) -> &'static str {
        match self {
            Tonemap::Clamp => "clamp",
            Tonemap::Reinhard => "reinhard",
            Tonemap::Aces => "aces",
        }
    }

    /// The curve by its [`Self::name`], with a message listing the names.
    pub fn parse(name: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|t| t.name() == name)
            .ok_or_else(|| {
                let names: Vec<&str> = Self::ALL.iter().map(|t| t.name()).collect();
                format!("unknown tone curve `{name}` (one of {})", names.join(", "))
            })
    }

    /// The curve at `x` (exposed linear radiance), in [0, 1].
    #[inline]
    pub fn apply(self, x: f32) -> f32 {
        let x = x.max(0.0);
        match self {
            Tonemap::Clamp => x.min(1.0),
            Tonemap::Reinhard => x / (1.0 + x),
            Tonemap::Aces => {
                ((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14)).clamp(0.0, 1.0)
            }
        }
    }
}

/// How a film becomes an 8- or 16-bit image: `srgb(tonemap(exposure x
/// radiance))` per channel.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Look {
    pub exposure: Exposure,
    pub tonemap: Tonemap,
}

impl Look {
    /// Exposure 1, clamped: CONVENTIONS' PNG encoding.
    pub const PLAIN: Look = Look {
        exposure: Exposure::Fixed(1.0),
        tonemap: Tonemap::Clamp,
    };

    /// The linear scale for `pixels`.
    pub fn scale(&self, pixels: &[glam::Vec3]) -> f32 {
        match self.exposure {
            Exposure::Fixed(e) => e,
            Exposure::Auto => auto_exposure(pixels),
        }
    }
}

/// Middle grey, the value the log-average luminance is exposed to.
pub const AUTO_EXPOSURE_KEY: f64 = 0.18;

/// Reinhard et al.'s (2002) automatic exposure: `0.18 / exp(mean(ln(1e-4 +
/// Y)))` over the pixels, Y the Rec. 709 luminance `0.2126 R + 0.7152 G +
/// 0.0722 B` (negative and non-finite values count as 0). 1 for no pixels.
pub fn auto_exposure(pixels: &[glam::Vec3]) -> f32 {
    if pixels.is_empty() {
        return 1.0;
    }
    let sum: f64 = pixels
        .iter()
        .map(|p| {
            let y = 0.2126 * p.x as f64 + 0.7152 * p.y as f64 + 0.0722 * p.z as f64;
            (1e-4 + if y.is_finite() { y.max(0.0) } else { 0.0 }).ln()
        })
        .sum();
    (AUTO_EXPOSURE_KEY / (sum / pixels.len() as f64).exp()) as f32
}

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

/// The 8-bit sRGB code of a display value: `(srgb_encode(x) * 255 + 0.5)
/// as u8`, [`Srgb8::code`]'s definition.
#[inline]
pub fn srgb8(x: f32) -> u8 {
    (srgb_encode(x) * 255.0 + 0.5) as u8
}

/// [`srgb8`] without a power function: the code of `x` is the number of
/// the 255 steps (the least `x` of each code from 1 to 255) at or below it.
/// The steps are found once by bisection on the order of the floats, with
/// [`srgb8`] itself, so that the codes are [`srgb8`]'s, bit for bit, for
/// every input, as long as it never decreases (the tests check every float
/// against it). An 8-bit image's writing was a `powf` a channel: 47-54 ms
/// of the classic scene's 1.5 s at 1920x1080 on two threads.
pub struct Srgb8 {
    /// `steps[k]` is the least float of code `k` or more (`k >= 1`);
    /// `steps[0]` is minus infinity, below every input.
    steps: [f32; 256],
}

impl Default for Srgb8 {
    fn default() -> Self {
        Self::new()
    }
}

impl Srgb8 {
    pub fn new() -> Self {
        let mut steps = [f32::NEG_INFINITY; 256];
        // Non-negative floats are ordered as their bits; every code is
        // reached by 1.0 (255).
        let one = 1.0f32.to_bits();
        for (k, step) in steps.iter_mut().enumerate().skip(1) {
            let (mut lo, mut hi) = (0u32, one);
            while lo < hi {
                let mid = lo + (hi - lo) / 2;
                if usize::from(srgb8(f32::from_bits(mid))) >= k {
                    hi = mid;
                } else {
                    lo = mid + 1;
                }
            }
            *step = f32::from_bits(lo);
        }
        Self { steps }
    }

    /// [`srgb8`] of `x`: eight comparisons (NaN is below every step, code
    /// 0, as [`srgb8`] makes it).
    #[inline]
    pub fn code(&self, x: f32) -> u8 {
        let mut k = 0;
        for half in [128, 64, 32, 16, 8, 4, 2, 1] {
            if x >= self.steps[k + half] {
                k += half;
            }
        }
        k as u8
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
    fn tone_curves_by_hand() {
        assert_eq!(Tonemap::Clamp.apply(0.25), 0.25);
        assert_eq!(Tonemap::Clamp.apply(3.0), 1.0);
        assert_eq!(Tonemap::Reinhard.apply(1.0), 0.5);
        assert_eq!(Tonemap::Reinhard.apply(3.0), 0.75);
        // ACES fit at 1: 2.54 / 3.16.
        assert!((Tonemap::Aces.apply(1.0) - 2.54 / 3.16).abs() < 1e-6);
        assert_eq!(Tonemap::Aces.apply(0.0), 0.0);
        assert_eq!(Tonemap::Aces.apply(1e6), 1.0);
        for t in Tonemap::ALL {
            assert_eq!(t.apply(-1.0), 0.0);
            assert_eq!(Tonemap::parse(t.name()), Ok(t));
        }
        assert!(Tonemap::parse("agx").unwrap_err().contains("reinhard"));
    }

    #[test]
    fn auto_exposure_maps_the_log_average_to_middle_grey() {
        // A uniform image of luminance 2 (grey): 0.18 / (2 + 1e-4).
        let grey = vec![glam::Vec3::splat(2.0); 10];
        assert!((auto_exposure(&grey) as f64 - 0.18 / 2.0001).abs() < 1e-7);
        // Half at Y = 4, half at Y = 1: the geometric mean is about 2.
        let mut two = vec![glam::Vec3::splat(4.0); 5];
        two.extend(vec![glam::Vec3::ONE; 5]);
        let want = 0.18 / ((4.0001f64.ln() + 1.0001f64.ln()) / 2.0).exp();
        assert!((auto_exposure(&two) as f64 - want).abs() < 1e-7);
        assert_eq!(auto_exposure(&[]), 1.0);
    }

    /// `Srgb8` against `srgb8` on the floats of bit patterns `bits`;
    /// returns how many were checked.
    fn srgb8_agrees(table: &Srgb8, bits: impl Iterator<Item = u32>) -> u64 {
        let mut n = 0;
        for b in bits {
            let x = f32::from_bits(b);
            assert_eq!(table.code(x), srgb8(x), "{x:e} ({b:#010x})");
            n += 1;
        }
        n
    }

    /// The steps' table gives `srgb8`'s code around every step (4096 floats
    /// either side), at special values, and on a spread of all floats.
    #[test]
    fn srgb8_table_is_the_formula_bit_for_bit() {
        let table = Srgb8::new();
        // Hand-computed codes: 18% grey is 118, the top of the toe
        // (0.0031308, 12.92 x = 0.04045) is 10, 1 is 255.
        assert_eq!(table.code(0.18), 118);
        assert_eq!(table.code(0.003_130_8), 10);
        assert_eq!(table.code(1.0), 255);
        for x in [
            0.0,
            -0.0,
            -1.0,
            2.0,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            1e-45,
        ] {
            assert_eq!(table.code(x), srgb8(x), "{x:e}");
        }
        assert_eq!(table.code(f32::NAN), 0);
        for k in 1..256 {
            let b = table.steps[k].to_bits();
            srgb8_agrees(&table, b.saturating_sub(4096)..b + 4096);
            // A step is where the code reaches `k`, not past it.
            assert_eq!(srgb8(table.steps[k]), k as u8);
        }
        // A spread over every bit pattern, negative floats and NaNs too.
        let n = srgb8_agrees(&table, (0..=u32::MAX).step_by(997));
        assert!(n > 4_000_000);
    }

    /// Every one of the 2^32 floats (20.7 s on two threads): the formula,
    /// with this machine's `powf`, never decreases, so the table is exact.
    #[test]
    fn srgb8_table_is_the_formula_for_every_float() {
        use rayon::prelude::*;
        let table = Srgb8::new();
        let n: u64 = (0..=u16::MAX as u32)
            .into_par_iter()
            .map(|hi| srgb8_agrees(&table, (hi << 16)..=(hi << 16 | 0xffff)))
            .sum();
        assert_eq!(n, 1 << 32);
    }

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
