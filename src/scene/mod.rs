//! Scene files into a hecs [`World`]: the RON schema and its validation
//! ([`format`]), the components entities carry ([`components`]) and the
//! loader that spawns them ([`load`]).

pub mod components;
pub mod format;
pub mod gltf;
pub mod load;
pub mod standalone;

use std::path::PathBuf;

use glam::Vec3;
use hecs::World;

use crate::settings::RenderSettings;

/// A loaded scene: entities in a hecs world plus scene-wide settings.
pub struct Scene {
    pub world: World,
    pub settings: RenderSettings,
    /// Radiance returned by rays that hit nothing.
    pub background: Vec3,
    /// The ambient term Ia of Whitted's model.
    pub ambient_light: Vec3,
    /// Where the scene came from, for messages.
    pub source: PathBuf,
    /// Things the loader skipped and why (one line each), for the user.
    pub warnings: Vec<String>,
}

pub use load::{load_scene, parse_scene};
