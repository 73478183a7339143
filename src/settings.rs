//! Render settings: from the scene file's `render` section, overridden by the
//! command line ([`Overrides`], the same flags for `render` and `animate`).
//! A shared leaf: the loaders fill them in, the renderer reads them.

pub use crate::color::{Exposure, Look, Tonemap};

/// What a frame is rendered with. Every field has a default; see README.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderSettings {
    pub width: u32,
    pub height: u32,
    /// k * k: a regular k x k grid of sub-pixel centres, box-filtered.
    pub samples_per_pixel: u32,
    /// Deepest reflection/refraction ray traced (camera rays are depth 0).
    pub max_depth: u32,
    /// A secondary ray whose RGB weight is below this in every channel is
    /// culled (not traced). 0 traces every ray up to `max_depth`.
    pub min_weight: f32,
    /// Linear scale applied before 8- or 16-bit encoding.
    pub exposure: Exposure,
    /// Tone curve of 8- and 16-bit images.
    pub tonemap: Tonemap,
    /// Whitted's adaptive anti-aliasing instead of the regular grid.
    pub adaptive: Option<Adaptive>,
    /// BVH builder preset.
    pub bvh_quality: BvhQuality,
}

/// The image size flags, shared by every command that renders.
#[derive(Clone, Copy, Debug, Default, PartialEq, clap::Args)]
pub struct ImageSize {
    /// Image width in pixels (overrides the scene).
    #[arg(long, allow_negative_numbers = true, value_parser = parse_size)]
    pub width: Option<u32>,
    /// Image height in pixels (overrides the scene).
    #[arg(long, allow_negative_numbers = true, value_parser = parse_size)]
    pub height: Option<u32>,
}

impl ImageSize {
    pub fn apply(&self, s: &mut RenderSettings) {
        s.width = self.width.unwrap_or(s.width);
        s.height = self.height.unwrap_or(s.height);
    }
}

/// An integer flag in `lo..=u32::MAX`, refusing what is out of range (a
/// negative number included) with the range, not clap's advice to write
/// `-- -5`.
fn parse_at_least(s: &str, lo: u32) -> Result<u32, String> {
    let v: i64 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a whole number"))?;
    if v < lo as i64 || v > u32::MAX as i64 {
        return Err(format!("{v} is out of range: it must be at least {lo}"));
    }
    Ok(v as u32)
}

/// A count of at least 1 (threads, samples, repeats).
pub fn parse_count(s: &str) -> Result<u32, String> {
    parse_at_least(s, 1)
}

/// An image side: 1 to 65536.
pub fn parse_size(s: &str) -> Result<u32, String> {
    let v = parse_at_least(s, 1)?;
    if v > 65536 {
        return Err(format!("{v} is out of range: it must be at most 65536"));
    }
    Ok(v)
}

/// A whole number of at least 0 (depths, levels, frames).
pub fn parse_natural(s: &str) -> Result<u32, String> {
    parse_at_least(s, 0)
}

/// A finite number of at least 0.
pub fn parse_non_negative(s: &str) -> Result<f32, String> {
    let v: f32 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a number"))?;
    if !(v >= 0.0 && v.is_finite()) {
        return Err(format!(
            "{v} is out of range: it must be finite and at least 0"
        ));
    }
    Ok(v)
}

/// `auto`, or a finite exposure scale above 0.
pub fn parse_exposure(s: &str) -> Result<Exposure, String> {
    if s.trim().eq_ignore_ascii_case("auto") {
        return Ok(Exposure::Auto);
    }
    let v: f32 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is neither `auto` nor a number"))?;
    if !(v > 0.0 && v.is_finite()) {
        return Err(format!(
            "{v} is out of range: an exposure scale must be finite and above 0 (or `auto`)"
        ));
    }
    Ok(Exposure::Fixed(v))
}

/// Settings given on the command line over the scene's own: one set of
/// flags for `render` and `animate` alike.
#[derive(Clone, Copy, Debug, Default, PartialEq, clap::Args)]
pub struct Overrides {
    #[command(flatten)]
    pub size: ImageSize,
    /// Samples per pixel, a square k*k on a regular sub-pixel grid.
    #[arg(long, allow_negative_numbers = true, value_parser = parse_count)]
    pub spp: Option<u32>,
    /// Deepest reflection/refraction ray traced.
    #[arg(long, allow_negative_numbers = true, value_parser = parse_natural)]
    pub max_depth: Option<u32>,
    /// Cull secondary rays whose weight is below this (0 disables culling).
    #[arg(long, allow_negative_numbers = true, value_parser = parse_non_negative)]
    pub min_weight: Option<f32>,
    /// Linear exposure scale for PNG output, or `auto` (the log-average
    /// luminance to middle grey).
    #[arg(long, allow_negative_numbers = true, value_parser = parse_exposure)]
    pub exposure: Option<Exposure>,
    /// Tone curve for PNG output: clamp, reinhard, aces.
    #[arg(long, value_parser = Tonemap::parse)]
    pub tonemap: Option<Tonemap>,
    /// Adaptive anti-aliasing: split squares whose corners differ by more than this.
    #[arg(long, allow_negative_numbers = true, value_parser = parse_non_negative)]
    pub adaptive_threshold: Option<f32>,
    /// Adaptive anti-aliasing: deepest subdivision level.
    #[arg(long, allow_negative_numbers = true, value_parser = parse_natural)]
    pub adaptive_level: Option<u32>,
    /// BVH build preset: fastest, very-fast, fast, medium, slow, very-slow.
    #[arg(long, value_parser = BvhQuality::parse)]
    pub bvh_quality: Option<BvhQuality>,
}

