//! The validator's checks of single values: finite numbers, non-zero
//! directions, non-negative colours, each failing with an error that names
//! the file, the line (see [`super::locate`]), the item and the field.

use std::path::Path;

use glam::{DVec3, Vec3};

use super::format::{Point3, Rgb};
use super::locate::{Locator, Locus};
use crate::error::{Error, Result};
use crate::scene::limits::{MAX_MAGNITUDE, MAX_WEIGHT, in_range};

/// Checks the values of one scene file.
pub struct Validator<'a> {
    pub file: &'a Path,
    pub locator: Locator<'a>,
}

impl Validator<'_> {
    pub fn err(&self, locus: Locus, field: &str, message: impl Into<String>) -> Error {
        Error::Invalid {
            file: self.file.to_path_buf(),
            line: self.locator.line(locus, field),
            item: locus.item_name(),
            field: field.to_string(),
            message: message.into(),
        }
    }

    /// A finite number within the loader's limit ([`MAX_MAGNITUDE`]).
    pub fn finite(&self, locus: Locus, field: &str, x: f64) -> Result<f64> {
        if !x.is_finite() {
            Err(self.err(locus, field, format!("{x} is not a finite number")))
        } else if !in_range(x) {
            Err(self.err(
                locus,
                field,
                format!("{x:e} is beyond the limit of {MAX_MAGNITUDE:e} on any number in a scene"),
            ))
        } else {
            Ok(x)
        }
    }

    pub fn vec3(&self, locus: Locus, field: &str, p: Point3) -> Result<DVec3> {
        for x in [p.0, p.1, p.2] {
            self.finite(locus, field, x)?;
        }
        Ok(DVec3::new(p.0, p.1, p.2))
    }

    pub fn direction(&self, locus: Locus, field: &str, p: Point3) -> Result<DVec3> {
        let d = self.vec3(locus, field, p)?;
        let len = d.length();
        if !(len > 0.0) || !len.is_finite() {
            return Err(self.err(locus, field, "direction must be a non-zero vector"));
        }
        Ok(d / len)
    }

    pub fn colour(&self, locus: Locus, field: &str, c: Rgb) -> Result<Vec3> {
        for x in [c.0, c.1, c.2] {
            self.finite(locus, field, x as f64)?;
            if x < 0.0 {
                return Err(self.err(locus, field, format!("colour component {x} is negative")));
            }
        }
        Ok(Vec3::new(c.0, c.1, c.2))
    }

    /// A reflection or transmission weight: a colour of at most
    /// [`MAX_WEIGHT`] per channel.
    pub fn weight(&self, locus: Locus, field: &str, c: Rgb) -> Result<Vec3> {
        let w = self.colour(locus, field, c)?;
        if w.max_element() > MAX_WEIGHT {
            return Err(self.err(
                locus,
                field,
                format!("{} is above the limit of {MAX_WEIGHT} on a reflection or transmission weight (light would grow without bound over the bounces)", w.max_element()),
            ));
        }
        Ok(w)
    }

    pub fn non_negative(&self, locus: Locus, field: &str, x: f32) -> Result<f32> {
        self.finite(locus, field, x as f64)?;
        if x < 0.0 {
            return Err(self.err(locus, field, format!("{x} must be >= 0")));
        }
        Ok(x)
    }

    pub fn positive(&self, locus: Locus, field: &str, x: f32) -> Result<f32> {
        self.finite(locus, field, x as f64)?;
        if !(x > 0.0) {
            return Err(self.err(locus, field, format!("{x} must be > 0")));
        }
        Ok(x)
    }
}
