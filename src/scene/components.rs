//! ECS components. World-space quantities are f64 so that a scene far from
//! the origin keeps its precision until extraction re-centres it on the
//! camera.

use glam::{DAffine3, DQuat, DVec3, Vec2, Vec3, Vec4};

use hecs::Entity;

use crate::light::Light;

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
    /// Per-vertex colours (COLOR_0, linear RGB and alpha), multiplying
    /// albedo and its alpha.
    pub colors: Option<Vec<Vec4>>,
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

/// A light as loaded, in its own frame: world space for a RON light (the
/// animate system turns and moves it from here), its node's frame for a
/// light on a glTF node (an entity with a [`Parent`]: the place system puts
/// it where the node is, every frame). The entity's [`Light`] is the result,
/// in world space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BaseLight(pub Light);

/// A glTF camera: the entity's [`Camera`] sits on its [`Parent`] node,
/// looking down the node's -z with its +y up, placed every frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NodeCamera {
    pub vfov_deg: f64,
}

impl NodeCamera {
    /// The camera on a node whose world transform is `node`.
    pub fn camera(&self, node: &DAffine3) -> Camera {
        let position = node.transform_point3(DVec3::ZERO);
        let forward = node.transform_vector3(DVec3::NEG_Z).normalize();
        let up = node.transform_vector3(DVec3::Y).normalize();
        Camera {
            position,
            look_at: position + forward,
            up,
            vfov_deg: self.vfov_deg,
        }
    }
}

/// A camera still to be aimed at the scene's meshes as posed at the
/// animation's first frame (a glTF file without a camera, rendered on its
/// own). The place system frames it once and removes the mark.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FramingCamera;

/// A directional light still to be aimed from the camera (a glTF file
/// without lights, rendered on its own): once the camera is placed, from
/// above, over the viewer's right shoulder. Removed once aimed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KeyLight;

/// A pinhole camera (CONVENTIONS.md, "Space and camera").
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub position: DVec3,
    pub look_at: DVec3,
    pub up: DVec3,
    pub vfov_deg: f64,
}