impl Overrides {
    /// Writes every given flag over `s`; either adaptive flag turns
    /// adaptive anti-aliasing on, the other taking the scene's value or the
    /// default.
    pub fn apply(&self, s: &mut RenderSettings) {
        self.size.apply(s);
        s.samples_per_pixel = self.spp.unwrap_or(s.samples_per_pixel);
        s.max_depth = self.max_depth.unwrap_or(s.max_depth);
        s.min_weight = self.min_weight.unwrap_or(s.min_weight);
        s.exposure = self.exposure.unwrap_or(s.exposure);
        s.tonemap = self.tonemap.unwrap_or(s.tonemap);
        s.bvh_quality = self.bvh_quality.unwrap_or(s.bvh_quality);
        if self.adaptive_threshold.is_some() || self.adaptive_level.is_some() {
            let a = s.adaptive.unwrap_or_default();
            s.adaptive = Some(Adaptive {
                threshold: self.adaptive_threshold.unwrap_or(a.threshold),
                max_level: self.adaptive_level.unwrap_or(a.max_level),
            });
        }
    }
}

/// Whitted's (1980) adaptive anti-aliasing: trace pixel corners and
/// subdivide a square whose corner values differ by more than `threshold`
/// (in any channel), down to `max_level` halvings, reusing shared corners.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Adaptive {
    pub threshold: f32,
    pub max_level: u32,
}

impl Default for Adaptive {
    fn default() -> Self {
        Self {
            threshold: 0.05,
            max_level: 2,
        }
    }
}

/// obvhs' build presets, fastest build to best tree.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize)]
pub enum BvhQuality {
    Fastest,
    VeryFast,
    Fast,
    #[default]
    Medium,
    Slow,
    VerySlow,
}

impl BvhQuality {
    pub const ALL: [BvhQuality; 6] = [
        BvhQuality::Fastest,
        BvhQuality::VeryFast,
        BvhQuality::Fast,
        BvhQuality::Medium,
        BvhQuality::Slow,
        BvhQuality::VerySlow,
    ];

    pub fn params(self) -> obvhs::BvhBuildParams {
        use obvhs::BvhBuildParams as P;
        match self {
            BvhQuality::Fastest => P::fastest_build(),
            BvhQuality::VeryFast => P::very_fast_build(),
            BvhQuality::Fast => P::fast_build(),
            BvhQuality::Medium => P::medium_build(),
            BvhQuality::Slow => P::slow_build(),
            BvhQuality::VerySlow => P::very_slow_build(),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            BvhQuality::Fastest => "fastest",
            BvhQuality::VeryFast => "very-fast",
            BvhQuality::Fast => "fast",
            BvhQuality::Medium => "medium",
            BvhQuality::Slow => "slow",
            BvhQuality::VerySlow => "very-slow",
        }
    }

    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|q| q.name() == name)
    }

    /// [`Self::from_name`], with a message listing the names.
    pub fn parse(name: &str) -> Result<Self, String> {
        Self::from_name(name).ok_or_else(|| {
            let names: Vec<&str> = Self::ALL.iter().map(|q| q.name()).collect();
            format!("unknown BVH quality `{name}` (one of {})", names.join(", "))
        })
    }
}

impl Default for RenderSettings {
    fn default() -> Self {
        Self {
            width: 640,
            height: 480,
            samples_per_pixel: 1,
            max_depth: 8,
            min_weight: 1e-4,
            exposure: Exposure::Fixed(1.0),
            tonemap: Tonemap::Clamp,
            adaptive: None,
            bvh_quality: BvhQuality::Medium,
        }
    }
}

impl RenderSettings {
    /// How 8- and 16-bit images of a frame are encoded.
    pub fn look(&self) -> Look {
        Look {
            exposure: self.exposure,
            tonemap: self.tonemap,
        }
    }

    /// k such that `samples_per_pixel = k * k`.
    pub fn grid_size(&self) -> u32 {
        self.samples_per_pixel.isqrt()
    }

