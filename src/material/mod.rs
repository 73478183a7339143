//! Materials and textures: Whitted's weights for a surface, and the image
//! textures that modulate them. A shared leaf: the loaders build these, the
//! renderer reads them, and neither side owns them.

pub mod texture;

use glam::Vec3;

use texture::TextureRef;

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

/// How a surface's alpha (glTF's baseColor alpha) is used.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AlphaMode {
    /// Alpha is ignored.
    Opaque,
    /// Where alpha is below the cutoff there is no surface, for every ray.
    Mask { cutoff: f32 },
    /// The surface covers `alpha` of what it is in front of: it shades
    /// with weight alpha and lets 1 - alpha of the light behind through,
    /// unbent. Shadow rays are still blocked (every surface is opaque to
    /// them, CONVENTIONS.md).
    Blend,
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
    /// Whether the back side is seen. A single-sided surface (a glTF
    /// material without `doubleSided`) is invisible from behind to camera,
    /// reflection and refraction rays, unless it transmits (a dielectric's
    /// back side is where refracted light leaves it); it still casts
    /// shadows from both sides.
    pub double_sided: bool,
    /// Alpha factor (glTF baseColorFactor's alpha), times the albedo
    /// texture's alpha and the vertex alpha.
    pub alpha: f32,
    pub alpha_mode: AlphaMode,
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
            double_sided: true,
            alpha: 1.0,
            alpha_mode: AlphaMode::Opaque,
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
    /// Whether some hits on this material do not count (alpha below its
    /// cutoff), for every ray.
    pub fn masks(&self) -> bool {
        matches!(self.alpha_mode, AlphaMode::Mask { .. })
    }
    /// Whether rays other than shadow rays ignore the back side.
    pub fn culls_back_faces(&self) -> bool {
        !self.double_sided && !self.transmits()
    }
    /// Whether lights shade this surface at all (Lambert or highlight).
    pub fn is_lit(&self) -> bool {
        self.diffuse > 0.0 || self.specular > 0.0
    }
}
