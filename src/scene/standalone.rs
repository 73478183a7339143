//! A glTF file rendered on its own: its first camera, else one that frames
//! the scene; its lights, else a default key light; a neutral background.
//!
//! The loader only spawns: a glTF camera is an entity on its node and a
//! framing camera or key light is an entity marked for aiming, and the
//! place system (`crate::systems::place`) puts them where they belong.

use std::path::Path;

use glam::{DAffine3, DVec3, Vec3};
use hecs::World;

use super::Scene;
use super::animation::Animation;
use super::components::{
    Camera, FramingCamera, GlobalTransform, KeyLight, Name, NodeCamera, Parent, Transform,
};
use super::gltf::{GltfCamera, gltf_animation, read_gltf, spawn_gltf, spawn_lights};
use super::meshfile::{self, read_mesh_file};
use crate::error::{Error, Result};
use crate::light::Light;
use crate::material::Material;
use crate::settings::{Exposure, RenderSettings, Tonemap};

/// Radiance of the background behind a model rendered on its own.
pub const BACKGROUND: f32 = 0.3;
/// The default light when a file has none: a directional key light from
/// above, over the viewer's right shoulder, of irradiance 3 (a white
/// Lambert surface facing it shows radiance 3/pi ~ 0.95).
pub const DEFAULT_LIGHT_IRRADIANCE: f32 = 3.0;
/// Ambient light with the default light, so shadowed sides stay visible.
pub const DEFAULT_AMBIENT: f32 = 0.1;
/// Vertical field of view of the framing camera, degrees.
pub const FRAMING_VFOV: f64 = 40.0;

/// Loads a glTF file as a scene of its own, with its animation `animation`
/// (by name), or its first, attached: 24 frames per second over the
/// animation's length, posed at its first frame.
pub fn gltf_scene(path: &Path, animation: Option<&str>) -> Result<Scene> {
    let file = read_gltf(path)?;
    let mut world = World::new();
    let root = world.spawn((
        Name("glTF root".into()),
        Transform::default(),
        GlobalTransform(DAffine3::IDENTITY),
    ));
    let mut imported = spawn_gltf(&mut world, &file, None, root, None)?;
    let clip = match gltf_animation(&file, &mut imported, animation)? {
        None => None,
        Some((tracks, duration)) => Some(Animation::gltf_clip(tracks, duration).ok_or_else(
            || Error::Gltf {
                file: path.to_path_buf(),
                message: format!(
                    "its animation lasts {duration} s, past the limit of {} frames at 24 fps",
                    crate::scene::limits::MAX_FRAMES
                ),
            },
        )?),
    };
    spawn_lights(&mut world, &imported.lights);

    // A model's lights come in photometric units and its materials were
    // made for a viewer's display transform: expose automatically and
    // tone map with the filmic curve, as glTF viewers do.
    let mut settings = RenderSettings {
        exposure: Exposure::Auto,
        tonemap: Tonemap::Aces,
        ..RenderSettings::default()
    };
    let camera = match imported.cameras.first() {
        Some(c) => {
            if let Some(a) = c.aspect_ratio.filter(|a| a.is_finite() && *a > 0.0) {
                settings.width = ((settings.height as f64 * a).round() as u32).clamp(1, 65536);
            }
            Some(node_camera(c, path)?)
        }
        None if imported.instances.is_empty() => {
            return Err(Error::Gltf {
                file: path.to_path_buf(),
                message: "its scene has no triangles to render".into(),
            });
        }
        None => None,
    };
    // A model with neither lights nor emitters gets a key light and some
    // ambient; one with emitters is lit by them alone (they are area
    // lights), as its author lit it.
    let emits = world.query::<&Material>().iter().any(|m| m.emits());
    let no_lights = imported.lights.is_empty() && !emits;
    if no_lights {
        let light = Light::Directional {
            direction: DVec3::NEG_Y,
            irradiance: Vec3::splat(DEFAULT_LIGHT_IRRADIANCE),
        };
        world.spawn((light, KeyLight));
    }
    match camera {
        Some(mounted) => world.spawn(mounted),
        None => world.spawn((framing_placeholder(), FramingCamera)),
    };
    Ok(Scene {
        world,
        settings,
        background: Vec3::splat(BACKGROUND),
        ambient_light: Vec3::splat(if no_lights { DEFAULT_AMBIENT } else { 0.0 }),
        shadows: Default::default(),
        source: path.to_path_buf(),
        warnings: imported.warnings,
        frame: clip.as_ref().map(|a| a.frames.0),
        animation: clip,
    })
}

/// An OBJ or PLY file rendered on its own: the glTF defaults without a
/// camera or lights (a framing camera, the key light, ambient 0.1, the grey
/// background), exposure 1 and clamped as for RON scenes.
pub fn mesh_scene(path: &Path) -> Result<Scene> {
    let file = read_mesh_file(path)?;
    let warnings = file.warnings.clone();
    let mut world = World::new();
    meshfile::spawn_mesh_file(
        &mut world,
        file,
        ("model".into(), Transform::default()),
        None,
        |w| w.spawn((Name("default".into()), Material::default())),
    );
    let light = Light::Directional {
        direction: DVec3::NEG_Y,
        irradiance: Vec3::splat(DEFAULT_LIGHT_IRRADIANCE),
    };
    world.spawn((light, KeyLight));
    world.spawn((framing_placeholder(), FramingCamera));
    Ok(Scene {
        world,
        settings: RenderSettings::default(),
        background: Vec3::splat(BACKGROUND),
        ambient_light: Vec3::splat(DEFAULT_AMBIENT),
        shadows: Default::default(),
        source: path.to_path_buf(),
        warnings,
        animation: None,
        frame: None,
    })
}

/// The file's first camera, checked in the file's rest pose: the camera
/// as it stands there, mounted on its node.
fn node_camera(c: &GltfCamera, path: &Path) -> Result<(Camera, NodeCamera, Parent)> {
    let mount = NodeCamera {
        vfov_deg: c.yfov.to_degrees(),
    };
    let camera = mount.camera(&c.rest);
    let usable = mount.vfov_deg > 0.0
        && mount.vfov_deg < 180.0
        && camera.position.is_finite()
        && camera.look_at.is_finite()
        && camera.up.is_finite();
    if !usable {
        return Err(Error::Gltf {
            file: path.to_path_buf(),
            message: "its first camera has an unusable pose or field of view".into(),
        });
    }
    Ok((camera, mount, Parent(c.node)))
}

/// Where a framing camera stands until the place system aims it.
fn framing_placeholder() -> Camera {
    Camera {
        position: DVec3::Z,
        look_at: DVec3::ZERO,
        up: DVec3::Y,
        vfov_deg: FRAMING_VFOV,
    }
}
