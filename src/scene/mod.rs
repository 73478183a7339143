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
pub mod files;
pub mod gltf;
pub mod limits;
pub mod meshfile;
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
    /// Opaque (default) or transmissive shadows.
    pub shadows: crate::light::Shadows,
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

/// What `load_scene` reads, by extension.
pub const SCENE_EXTENSIONS: &str = ".ron (a scene), .gltf, .glb, .obj or .ply (a model on its own)";

/// Reads and loads a scene, chosen by the file's extension: a RON scene
/// file, or a model (glTF, OBJ, PLY) rendered on its own. A panic inside a
/// dependency's reader (one this crate's checks did not foresee) becomes an
/// error naming the file.
pub fn load_scene(path: &Path) -> Result<Scene> {
    contained(path, || load_scene_unguarded(path))
}

/// Runs `load`, turning a panic into an error naming `path`.
pub(crate) fn contained(path: &Path, load: impl FnOnce() -> Result<Scene>) -> Result<Scene> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(load)).unwrap_or_else(|panic| {
        let why = panic
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| panic.downcast_ref::<&str>().copied())
            .unwrap_or("no message");
        Err(Error::Settings(format!(
            "{}: a reader failed on this file ({why}); it is malformed in a way wavetrace does not check yet; please report it with the file",
            path.display()
        )))
    })
}

fn load_scene_unguarded(path: &Path) -> Result<Scene> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("ron") => ron::read_scene(path),
        _ if is_gltf(path) => standalone::gltf_scene(path, None),
        _ if meshfile::is_mesh_file(path) => standalone::mesh_scene(path),
        _ => Err(Error::Settings(format!(
            "{}: not a scene wavetrace reads; it takes {SCENE_EXTENSIONS}",
            path.display()
        ))),
    }
}

/// [`load_scene`], choosing a glTF file's animation by name (RON scenes
/// carry their own `animation` section and take no name).
pub fn load_scene_with_animation(path: &Path, animation: Option<&str>) -> Result<Scene> {
    match animation {
        Some(name) if is_gltf(path) => contained(path, || standalone::gltf_scene(path, Some(name))),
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panicking_reader_becomes_an_error_naming_the_file() {
        let e = contained(Path::new("model.glb"), || panic!("index out of bounds"))
            .err()
            .unwrap()
            .to_string();
        assert!(
            e.contains("model.glb") && e.contains("index out of bounds"),
            "{e}"
        );
    }
}
