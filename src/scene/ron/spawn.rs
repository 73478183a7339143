//! Spawning a checked RON scene into a hecs world: the camera, lights,
//! materials and objects as entities, glTF objects through the glTF
//! importer. Every item is converted (and so checked) before the scene is
//! returned, so a bad file never yields a half-built world.

use std::collections::HashMap;
use std::path::Path;

use glam::Vec3;
use hecs::{Entity, World};

use super::format::*;
use super::locate::Locus;
use super::validate::Validator;
use crate::error::{Error, Result};
use crate::light::Light;
use crate::material::Material;
use crate::scene::Scene;
use crate::scene::animation::{Animation, Track};
use crate::scene::components::{BaseLight, GlobalTransform, MaterialRef, Name};
use crate::scene::limits::MAX_FRAMES;
use crate::scene::{gltf, meshfile};

/// What the objects section spawned besides plain objects.
#[derive(Default)]
struct Objects {
    /// Named plain objects, for animation tracks.
    by_name: HashMap<String, Entity>,
    /// Lights found on glTF nodes: node and light in the node's frame.
    gltf_lights: Vec<(Entity, Light)>,
    gltf_tracks: Vec<Track>,
    /// Longest glTF animation played, seconds.
    gltf_duration: f64,
    warnings: Vec<String>,
}

impl Validator<'_> {
    pub fn build(&self, file: SceneFile) -> Result<Scene> {
        let settings = self.settings(&file.render)?;
        let camera = self.camera(&file.camera)?;
        let top = Locus::Section("Scene");
        let background = match file.background {
            Some(c) => self.colour(top, "background", c)?,
            None => Vec3::ZERO,
        };
        let ambient_light = match file.ambient_light {
            Some(c) => self.colour(top, "ambient_light", c)?,
            None => Vec3::ZERO,
        };
        let mut materials = Vec::with_capacity(file.materials.len());
        for (name, desc) in &file.materials {
            materials.push((name.as_str(), self.material(name, desc)?));
        }
        let lights = file
            .lights
            .iter()
            .enumerate()
            .map(|(i, l)| self.light(i, l))
            .collect::<Result<Vec<_>>>()?;

        let mut world = World::new();
        let camera_entity = world.spawn((camera,));
        let light_entities: Vec<Entity> = lights
            .into_iter()
            .map(|l| world.spawn((l, BaseLight(l))))
            .collect();
        let material_entities: HashMap<&str, Entity> = materials
            .into_iter()
            .map(|(name, m)| (name, world.spawn((Name(name.to_string()), m))))
            .collect();
        let objects = self.objects(&file.objects, &material_entities, &mut world)?;
        gltf::spawn_lights(&mut world, &objects.gltf_lights);
        let mut warnings = objects.warnings;
        if ambient_light == Vec3::ZERO && !lit_at_all(&world) {
            warnings.push(format!(
                "{}: no light with power, no emissive material and no ambient light: the image will show only the background",
                self.file.display()
            ));
        }

        let mut animation = match &file.animation {
            Some(a) => Some(self.animation(a, camera_entity, &light_entities, &objects.by_name)?),
            None => None,
        };
        if !objects.gltf_tracks.is_empty() {
            // glTF tracks join the scene's animation, or make one at the
            // glTF default of 24 fps over their length.
            if animation.is_none() {
                let clip = Animation::gltf_clip(Vec::new(), objects.gltf_duration).ok_or_else(|| {
                    self.err(
                        Locus::Section("objects"),
                        "animation",
                        format!(
                            "a glTF animation of {} s is past the limit of {MAX_FRAMES} frames at 24 fps",
                            objects.gltf_duration
                        ),
                    )
                })?;
                animation = Some(clip);
            }
            if let Some(a) = &mut animation {
                a.tracks.extend(objects.gltf_tracks);
            }
        }
        Ok(Scene {
            world,
            settings,
            background,
            ambient_light,
            shadows: file.shadows.unwrap_or_default(),
            source: self.file.to_path_buf(),
            warnings,
            animation,
            frame: None,
        })
    }

    fn objects(
        &self,
        objects: &[ObjectDesc],
        materials: &HashMap<&str, Entity>,
        world: &mut World,
    ) -> Result<Objects> {
        let mut out = Objects::default();
        let mut default_material = None;
        let mut named: HashMap<&str, usize> = HashMap::new();
        for (index, obj) in objects.iter().enumerate() {
            let locus = Locus::Object {
                index,
                name: obj.name.as_deref(),
            };
            if let Some(name) = obj.name.as_deref()
                && let Some(&first) = named.get(name)
            {
                let at = self.locator.line(
                    Locus::Object {
                        index: first,
                        name: Some(name),
                    },
                    "name",
                );
                return Err(self.err(
                    locus,
                    "name",
                    format!(
                        "\"{name}\" already names object {first}{}: animation tracks find objects by name, so names must be unique",
                        at.map_or(String::new(), |l| format!(" (line {l})"))
                    ),
                ));
            }
            if let Some(name) = obj.name.as_deref() {
                named.insert(name, index);
            }
            let material = match &obj.material {
                Some(m) => *materials
                    .get(m.as_str())
                    .ok_or_else(|| self.unknown_material(locus, m, materials))?,
                None => *default_material.get_or_insert_with(|| {
                    world.spawn((Name("default".into()), Material::default()))
                }),
            };
            let transform = self.transform(locus, &obj.transform)?;
            let name = obj
                .name
                .clone()
                .unwrap_or_else(|| format!("object {index}"));
            let global = GlobalTransform(transform.to_affine());
            if let ShapeDesc::Gltf {
                path,
                scene,
                animation,
            } = &obj.shape
            {
                let root = world.spawn((Name(name), transform, global));
                let object = GltfObject {
                    locus,
                    path,
                    scene: *scene,
                    animation: animation.as_deref(),
                    root,
                    material_override: obj.material.as_ref().map(|_| material),
                };
                self.gltf_object(&object, world, &mut out)?;
                continue;
            }
            if let ShapeDesc::Obj(path) | ShapeDesc::Ply(path) = &obj.shape {
                let base = self.file.parent().unwrap_or(Path::new("."));
                let full = base.join(path);
                if !full.is_file() {
                    return Err(self.err(
                        locus,
                        "shape",
                        format!("cannot read mesh file {}: no such file", full.display()),
                    ));
                }
                let file = meshfile::read_mesh_file(&full)?;
                out.warnings.extend(file.warnings.iter().cloned());
                let chosen = obj.material.as_ref().map(|_| material);
                let placed = (name.clone(), transform);
                let entity = meshfile::spawn_mesh_file(world, file, placed, chosen, |_| material);
                out.by_name.insert(name, entity);
                continue;
            }
            let shape = self.shape(locus, &obj.shape, world)?;
            let entity = world.spawn((
                Name(name.clone()),
                transform,
                global,
                shape,
                MaterialRef(material),
            ));
            out.by_name.insert(name, entity);
        }
        Ok(out)
    }

    fn unknown_material(&self, locus: Locus, m: &str, known: &HashMap<&str, Entity>) -> Error {
        let mut names: Vec<&str> = known.keys().copied().collect();
        names.sort_unstable();
        let defined = if names.is_empty() {
            "none".to_string()
        } else {
            names.join(", ")
        };
        self.err(
            locus,
            "material",
            format!("unknown material \"{m}\" (defined: {defined})"),
        )
    }
}

