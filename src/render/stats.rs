//! Render statistics: what was traced per wave kind, and what was skipped
//! and why.

use std::fmt;
use std::ops::AddAssign;

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RenderStats {
    pub camera_rays: u64,
    pub reflection_rays: u64,
    pub refraction_rays: u64,
    /// Shadow rays toward point-like lights (directional, point, spot).
    pub shadow_rays: u64,
    /// Shadow rays that found a blocker.
    pub shadow_occluded: u64,
    /// Shadow rays toward area lights (emitters).
    pub area_shadow_rays: u64,
    pub area_shadow_occluded: u64,
    /// Area lights (or parts of one) not sampled: below the horizon or
    /// facing away.
    pub area_skipped_behind: u64,
    /// Area lights (or parts of one) skipped: their bound is below
    /// `min_weight` of the hit's bound (`render::emitters`).
    pub area_skipped_negligible: u64,
    /// Lights not traced towards: behind the surface.
    pub shadow_skipped_behind: u64,
    /// Lights not traced towards: no power reaches the point (outside a
    /// spot cone, or a zero contribution).
    pub shadow_skipped_dark: u64,
    /// Secondary rays not traced: weight below `min_weight`.
    pub culled_weight: u64,
    /// Secondary rays not traced: deeper than `max_depth`.
    pub culled_depth: u64,
    pub total_internal_reflections: u64,
    /// Waves run, summed over tiles.
    pub waves: u64,
    /// Pixels that came out NaN or infinite (set to 0). Should stay 0.
    pub non_finite_pixels: u64,
}

impl RenderStats {
    pub fn rays_traced(&self) -> u64 {
        self.camera_rays
            + self.reflection_rays
            + self.refraction_rays
            + self.shadow_rays
            + self.area_shadow_rays
    }
    pub fn rays_skipped(&self) -> u64 {
        self.shadow_skipped_behind
            + self.shadow_skipped_dark
            + self.culled_weight
            + self.culled_depth
            + self.area_skipped_behind
            + self.area_skipped_negligible
    }
}

impl AddAssign for RenderStats {
    fn add_assign(&mut self, o: Self) {
        self.camera_rays += o.camera_rays;
        self.reflection_rays += o.reflection_rays;
        self.refraction_rays += o.refraction_rays;
        self.shadow_rays += o.shadow_rays;
        self.shadow_occluded += o.shadow_occluded;
        self.area_shadow_rays += o.area_shadow_rays;
        self.area_shadow_occluded += o.area_shadow_occluded;
        self.area_skipped_behind += o.area_skipped_behind;
        self.area_skipped_negligible += o.area_skipped_negligible;
        self.shadow_skipped_behind += o.shadow_skipped_behind;
        self.shadow_skipped_dark += o.shadow_skipped_dark;
        self.culled_weight += o.culled_weight;
        self.culled_depth += o.culled_depth;
        self.total_internal_reflections += o.total_internal_reflections;
        self.waves += o.waves;
        self.non_finite_pixels += o.non_finite_pixels;
    }
}

impl fmt::Display for RenderStats {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "rays traced  {:>12}  (camera {}, shadow {} of which {} occluded, reflection {}, refraction {})",
            self.rays_traced(),
            self.camera_rays,
            self.shadow_rays,
            self.shadow_occluded,
            self.reflection_rays,
            self.refraction_rays
        )?;
        if self.area_shadow_rays > 0 {
            writeln!(
                f,
                "area lights  {:>12}  shadow rays, {} occluded",
                self.area_shadow_rays, self.area_shadow_occluded
            )?;
        }
        writeln!(
            f,
            "rays skipped {:>12}  (light behind surface {}, no light reaching {}, weight < min_weight {}, beyond max_depth {})",
            self.rays_skipped(),
            self.shadow_skipped_behind + self.area_skipped_behind,
            self.shadow_skipped_dark + self.area_skipped_negligible,
            self.culled_weight,
            self.culled_depth
        )?;
        write!(
            f,
            "total internal reflections {}, non-finite pixels {}",
            self.total_internal_reflections, self.non_finite_pixels
        )
    }
}
