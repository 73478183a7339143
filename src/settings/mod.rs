//! Render settings: from the scene file's `render` section, overridden by the
//! command line ([`flags`]: the same flags for `render` and `animate`).
//! A shared leaf: the loaders fill them in, the renderer reads them.

pub mod flags;

pub use crate::color::{Exposure, Look, Tonemap};
pub use flags::{ImageSize, Overrides, parse_count, parse_exposure};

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
    /// Shadow rays per area light per lit hit: a square k*k is a
    /// stratified k x k pattern.
    pub light_samples: u32,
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
            light_samples: 4,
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
    /// Most shadow rays per area light per hit.
    pub const MAX_LIGHT_SAMPLES: u32 = 4096;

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
        if !(1..=Self::MAX_LIGHT_SAMPLES).contains(&self.light_samples) {
            return Err(format!(
                "light_samples = {} must be between 1 and {}",
                self.light_samples,
                Self::MAX_LIGHT_SAMPLES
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
