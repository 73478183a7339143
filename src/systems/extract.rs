//! Extraction: World -> `RenderScene`, flat arrays in f32 render space
//! centred on the camera (a floating origin: world transforms stay f64).

use std::collections::HashMap;
use std::sync::Arc;

use glam::{Affine3A, DAffine3, DVec3, Mat3A};
use hecs::{Entity, World};

use super::accel::{AccelFrame, BlasHandle};
use super::plan::FramePlan;
use crate::light::Light;
use crate::material::Material;
use crate::render::scene::{CameraRays, Instance, InstanceShape, RenderScene};
use crate::scene::Scene;
use crate::scene::components::{Camera, GlobalTransform, MaterialRef, MaterialSlots, Shape};

/// The camera entity's component (the loader spawns exactly one).
pub fn camera(world: &World) -> Camera {
    *world
        .query::<&Camera>()
        .iter()
        .next()
        .expect("a scene has a camera")
}

/// World position that render space is centred on: the camera.
pub fn frame_origin(world: &World) -> DVec3 {
    camera(world).position
}

fn to_f32_affine(m: &DAffine3) -> Affine3A {
    Affine3A::from_mat3_translation(m.matrix3.as_mat3(), m.translation.as_vec3())
}

fn camera_rays(c: &Camera, width: u32, height: u32) -> CameraRays {
    let f = (c.look_at - c.position).normalize();
    let r = f.cross(c.up).normalize();
    let u = r.cross(f);
    let tan = (c.vfov_deg.to_radians() * 0.5).tan();
    let aspect = width as f64 / height as f64;
    CameraRays {
        forward: f.as_vec3().into(),
        right: (r * tan * aspect).as_vec3().into(),
        up: (u * tan).as_vec3().into(),
    }
}

pub fn extract(scene: &Scene, accel: AccelFrame, plan: &FramePlan, origin: DVec3) -> RenderScene {
    let world = &scene.world;
    let to_render = DAffine3::from_translation(-origin);

    let mut material_index: HashMap<Entity, u32> = HashMap::new();
    let mut materials = Vec::with_capacity(plan.used_materials.len());
    for &m in &plan.used_materials {
        material_index.insert(m, materials.len() as u32);
        materials.push(Material::clone(
            &world.get::<&Material>(m).expect("material entity"),
        ));
    }

    let mut mesh_index: HashMap<Entity, u32> = HashMap::new();
    let mut meshes = Vec::new();
    let mut instances = Vec::with_capacity(accel.bounded.len() + accel.unbounded.len());
    let mut material_slots = Vec::new();
    for &entity in accel.bounded.iter().chain(&accel.unbounded) {
        let shape = *world.get::<&Shape>(entity).expect("instance has a shape");
        let global = world.get::<&GlobalTransform>(entity).expect("propagated").0;
        let first = material_slots.len() as u32;
        match world.get::<&MaterialSlots>(entity) {
            Ok(slots) => material_slots.extend(slots.0.iter().map(|m| material_index[m])),
            Err(_) => {
                let m = world
                    .get::<&MaterialRef>(entity)
                    .expect("instance material")
                    .0;
                material_slots.push(material_index[&m]);
            }
        }
        let material_count = material_slots.len() as u32 - first;
        let shape = match shape {
            Shape::Sphere { radius } => InstanceShape::Sphere { radius },
            Shape::Quad { half_x, half_z } => InstanceShape::Quad { half_x, half_z },
            Shape::Plane => InstanceShape::Plane,
            Shape::Mesh(mesh) => {
                let next = meshes.len() as u32;
                let index = *mesh_index.entry(mesh).or_insert_with(|| {
                    let blas = world
                        .get::<&BlasHandle>(mesh)
                        .expect("BLAS built by sync_accel");
                    meshes.push(Arc::clone(&blas.0));
                    next
                });
                InstanceShape::Mesh(index)
            }
        };
        let m = to_render * global;
        let to_world = to_f32_affine(&m);
        let to_local = to_f32_affine(&m.inverse());
        let normal_to_world = Mat3A::from(m.matrix3.inverse().transpose().as_mat3());
        instances.push(Instance {
            shape,
            to_world,
            to_local,
            normal_to_world,
            materials: first,
            material_count,
            filtered: material_slots[first as usize..].iter().any(|&m| {
                materials[m as usize].culls_back_faces() || materials[m as usize].masks()
            }),
        });
    }

    let lights = plan
        .lights
        .iter()
        .map(|&e| {
            world
                .get::<&Light>(e)
                .expect("light entity")
                .transformed(&to_render)
                .to_render()
        })
        .collect();

    let s = &scene.settings;
    RenderScene {
        origin,
        camera: camera_rays(&camera(world), s.width, s.height),
        bounded_count: accel.bounded.len() as u32,
        instances,
        tlas: accel.tlas,
        meshes,
        materials,
        material_slots,
        lights,
        background: scene.background,
        ambient_light: scene.ambient_light,
        shadows: plan.shadow_wave,
    }
}
