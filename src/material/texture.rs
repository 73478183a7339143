//! Image textures: linear RGB texels, bilinear filtering, glTF wrap modes,
//! and KHR_texture_transform's UV affine map (see [`crate::material`]).

use std::sync::Arc;

use glam::{Vec2, Vec3};

/// How texture coordinates outside [0, 1] wrap (glTF sampler modes).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wrap {
    Repeat,
    ClampToEdge,
    MirroredRepeat,
}

/// A decoded texture, linear RGB (sRGB images are decoded on load).
#[derive(Debug)]
pub struct Texture {
    pub width: u32,
    pub height: u32,
    pub texels: Arc<[Vec3]>,
    /// Linear alpha per texel, when the image has an alpha channel.
    pub alpha: Option<Arc<[f32]>>,
    pub wrap_s: Wrap,
    pub wrap_t: Wrap,
}

impl Texture {
    fn wrap(i: i64, n: u32, mode: Wrap) -> usize {
        let n = n as i64;
        (match mode {
            Wrap::Repeat => i.rem_euclid(n),
            Wrap::ClampToEdge => i.clamp(0, n - 1),
            Wrap::MirroredRepeat => {
                let m = i.rem_euclid(2 * n);
                if m < n { m } else { 2 * n - 1 - m }
            }
        }) as usize
    }

    /// Bilinear lookup at `uv` ((0, 0) the top-left of the image, as glTF).
    pub fn sample(&self, uv: Vec2) -> Vec3 {
        if !uv.is_finite() {
            return Vec3::ZERO;
        }
        self.bilinear(uv, |i| self.texels[i], Vec3::lerp)
    }

    /// Bilinear alpha at `uv`; 1 for an image without alpha.
    pub fn sample_alpha(&self, uv: Vec2) -> f32 {
        match &self.alpha {
            None => 1.0,
            Some(_) if !uv.is_finite() => 0.0,
            Some(a) => self.bilinear(uv, |i| a[i], |p, q, t| p + (q - p) * t),
        }
    }

    #[inline]
    fn bilinear<T: Copy>(
        &self,
        uv: Vec2,
        texel: impl Fn(usize) -> T,
        lerp: impl Fn(T, T, f32) -> T,
    ) -> T {
        let x = uv.x * self.width as f32 - 0.5;
        let y = uv.y * self.height as f32 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let (x0, y0) = (x0 as i64, y0 as i64);
        let at = |i: i64, j: i64| {
            let u = Self::wrap(i, self.width, self.wrap_s);
            let v = Self::wrap(j, self.height, self.wrap_t);
            texel(v * self.width as usize + u)
        };
        let top = lerp(at(x0, y0), at(x0 + 1, y0), fx);
        let bottom = lerp(at(x0, y0 + 1), at(x0 + 1, y0 + 1), fx);
        lerp(top, bottom, fy)
    }
}

/// A texture as a material uses it: which UV set, and the UV transform
/// `u' = m[0] u + m[1] v + m[2]`, `v' = m[3] u + m[4] v + m[5]`.
#[derive(Clone, Debug)]
pub struct TextureRef {
    pub texture: Arc<Texture>,
    pub texcoord: u32,
    pub transform: [f32; 6],
}