/// Whether anything can light the world: a light with power or an emissive
/// material.
fn lit_at_all(world: &World) -> bool {
    world
        .query::<&Light>()
        .iter()
        .any(|l| l.power().max_element() > 0.0)
        || world.query::<&Material>().iter().any(|m| m.emits())
}

/// A glTF object of a RON scene: where its file is and how to spawn it.
struct GltfObject<'a> {
    locus: Locus<'a>,
    path: &'a str,
    scene: Option<usize>,
    animation: Option<&'a str>,
    root: Entity,
    material_override: Option<Entity>,
}

impl Validator<'_> {
    fn gltf_object(&self, o: &GltfObject, world: &mut World, out: &mut Objects) -> Result<()> {
        let base = self.file.parent().unwrap_or(Path::new("."));
        let file = gltf::read_gltf(&base.join(o.path)).map_err(|e| match e {
            Error::Io { path: p, source } => self.err(
                o.locus,
                "shape",
                format!("cannot read glTF file {}: {source}", p.display()),
            ),
            other => other,
        })?;
        let mut imported = gltf::spawn_gltf(world, &file, o.scene, o.root, o.material_override)?;
        if let Some(name) = o.animation {
            let (tracks, duration) = gltf::gltf_animation(&file, &mut imported, Some(name))?
                .ok_or_else(|| self.err(o.locus, "animation", "the glTF file has no animation"))?;
            out.gltf_tracks.extend(tracks);
            out.gltf_duration = out.gltf_duration.max(duration);
        }
        out.warnings.extend(imported.warnings);
        out.gltf_lights.extend(imported.lights);
        Ok(())
    }
}
