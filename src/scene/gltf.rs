//! glTF 2.0 import: a file's default scene (or a chosen one) into the hecs
//! world, as a hierarchy of node entities under a root, one mesh entity per
//! glTF mesh (so one BLAS, however many nodes use it), its materials mapped
//! to Whitted weights (README, "glTF materials"), its KHR_lights_punctual
//! lights and its perspective cameras.
//!
//! Buffers and images are resolved here, not by the `gltf` crate: data URIs
//! are base64-decoded, other URIs percent-decoded and required to stay
//! inside the model's own folder.

use std::collections::HashMap;
use std::path::{Component, Path, PathBuf};
use std::sync::Arc;

use glam::{DAffine3, DQuat, DVec3, Vec2, Vec3};
use hecs::{Entity, World};

use super::animation::{Interpolation, Keys, Property, Target, Track};
use super::components::{
    Albedo, GlobalTransform, Light, Material, MaterialRef, MaterialSlots, MeshGeometry, Name,
    Parent, Shape, Transform,
};
use crate::error::{Error, Result};
use crate::image_io::srgb_decode;
use crate::render::texture::{Texture, TextureRef, Wrap};

/// Extensions this importer implements (or, for KHR_materials_volume,
/// safely ignores: a ray tracer has no use for its thickness hint). A file
/// that requires any other is refused, naming it.
pub const SUPPORTED_EXTENSIONS: &[&str] = &[
    "KHR_lights_punctual",
    "KHR_materials_emissive_strength",
    "KHR_materials_ior",
    "KHR_materials_transmission",
    "KHR_materials_unlit",
    "KHR_materials_volume",
    "KHR_texture_transform",
    "EXT_mesh_gpu_instancing",
];

fn err(file: &Path, message: impl Into<String>) -> Error {
    Error::Gltf {
        file: file.to_path_buf(),
        message: message.into(),
    }
}

/// A parsed glTF file with its buffers loaded.
pub struct GltfFile {
    pub path: PathBuf,
    pub doc: gltf::Document,
    pub buffers: Vec<Vec<u8>>,
}

