//! ECS components. World-space quantities are f64 so that a scene far from
//! the origin keeps its precision until extraction re-centres it on the
//! camera.

use glam::{DAffine3, DQuat, DVec3, Vec2, Vec3};

use crate::render::texture::TextureRef;
use hecs::Entity;

/// A user-visible name, for messages and statistics.
#[derive(Clone, Debug)]
pub struct Name(pub String);

/// Local transform relative to the parent (or the world).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    pub translation: DVec3,
    pub rotation: DQuat,
    pub scale: DVec3,
}

impl Default for Transform {
    fn default() -> Self {
        Self {
            translation: DVec3::ZERO,
            rotation: DQuat::IDENTITY,
            scale: DVec3::ONE,
        }
    }
}

impl Transform {
    pub fn to_affine(&self) -> DAffine3 {
        DAffine3::from_scale_rotation_translation(self.scale, self.rotation, self.translation)
    }
}

/// Object-to-world transform, written by `propagate_transforms`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GlobalTransform(pub DAffine3);

/// Transform hierarchy link: this entity's `Transform` is relative to the
/// parent's `GlobalTransform`.
#[derive(Clone, Copy, Debug)]
pub struct Parent(pub Entity);

/// What an object's surface is, in its local frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// Centred at the local origin.
    Sphere { radius: f32 },
    /// `|x| <= half_x, |z| <= half_z` in the plane `y = 0`, normal +y.
    Quad { half_x: f32, half_z: f32 },
    /// The plane `y = 0`, normal +y.
    Plane,
    /// A triangle mesh: the entity holding its [`MeshGeometry`].
    Mesh(Entity),
}

/// Triangles in a mesh's local frame, counter-clockwise front faces.
#[derive(Clone, Debug, Default)]
pub struct MeshGeometry {
    pub positions: Vec<Vec3>,
    /// Per-vertex normals, or `None` for flat shading.
    pub normals: Option<Vec<Vec3>>,
    pub indices: Vec<[u32; 3]>,
    /// Per-vertex texture coordinates, sets 0 and 1 (TEXCOORD_0/1).
    pub uvs: [Option<Vec<Vec2>>; 2],
    /// Per-vertex colours (COLOR_0, linear RGB), multiplying albedo.
    pub colors: Option<Vec<Vec3>>,
    /// Per-triangle material slot (index into the instance's
    /// `MaterialSlots`); `None` means slot 0 for every triangle.
    pub slots: Option<Vec<u32>>,
}

/// Materials of a multi-material instance, by slot; an instance without it
/// uses its `MaterialRef` for every triangle.
#[derive(Clone, Debug)]
pub struct MaterialSlots(pub Vec<Entity>);

/// The material entity an object is made of.
#[derive(Clone, Copy, Debug)]
pub struct MaterialRef(pub Entity);

/// Surface colour.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Albedo {
    Solid(Vec3),
    /// `a` where `floor(x / size) + floor(z / size)` is even (world x, z),
    /// else `b`.
    Checker {
        size: f64,
        a: Vec3,
        b: Vec3,
    },
}

/// Whitted material weights (CONVENTIONS.md, "The Whitted model").
#[derive(Clone, Debug)]
pub struct Material {
    pub albedo: Albedo,
    /// Multiplies `albedo` (a glTF baseColorTexture).
    pub albedo_texture: Option<TextureRef>,
    /// Multiplies `emission` (a glTF emissiveTexture).
    pub emission_texture: Option<TextureRef>,
    /// ka: weight of `albedo * ambient_light`.
    pub ambient: f32,
    /// kd: weight of Lambert direct lighting.
    pub diffuse: f32,
    /// Weight of the Blinn-Phong highlight from each light.
    pub specular: f32,
    pub shininess: f32,
    /// kr (with `fresnel`: a tint on F).
    pub reflect: Vec3,
    /// kt (with `fresnel`: a tint on 1 - F).
    pub transmit: Vec3,
    pub ior: f32,
    pub fresnel: bool,
    pub emission: Vec3,
}

impl Default for Material {
    fn default() -> Self {
        Self {
            albedo: Albedo::Solid(Vec3::splat(0.8)),
            albedo_texture: None,
            emission_texture: None,
            ambient: 1.0,
            diffuse: 1.0,
            specular: 0.0,
            shininess: 32.0,
            reflect: Vec3::ZERO,
            transmit: Vec3::ZERO,
            ior: 1.5,
            fresnel: false,
            emission: Vec3::ZERO,
        }
    }
}

impl Material {
    pub fn emits(&self) -> bool {
        self.emission != Vec3::ZERO
    }
    pub fn reflects(&self) -> bool {
        self.reflect != Vec3::ZERO
    }
    pub fn transmits(&self) -> bool {
        self.transmit != Vec3::ZERO
    }
    /// Whether lights shade this surface at all (Lambert or highlight).
    pub fn is_lit(&self) -> bool {
        self.diffuse > 0.0 || self.specular > 0.0
    }
}

/// A light, in world space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Light {
    /// `direction` is the unit direction the light travels.
    Directional {
        direction: DVec3,
        irradiance: Vec3,
    },
    Point {
        position: DVec3,
        intensity: Vec3,
    },
    /// KHR_lights_punctual falloff between the two cone cosines.
    Spot {
        position: DVec3,
        direction: DVec3,
        intensity: Vec3,
        cos_inner: f32,
        cos_outer: f32,
    },
}

impl Light {
    /// The light moved by `m`: positions transformed, directions turned
    /// (and renormalised).
    pub fn transformed(&self, m: &DAffine3) -> Light {
        let turn = |d: DVec3| m.transform_vector3(d).try_normalize().unwrap_or(d);
        match *self {
            Light::Directional {
                direction,
                irradiance,
            } => Light::Directional {
                direction: turn(direction),
                irradiance,
            },
            Light::Point {
                position,
                intensity,
            } => Light::Point {
                position: m.transform_point3(position),
                intensity,
            },
            Light::Spot {
                position,
                direction,
                intensity,
                cos_inner,
                cos_outer,
            } => Light::Spot {
                position: m.transform_point3(position),
                direction: turn(direction),
                intensity,
                cos_inner,
                cos_outer,
            },
        }
    }

    pub fn power(&self) -> Vec3 {
        match *self {
            Light::Directional { irradiance, .. } => irradiance,
            Light::Point { intensity, .. } | Light::Spot { intensity, .. } => intensity,
        }
    }
}

/// A light as loaded, before animation turned it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BaseLight(pub Light);

/// A pinhole camera (CONVENTIONS.md, "Space and camera").
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub position: DVec3,
    pub look_at: DVec3,
    pub up: DVec3,
    pub vfov_deg: f64,
}
