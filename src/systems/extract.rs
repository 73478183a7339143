//! Extraction: World -> `RenderScene`, flat arrays in f32 render space
//! centred on the camera (a floating origin: world transforms stay f64).

use std::collections::HashMap;
use std::sync::Arc;

use glam::{Affine3A, DAffine3, DVec3, Mat3A, Vec2, Vec3, Vec3A};
use hecs::{Entity, World};

use super::accel::{AccelFrame, BlasHandle};
use super::plan::FramePlan;
use crate::geom::offset::{NormalTransform, RayTransform};
use crate::light::Light;
use crate::material::Material;
use crate::render::scene::{
    AreaLights, Blas, CameraRays, Emitter, EmitterShape, Instance, InstanceShape,
    LANE_WALKS_TOGETHER_BYTES, RenderScene, plain_shading,
};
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
        let to_world = RayTransform::new(to_f32_affine(&m));
        let to_local = RayTransform::new(to_f32_affine(&m.inverse()));
        let normal_to_world =
            NormalTransform::new(Mat3A::from(m.matrix3.inverse().transpose().as_mat3()));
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

    let s = &scene.settings;
    let mut area_lights = AreaLights {
        samples: s.light_samples,
        cutoff: s.min_weight,
        ..Default::default()
    };
    if plan.area_wave {
        for inst in &instances {
            let slots = &material_slots[inst.materials as usize..][..inst.material_count as usize];
            if slots.iter().any(|&m| materials[m as usize].emits()) {
                area_lights.push(emitters(inst, slots, &materials, &meshes));
            }
        }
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

    let blas_bytes: usize = meshes.iter().map(|m| m.walked_bytes()).sum();
    RenderScene {
        plain_shading: plain_shading(&materials, &area_lights),
        lane_walks_together: blas_bytes >= LANE_WALKS_TOGETHER_BYTES,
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
        area_lights,
        transmissive_shadows: scene.shadows == crate::light::Shadows::Transmissive,
    }
}

/// Rings and segments of the triangle mesh that stands in for a sphere
/// light under a non-uniform scale (an ellipsoid has no closed form).
const ELLIPSOID_RINGS: u32 = 24;

/// The emitters of one instance, in render space: a sphere (or, scaled
/// unevenly, an ellipsoid's triangles), a quad's two triangles, or a mesh's
/// emitting triangles. Triangles are wound to face their emitting side; a
/// textured emitter's radiance is its texture's mean over four points of
/// the triangle.
fn emitters(
    inst: &Instance,
    slots: &[u32],
    materials: &[Material],
    meshes: &[Arc<Blas>],
) -> Vec<Emitter> {
    let mut out = Vec::new();
    let m = &materials[slots[0] as usize];
    let mut push = |local: [Vec3A; 3], front: Vec3A, radiance: Vec3| {
        if radiance.max_element() <= 0.0 {
            return;
        }
        let [a, b, c] = local.map(|p| inst.to_world.affine.transform_point3a(p));
        let n = inst.normal_to_world.matrix * front;
        let v = if (b - a).cross(c - a).dot(n) >= 0.0 {
            [a, b, c]
        } else {
            [a, c, b]
        };
        if v.iter().all(|p| p.is_finite()) && (v[1] - v[0]).cross(v[2] - v[0]) != Vec3A::ZERO {
            out.push(Emitter {
                shape: EmitterShape::Triangle(v),
                radiance,
            });
        }
    };
    let flat = |m: &Material| match &m.emission_texture {
        Some(t) => m.emission * t.sample(&[Vec2::ZERO; 2]),
        None => m.emission,
    };
    match inst.shape {
        InstanceShape::Sphere { radius } => {
            let l = inst.to_world.affine.matrix3;
            let (x, y, z) = (l.x_axis, l.y_axis, l.z_axis);
            let len = x.length();
            let similar = (y.length() - len).abs() <= 1e-6 * len
                && (z.length() - len).abs() <= 1e-6 * len
                && x.dot(y).abs() <= 1e-6 * len * len
                && y.dot(z).abs() <= 1e-6 * len * len
                && z.dot(x).abs() <= 1e-6 * len * len;
            if similar {
                return vec![Emitter {
                    shape: EmitterShape::Sphere {
                        center: inst.to_world.affine.translation,
                        radius: radius * len,
                    },
                    radiance: flat(m),
                }];
            }
            let (rings, segments) = (ELLIPSOID_RINGS, 2 * ELLIPSOID_RINGS);
            let point = |i: u32, j: u32| {
                let theta = std::f32::consts::PI * i as f32 / rings as f32;
                let phi = std::f32::consts::TAU * j as f32 / segments as f32;
                Vec3A::new(
                    theta.sin() * phi.cos(),
                    theta.cos(),
                    theta.sin() * phi.sin(),
                ) * radius
            };
            for i in 0..rings {
                for j in 0..segments {
                    let (a, b, c, d) = (
                        point(i, j),
                        point(i + 1, j),
                        point(i + 1, j + 1),
                        point(i, j + 1),
                    );
                    for t in [[a, b, c], [a, c, d]] {
                        let centre = (t[0] + t[1] + t[2]) / 3.0;
                        push(t, centre, flat(m));
                    }
                }
            }
        }
        InstanceShape::Quad { half_x, half_z } => {
            let (x, z) = (half_x, half_z);
            let [a, b, c, d] =
                [(-x, -z), (x, -z), (x, z), (-x, z)].map(|(x, z)| Vec3A::new(x, 0.0, z));
            for t in [[a, b, c], [a, c, d]] {
                push(t, Vec3A::Y, flat(m));
            }
        }
        InstanceShape::Plane => {}
        InstanceShape::Mesh(index) => {
            let blas = &meshes[index as usize];
            for (prim, &t) in blas.triangles.iter().enumerate() {
                let slot = blas.slots.as_ref().map_or(0, |s| s[prim] as usize);
                let m = &materials[slots[slot.min(slots.len() - 1)] as usize];
                if !m.emits() {
                    continue;
                }
                let radiance = match &m.emission_texture {
                    None => m.emission,
                    Some(tex) => {
                        let mut sum = Vec3::ZERO;
                        for b in MEAN_POINTS {
                            let uv = [0, 1].map(|set| {
                                blas.uvs[set].as_ref().map_or(Vec2::ZERO, |uvs| {
                                    let [u0, u1, u2] = uvs[prim];
                                    u0 * b[0] + u1 * b[1] + u2 * b[2]
                                })
                            });
                            sum += tex.sample(&uv);
                        }
                        m.emission * sum / MEAN_POINTS.len() as f32
                    }
                };
                push(t, (t[1] - t[0]).cross(t[2] - t[0]), radiance);
            }
        }
    }
    out
}

/// Barycentric points whose texture mean stands for a triangle's: the
/// centroid and three points toward the corners.
const MEAN_POINTS: [[f32; 3]; 4] = [
    [1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0],
    [2.0 / 3.0, 1.0 / 6.0, 1.0 / 6.0],
    [1.0 / 6.0, 2.0 / 3.0, 1.0 / 6.0],
    [1.0 / 6.0, 1.0 / 6.0, 2.0 / 3.0],
];
