//! Command-line flags over a scene's settings: the image size, the quality
//! and exposure overrides `render` and `animate` share, and parsers that
//! refuse out-of-range numbers (negative ones included) with the range.

use super::{Adaptive, BvhQuality, Exposure, RenderSettings, Tonemap};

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

/// Shadow rays per area light: 1 to `RenderSettings::MAX_LIGHT_SAMPLES`.
pub fn parse_light_samples(s: &str) -> Result<u32, String> {
    let v = parse_at_least(s, 1)?;
    let max = super::RenderSettings::MAX_LIGHT_SAMPLES;
    if v > max {
        return Err(format!("{v} is out of range: it must be at most {max}"));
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
    /// Shadow rays per area light per lit hit (a square k*k is a
    /// stratified k x k pattern).
    #[arg(long, allow_negative_numbers = true, value_parser = parse_light_samples)]
    pub light_samples: Option<u32>,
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
        s.light_samples = self.light_samples.unwrap_or(s.light_samples);
        if self.adaptive_threshold.is_some() || self.adaptive_level.is_some() {
            let a = s.adaptive.unwrap_or_default();
            s.adaptive = Some(Adaptive {
                threshold: self.adaptive_threshold.unwrap_or(a.threshold),
                max_level: self.adaptive_level.unwrap_or(a.max_level),
            });
        }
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
