//! The place system: lights and cameras mounted on glTF nodes go where
//! their nodes are, every frame, after transform propagation; and, once, a
//! framing camera is aimed at the scene and a key light is aimed from the
//! camera (a glTF file rendered on its own with no camera or no light).

use glam::DVec3;
use hecs::{Entity, World};

use crate::light::Light;
use crate::scene::components::{
    BaseLight, Camera, FramingCamera, GlobalTransform, KeyLight, MeshGeometry, NodeCamera, Parent,
    Shape,
};
use crate::scene::standalone::FRAMING_VFOV;

/// Puts every light with a [`Parent`] at its node (its [`BaseLight`] moved
/// by the node's world transform) and every [`NodeCamera`] on its node.
pub fn place_on_nodes(world: &mut World) {
    let global = |world: &World, e: Entity| world.get::<&GlobalTransform>(e).map(|g| g.0).ok();
    let mut lights = world.query::<(&mut Light, &BaseLight, &Parent)>();
    for (light, base, parent) in lights.iter() {
        if let Some(g) = global(world, parent.0) {
            *light = base.0.transformed(&g);
        }
    }
    drop(lights);
    let mut cameras = world.query::<(&mut Camera, &NodeCamera, &Parent)>();
    for (camera, mount, parent) in cameras.iter() {
        if let Some(g) = global(world, parent.0) {
            let placed = mount.camera(&g);
            // A node scaled to nothing has no view direction: keep the
            // last good pose rather than render NaN.
            if placed.position.is_finite() && placed.look_at.is_finite() && placed.up.is_finite() {
                *camera = placed;
            }
        }
    }
}

/// Whether some camera or light still waits to be aimed by [`aim_once`].
pub fn needs_aiming(world: &World) -> bool {
    world.query::<&FramingCamera>().iter().next().is_some()
        || world.query::<&KeyLight>().iter().next().is_some()
}

/// Aims what [`needs_aiming`], from the world as it is posed now, and
/// removes the marks: a framing camera on a three-quarter view of the
/// scene's meshes from above the front-left (glTF's front is +z), far
/// enough that their bounding sphere fills the view; then a key light from
/// above, over the viewer's right shoulder.
pub fn aim_once(world: &mut World) {
    let framing: Vec<Entity> = world
        .query::<(Entity, &FramingCamera)>()
        .iter()
        .map(|(e, _)| e)
        .collect();
    if !framing.is_empty()
        && let Some(camera) = framing_camera(world)
    {
        for &e in &framing {
            if let Ok(mut c) = world.get::<&mut Camera>(e) {
                *c = camera;
            }
        }
    }
    for e in framing {
        let _ = world.remove_one::<FramingCamera>(e);
    }

    let keys: Vec<Entity> = world
        .query::<(Entity, &KeyLight)>()
        .iter()
        .map(|(e, _)| e)
        .collect();
    let camera = world.query::<&Camera>().iter().next().copied();
    for e in keys {
        if let (Some(camera), Ok(mut light)) = (camera, world.get::<&mut Light>(e))
            && let Light::Directional { direction, .. } = &mut *light
        {
            *direction = key_light_direction(&camera);
        }
        let _ = world.remove_one::<KeyLight>(e);
    }
}

/// From the scene's centre towards the framing camera: 45 degrees to the
/// left of glTF's front (+z) and about 27 degrees above it, a three-quarter
/// view.
pub const FRAMING_DIRECTION: DVec3 = DVec3::new(-1.0, 0.7, 1.0);

/// The direction a key light travels: from behind the viewer, over the
/// right shoulder (from the camera's right and above), into the view.
pub fn key_light_direction(camera: &Camera) -> DVec3 {
    let view = (camera.look_at - camera.position).normalize();
    let right = view.cross(camera.up).normalize();
    (view - right * 0.5 - camera.up * 1.5).normalize()
}

/// The framing camera for the meshes as posed now; `None` without any.
fn framing_camera(world: &World) -> Option<Camera> {
    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = DVec3::splat(f64::NEG_INFINITY);
    for (shape, g) in world.query::<(&Shape, &GlobalTransform)>().iter() {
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
        return None;
    }
    let centre = (lo + hi) * 0.5;
    let radius = ((hi - lo).length() * 0.5).max(1e-9);
    let distance = radius / (FRAMING_VFOV.to_radians() * 0.5).sin() * 1.05;
    let dir = FRAMING_DIRECTION.normalize();
    Some(Camera {
        position: centre + dir * distance,
        look_at: centre,
        up: DVec3::Y,
        vfov_deg: FRAMING_VFOV,
    })
}
