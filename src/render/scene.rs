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
    /// with power. Without it, shading asks for no light at all.
    pub shadows: bool,
}
