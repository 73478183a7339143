//! glTF nodes: the hierarchy as entities under a root, EXT_mesh_gpu_instancing
//! instances as child entities, cameras and lights found on nodes.

use glam::{DAffine3, DQuat, DVec3, Vec3};
use hecs::{Entity, World};

use super::{GltfCamera, Importer, accessors, err};
use crate::error::Result;
use crate::light::Light;
use crate::scene::components::{
    GlobalTransform, MaterialRef, MaterialSlots, Name, Parent, Shape, Transform,
};
use crate::scene::limits::{MAX_MAGNITUDE, in_range};

/// Luminous efficacy used to turn glTF's photometric light units into
/// radiometric ones.
pub const LUMENS_PER_WATT: f32 = 683.0;

/// Refuses a transform that is non-finite, has a zero-length rotation, or
/// has a translation or scale beyond the limit.
fn check_transform(path: &std::path::Path, what: &str, t: &Transform) -> Result<()> {
    if !(t.translation.is_finite() && t.rotation.is_finite() && t.scale.is_finite()) {
        return Err(err(path, format!("{what} has a non-finite transform")));
    }
    let big = t
        .translation
        .to_array()
        .iter()
        .chain(&t.scale.to_array())
        .any(|&c| !in_range(c));
    if big {
        return Err(err(
            path,
            format!("{what} has a translation or scale beyond the limit of {MAX_MAGNITUDE:e}"),
        ));
    }
    Ok(())
}

