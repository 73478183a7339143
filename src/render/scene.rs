//! `RenderScene`: the flat, read-only frame data every hot loop reads.
//!
//! Positions are relative to `origin` (the camera, a floating origin) and in
//! f32; the ECS world is never touched while rays are in flight. This is
//! the whole interface between the systems, which fill it in, and the
//! renderer, which only reads it.

use std::sync::Arc;

use glam::{Affine3A, DVec3, Mat3A, Vec2, Vec3, Vec3A, Vec4};
use obvhs::aabb::Aabb;
use obvhs::cwbvh::CwBvh;

pub use crate::light::RenderLight;
use crate::material::Material;

/// A mesh's bottom-level acceleration structure, built once per mesh and
/// shared by every instance of it.
#[derive(Debug)]
pub struct Blas {
    pub bvh: CwBvh,
    /// Triangle vertices in BVH primitive order (local space).
    pub triangles: Vec<[Vec3A; 3]>,
    /// Vertex normals in the same order, when the mesh has them.
    pub normals: Option<Vec<[Vec3A; 3]>>,
    /// Texture coordinates, sets 0 and 1, in the same order.
    pub uvs: [Option<Vec<[Vec2; 3]>>; 2],
    /// Vertex colours (RGB and alpha) in the same order.
    pub colors: Option<Vec<[Vec4; 3]>>,
    /// Material slot per triangle in the same order (`None`: all slot 0).
    pub slots: Option<Vec<u32>>,
    pub bounds: Aabb,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum InstanceShape {
    Sphere {
        radius: f32,
    },
    Quad {
        half_x: f32,
        half_z: f32,
    },
    Plane,
    /// Index into `RenderScene::meshes`.
    Mesh(u32),
}

#[derive(Clone, Copy, Debug)]
pub struct Instance {
    pub shape: InstanceShape,
    /// Local to render space (world minus `origin`).
    pub to_world: Affine3A,
    pub to_local: Affine3A,
    /// Inverse transpose of `to_world`'s linear part, for normals.
    pub normal_to_world: Mat3A,
    /// First of this instance's entries in `RenderScene::material_slots`.
    pub materials: u32,
    /// How many slots it has (at least 1).
    pub material_count: u32,
    /// Whether some slot's material decides per triangle hit whether the
    /// hit counts (back-face culling, alpha masks); without it every hit
    /// counts.
    pub filtered: bool,
}

/// Camera basis for CONVENTIONS' ray formula, scaled by the field of view:
/// `d = normalize(forward + (2s - 1) right + (1 - 2t) up)`.
#[derive(Clone, Copy, Debug)]
pub struct CameraRays {
    pub forward: Vec3A,
    /// `tan(vfov / 2) * (W / H) * r`.
    pub right: Vec3A,
    /// `tan(vfov / 2) * u`.
    pub up: Vec3A,
}

pub struct RenderScene {
    /// World position of render space's origin (the camera position).
    pub origin: DVec3,
    pub camera: CameraRays,
    /// Bounded instances first, in TLAS primitive order, then unbounded ones.
    pub instances: Vec<Instance>,
    /// How many of `instances` the TLAS holds.
    pub bounded_count: u32,
    pub tlas: CwBvh,
    pub meshes: Vec<Arc<Blas>>,
    pub materials: Vec<Material>,
    /// Per instance slot: an index into `materials`.
    pub material_slots: Vec<u32>,
    /// Lights with power, in render space (the plan drops the others).
    pub lights: Vec<RenderLight>,
    pub background: Vec3,
    pub ambient_light: Vec3,
    /// Whether the plan has a shadow wave: some lit surface and some light
    /// with power. Without it, shading asks no point-like light.
    pub shadows: bool,
    /// Emissive objects as area lights (empty unless the plan has an
    /// area-light wave: some lit surface and some emitter).
    pub area_lights: AreaLights,
    /// Shadow rays pass through transmissive surfaces, attenuated by kt
    /// (CONVENTIONS.md, the opt-in tinted shadows), instead of stopping.
    pub transmissive_shadows: bool,
}

/// One emitting primitive, in render space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EmitterShape {
    /// Ordered so that `(v1 - v0) x (v2 - v0)` points to the emitting side.
    Triangle([Vec3A; 3]),
    /// Emits outward.
    Sphere { center: Vec3A, radius: f32 },
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Emitter {
    pub shape: EmitterShape,
    /// Le (a textured emitter: its texture's mean over the triangle).
    pub radiance: Vec3,
}

impl Emitter {
    fn bounds(&self) -> (Vec3A, Vec3A) {
        match self.shape {
            EmitterShape::Triangle([a, b, c]) => (a.min(b).min(c), a.max(b).max(c)),
            EmitterShape::Sphere { center, radius } => (center - radius, center + radius),
        }
    }
}

/// A node of an area light's binary BVH over its emitters: a leaf when
/// `count > 0` (emitters `first..first + count`), else an inner node whose
/// children are the next node and `first`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EmitterNode {
    pub min: Vec3A,
    pub max: Vec3A,
    pub first: u32,
    pub count: u32,
    /// How many emitters lie below this node.
    pub size: u32,
    /// The largest channel of any emitter's radiance below it.
    pub radiance_max: f32,
}