/// Reads, parses and validates a .gltf or .glb file and loads its buffers.
pub fn read_gltf(path: &Path) -> Result<GltfFile> {
    let bytes = std::fs::read(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let gltf = match gltf::Gltf::from_slice(&bytes) {
        Ok(g) => g,
        Err(gltf::Error::Validation(errors)) => {
            // Name an unsupported required extension plainly.
            let raw = gltf::Gltf::from_slice_without_validation(&bytes).ok();
            if let Some(raw) = raw {
                for ext in raw.extensions_required() {
                    if !SUPPORTED_EXTENSIONS.contains(&ext) {
                        return Err(err(
                            path,
                            format!(
                                "requires the glTF extension {ext}, which wavetrace does not support"
                            ),
                        ));
                    }
                }
            }
            let list: Vec<String> = errors.iter().map(|(p, e)| format!("{p}: {e}")).collect();
            return Err(err(path, format!("invalid glTF: {}", list.join("; "))));
        }
        Err(e) => return Err(err(path, format!("not a readable glTF file: {e}"))),
    };
    for ext in gltf.extensions_required() {
        if !SUPPORTED_EXTENSIONS.contains(&ext) {
            return Err(err(
                path,
                format!("requires the glTF extension {ext}, which wavetrace does not support"),
            ));
        }
    }
    let dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
    let mut buffers = Vec::new();
    for buffer in gltf.buffers() {
        let data = match buffer.source() {
            gltf::buffer::Source::Bin => gltf.blob.clone().ok_or_else(|| {
                err(
                    path,
                    format!(
                        "buffer {} refers to a GLB chunk that is missing",
                        buffer.index()
                    ),
                )
            })?,
            gltf::buffer::Source::Uri(uri) => resolve_uri(path, &dir, uri)?,
        };
        if data.len() < buffer.length() {
            return Err(err(
                path,
                format!(
                    "buffer {} holds {} bytes, {} expected",
                    buffer.index(),
                    data.len(),
                    buffer.length()
                ),
            ));
        }
        buffers.push(data);
    }
    Ok(GltfFile {
        path: path.to_path_buf(),
        doc: gltf.document,
        buffers,
    })
}

/// The bytes a URI names: a base64 data URI, or a file inside `dir`.
fn resolve_uri(file: &Path, dir: &Path, uri: &str) -> Result<Vec<u8>> {
    if let Some(rest) = uri.strip_prefix("data:") {
        let (meta, data) = rest
            .split_once(',')
            .ok_or_else(|| err(file, "malformed data URI (no comma)"))?;
        if !meta.ends_with(";base64") {
            return Err(err(file, format!("data URI `{meta}` is not base64")));
        }
        return base64_decode(data).ok_or_else(|| err(file, "data URI holds invalid base64"));
    }
    if uri.contains("://") {
        return Err(err(
            file,
            format!("URI `{uri}` is not a file next to the model"),
        ));
    }
    let decoded =
        percent_decode(uri).ok_or_else(|| err(file, format!("URI `{uri}` has a bad %-escape")))?;
    let mut rel = PathBuf::new();
    for c in Path::new(&decoded).components() {
        match c {
            Component::Normal(p) => rel.push(p),
            Component::CurDir => {}
            Component::ParentDir => {
                if !rel.pop() {
                    return Err(err(file, format!("URI `{uri}` escapes the model's folder")));
                }
            }
            Component::RootDir | Component::Prefix(_) => {
                return Err(err(
                    file,
                    format!(
                        "URI `{uri}` is an absolute path; only paths inside the model's folder are allowed"
                    ),
                ));
            }
        }
    }
    let full = dir.join(&rel);
    std::fs::read(&full).map_err(|e| err(file, format!("URI `{uri}` ({}): {e}", full.display())))
}

fn percent_decode(s: &str) -> Option<String> {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = std::str::from_utf8(bytes.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

fn base64_decode(s: &str) -> Option<Vec<u8>> {
    let value = |c: u8| -> Option<u32> {
        Some(match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' | b'-' => 62,
            b'/' | b'_' => 63,
            _ => return None,
        } as u32)
    };
    let clean: Vec<u8> = s
        .bytes()
        .filter(|c| !c.is_ascii_whitespace() && *c != b'=')
        .collect();
    let mut out = Vec::with_capacity(clean.len() * 3 / 4);
    for chunk in clean.chunks(4) {
        let mut acc = 0u32;
        for (k, &c) in chunk.iter().enumerate() {
            acc |= value(c)? << (18 - 6 * k);
        }
        let n = match chunk.len() {
            4 => 3,
            3 => 2,
            2 => 1,
            _ => return None,
        };
        out.extend_from_slice(&acc.to_be_bytes()[1..1 + n]);
    }
    Some(out)
}

/// What an import found besides geometry, for the caller to place.
#[derive(Default)]
pub struct Imported {
    /// Perspective cameras: node entity, yfov (radians), aspect ratio.
    pub cameras: Vec<(Entity, f64, Option<f64>)>,
    /// Lights: node entity and the light as if the node were the identity.
    pub lights: Vec<(Entity, Light)>,
    /// Entities holding a mesh instance.
    pub instances: Vec<Entity>,
    /// glTF node index -> its entity.
    pub nodes: HashMap<usize, Entity>,
    pub warnings: Vec<String>,
}

/// Spawns scene `scene` (default: the file's default scene, else scene 0)
/// under `root`. With `material_override`, every instance uses it.
pub fn spawn_gltf(
    world: &mut World,
    file: &GltfFile,
    scene: Option<usize>,
    root: Entity,
    material_override: Option<Entity>,
) -> Result<Imported> {
    let doc = &file.doc;
    let gscene = match scene {
        Some(i) => doc.scenes().nth(i).ok_or_else(|| {
            err(
                &file.path,
                format!("scene {i} does not exist ({} scenes)", doc.scenes().len()),
            )
        })?,
        None => doc
            .default_scene()
            .or_else(|| doc.scenes().next())
            .ok_or_else(|| err(&file.path, "the file has no scene"))?,
    };
    let mut importer = Importer {
        file,
        meshes: HashMap::new(),
        materials: HashMap::new(),
        images: HashMap::new(),
        material_override,
        out: Imported::default(),
    };
    for node in gscene.nodes() {
        importer.node(world, &node, root, 0)?;
    }
    Ok(importer.out)
}

/// The tracks of one of the file's animations (`name`, or the first),
/// driving the nodes spawned by `imported`, and its length in seconds.
/// `None` when the file has no animation.
pub fn gltf_animation(
    file: &GltfFile,
    imported: &mut Imported,
    name: Option<&str>,
) -> Result<Option<(Vec<Track>, f64)>> {
    let path = &file.path;
    let anim = match name {
        Some(n) => Some(
            file.doc
                .animations()
                .find(|a| a.name() == Some(n))
                .ok_or_else(|| {
                    let names: Vec<String> = file
                        .doc
                        .animations()
                        .map(|a| {
                            a.name()
                                .map_or_else(|| format!("#{}", a.index()), str::to_string)
                        })
                        .collect();
                    err(
                        path,
                        format!("no animation named \"{n}\" (has: {})", names.join(", ")),
                    )
                })?,
        ),
        None => file.doc.animations().next(),
    };
    let Some(anim) = anim else { return Ok(None) };
    let mut tracks = Vec::new();
    let mut duration = 0.0f64;
    for channel in anim.channels() {
        let node = channel.target().node();
        let Some(&entity) = imported.nodes.get(&node.index()) else {
            continue; // a node outside the rendered scene
        };
        let reader = channel.reader(|b| file.buffers.get(b.index()).map(|d| d.as_slice()));
        let times: Vec<f64> = reader
            .read_inputs()
            .ok_or_else(|| {
                err(
                    path,
                    format!("animation channel {} has no times", channel.index()),
                )
            })?
            .map(|t| t as f64)
            .collect();
        if times.is_empty()
            || times.windows(2).any(|w| !(w[1] > w[0]))
            || times.iter().any(|t| !t.is_finite())
        {
            return Err(err(
                path,
                format!(
                    "animation channel {}: key times must be finite and increasing",
                    channel.index()
                ),
            ));
        }
        duration = duration.max(*times.last().expect("non-empty"));
        let interpolation = channel.sampler().interpolation();
        let cubic = interpolation == gltf::animation::Interpolation::CubicSpline;
        let outputs = reader.read_outputs().ok_or_else(|| {
            err(
                path,
                format!("animation channel {} has no values", channel.index()),
            )
        })?;
        use gltf::animation::util::ReadOutputs;
        let (property, values): (Property, Vec<[f64; 4]>) = match outputs {
            ReadOutputs::Translations(it) => (
                Property::Translation,
                it.map(|v| [v[0] as f64, v[1] as f64, v[2] as f64, 0.0])
                    .collect(),
            ),
            ReadOutputs::Scales(it) => (
                Property::Scale,
                it.map(|v| [v[0] as f64, v[1] as f64, v[2] as f64, 0.0])
                    .collect(),
            ),
            ReadOutputs::Rotations(r) => (
                Property::Rotation,
                r.into_f32().map(|v| v.map(|c| c as f64)).collect(),
            ),
            ReadOutputs::MorphTargetWeights(_) => {
                imported.warnings.push(format!(
                    "{}: animation channel {} drives morph target weights, which are not applied",
                    path.display(),
                    channel.index()
                ));
                continue;
            }
        };
        let per_key = if cubic { 3 } else { 1 };
        if values.len() != times.len() * per_key || values.iter().flatten().any(|c| !c.is_finite())
        {
            return Err(err(
                path,
                format!(
                    "animation channel {}: {} values for {} keys",
                    channel.index(),
                    values.len(),
                    times.len()
                ),
            ));
        }
        let keys = if cubic {
            Keys::CubicSpline(values.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect())
        } else if property == Property::Rotation {
            Keys::Quat(
                values
                    .iter()
                    .map(|v| DQuat::from_xyzw(v[0], v[1], v[2], v[3]).normalize())
                    .collect(),
            )
        } else {
            Keys::Vec3(
                values
                    .iter()
                    .map(|v| DVec3::new(v[0], v[1], v[2]))
                    .collect(),
            )
        };
        tracks.push(Track {
            name: format!(
                "glTF animation {} channel {}",
                anim.index(),
                channel.index()
            ),
            target: Target::Transform(entity),
            property,
            interpolation: match interpolation {
                gltf::animation::Interpolation::Step => Interpolation::Step,
                gltf::animation::Interpolation::Linear => Interpolation::Linear,
                gltf::animation::Interpolation::CubicSpline => Interpolation::Cubic,
            },
            times,
            keys,
        });
    }
    Ok(Some((tracks, duration)))
}

struct Importer<'a> {
    file: &'a GltfFile,
    /// glTF mesh index -> (mesh entity, its materials by slot).
    meshes: HashMap<usize, (Entity, Vec<Entity>)>,
    materials: HashMap<Option<usize>, Entity>,
    images: HashMap<usize, (u32, u32, Arc<[Vec3]>)>,
    material_override: Option<Entity>,
    out: Imported,
}

impl Importer<'_> {
    fn node(
        &mut self,
        world: &mut World,
        node: &gltf::Node,
        parent: Entity,
        depth: usize,
    ) -> Result<()> {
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
        if !(transform.translation.is_finite()
            && transform.rotation.is_finite()
            && transform.scale.is_finite())
        {
            return Err(err(
                &self.file.path,
                format!("node {} has a non-finite transform", node.index()),
            ));
        }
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
            self.out
                .cameras
                .push((entity, p.yfov() as f64, p.aspect_ratio().map(|a| a as f64)));
        }
        if let Some(light) = node.light() {
            let c = Vec3::from(light.color()) * light.intensity();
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
            self.node(world, &child, entity, depth + 1)?;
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
        Ok((0..count)
            .map(|i| {
                let v3 = |v: &Option<Vec<Vec<f32>>>, d: f64| {
                    v.as_ref()
                        .and_then(|v| v.get(i))
                        .map_or(DVec3::splat(d), |x| {
                            DVec3::new(x[0] as f64, x[1] as f64, x[2] as f64)
                        })
                };
                Transform {
                    translation: v3(&t, 0.0),
                    rotation: r
                        .as_ref()
                        .and_then(|v| v.get(i))
                        .map_or(DQuat::IDENTITY, |x| {
                            DQuat::from_xyzw(x[0] as f64, x[1] as f64, x[2] as f64, x[3] as f64)
                                .normalize()
                        }),
                    scale: v3(&s, 1.0),
                }
            })
            .collect())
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

    /// Builds a mesh entity from every triangle primitive of `mesh`;
    /// `None` when it has no triangles.
    fn mesh(
        &mut self,
        world: &mut World,
        mesh: &gltf::Mesh,
    ) -> Result<Option<(Entity, Vec<Entity>)>> {
        let path = &self.file.path;
        let mut geometry = MeshGeometry::default();
        let (mut normals, mut uv0, mut uv1, mut colors, mut slots) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let (mut any_normals, mut any_uv0, mut any_uv1, mut any_colors) =
            (false, false, false, false);
        let mut material_slots: Vec<gltf::Material> = Vec::new();
        let mesh_name = mesh.name().map_or_else(
            || format!("mesh {}", mesh.index()),
            |n| format!("mesh \"{n}\""),
        );
        for prim in mesh.primitives() {
            use gltf::mesh::Mode;
            let mode = prim.mode();
            if !matches!(
                mode,
                Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
            ) {
                self.out.warnings.push(format!(
                    "{}: {mesh_name} primitive {}: {mode:?} skipped (a ray tracer renders only triangles)",
                    path.display(),
                    prim.index()
                ));
                continue;
            }
            let reader = prim.reader(|b| self.file.buffers.get(b.index()).map(|d| d.as_slice()));
            let positions: Vec<Vec3> = reader
                .read_positions()
                .ok_or_else(|| {
                    err(
                        path,
                        format!("{mesh_name} primitive {} has no POSITION", prim.index()),
                    )
                })?
                .map(Vec3::from)
                .collect();
            if positions.iter().any(|p| !p.is_finite()) {
                return Err(err(
                    path,
                    format!(
                        "{mesh_name} primitive {} has non-finite positions",
                        prim.index()
                    ),
                ));
            }
            let n = positions.len();
            let base = geometry.positions.len() as u32;
            let indices: Vec<u32> = match reader.read_indices() {
                Some(i) => i.into_u32().collect(),
                None => (0..n as u32).collect(),
            };
            if let Some(&bad) = indices.iter().find(|&&i| i as usize >= n) {
                return Err(err(
                    path,
                    format!(
                        "{mesh_name} primitive {}: index {bad} out of range ({n} vertices)",
                        prim.index()
                    ),
                ));
            }
            let tris: Vec<[u32; 3]> = match mode {
                Mode::Triangles => indices
                    .chunks_exact(3)
                    .map(|c| [c[0], c[1], c[2]])
                    .collect(),
                Mode::TriangleStrip => (0..indices.len().saturating_sub(2))
                    .map(|i| {
                        if i % 2 == 0 {
                            [indices[i], indices[i + 1], indices[i + 2]]
                        } else {
                            [indices[i], indices[i + 2], indices[i + 1]]
                        }
                    })
                    .collect(),
                _ => (1..indices.len().saturating_sub(1))
                    .map(|i| [indices[i], indices[i + 1], indices[0]])
                    .collect(),
            };
            let slot = match material_slots
                .iter()
                .position(|m| m.index() == prim.material().index())
            {
                Some(s) => s,
                None => {
                    material_slots.push(prim.material());
                    material_slots.len() - 1
                }
            } as u32;
            match reader.read_normals() {
                Some(it) => {
                    any_normals = true;
                    normals.extend(it.map(Vec3::from));
                }
                None => normals.extend(std::iter::repeat_n(Vec3::ZERO, n)),
            }
            for (set, (dst, any)) in [(&mut uv0, &mut any_uv0), (&mut uv1, &mut any_uv1)]
                .into_iter()
                .enumerate()
            {
                match reader.read_tex_coords(set as u32) {
                    Some(it) => {
                        *any = true;
                        dst.extend(it.into_f32().map(Vec2::from));
                    }
                    None => dst.extend(std::iter::repeat_n(Vec2::ZERO, n)),
                }
            }
            match reader.read_colors(0) {
                Some(it) => {
                    any_colors = true;
                    colors.extend(it.into_rgb_f32().map(Vec3::from));
                }
                None => colors.extend(std::iter::repeat_n(Vec3::ONE, n)),
            }
            geometry.positions.extend(positions);
            geometry
                .indices
                .extend(tris.iter().map(|t| t.map(|i| i + base)));
            slots.extend(std::iter::repeat_n(slot, tris.len()));
        }
        if geometry.indices.is_empty() {
            return Ok(None);
        }
        // Primitives without normals get zero ones: the renderer then uses
        // the geometric normal there (flat shading, as the spec says).
        geometry.normals = any_normals.then_some(normals);
        geometry.uvs = [any_uv0.then_some(uv0), any_uv1.then_some(uv1)];
        geometry.colors = any_colors.then_some(colors);
        geometry.slots = (material_slots.len() > 1).then_some(slots);
        let mut materials = Vec::with_capacity(material_slots.len());
        for m in &material_slots {
            materials.push(self.material(world, m)?);
        }
        let entity = world.spawn((Name(mesh_name), geometry));
        Ok(Some((entity, materials)))
    }

    fn material(&mut self, world: &mut World, gm: &gltf::Material) -> Result<Entity> {
        let index = gm.index();
        if let Some(&e) = self.materials.get(&index) {
            return Ok(e);
        }
        let m = self.convert_material(gm)?;
        let name = gm
            .name()
            .map_or_else(|| format!("glTF material {index:?}"), str::to_string);
        let e = world.spawn((Name(name), m));
        self.materials.insert(index, e);
        Ok(e)
    }

    /// The glTF metallic-roughness to Whitted mapping of the README.
    fn convert_material(&mut self, gm: &gltf::Material) -> Result<Material> {
        let pbr = gm.pbr_metallic_roughness();
        let [r, g, b, _] = pbr.base_color_factor();
        let base = Vec3::new(r, g, b);
        let metallic = pbr.metallic_factor().clamp(0.0, 1.0);
        let roughness = pbr.roughness_factor().clamp(0.0, 1.0);
        let transmission = gm
            .transmission()
            .map_or(0.0, |t| t.transmission_factor())
            .clamp(0.0, 1.0);
        let ior = gm.ior().unwrap_or(1.5).max(1.0);
        let gloss = (1.0 - roughness) * (1.0 - roughness);
        let albedo_texture = match pbr.base_color_texture() {
            Some(info) => Some(self.texture_ref(
                &info.texture(),
                info.tex_coord(),
                info.texture_transform(),
            )?),
            None => None,
        };
        let emission_texture = match gm.emissive_texture() {
            Some(info) => Some(self.texture_ref(
                &info.texture(),
                info.tex_coord(),
                info.texture_transform(),
            )?),
            None => None,
        };
        let emission = Vec3::from(gm.emissive_factor()) * gm.emissive_strength().unwrap_or(1.0);
        if gm.unlit() {
            return Ok(Material {
                albedo: Albedo::Solid(base),
                albedo_texture: None,
                emission_texture: albedo_texture,
                ambient: 0.0,
                diffuse: 0.0,
                specular: 0.0,
                reflect: Vec3::ZERO,
                emission: base,
                ..Material::default()
            });
        }
        let alpha = (roughness * roughness).max(1e-3);
        let diffuse = (1.0 - transmission) * (1.0 - metallic * gloss);
        Ok(Material {
            albedo: Albedo::Solid(base),
            albedo_texture,
            emission_texture,
            ambient: diffuse,
            diffuse,
            specular: 0.25 * (1.0 - roughness) * (1.0 - transmission),
            shininess: (2.0 / (alpha * alpha) - 2.0).clamp(1.0, 4096.0),
            reflect: if transmission > 0.0 {
                Vec3::ONE
            } else {
                base * (metallic * gloss)
            },
            transmit: base * transmission,
            ior,
            fresnel: transmission > 0.0,
            emission,
        })
    }

    fn texture_ref(
        &mut self,
        texture: &gltf::Texture,
        tex_coord: u32,
        transform: Option<gltf::texture::TextureTransform>,
    ) -> Result<TextureRef> {
        let image = texture.source();
        let (width, height, texels) = self.image(&image)?;
        let sampler = texture.sampler();
        let wrap = |m: gltf::texture::WrappingMode| match m {
            gltf::texture::WrappingMode::ClampToEdge => Wrap::ClampToEdge,
            gltf::texture::WrappingMode::MirroredRepeat => Wrap::MirroredRepeat,
            gltf::texture::WrappingMode::Repeat => Wrap::Repeat,
        };
        let (texcoord, transform) = match transform {
            Some(t) => (
                t.tex_coord().unwrap_or(tex_coord),
                TextureRef::khr_transform(t.offset(), t.rotation(), t.scale()),
            ),
            None => (tex_coord, TextureRef::IDENTITY),
        };
        Ok(TextureRef {
            texture: Arc::new(Texture {
                width,
                height,
                texels,
                wrap_s: wrap(sampler.wrap_s()),
                wrap_t: wrap(sampler.wrap_t()),
            }),
            texcoord,
            transform,
        })
    }

    /// Decodes an image once, sRGB to linear.
    fn image(&mut self, image: &gltf::Image) -> Result<(u32, u32, Arc<[Vec3]>)> {
        if let Some(cached) = self.images.get(&image.index()) {
            return Ok(cached.clone());
        }
        let path = &self.file.path;
        let bytes: Vec<u8> = match image.source() {
            gltf::image::Source::View { view, .. } => {
                let buf = &self.file.buffers[view.buffer().index()];
                buf.get(view.offset()..view.offset() + view.length())
                    .ok_or_else(|| {
                        err(
                            path,
                            format!("image {} lies outside its buffer", image.index()),
                        )
                    })?
                    .to_vec()
            }
            gltf::image::Source::Uri { uri, .. } => {
                resolve_uri(path, path.parent().unwrap_or(Path::new(".")), uri)?
            }
        };
        let decoded = image::load_from_memory(&bytes)
            .map_err(|e| err(path, format!("image {}: {e}", image.index())))?
            .into_rgb8();
        let (w, h) = decoded.dimensions();
        let texels: Arc<[Vec3]> = decoded
            .pixels()
            .map(|p| Vec3::from(p.0.map(|c| srgb_decode(c as f32 / 255.0))))
            .collect();
        self.images.insert(image.index(), (w, h, texels.clone()));
        Ok((w, h, texels))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_and_percent_decoding() {
        assert_eq!(base64_decode("aGVsbG8=").unwrap(), b"hello");
        assert_eq!(base64_decode("aGVsbG8h").unwrap(), b"hello!");
        assert_eq!(base64_decode("AAEC").unwrap(), [0, 1, 2]);
        assert!(base64_decode("a$b=").is_none());
        assert_eq!(
            percent_decode("Box%20With%20Spaces.bin").unwrap(),
            "Box With Spaces.bin"
        );
        assert!(percent_decode("bad%2").is_none());
    }

    #[test]
    fn uris_may_not_escape_the_model_folder() {
        let dir = std::env::temp_dir();
        let f = Path::new("model.gltf");
        for uri in [
            "../secret.bin",
            "a/../../secret.bin",
            "/etc/passwd",
            "http://example.com/x.bin",
        ] {
            let e = resolve_uri(f, &dir, uri).unwrap_err().to_string();
            assert!(
                e.contains("model.gltf")
                    && (e.contains("escapes")
                        || e.contains("absolute")
                        || e.contains("not a file")),
                "{uri}: {e}"
            );
        }
    }
}