impl Importer<'_> {
    pub(super) fn node(
        &mut self,
        world: &mut World,
        node: &gltf::Node,
        (parent, parent_rest): (Entity, DAffine3),
        depth: usize,
    ) -> Result<()> {
        self.spawned += 1;
        if self.spawned > super::MAX_NODE_INSTANCES {
            return Err(err(
                &self.file.path,
                format!(
                    "its node graph expands to more than {} nodes (children shared by several parents count once per path)",
                    super::MAX_NODE_INSTANCES
                ),
            ));
        }
        if depth > 256 {
            return Err(err(
                &self.file.path,
                "node hierarchy deeper than 256 (a cycle?)",
            ));
        }
        let (t, r, s) = node.transform().decomposed();
        let transform = Transform {
            translation: DVec3::new(t[0] as f64, t[1] as f64, t[2] as f64),
            rotation: DQuat::from_xyzw(r[0] as f64, r[1] as f64, r[2] as f64, r[3] as f64)
                .normalize(),
            scale: DVec3::new(s[0] as f64, s[1] as f64, s[2] as f64),
        };
        check_transform(
            &self.file.path,
            &format!("node {}", node.index()),
            &transform,
        )?;
        let name = node
            .name()
            .map_or_else(|| format!("node {}", node.index()), str::to_string);
        let entity = world.spawn((
            Name(name),
            transform,
            GlobalTransform(DAffine3::IDENTITY),
            Parent(parent),
        ));
        self.out.nodes.insert(node.index(), entity);
        let rest = parent_rest * transform.to_affine();
        if node.skin().is_some() {
            self.out.warnings.push(format!(
                "{}: node {} is skinned; skins are not applied (the mesh renders in its bind pose)",
                self.file.path.display(),
                node.index()
            ));
        }

        if let Some(mesh) = node.mesh() {
            let instancing = node
                .extension_value("EXT_mesh_gpu_instancing")
                .and_then(|v| v.get("attributes"));
            match instancing {
                Some(attrs) => {
                    for tr in self.gpu_instances(attrs)? {
                        let child = world.spawn((
                            Name(format!("node {} instance", node.index())),
                            tr,
                            GlobalTransform(DAffine3::IDENTITY),
                            Parent(entity),
                        ));
                        self.attach_mesh(world, child, &mesh)?;
                    }
                }
                None => self.attach_mesh(world, entity, &mesh)?,
            }
        }
        if let Some(camera) = node.camera()
            && let gltf::camera::Projection::Perspective(p) = camera.projection()
        {
            self.out.cameras.push(GltfCamera {
                node: entity,
                yfov: p.yfov() as f64,
                aspect_ratio: p.aspect_ratio().map(|a| a as f64),
                rest,
            });
        }
        if let Some(light) = node.light() {
            // Candela (point, spot) and lux (directional) to radiant
            // intensity and irradiance: divided by the 683 lm/W of the
            // luminous efficacy's peak, as Blender's glTF importer does.
            let c = Vec3::from(light.color()) * (light.intensity() / LUMENS_PER_WATT);
            let l = match light.kind() {
                gltf::khr_lights_punctual::Kind::Directional => Light::Directional {
                    direction: DVec3::NEG_Z,
                    irradiance: c,
                },
                gltf::khr_lights_punctual::Kind::Point => Light::Point {
                    position: DVec3::ZERO,
                    intensity: c,
                },
                gltf::khr_lights_punctual::Kind::Spot {
                    inner_cone_angle,
                    outer_cone_angle,
                } => Light::Spot {
                    position: DVec3::ZERO,
                    direction: DVec3::NEG_Z,
                    intensity: c,
                    cos_inner: inner_cone_angle.cos(),
                    cos_outer: outer_cone_angle.cos(),
                },
            };
            if c.is_finite() && c.min_element() >= 0.0 {
                self.out.lights.push((entity, l));
            } else {
                self.out.warnings.push(format!(
                    "light {} has a bad colour or intensity; skipped",
                    light.index()
                ));
            }
        }
        for child in node.children() {
            self.node(world, &child, (entity, rest), depth + 1)?;
        }
        Ok(())
    }

    fn gpu_instances(&self, attrs: &gltf::json::Value) -> Result<Vec<Transform>> {
        let read = |name: &str, n: usize| -> Result<Option<Vec<Vec<f32>>>> {
            let Some(index) = attrs.get(name).and_then(|v| v.as_u64()) else {
                return Ok(None);
            };
            let accessor = self
                .file
                .doc
                .accessors()
                .nth(index as usize)
                .ok_or_else(|| {
                    err(
                        &self.file.path,
                        format!("EXT_mesh_gpu_instancing {name}: no accessor {index}"),
                    )
                })?;
            let allowed = if n == 4 {
                &accessors::INSTANCE_ROTATION
            } else {
                &accessors::TRANSLATION
            };
            accessors::check(
                self.file,
                &accessor,
                &format!("EXT_mesh_gpu_instancing {name}"),
                allowed,
            )?;
            let get = |b: gltf::Buffer| self.file.buffers.get(b.index()).map(|d| d.as_slice());
            let values: Option<Vec<Vec<f32>>> = match n {
                3 => gltf::accessor::Iter::<[f32; 3]>::new(accessor, get)
                    .map(|it| it.map(|v| v.to_vec()).collect()),
                _ => gltf::accessor::Iter::<[f32; 4]>::new(accessor, get)
                    .map(|it| it.map(|v| v.to_vec()).collect()),
            };
            values.map(Some).ok_or_else(|| {
                err(
                    &self.file.path,
                    format!("EXT_mesh_gpu_instancing {name}: unreadable accessor"),
                )
            })
        };
        let t = read("TRANSLATION", 3)?;
        let r = read("ROTATION", 4)?;
        let s = read("SCALE", 3)?;
        let count = [&t, &r, &s]
            .iter()
            .filter_map(|v| v.as_ref().map(Vec::len))
            .max()
            .unwrap_or(0);
        let path = &self.file.path;
        (0..count)
            .map(|i| {
                let v3 = |v: &Option<Vec<Vec<f32>>>, d: f64| {
                    v.as_ref()
                        .and_then(|v| v.get(i))
                        .map_or(DVec3::splat(d), |x| {
                            DVec3::new(x[0] as f64, x[1] as f64, x[2] as f64)
                        })
                };
                let what = format!("EXT_mesh_gpu_instancing instance {i}");
                let q = r
                    .as_ref()
                    .and_then(|v| v.get(i))
                    .map_or(DQuat::IDENTITY, |x| {
                        DQuat::from_xyzw(x[0] as f64, x[1] as f64, x[2] as f64, x[3] as f64)
                    });
                if !(q.length() > 1e-6) {
                    return Err(err(
                        path,
                        format!("{what} has a zero or non-finite rotation"),
                    ));
                }
                let tr = Transform {
                    translation: v3(&t, 0.0),
                    rotation: q.normalize(),
                    scale: v3(&s, 1.0),
                };
                check_transform(path, &what, &tr)?;
                Ok(tr)
            })
            .collect()
    }

    fn attach_mesh(&mut self, world: &mut World, entity: Entity, mesh: &gltf::Mesh) -> Result<()> {
        let (mesh_entity, slots) = match self.meshes.get(&mesh.index()) {
            Some(m) => m.clone(),
            None => {
                let Some(m) = self.mesh(world, mesh)? else {
                    return Ok(());
                };
                self.meshes.insert(mesh.index(), m.clone());
                m
            }
        };
        world
            .insert(entity, (Shape::Mesh(mesh_entity),))
            .expect("node entity exists");
        match self.material_override {
            Some(m) => world.insert_one(entity, MaterialRef(m)),
            None => world.insert(entity, (MaterialRef(slots[0]), MaterialSlots(slots))),
        }
        .expect("node entity exists");
        self.out.instances.push(entity);
        Ok(())
    }
}
