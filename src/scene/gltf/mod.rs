//! glTF 2.0 import: a file's default scene (or a chosen one) into the hecs
//! world, as a hierarchy of node entities under a root, one mesh entity per
//! glTF mesh (so one BLAS, however many nodes use it), its materials mapped
//! to Whitted weights (README, "glTF materials"), its KHR_lights_punctual
//! lights and its perspective cameras.
//!
//! Buffers and images are resolved here, not by the `gltf` crate: data URIs
//! are base64-decoded, other URIs percent-decoded and required to stay
//! inside the model's own folder.
//!
//! Files: `read` (the container and URIs), `nodes` (hierarchy,
//! instancing, cameras, lights), `mesh`, `material` (materials,
//! textures, images), `animation`.

mod accessors;
mod animation;
mod material;
mod mesh;
mod nodes;
mod read;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{DAffine3, Vec3};
use hecs::{Entity, World};

use crate::error::{Error, Result};
use crate::light::Light;
use crate::scene::components::{BaseLight, GlobalTransform, Parent};

pub use animation::gltf_animation;
pub use read::read_gltf;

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

/// What an import found besides geometry, for the caller to place.
#[derive(Default)]
pub struct Imported {
    /// Perspective cameras, in file order.
    pub cameras: Vec<GltfCamera>,
    /// Lights: node entity and the light as if the node were the identity.
    pub lights: Vec<(Entity, Light)>,
    /// Entities holding a mesh instance.
    pub instances: Vec<Entity>,
    /// glTF node index -> its entity.
    pub nodes: HashMap<usize, Entity>,
    pub warnings: Vec<String>,
}

/// A perspective camera found on a node.
#[derive(Clone, Copy, Debug)]
pub struct GltfCamera {
    pub node: Entity,
    /// Vertical field of view, radians.
    pub yfov: f64,
    pub aspect_ratio: Option<f64>,
    /// The node's world transform in the file's rest pose (before any
    /// animation), for checking the camera at load.
    pub rest: DAffine3,
}

/// Spawns the lights an import found as entities under their nodes: each
/// holds the light in its node's frame ([`BaseLight`]), and the place
/// system puts its world-space [`Light`] where the node is, every frame.
pub fn spawn_lights(world: &mut World, lights: &[(Entity, Light)]) {
    for &(node, light) in lights {
        world.spawn((light, BaseLight(light), Parent(node)));
    }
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
        spawned: 0,
        texels: 0,
        out: Imported::default(),
    };
    let rest = world
        .get::<&GlobalTransform>(root)
        .map_or(DAffine3::IDENTITY, |g| g.0);
    for node in gscene.nodes() {
        importer.node(world, &node, (root, rest), 0)?;
    }
    Ok(importer.out)
}

/// A decoded image: width, height, linear RGB texels and alpha, if any.
type Image = (u32, u32, Arc<[Vec3]>, Option<Arc<[f32]>>);

/// One import's state: what has been spawned so far, so each glTF mesh,
/// material and image is converted once.
struct Importer<'a> {
    file: &'a GltfFile,
    /// glTF mesh index -> (mesh entity, its materials by slot).
    meshes: HashMap<usize, (Entity, Vec<Entity>)>,
    materials: HashMap<Option<usize>, Entity>,
    images: HashMap<usize, Image>,
    material_override: Option<Entity>,
    /// Texels of the images decoded so far.
    texels: u64,
    /// Node entities spawned so far: a node graph that lists a child under
    /// several parents (a DAG) spawns it once per path.
    spawned: usize,
    out: Imported,
}

/// Most texels the images of one file may decode to (about 5 GiB).
pub const MAX_TEXELS: u64 = 1 << 28;

/// Most node entities one import may spawn, counting every path through a
/// graph that shares children.
pub const MAX_NODE_INSTANCES: usize = 1_000_000;