/// One emissive object: its emitters and their tree.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AreaLight {
    /// Root in `AreaLights::nodes`.
    pub root: u32,
    /// How many emitters it has.
    pub size: u32,
}

/// Every area light of a frame, flat.
#[derive(Clone, Debug, Default)]
pub struct AreaLights {
    pub lights: Vec<AreaLight>,
    pub emitters: Vec<Emitter>,
    pub nodes: Vec<EmitterNode>,
    /// Shadow rays per area light per lit hit (`light_samples`).
    pub samples: u32,
    /// The share of the bound at a hit below which a light, or a part of
    /// one, is skipped (`min_weight`): see `render::emitters`.
    pub cutoff: f32,
}

/// Emitters per leaf of an area light's tree.
const LEAF_SIZE: usize = 4;

impl AreaLights {
    /// Adds one emissive object; `emitters` is reordered into its tree.
    pub fn push(&mut self, mut emitters: Vec<Emitter>) {
        if emitters.is_empty() {
            return;
        }
        let base = self.emitters.len();
        let root = self.nodes.len() as u32;
        let size = emitters.len() as u32;
        self.build(&mut emitters, base);
        self.emitters.extend(emitters);
        self.lights.push(AreaLight { root, size });
    }

    /// Builds the subtree over `items` (to be stored from `base` on) by
    /// median splits on the widest centroid axis.
    fn build(&mut self, items: &mut [Emitter], base: usize) {
        let (mut min, mut max) = (Vec3A::INFINITY, Vec3A::NEG_INFINITY);
        let (mut cmin, mut cmax) = (Vec3A::INFINITY, Vec3A::NEG_INFINITY);
        let mut radiance_max = 0.0f32;
        for e in items.iter() {
            let (lo, hi) = e.bounds();
            min = min.min(lo);
            max = max.max(hi);
            let c = (lo + hi) * 0.5;
            cmin = cmin.min(c);
            cmax = cmax.max(c);
            radiance_max = radiance_max.max(e.radiance.max_element());
        }
        let index = self.nodes.len();
        self.nodes.push(EmitterNode {
            min,
            max,
            first: base as u32,
            count: items.len() as u32,
            size: items.len() as u32,
            radiance_max,
        });
        if items.len() <= LEAF_SIZE {
            return;
        }
        let extent = cmax - cmin;
        let axis = if extent.x >= extent.y && extent.x >= extent.z {
            0
        } else if extent.y >= extent.z {
            1
        } else {
            2
        };
        let mid = items.len() / 2;
        let key = |e: &Emitter| {
            let (lo, hi) = e.bounds();
            (lo + hi)[axis]
        };
        items.select_nth_unstable_by(mid, |a, b| key(a).total_cmp(&key(b)));
        let (left, right) = items.split_at_mut(mid);
        self.build(left, base);
        let right_index = self.nodes.len() as u32;
        self.build(right, base + mid);
        let node = &mut self.nodes[index];
        node.first = right_index;
        node.count = 0;
    }
}
