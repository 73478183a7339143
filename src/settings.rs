//! Render settings: from the scene file's `render` section, overridden by the
//! command line.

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
    pub exposure: f32,
}

impl Default for RenderSettings {
    fn default() -> Self {
        Self {
            width: 640,
            height: 480,
            samples_per_pixel: 1,
            max_depth: 8,
            min_weight: 1e-4,
            exposure: 1.0,
        }
    }
}

impl RenderSettings {
    /// k such that `samples_per_pixel = k * k`.
    pub fn grid_size(&self) -> u32 {
        self.samples_per_pixel.isqrt()
    }

    /// The path weight below which a secondary ray is culled. Path weights
    /// carry each sample's 1/spp share of its pixel, so the threshold is
    /// scaled by it: `min_weight` is relative to a whole sample.
    pub fn cull_threshold(&self) -> f32 {
        self.min_weight / self.samples_per_pixel as f32
    }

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
        if !(self.exposure > 0.0 && self.exposure.is_finite()) {
            return Err(format!(
                "exposure = {} must be finite and > 0",
                self.exposure
            ));
        }
        Ok(())
    }
}