    /// The reference preset: `samples_per_pixel` and `max_depth` as given
    /// (the command line defaults them to [`Self::REFERENCE_SPP`] and
    /// [`Self::REFERENCE_MAX_DEPTH`]), culling only below
    /// [`Self::REFERENCE_MIN_WEIGHT`], the regular grid.
    pub fn reference(self, samples_per_pixel: u32, max_depth: u32) -> Self {
        Self {
            samples_per_pixel,
            max_depth,
            min_weight: Self::REFERENCE_MIN_WEIGHT,
            adaptive: None,
            ..self
        }
    }

    /// Culling weight of the reference. Not 0: a Whitted tree through glass
    /// doubles at every hit, so with no culling at all depth 32 means up to
    /// 2^32 rays per sample. Fresnel weights sum to at most 1 per depth, so
    /// with this threshold at most `max_depth / 1e-6` rays survive per sample
    /// and what is dropped is below 1e-6 of a sample's weight per ray.
    pub const REFERENCE_MIN_WEIGHT: f32 = 1e-6;

    pub const REFERENCE_SPP: u32 = 256;
    pub const REFERENCE_MAX_DEPTH: u32 = 32;

    /// Checks the ranges the renderer relies on.
    pub fn validate(&self) -> Result<(), String> {
        if self.width == 0 || self.height == 0 {
            return Err(format!(
                "image size {}x{} must be at least 1x1",
                self.width, self.height
            ));
        }
        if self.width > 65536 || self.height > 65536 {
            return Err(format!(
                "image size {}x{} exceeds 65536 on a side",
                self.width, self.height
            ));
        }
        let k = self.grid_size();
        if self.samples_per_pixel == 0 || k * k != self.samples_per_pixel {
            return Err(format!(
                "samples_per_pixel = {} must be a square k*k (1, 4, 9, 16, ...)",
                self.samples_per_pixel
            ));
        }
        if k > 64 {
            return Err(format!(
                "samples_per_pixel = {} exceeds 64*64",
                self.samples_per_pixel
            ));
        }
        if self.max_depth > 64 {
            return Err(format!("max_depth = {} exceeds 64", self.max_depth));
        }
        if !(self.min_weight >= 0.0 && self.min_weight.is_finite()) {
            return Err(format!(
                "min_weight = {} must be finite and >= 0",
                self.min_weight
            ));
        }
        if let Some(a) = self.adaptive {
            if !(a.threshold >= 0.0 && a.threshold.is_finite()) {
                return Err(format!(
                    "adaptive threshold = {} must be finite and >= 0",
                    a.threshold
                ));
            }
            if a.max_level > 8 {
                return Err(format!("adaptive max_level = {} exceeds 8", a.max_level));
            }
        }
        if let Exposure::Fixed(e) = self.exposure
            && !(e > 0.0 && e.is_finite())
        {
            return Err(format!("exposure = {e} must be finite and > 0"));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overrides_replace_only_what_is_given() {
        let scene = RenderSettings {
            width: 100,
            max_depth: 3,
            adaptive: Some(Adaptive {
                threshold: 0.2,
                max_level: 1,
            }),
            ..Default::default()
        };
        let mut s = scene;
        Overrides::default().apply(&mut s);
        assert_eq!(s, scene);
        let o = Overrides {
            size: ImageSize {
                width: None,
                height: Some(7),
            },
            exposure: Some(Exposure::Fixed(0.5)),
            adaptive_level: Some(3),
            ..Default::default()
        };
        o.apply(&mut s);
        assert_eq!(
            (s.width, s.height, s.max_depth, s.exposure),
            (100, 7, 3, Exposure::Fixed(0.5))
        );
        // The level is given, the threshold kept from the scene.
        assert_eq!(
            s.adaptive,
            Some(Adaptive {
                threshold: 0.2,
                max_level: 3
            })
        );
        let mut plain = RenderSettings::default();
        Overrides {
            adaptive_threshold: Some(0.1),
            ..Default::default()
        }
        .apply(&mut plain);
        assert_eq!(
            plain.adaptive.map(|a| a.max_level),
            Some(Adaptive::default().max_level)
        );
        assert_eq!(BvhQuality::parse("slow"), Ok(BvhQuality::Slow));
        // Numbers out of range name the range, negative ones included.
        assert!(parse_size("-5").unwrap_err().contains("at least 1"));
        assert!(parse_size("70000").unwrap_err().contains("at most 65536"));
        assert_eq!(parse_size("640"), Ok(640));
        assert!(parse_exposure("-1").unwrap_err().contains("above 0"));
        assert_eq!(parse_exposure("auto"), Ok(Exposure::Auto));
        assert_eq!(parse_exposure("0.25"), Ok(Exposure::Fixed(0.25)));
        assert!(
            parse_non_negative("-0.5")
                .unwrap_err()
                .contains("at least 0")
        );
        assert_eq!(parse_natural("0"), Ok(0));
        assert!(
            BvhQuality::parse("quick")
                .unwrap_err()
                .contains("very-fast")
        );
    }
}
