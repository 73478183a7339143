//! Punctual lights (CONVENTIONS.md, "Light and colour"): one definition for
//! both sides. The scene holds them in f64 world space (`Light<DVec3>`), the
//! renderer in f32 render space ([`RenderLight`]); [`Light::map`] is the one
//! place that converts between them.

use glam::{DAffine3, DVec3, Vec3, Vec3A};

/// A light whose points and directions are `V`s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Light<V = DVec3> {
    /// `direction` is the unit direction the light travels.
    Directional {
        direction: V,
        irradiance: Vec3,
    },
    Point {
        position: V,
        intensity: Vec3,
    },
    /// KHR_lights_punctual falloff between the two cone cosines.
    Spot {
        position: V,
        /// Unit direction the spot points along.
        direction: V,
        intensity: Vec3,
        cos_inner: f32,
        cos_outer: f32,
    },
}

/// What shadow rays do at transmissive surfaces (CONVENTIONS.md,
/// "Shadows"), for lights of every kind.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize)]
pub enum Shadows {
    /// Every surface blocks shadow rays (Whitted 1980, pbrt's Whitted).
    #[default]
    Opaque,
    /// A shadow ray goes straight through transmissive and blended
    /// surfaces, times their kt at the crossing angle.
    Transmissive,
}

/// A light in render space, as the hot loops read it.
pub type RenderLight = Light<Vec3A>;

impl<V: Copy> Light<V> {
    /// The same light with positions mapped by `point` and directions by
    /// `direction`.
    pub fn map<W>(&self, point: impl Fn(V) -> W, direction: impl Fn(V) -> W) -> Light<W> {
        match *self {
            Light::Directional {
                direction: d,
                irradiance,
            } => Light::Directional {
                direction: direction(d),
                irradiance,
            },
            Light::Point {
                position,
                intensity,
            } => Light::Point {
                position: point(position),
                intensity,
            },
            Light::Spot {
                position,
                direction: d,
                intensity,
                cos_inner,
                cos_outer,
            } => Light::Spot {
                position: point(position),
                direction: direction(d),
                intensity,
                cos_inner,
                cos_outer,
            },
        }
    }

    /// Irradiance (directional) or intensity (point, spot).
    pub fn power(&self) -> Vec3 {
        match *self {
            Light::Directional { irradiance, .. } => irradiance,
            Light::Point { intensity, .. } | Light::Spot { intensity, .. } => intensity,
        }
    }
}

impl Light<DVec3> {
    /// The light moved by `m`: positions transformed, directions turned
    /// (and renormalised).
    pub fn transformed(&self, m: &DAffine3) -> Self {
        self.map(
            |p| m.transform_point3(p),
            |d| m.transform_vector3(d).try_normalize().unwrap_or(d),
        )
    }

    /// In f32 render space.
    pub fn to_render(&self) -> RenderLight {
        let f32v = |p: DVec3| Vec3A::from(p.as_vec3());
        self.map(f32v, f32v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DQuat;

    #[test]
    fn transformed_moves_points_and_turns_directions() {
        let m = DAffine3::from_scale_rotation_translation(
            DVec3::splat(2.0),
            DQuat::from_rotation_y(std::f64::consts::FRAC_PI_2),
            DVec3::new(1.0, 2.0, 3.0),
        );
        let spot = Light::Spot {
            position: DVec3::X,
            direction: DVec3::NEG_Z,
            intensity: Vec3::ONE,
            cos_inner: 0.9,
            cos_outer: 0.5,
        };
        let Light::Spot {
            position,
            direction,
            ..
        } = spot.transformed(&m)
        else {
            panic!("a spot stays a spot")
        };
        // (1, 0, 0) scaled to (2, 0, 0), turned 90 degrees about y to
        // (0, 0, -2), moved to (1, 2, 1); -z turns to -x, still unit length.
        assert!((position - DVec3::new(1.0, 2.0, 1.0)).length() < 1e-12);
        assert!((direction - DVec3::NEG_X).length() < 1e-12);
        assert_eq!(spot.power(), Vec3::ONE);
    }
}
