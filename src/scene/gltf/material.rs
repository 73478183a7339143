//! glTF materials to Whitted weights (README, "glTF materials"), their
//! textures and the images behind them, each decoded once.

use std::path::Path;
use std::sync::Arc;

use glam::Vec3;
use hecs::{Entity, World};

use super::read::resolve_uri;
use super::{Image, Importer, MAX_TEXELS, err};
use crate::color::srgb_decode;
use crate::error::Result;
use crate::material::texture::{Texture, TextureRef, Wrap};
use crate::material::{Albedo, AlphaMode, Material};
use crate::scene::components::Name;

impl Importer<'_> {
    pub(super) fn material(&mut self, world: &mut World, gm: &gltf::Material) -> Result<Entity> {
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
        let [r, g, b, base_alpha] = pbr.base_color_factor();
        let alpha_mode = match gm.alpha_mode() {
            gltf::material::AlphaMode::Opaque => AlphaMode::Opaque,
            gltf::material::AlphaMode::Mask => AlphaMode::Mask {
                cutoff: gm.alpha_cutoff().unwrap_or(0.5),
            },
            gltf::material::AlphaMode::Blend => AlphaMode::Blend,
        };
        let base_alpha = base_alpha.clamp(0.0, 1.0);
        let base = Vec3::new(r, g, b);
        let metallic = pbr.metallic_factor().clamp(0.0, 1.0);
        let roughness = pbr.roughness_factor().clamp(0.0, 1.0);
        let transmission = gm
            .transmission()
            .map_or(0.0, |t| t.transmission_factor())
            .clamp(0.0, 1.0);
        let ior = gm.ior().unwrap_or(1.5).max(1.0);
        let gloss = (1.0 - roughness) * (1.0 - roughness);
        let albedo_texture = self.texture_ref(pbr.base_color_texture())?;
        let emission_texture = self.texture_ref(gm.emissive_texture())?;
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
                double_sided: gm.double_sided(),
                alpha: base_alpha,
                alpha_mode,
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
            double_sided: gm.double_sided(),
            alpha: base_alpha,
            alpha_mode,
        })
    }

    /// The texture a material slot names, if any: its image, sampler, UV
    /// set and KHR_texture_transform.
    fn texture_ref(&mut self, info: Option<gltf::texture::Info>) -> Result<Option<TextureRef>> {
        let Some(info) = info else {
            return Ok(None);
        };
        let texture = info.texture();
        let (tex_coord, transform) = (info.tex_coord(), info.texture_transform());
        let image = texture.source();
        let (width, height, texels, alpha) = self.image(&image)?;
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
        Ok(Some(TextureRef {
            texture: Arc::new(Texture {
                width,
                height,
                texels,
                alpha,
                wrap_s: wrap(sampler.wrap_s()),
                wrap_t: wrap(sampler.wrap_t()),
            }),
            texcoord,
            transform,
        }))
    }

    /// Decodes an image once: colour sRGB to linear, alpha (if the image has
    /// it) as it is.
    fn image(&mut self, image: &gltf::Image) -> Result<Image> {
        if let Some(cached) = self.images.get(&image.index()) {
            return Ok(cached.clone());
        }
        let path = &self.file.path;
        // `Image::source` panics on an image with neither a URI nor a
        // buffer view, or a buffer view without a MIME type.
        let json = &self.file.doc.as_json().images[image.index()];
        match (&json.uri, &json.buffer_view, &json.mime_type) {
            (None, None, _) => {
                return Err(err(
                    path,
                    format!("image {} has neither a uri nor a bufferView", image.index()),
                ));
            }
            (_, Some(_), None) => {
                return Err(err(
                    path,
                    format!(
                        "image {} is in a bufferView but has no mimeType",
                        image.index()
                    ),
                ));
            }
            _ => {}
        }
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
        // The size from the header, before anything is decoded: decoded
        // texels take 20 bytes each (linear RGB f32 and alpha).
        let reader = image::ImageReader::new(std::io::Cursor::new(&bytes))
            .with_guessed_format()
            .map_err(|e| err(path, format!("image {}: {e}", image.index())))?;
        let (w, h) = reader
            .into_dimensions()
            .map_err(|e| err(path, format!("image {}: {e}", image.index())))?;
        self.texels += w as u64 * h as u64;
        if self.texels > MAX_TEXELS {
            return Err(err(
                path,
                format!(
                    "image {} ({w}x{h}) takes the file's textures past {MAX_TEXELS} texels (about {} GiB decoded)",
                    image.index(),
                    (MAX_TEXELS * 20) >> 30
                ),
            ));
        }
        let decoded = image::load_from_memory(&bytes)
            .map_err(|e| err(path, format!("image {}: {e}", image.index())))?;
        let alpha: Option<Arc<[f32]>> = decoded.color().has_alpha().then(|| {
            decoded
                .to_rgba8()
                .pixels()
                .map(|p| p.0[3] as f32 / 255.0)
                .collect()
        });
        let decoded = decoded.into_rgb8();
        let (w, h) = decoded.dimensions();
        let texels: Arc<[Vec3]> = decoded
            .pixels()
            .map(|p| Vec3::from(p.0.map(|c| srgb_decode(c as f32 / 255.0))))
            .collect();
        let out = (w, h, texels, alpha);
        self.images.insert(image.index(), out.clone());
        Ok(out)
    }
}
