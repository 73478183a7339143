//! A glTF file rendered on its own: its first camera, else one framing the
//! scene; its lights, else a default key light; a neutral background.

use std::path::Path;

use glam::{DAffine3, DVec3, Vec3};
use hecs::World;

use super::Scene;
use super::animation::Animation;
use super::components::{
    BaseLight, Camera, GlobalTransform, Light, MeshGeometry, Name, Shape, Transform,
};
use super::gltf::{gltf_animation, read_gltf, spawn_gltf};
use super::load::place_lights;
use crate::error::{Error, Result};
use crate::settings::RenderSettings;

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

pub fn gltf_scene(path: &Path) -> Result<Scene> {
    gltf_scene_animated(path, None)
}

/// Frames per second of a glTF file's animation rendered on its own.
pub const GLTF_FPS: f64 = 24.0;

/// [`gltf_scene`] with the file's animation `animation` (by name), or its
/// first, attached: 24 frames per second over the animation's length.
pub fn gltf_scene_animated(path: &Path, animation: Option<&str>) -> Result<Scene> {
    let file = read_gltf(path)?;
    let mut world = World::new();
    let root = world.spawn((
        Name("glTF root".into()),
        Transform::default(),
        GlobalTransform(DAffine3::IDENTITY),
    ));
    let mut imported = spawn_gltf(&mut world, &file, None, root, None)?;
    let clip =
        gltf_animation(&file, &mut imported, animation)?.map(|(tracks, duration)| Animation {
            fps: GLTF_FPS,
            frames: (0, (duration * GLTF_FPS).ceil() as u32 + 1),
            tracks,
        });
    // Pose the first frame before framing the camera and placing lights.
    if let Some(a) = &clip {
        crate::systems::animate::animate(&mut world, a, a.time_of(a.frames.0));
    }
    crate::systems::transforms::propagate_transforms(&mut world);
    place_lights(&mut world, &imported.lights);
    let global = |world: &World, e| {
        world
            .get::<&GlobalTransform>(e)
            .map_or(DAffine3::IDENTITY, |g| g.0)
    };

    let mut settings = RenderSettings::default();
    let camera = match imported.cameras.first() {
        Some(&(node, yfov, aspect)) => {
            let g = global(&world, node);
            let position = g.transform_point3(DVec3::ZERO);
            let forward = g.transform_vector3(DVec3::NEG_Z).normalize();
            let up = g.transform_vector3(DVec3::Y).normalize();
            if let Some(a) = aspect.filter(|a| a.is_finite() && *a > 0.0) {
                settings.width = ((settings.height as f64 * a).round() as u32).clamp(1, 65536);
            }
            let vfov_deg = yfov.to_degrees();
            let usable =
                vfov_deg > 0.0 && vfov_deg < 180.0 && position.is_finite() && forward.is_finite();
            if !usable {
                return Err(Error::Gltf {
                    file: path.to_path_buf(),
                    message: "its first camera has an unusable pose or field of view".into(),
                });
            }
            Camera {
                position,
                look_at: position + forward,
                up,
                vfov_deg,
            }
        }
        None => framing_camera(&world, &imported.instances, path)?,
    };
    let no_lights = imported.lights.is_empty();
    if no_lights {
        // From above, behind the viewer's right shoulder.
        let view = (camera.look_at - camera.position).normalize();
        let right = view.cross(camera.up).normalize();
        let direction = (view + right * 0.5 - camera.up * 1.5).normalize();
        let light = Light::Directional {
            direction,
            irradiance: Vec3::splat(DEFAULT_LIGHT_IRRADIANCE),
        };
        world.spawn((light, BaseLight(light)));
    }
    world.spawn((camera,));
    Ok(Scene {
        world,
        settings,
        background: Vec3::splat(BACKGROUND),
        ambient_light: Vec3::splat(if no_lights { DEFAULT_AMBIENT } else { 0.0 }),
        source: path.to_path_buf(),
        warnings: imported.warnings,
        animation: clip,
    })
}

/// A camera in front of the scene (+z, glTF's front), a little above and to
/// the right, far enough that the bounding sphere fills the view.
fn framing_camera(world: &World, instances: &[hecs::Entity], path: &Path) -> Result<Camera> {
    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = DVec3::splat(f64::NEG_INFINITY);
    for &e in instances {
        let (Ok(shape), Ok(g)) = (world.get::<&Shape>(e), world.get::<&GlobalTransform>(e)) else {
            continue;
        };
        let Shape::Mesh(mesh) = *shape else { continue };
        let Ok(geometry) = world.get::<&MeshGeometry>(mesh) else {
            continue;
        };
        for p in &geometry.positions {
            let w = g.0.transform_point3(p.as_dvec3());
            lo = lo.min(w);
            hi = hi.max(w);
        }
    }
    if !(lo.x <= hi.x) {
        return Err(Error::Gltf {
            file: path.to_path_buf(),
            message: "its scene has no triangles to render".into(),
        });
    }
    let centre = (lo + hi) * 0.5;
    let radius = ((hi - lo).length() * 0.5).max(1e-9);
    let distance = radius / (FRAMING_VFOV.to_radians() * 0.5).sin() * 1.05;
    let dir = DVec3::new(0.35, 0.45, 1.0).normalize();
    Ok(Camera {
        position: centre + dir * distance,
        look_at: centre,
        up: DVec3::Y,
        vfov_deg: FRAMING_VFOV,
    })
}