impl TextureRef {
    pub const IDENTITY: [f32; 6] = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0];

    /// KHR_texture_transform: `T(offset) * R(rotation) * S(scale)` applied to
    /// `(u, v, 1)`. The rotation turns UVs counter-clockwise as seen in UV
    /// space, whose v axis points down: `R = [[cos, sin], [-sin, cos]]`, the
    /// transpose of the extension's GLSL listing, which is a known erratum
    /// (KhronosGroup/glTF issue 1563; Babylon, three.js, Blender and the
    /// sample model TextureTransformTest all use this form).
    pub fn khr_transform(offset: [f32; 2], rotation: f32, scale: [f32; 2]) -> [f32; 6] {
        let (s, c) = rotation.sin_cos();
        [
            c * scale[0],
            s * scale[1],
            offset[0],
            -s * scale[0],
            c * scale[1],
            offset[1],
        ]
    }

    #[inline]
    pub fn sample(&self, uvs: &[Vec2; 2]) -> Vec3 {
        self.texture.sample(self.texcoords(uvs))
    }

    #[inline]
    pub fn sample_alpha(&self, uvs: &[Vec2; 2]) -> f32 {
        self.texture.sample_alpha(self.texcoords(uvs))
    }

    /// The texture's coordinates at a point with UV sets `uvs`.
    #[inline]
    fn texcoords(&self, uvs: &[Vec2; 2]) -> Vec2 {
        let uv = uvs[(self.texcoord as usize).min(1)];
        let m = &self.transform;
        Vec2::new(
            m[0] * uv.x + m[1] * uv.y + m[2],
            m[3] * uv.x + m[4] * uv.y + m[5],
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn checker() -> Texture {
        // 2x2: black, white / white, black.
        Texture {
            width: 2,
            height: 2,
            texels: vec![Vec3::ZERO, Vec3::ONE, Vec3::ONE, Vec3::ZERO].into(),
            alpha: Some(vec![0.0, 1.0, 0.5, 0.25].into()),
            wrap_s: Wrap::Repeat,
            wrap_t: Wrap::ClampToEdge,
        }
    }

    #[test]
    fn bilinear_hits_texel_centres_and_blends_between() {
        let t = checker();
        assert_eq!(t.sample(Vec2::new(0.25, 0.25)), Vec3::ZERO);
        assert_eq!(t.sample(Vec2::new(0.75, 0.25)), Vec3::ONE);
        assert!(
            (t.sample(Vec2::new(0.5, 0.25)) - Vec3::splat(0.5))
                .abs()
                .max_element()
                < 1e-6
        );
        // Repeat in s: u = 1.25 is u = 0.25.
        assert_eq!(t.sample(Vec2::new(1.25, 0.25)), Vec3::ZERO);
        // Clamp in t: far below the image stays on the last row.
        assert_eq!(t.sample(Vec2::new(0.25, 7.0)), Vec3::ONE);
        // Alpha filters the same way: texel centres, then halfway between
        // 0 and 1 along the top row, and (0.5 + 0.25) / 2 along the bottom.
        assert_eq!(t.sample_alpha(Vec2::new(0.25, 0.25)), 0.0);
        assert_eq!(t.sample_alpha(Vec2::new(0.75, 0.75)), 0.25);
        assert!((t.sample_alpha(Vec2::new(0.5, 0.25)) - 0.5).abs() < 1e-6);
        assert!((t.sample_alpha(Vec2::new(0.5, 0.75)) - 0.375).abs() < 1e-6);
    }

    #[test]
    fn mirrored_repeat_reflects() {
        assert_eq!(Texture::wrap(-1, 4, Wrap::MirroredRepeat), 0);
        assert_eq!(Texture::wrap(4, 4, Wrap::MirroredRepeat), 3);
        assert_eq!(Texture::wrap(5, 4, Wrap::MirroredRepeat), 2);
        assert_eq!(Texture::wrap(9, 4, Wrap::Repeat), 1);
    }

    #[test]
    fn texture_transform_rotates_counter_clockwise_in_v_down_uv_space() {
        let apply = |m: [f32; 6], (u, v): (f32, f32)| {
            (m[0] * u + m[1] * v + m[2], m[3] * u + m[4] * v + m[5])
        };
        // A quarter turn counter-clockwise on the screen, v pointing down:
        // right (1, 0) goes to up (0, -1), and down (0, 1) to right (1, 0).
        let m = TextureRef::khr_transform([0.0, 0.0], std::f32::consts::FRAC_PI_2, [1.0, 1.0]);
        let (u, v) = apply(m, (1.0, 0.0));
        assert!(u.abs() < 1e-6 && (v + 1.0).abs() < 1e-6, "{u} {v}");
        let (u, v) = apply(m, (0.0, 1.0));
        assert!((u - 1.0).abs() < 1e-6 && v.abs() < 1e-6, "{u} {v}");
        // Scale first, then rotate, then offset: (1, 0) scaled by 2 to
        // (2, 0), turned to (0, -2), moved by (0.5, 0) to (0.5, -2).
        let m = TextureRef::khr_transform([0.5, 0.0], std::f32::consts::FRAC_PI_2, [2.0, 1.0]);
        let (u, v) = apply(m, (1.0, 0.0));
        assert!((u - 0.5).abs() < 1e-6 && (v + 2.0).abs() < 1e-6, "{u} {v}");
    }
}
