//! Parsing, validation and spawning: RON text -> a checked [`Scene`].
//!
//! Validation happens before anything is spawned, so a bad file never yields
//! a half-built world. Semantic errors name the item (object, material,
//! light, camera, render) and the field, and the line where it stands.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use glam::{DQuat, DVec3, EulerRot, Vec3};
use hecs::{Entity, World};

use super::Scene;
use super::animation::{Animation, Interpolation, Keys, Property, Target, Track};
use super::components::{
    Albedo, BaseLight, Camera, GlobalTransform, Light, Material, MaterialRef, MeshGeometry, Name,
    Shape, Transform,
};
use super::format::*;
use crate::error::{Error, Result};
use crate::settings::RenderSettings;

/// Spawns world-space lights for lights found on glTF nodes, from the
/// nodes' global transforms.
pub(crate) fn place_lights(world: &mut World, lights: &[(Entity, Light)]) {
    if lights.is_empty() {
        return;
    }
    crate::systems::transforms::propagate_transforms(world);
    for &(node, light) in lights {
        let g = world
            .get::<&GlobalTransform>(node)
            .map(|g| g.0)
            .unwrap_or(glam::DAffine3::IDENTITY);
        let placed = light.transformed(&g);
        world.spawn((placed, BaseLight(placed)));
    }
}

/// Reads and loads a scene: a RON scene file, or a glTF file (`.gltf`,
/// `.glb`) rendered on its own.
pub fn load_scene(path: &Path) -> Result<Scene> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    if matches!(ext.as_deref(), Some("gltf" | "glb")) {
        return super::standalone::gltf_scene(path);
    }
    let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse_scene(&text, path)
}

/// Loads a scene from RON text; `path` is used in messages.
pub fn parse_scene(text: &str, path: &Path) -> Result<Scene> {
    let options =
        ron::Options::default().with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME);
    let file: SceneFile = options.from_str(text).map_err(|e| Error::Parse {
        file: path.to_path_buf(),
        line: e.span.start.line,
        column: e.span.start.col,
        message: e.code.to_string(),
    })?;
    let v = Validator {
        file: path.to_path_buf(),
        text,
    };
    v.build(file)
}

struct Validator<'a> {
    file: PathBuf,
    text: &'a str,
}

