//! Scene files into a hecs [`World`]: the RON schema and its validation
//! ([`format`]), the components entities carry ([`components`]) and the
//! loader that spawns them ([`load`]).

pub mod animation;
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
    /// Keyframe animation, if the scene has any.
    pub animation: Option<animation::Animation>,
}

impl Scene {
    /// Poses the scene at `frame` of its animation (a no-op without one);
    /// returns whether anything moved.
    pub fn set_frame(&mut self, frame: u32) -> bool {
        match &self.animation {
            Some(a) => {
                let t = a.time_of(frame);
                crate::systems::animate::animate(&mut self.world, a, t)
            }
            None => false,
        }
    }
}

pub use load::{load_scene, parse_scene};

/// [`load_scene`], choosing a glTF file's animation by name (RON scenes
/// carry their own `animation` section and take no name).
pub fn load_scene_with_animation(
    path: &std::path::Path,
    animation: Option<&str>,
) -> crate::Result<Scene> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match (animation, ext.as_deref()) {
        (Some(name), Some("gltf" | "glb")) => standalone::gltf_scene_animated(path, Some(name)),
        (Some(_), _) => Err(crate::Error::Settings(format!(
            "--animation picks a glTF animation; {} is not a glTF file",
            path.display()
        ))),
        (None, _) => load_scene(path),
    }
}
