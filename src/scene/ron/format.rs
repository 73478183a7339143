//! The RON scene schema, exactly as the README documents it. Unknown fields
//! are errors; every field with a sensible default may be left out.

use std::collections::BTreeMap;

use serde::Deserialize;

pub type Rgb = (f32, f32, f32);
pub type Point3 = (f64, f64, f64);

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, rename = "Scene")]
pub struct SceneFile {
    pub camera: CameraDesc,
    #[serde(default)]
    pub render: RenderDesc,
    #[serde(default)]
    pub background: Option<Rgb>,
    #[serde(default)]
    pub ambient_light: Option<Rgb>,
    #[serde(default)]
    pub shadows: Option<crate::light::Shadows>,
    #[serde(default)]
    pub materials: BTreeMap<String, MaterialDesc>,
    #[serde(default)]
    pub lights: Vec<LightDesc>,
    #[serde(default)]
    pub objects: Vec<ObjectDesc>,
    #[serde(default)]
    pub animation: Option<AnimationDesc>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnimationDesc {
    /// Frames per second (default 24).
    #[serde(default)]
    pub fps: Option<f64>,
    /// Default frame range `(start, end)`, end exclusive (default: 0 to the
    /// frame of the last key, inclusive).
    #[serde(default)]
    pub frames: Option<(u32, u32)>,
    pub tracks: Vec<TrackDesc>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackDesc {
    pub target: TargetDesc,
    pub property: PropertyDesc,
    #[serde(default)]
    pub interpolation: Option<crate::scene::animation::Interpolation>,
    /// `(time in seconds, value)`: a triple, or a number for `Vfov`.
    pub keys: Vec<(f64, KeyValueDesc)>,
}

#[derive(Debug, Deserialize)]
pub enum TargetDesc {
    Object(String),
    Light(usize),
    Camera,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
pub enum PropertyDesc {
    Translation,
    /// Degrees about x, then y, then z, like an object's transform.
    Rotation,
    Scale,
    LookAt,
    Vfov,
}

#[derive(Debug, Deserialize)]
#[serde(untagged, expecting = "a triple (x, y, z) or a number")]
pub enum KeyValueDesc {
    Vec3((f64, f64, f64)),
    Scalar(f64),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraDesc {
    pub position: Point3,
    pub look_at: Point3,
    #[serde(default)]
    pub up: Option<Point3>,
    #[serde(default)]
    pub vfov_deg: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RenderDesc {
    pub width: Option<u32>,
    pub height: Option<u32>,
    pub samples_per_pixel: Option<u32>,
    pub max_depth: Option<u32>,
    pub min_weight: Option<f32>,
    pub exposure: Option<ExposureDesc>,
    pub tonemap: Option<crate::color::Tonemap>,
    pub adaptive: Option<AdaptiveDesc>,
    pub bvh_quality: Option<crate::settings::BvhQuality>,
    pub light_samples: Option<u32>,
}

/// `exposure: 0.5` or `exposure: Auto`.
#[derive(Debug, Deserialize)]
#[serde(untagged, expecting = "an exposure scale (a number) or Auto")]
pub enum ExposureDesc {
    Scale(f32),
    Named(AutoDesc),
}

#[derive(Debug, Deserialize)]
pub enum AutoDesc {
    Auto,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AdaptiveDesc {
    pub threshold: Option<f32>,
    pub max_level: Option<u32>,
}

#[derive(Debug, Deserialize)]
#[serde(
    untagged,
    expecting = "a colour (r, g, b) or Checker(size: s, a: (r, g, b), b: (r, g, b))"
)]
pub enum AlbedoDesc {
    Solid(Rgb),
    Texture(TextureDesc),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum TextureDesc {
    Checker { size: f64, a: Rgb, b: Rgb },
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialDesc {
    pub albedo: Option<AlbedoDesc>,
    pub ambient: Option<f32>,
    pub diffuse: Option<f32>,
    pub specular: Option<f32>,
    pub shininess: Option<f32>,
    pub reflect: Option<Rgb>,
    pub transmit: Option<Rgb>,
    pub ior: Option<f32>,
    pub fresnel: Option<bool>,
    pub emission: Option<Rgb>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum LightDesc {
    Directional {
        direction: Point3,
        irradiance: Rgb,
    },
    Point {
        position: Point3,
        intensity: Rgb,
    },
    Spot {
        position: Point3,
        direction: Point3,
        intensity: Rgb,
        #[serde(default)]
        inner_angle_deg: Option<f64>,
        outer_angle_deg: f64,
    },
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectDesc {
    #[serde(default)]
    pub name: Option<String>,
    pub shape: ShapeDesc,
    #[serde(default)]
    pub material: Option<String>,
    #[serde(default)]
    pub transform: TransformDesc,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum ShapeDesc {
    Sphere {
        radius: f32,
    },
    Quad {
        half_size: (f32, f32),
    },
    Plane,
    /// Every mesh of a glTF file's scene, path relative to the RON file.
    Gltf {
        path: String,
        #[serde(default)]
        scene: Option<usize>,
        /// A glTF animation (by name) to play with the scene's animation.
        #[serde(default)]
        animation: Option<String>,
    },
    /// A Wavefront OBJ file (path relative to the RON file), with its MTL
    /// materials unless the object names a material.
    Obj(String),
    /// A PLY file (path relative to the RON file).
    Ply(String),
    Mesh {
        positions: Vec<(f32, f32, f32)>,
        indices: Vec<u32>,
        #[serde(default)]
        normals: Option<Vec<(f32, f32, f32)>>,
    },
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TransformDesc {
    pub translation: Option<Point3>,
    /// Degrees about x, then y, then z: R = Rz Ry Rx.
    pub rotation: Option<Point3>,
    pub scale: Option<Point3>,
}