/// Where an item is in the file, to find its line for messages.
#[derive(Clone, Copy)]
enum Locus<'a> {
    Section(&'a str),
    Material(&'a str),
    Object { index: usize, name: Option<&'a str> },
    Light(usize),
    Track(usize),
}

impl<'a> Validator<'a> {
    fn item_name(locus: Locus) -> String {
        match locus {
            Locus::Section(s) => s.to_string(),
            Locus::Material(m) => format!("material \"{m}\""),
            Locus::Object { name: Some(n), .. } => format!("object \"{n}\""),
            Locus::Object { index, name: None } => format!("object {index} (unnamed)"),
            Locus::Light(i) => format!("light {i}"),
            Locus::Track(i) => format!("animation track {i}"),
        }
    }

    /// 1-based line of `field` inside the item, or of the item itself.
    fn locate(&self, locus: Locus, field: &str) -> Option<usize> {
        let start = match locus {
            Locus::Section(s) => self.text.find(&format!("{s}:"))?,
            Locus::Material(m) => self.text.find(&format!("\"{m}\""))?,
            Locus::Object { name: Some(n), .. } => {
                let at = self.text.find(&format!("name: \"{n}\""))?;
                self.enclosing_open(at)
            }
            Locus::Object { name: None, .. } => self.text.find("objects:")?,
            Locus::Track(i) => {
                let tracks = self.text.find("tracks:")?;
                let mut at = tracks;
                for _ in 0..=i {
                    at += 1 + self.text[at + 1..].find("target:")?;
                }
                self.enclosing_open(at)
            }
            Locus::Light(i) => {
                let lights = self.text.find("lights:")?;
                let mut at = lights;
                for _ in 0..=i {
                    let rest = &self.text[at + 1..];
                    let next = ["Directional", "Point", "Spot"]
                        .iter()
                        .filter_map(|k| rest.find(k))
                        .min()?;
                    at += 1 + next;
                }
                at
            }
        };
        // Search for the field only within the item's own parentheses.
        let end = self.item_end(start);
        let key = field.rsplit('.').next().unwrap_or(field);
        let field_at = self.text[start..end]
            .find(&format!("{key}:"))
            .map_or(start, |off| start + off);
        Some(self.text[..field_at].matches('\n').count() + 1)
    }

    /// The unmatched `(` before `at`: where the item holding `at` opens.
    fn enclosing_open(&self, at: usize) -> usize {
        let mut depth = 0usize;
        for (i, b) in self.text.as_bytes()[..at].iter().enumerate().rev() {
            match b {
                b')' => depth += 1,
                b'(' if depth == 0 => return i,
                b'(' => depth -= 1,
                _ => {}
            }
        }
        at
    }

    /// End of the parenthesised item that opens at or after `start`.
    fn item_end(&self, start: usize) -> usize {
        let bytes = self.text.as_bytes();
        let mut depth = 0usize;
        let mut in_string = false;
        for (i, &b) in bytes.iter().enumerate().skip(start) {
            match b {
                b'"' => in_string = !in_string,
                b'(' | b'[' | b'{' if !in_string => depth += 1,
                b')' | b']' | b'}' if !in_string => {
                    if depth <= 1 {
                        return i;
                    }
                    depth -= 1;
                }
                _ => {}
            }
        }
        bytes.len()
    }

    fn err(&self, locus: Locus, field: &str, message: impl Into<String>) -> Error {
        Error::Invalid {
            file: self.file.clone(),
            line: self.locate(locus, field),
            item: Self::item_name(locus),
            field: field.to_string(),
            message: message.into(),
        }
    }

    fn finite(&self, locus: Locus, field: &str, x: f64) -> Result<f64> {
        if x.is_finite() {
            Ok(x)
        } else {
            Err(self.err(locus, field, format!("{x} is not a finite number")))
        }
    }

    fn vec3(&self, locus: Locus, field: &str, p: Point3) -> Result<DVec3> {
        for x in [p.0, p.1, p.2] {
            self.finite(locus, field, x)?;
        }
        Ok(DVec3::new(p.0, p.1, p.2))
    }

    fn direction(&self, locus: Locus, field: &str, p: Point3) -> Result<DVec3> {
        let d = self.vec3(locus, field, p)?;
        let len = d.length();
        if !(len > 0.0) || !len.is_finite() {
            return Err(self.err(locus, field, "direction must be a non-zero vector"));
        }
        Ok(d / len)
    }

    fn colour(&self, locus: Locus, field: &str, c: Rgb) -> Result<Vec3> {
        for x in [c.0, c.1, c.2] {
            self.finite(locus, field, x as f64)?;
            if x < 0.0 {
                return Err(self.err(locus, field, format!("colour component {x} is negative")));
            }
        }
        Ok(Vec3::new(c.0, c.1, c.2))
    }

    fn non_negative(&self, locus: Locus, field: &str, x: f32) -> Result<f32> {
        self.finite(locus, field, x as f64)?;
        if x < 0.0 {
            return Err(self.err(locus, field, format!("{x} must be >= 0")));
        }
        Ok(x)
    }

    fn positive(&self, locus: Locus, field: &str, x: f32) -> Result<f32> {
        self.finite(locus, field, x as f64)?;
        if !(x > 0.0) {
            return Err(self.err(locus, field, format!("{x} must be > 0")));
        }
        Ok(x)
    }

    fn build(&self, file: SceneFile) -> Result<Scene> {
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
        let mut object_entities: HashMap<String, Entity> = HashMap::new();
        let mut material_entities: HashMap<&str, Entity> = HashMap::new();
        for (name, material) in materials {
            let e = world.spawn((Name(name.to_string()), material));
            material_entities.insert(name, e);
        }
        let mut default_material = None;
        let mut warnings = Vec::new();
        let mut gltf_lights = Vec::new();
        let mut gltf_tracks = Vec::new();
        let mut gltf_duration = 0.0f64;

        for (index, obj) in file.objects.iter().enumerate() {
            let locus = Locus::Object {
                index,
                name: obj.name.as_deref(),
            };
            let material = match &obj.material {
                Some(m) => *material_entities.get(m.as_str()).ok_or_else(|| {
                    let known: Vec<&str> = material_entities.keys().copied().collect();
                    let mut known = known;
                    known.sort_unstable();
                    self.err(
                        locus,
                        "material",
                        format!(
                            "unknown material \"{m}\" (defined: {})",
                            if known.is_empty() {
                                "none".to_string()
                            } else {
                                known.join(", ")
                            }
                        ),
                    )
                })?,
                None => *default_material.get_or_insert_with(|| {
                    world.spawn((Name("default".into()), Material::default()))
                }),
            };
            let transform = self.transform(locus, &obj.transform)?;
            let name = obj
                .name
                .clone()
                .unwrap_or_else(|| format!("object {index}"));
            if let ShapeDesc::Gltf {
                path,
                scene,
                animation,
            } = &obj.shape
            {
                let base = self.file.parent().unwrap_or(Path::new("."));
                let file = super::gltf::read_gltf(&base.join(path)).map_err(|e| match e {
                    Error::Io { path: p, source } => self.err(
                        locus,
                        "shape",
                        format!("cannot read glTF file {}: {source}", p.display()),
                    ),
                    other => other,
                })?;
                let root = world.spawn((
                    Name(name),
                    transform,
                    GlobalTransform(transform.to_affine()),
                ));
                let mut imported = super::gltf::spawn_gltf(
                    &mut world,
                    &file,
                    *scene,
                    root,
                    obj.material.as_ref().map(|_| material),
                )?;
                if let Some(name) = animation {
                    let (tracks, duration) =
                        super::gltf::gltf_animation(&file, &mut imported, Some(name))?.ok_or_else(
                            || self.err(locus, "animation", "the glTF file has no animation"),
                        )?;
                    gltf_tracks.extend(tracks);
                    gltf_duration = gltf_duration.max(duration);
                }
                warnings.extend(imported.warnings);
                gltf_lights.extend(imported.lights);
                continue;
            }
            let shape = self.shape(locus, &obj.shape, &mut world)?;
            let entity = world.spawn((
                Name(name.clone()),
                transform,
                GlobalTransform(transform.to_affine()),
                shape,
                MaterialRef(material),
            ));
            object_entities.insert(name, entity);
        }
        place_lights(&mut world, &gltf_lights);
        let mut animation = match &file.animation {
            Some(a) => Some(self.animation(a, camera_entity, &light_entities, &object_entities)?),
            None => None,
        };
        if !gltf_tracks.is_empty() {
            // glTF tracks join the scene's animation, or make one at the
            // glTF default of 24 fps over their length.
            let a = animation.get_or_insert_with(|| Animation {
                fps: super::standalone::GLTF_FPS,
                frames: (
                    0,
                    (gltf_duration * super::standalone::GLTF_FPS).ceil() as u32 + 1,
                ),
                tracks: Vec::new(),
            });
            a.tracks.extend(gltf_tracks);
        }

        Ok(Scene {
            world,
            settings,
            background,
            ambient_light,
            source: self.file.clone(),
            warnings,
            animation,
        })
    }

    fn animation(
        &self,
        a: &AnimationDesc,
        camera: Entity,
        lights: &[Entity],
        objects: &HashMap<String, Entity>,
    ) -> Result<Animation> {
        let top = Locus::Section("animation");
        let fps = self.finite(top, "fps", a.fps.unwrap_or(24.0))?;
        if !(fps > 0.0) {
            return Err(self.err(top, "fps", format!("{fps} must be > 0")));
        }
        let mut tracks = Vec::with_capacity(a.tracks.len());
        let mut last_time = 0.0f64;
        for (i, t) in a.tracks.iter().enumerate() {
            let l = Locus::Track(i);
            let (target, what) = match &t.target {
                TargetDesc::Object(name) => {
                    let e = objects.get(name).ok_or_else(|| {
                        self.err(l, "target", format!("no object named \"{name}\""))
                    })?;
                    (Target::Transform(*e), format!("object \"{name}\""))
                }
                TargetDesc::Light(k) => {
                    let e = lights.get(*k).ok_or_else(|| {
                        self.err(
                            l,
                            "target",
                            format!("no light {k} ({} lights)", lights.len()),
                        )
                    })?;
                    (Target::Light(*e), format!("light {k}"))
                }
                TargetDesc::Camera => (Target::Camera(camera), "camera".to_string()),
            };
            let property = match t.property {
                PropertyDesc::Translation => Property::Translation,
                PropertyDesc::Rotation => Property::Rotation,
                PropertyDesc::Scale => Property::Scale,
                PropertyDesc::LookAt => Property::LookAt,
                PropertyDesc::Vfov => Property::Vfov,
            };
            let allowed = match target {
                Target::Transform(_) => matches!(
                    property,
                    Property::Translation | Property::Rotation | Property::Scale
                ),
                Target::Light(_) => matches!(property, Property::Translation | Property::Rotation),
                Target::Camera(_) => matches!(
                    property,
                    Property::Translation | Property::LookAt | Property::Vfov
                ),
            };
            if !allowed {
                return Err(self.err(
                    l,
                    "property",
                    format!("{what} cannot be animated by {:?}", t.property),
                ));
            }
            if t.keys.is_empty() {
                return Err(self.err(l, "keys", "a track needs at least one key"));
            }
            let mut times = Vec::with_capacity(t.keys.len());
            for (k, (time, _)) in t.keys.iter().enumerate() {
                let time = self.finite(l, "keys", *time)?;
                if let Some(&prev) = times.last()
                    && !(time > prev)
                {
                    return Err(self.err(
                        l,
                        "keys",
                        format!("key {k} time {time} does not follow {prev}: times must increase"),
                    ));
                }
                times.push(time);
            }
            last_time = last_time.max(*times.last().expect("non-empty"));
            let vec3 = |v: &KeyValueDesc, k: usize| -> Result<DVec3> {
                match v {
                    KeyValueDesc::Vec3(p) => self.vec3(l, "keys", *p),
                    KeyValueDesc::Scalar(_) => Err(self.err(
                        l,
                        "keys",
                        format!("key {k}: {:?} needs a triple (x, y, z)", t.property),
                    )),
                }
            };
            let keys = match property {
                Property::Vfov => Keys::Scalar(
                    t.keys
                        .iter()
                        .enumerate()
                        .map(|(k, (_, v))| match v {
                            KeyValueDesc::Scalar(x) => {
                                let x = self.finite(l, "keys", *x)?;
                                if x > 0.0 && x < 180.0 {
                                    Ok(x)
                                } else {
                                    Err(self.err(
                                        l,
                                        "keys",
                                        format!("key {k}: vfov {x} must be in (0, 180)"),
                                    ))
                                }
                            }
                            KeyValueDesc::Vec3(_) => {
                                Err(self.err(l, "keys", format!("key {k}: Vfov needs a number")))
                            }
                        })
                        .collect::<Result<_>>()?,
                ),
                Property::Rotation => Keys::Quat(
                    t.keys
                        .iter()
                        .enumerate()
                        .map(|(k, (_, v))| {
                            let r = vec3(v, k)?;
                            Ok(DQuat::from_euler(
                                EulerRot::ZYX,
                                r.z.to_radians(),
                                r.y.to_radians(),
                                r.x.to_radians(),
                            ))
                        })
                        .collect::<Result<_>>()?,
                ),
                _ => Keys::Vec3(
                    t.keys
                        .iter()
                        .enumerate()
                        .map(|(k, (_, v))| vec3(v, k))
                        .collect::<Result<_>>()?,
                ),
            };
            if property == Property::Scale
                && let Keys::Vec3(v) = &keys
                && v.iter().any(|s| s.x == 0.0 || s.y == 0.0 || s.z == 0.0)
            {
                return Err(self.err(
                    l,
                    "keys",
                    "a zero scale component makes the object degenerate",
                ));
            }
            tracks.push(Track {
                name: format!("track {i} ({what} {:?})", t.property),
                target,
                property,
                interpolation: t.interpolation.unwrap_or(Interpolation::Linear),
                times,
                keys,
            });
        }
        let frames = match a.frames {
            Some((s, e)) => {
                if s >= e {
                    return Err(self.err(
                        top,
                        "frames",
                        format!("({s}, {e}) is empty: the end is exclusive"),
                    ));
                }
                (s, e)
            }
            None => (0, (last_time * fps).ceil() as u32 + 1),
        };
        Ok(Animation {
            fps,
            frames,
            tracks,
        })
    }

    fn settings(&self, r: &RenderDesc) -> Result<RenderSettings> {
        let d = RenderSettings::default();
        let s = RenderSettings {
            width: r.width.unwrap_or(d.width),
            height: r.height.unwrap_or(d.height),
            samples_per_pixel: r.samples_per_pixel.unwrap_or(d.samples_per_pixel),
            max_depth: r.max_depth.unwrap_or(d.max_depth),
            min_weight: r.min_weight.unwrap_or(d.min_weight),
            exposure: r.exposure.unwrap_or(d.exposure),
            adaptive: r.adaptive.as_ref().map(|a| {
                let def = crate::settings::Adaptive::default();
                crate::settings::Adaptive {
                    threshold: a.threshold.unwrap_or(def.threshold),
                    max_level: a.max_level.unwrap_or(def.max_level),
                }
            }),
            bvh_quality: r.bvh_quality.unwrap_or_default(),
        };
        s.validate().map_err(|m| {
            let field = [
                "width",
                "height",
                "samples_per_pixel",
                "max_depth",
                "min_weight",
                "exposure",
            ]
            .into_iter()
            .find(|f| m.contains(f))
            // Only the image-size message names no field.
            .unwrap_or("width");
            self.err(Locus::Section("render"), field, m)
        })?;
        Ok(s)
    }

    fn camera(&self, c: &CameraDesc) -> Result<Camera> {
        let l = Locus::Section("camera");
        let position = self.vec3(l, "position", c.position)?;
        let look_at = self.vec3(l, "look_at", c.look_at)?;
        let up = match c.up {
            Some(u) => self.direction(l, "up", u)?,
            None => DVec3::Y,
        };
        let vfov_deg = self.finite(l, "vfov_deg", c.vfov_deg.unwrap_or(40.0))?;
        if !(vfov_deg > 0.0 && vfov_deg < 180.0) {
            return Err(self.err(l, "vfov_deg", format!("{vfov_deg} must be in (0, 180)")));
        }
        let forward = look_at - position;
        if !(forward.length() > 0.0) {
            return Err(self.err(l, "look_at", "look_at coincides with position"));
        }
        if forward.normalize().cross(up).length() < 1e-9 {
            return Err(self.err(l, "up", "up is parallel to the viewing direction"));
        }
        Ok(Camera {
            position,
            look_at,
            up,
            vfov_deg,
        })
    }

    fn material(&self, name: &str, m: &MaterialDesc) -> Result<Material> {
        let l = Locus::Material(name);
        let albedo = match &m.albedo {
            None => Albedo::Solid(Vec3::splat(0.8)),
            Some(AlbedoDesc::Solid(c)) => Albedo::Solid(self.colour(l, "albedo", *c)?),
            Some(AlbedoDesc::Texture(TextureDesc::Checker { size, a, b })) => {
                let size = self.finite(l, "albedo.size", *size)?;
                if !(size > 0.0) {
                    return Err(self.err(l, "albedo.size", format!("{size} must be > 0")));
                }
                Albedo::Checker {
                    size,
                    a: self.colour(l, "albedo.a", *a)?,
                    b: self.colour(l, "albedo.b", *b)?,
                }
            }
        };
        let transmit = match m.transmit {
            Some(c) => self.colour(l, "transmit", c)?,
            None => Vec3::ZERO,
        };
        let fresnel = m.fresnel.unwrap_or(false);
        let diffuse = match m.diffuse {
            Some(kd) => self.non_negative(l, "diffuse", kd)?,
            // A transmissive material gets no direct light unless asked.
            None if transmit != Vec3::ZERO => 0.0,
            None => 1.0,
        };
        let ambient = match m.ambient {
            Some(ka) => self.non_negative(l, "ambient", ka)?,
            None => diffuse,
        };
        let reflect = match m.reflect {
            Some(c) => self.colour(l, "reflect", c)?,
            // With Fresnel on, reflection is weighted by F, untinted.
            None if fresnel => Vec3::ONE,
            None => Vec3::ZERO,
        };
        let ior = m.ior.unwrap_or(1.5);
        self.finite(l, "ior", ior as f64)?;
        if !(ior >= 1.0) {
            return Err(self.err(l, "ior", format!("{ior} must be >= 1")));
        }
        let shininess = self.positive(l, "shininess", m.shininess.unwrap_or(32.0))?;
        Ok(Material {
            albedo,
            albedo_texture: None,
            emission_texture: None,
            ambient,
            diffuse,
            specular: self.non_negative(l, "specular", m.specular.unwrap_or(0.0))?,
            shininess,
            reflect,
            transmit,
            ior,
            fresnel,
            emission: match m.emission {
                Some(c) => self.colour(l, "emission", c)?,
                None => Vec3::ZERO,
            },
        })
    }

    fn light(&self, i: usize, desc: &LightDesc) -> Result<Light> {
        let l = Locus::Light(i);
        Ok(match *desc {
            LightDesc::Directional {
                direction,
                irradiance,
            } => Light::Directional {
                direction: self.direction(l, "direction", direction)?,
                irradiance: self.colour(l, "irradiance", irradiance)?,
            },
            LightDesc::Point {
                position,
                intensity,
            } => Light::Point {
                position: self.vec3(l, "position", position)?,
                intensity: self.colour(l, "intensity", intensity)?,
            },
            LightDesc::Spot {
                position,
                direction,
                intensity,
                inner_angle_deg,
                outer_angle_deg,
            } => {
                let outer = self.finite(l, "outer_angle_deg", outer_angle_deg)?;
                if !(outer > 0.0 && outer <= 90.0) {
                    return Err(self.err(
                        l,
                        "outer_angle_deg",
                        format!("{outer} must be in (0, 90]"),
                    ));
                }
                let inner = self.finite(l, "inner_angle_deg", inner_angle_deg.unwrap_or(0.0))?;
                if !(inner >= 0.0 && inner < outer) {
                    return Err(self.err(
                        l,
                        "inner_angle_deg",
                        format!("{inner} must be in [0, outer_angle_deg = {outer})"),
                    ));
                }
                Light::Spot {
                    position: self.vec3(l, "position", position)?,
                    direction: self.direction(l, "direction", direction)?,
                    intensity: self.colour(l, "intensity", intensity)?,
                    cos_inner: inner.to_radians().cos() as f32,
                    cos_outer: outer.to_radians().cos() as f32,
                }
            }
        })
    }

    fn transform(&self, l: Locus, t: &TransformDesc) -> Result<Transform> {
        let translation = match t.translation {
            Some(p) => self.vec3(l, "transform.translation", p)?,
            None => DVec3::ZERO,
        };
        let rotation = match t.rotation {
            Some(r) => {
                let r = self.vec3(l, "transform.rotation", r)?;
                // R = Rz Ry Rx: x is applied first.
                DQuat::from_euler(
                    EulerRot::ZYX,
                    r.z.to_radians(),
                    r.y.to_radians(),
                    r.x.to_radians(),
                )
            }
            None => DQuat::IDENTITY,
        };
        let scale = match t.scale {
            Some(s) => {
                let s = self.vec3(l, "transform.scale", s)?;
                if s.x == 0.0 || s.y == 0.0 || s.z == 0.0 {
                    return Err(self.err(
                        l,
                        "transform.scale",
                        "a zero scale component makes the object degenerate",
                    ));
                }
                s
            }
            None => DVec3::ONE,
        };
        Ok(Transform {
            translation,
            rotation,
            scale,
        })
    }

    fn shape(&self, l: Locus, s: &ShapeDesc, world: &mut World) -> Result<Shape> {
        Ok(match s {
            ShapeDesc::Sphere { radius } => Shape::Sphere {
                radius: self.positive(l, "radius", *radius)?,
            },
            ShapeDesc::Quad { half_size } => Shape::Quad {
                half_x: self.positive(l, "half_size", half_size.0)?,
                half_z: self.positive(l, "half_size", half_size.1)?,
            },
            ShapeDesc::Plane => Shape::Plane,
            ShapeDesc::Gltf { .. } => unreachable!("glTF objects are spawned by build"),
            ShapeDesc::Mesh {
                positions,
                indices,
                normals,
            } => {
                let positions = positions
                    .iter()
                    .map(|p| {
                        self.vec3(l, "positions", (p.0 as f64, p.1 as f64, p.2 as f64))
                            .map(|v| v.as_vec3())
                    })
                    .collect::<Result<Vec<_>>>()?;
                if indices.is_empty() || indices.len() % 3 != 0 {
                    return Err(self.err(
                        l,
                        "indices",
                        format!(
                            "{} indices: need a non-zero multiple of 3 (three per triangle)",
                            indices.len()
                        ),
                    ));
                }
                if let Some(&bad) = indices.iter().find(|&&i| i as usize >= positions.len()) {
                    return Err(self.err(
                        l,
                        "indices",
                        format!(
                            "index {bad} is out of range: there are {} positions",
                            positions.len()
                        ),
                    ));
                }
                let normals = match normals {
                    None => None,
                    Some(n) => {
                        if n.len() != positions.len() {
                            return Err(self.err(
                                l,
                                "normals",
                                format!(
                                    "{} normals for {} positions: need one per position",
                                    n.len(),
                                    positions.len()
                                ),
                            ));
                        }
                        Some(
                            n.iter()
                                .map(|p| {
                                    self.vec3(l, "normals", (p.0 as f64, p.1 as f64, p.2 as f64))
                                        .map(|v| v.as_vec3())
                                })
                                .collect::<Result<Vec<_>>>()?,
                        )
                    }
                };
                let geometry = MeshGeometry {
                    positions,
                    normals,
                    indices: indices
                        .chunks_exact(3)
                        .map(|c| [c[0], c[1], c[2]])
                        .collect(),
                    ..Default::default()
                };
                Shape::Mesh(world.spawn((geometry,)))
            }
        })
    }
}
