//! Scene files into a hecs [`World`]: RON scenes ([`ron`]), glTF import
//! ([`gltf`]) and glTF files rendered on their own ([`standalone`]), the
//! components entities carry ([`components`]) and keyframe animation data
//! ([`animation`]).
//!
//! Loading builds the world and nothing else: posing, transform
//! propagation and the placing of lights and cameras are systems that run
//! every frame (`crate::systems`).

pub mod animation;
pub mod components;
pub mod gltf;
pub mod ron;
pub mod standalone;

use std::path::{Path, PathBuf};

use glam::Vec3;
use hecs::World;

use crate::error::{Error, Result};
use crate::settings::RenderSettings;

pub use ron::parse_scene;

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
    /// Keyframe animation, if the scene has any.
    pub animation: Option<animation::Animation>,
    /// The frame of `animation` the frame systems pose the scene at; `None`
    /// leaves every entity as loaded.
    pub frame: Option<u32>,
}

/// Reads and loads a scene: a RON scene file, or a glTF file (`.gltf`,
/// `.glb`) rendered on its own.
pub fn load_scene(path: &Path) -> Result<Scene> {
    if is_gltf(path) {
        standalone::gltf_scene(path, None)
    } else {
        ron::read_scene(path)
    }
}

/// [`load_scene`], choosing a glTF file's animation by name (RON scenes
/// carry their own `animation` section and take no name).
pub fn load_scene_with_animation(path: &Path, animation: Option<&str>) -> Result<Scene> {
    match animation {
        Some(name) if is_gltf(path) => standalone::gltf_scene(path, Some(name)),
        Some(_) => Err(Error::Settings(format!(
            "--animation picks a glTF animation; {} is not a glTF file",
            path.display()
        ))),
        None => load_scene(path),
    }
}

fn is_gltf(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("gltf") || e.eq_ignore_ascii_case("glb"))
}
