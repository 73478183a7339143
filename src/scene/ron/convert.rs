//! Conversion of each checked item of a RON scene into what the world
//! holds: render settings, the camera, materials, lights, transforms and
//! shapes.

use glam::{DQuat, DVec3, EulerRot, Vec3};
use hecs::World;

use super::format::*;
use super::locate::Locus;
use super::validate::Validator;
use crate::error::Result;
use crate::light::Light;
use crate::material::{Albedo, Material};
use crate::scene::components::{Camera, MeshGeometry, Shape, Transform};
use crate::settings::{Adaptive, Exposure, RenderSettings};

impl Validator<'_> {
    pub fn settings(&self, r: &RenderDesc) -> Result<RenderSettings> {
        let d = RenderSettings::default();
        let s = RenderSettings {
            width: r.width.unwrap_or(d.width),
            height: r.height.unwrap_or(d.height),
            samples_per_pixel: r.samples_per_pixel.unwrap_or(d.samples_per_pixel),
            max_depth: r.max_depth.unwrap_or(d.max_depth),
            min_weight: r.min_weight.unwrap_or(d.min_weight),
            exposure: match r.exposure {
                None => d.exposure,
                Some(ExposureDesc::Scale(e)) => Exposure::Fixed(e),
                Some(ExposureDesc::Named(AutoDesc::Auto)) => Exposure::Auto,
            },
            tonemap: r.tonemap.unwrap_or(d.tonemap),
            adaptive: r.adaptive.as_ref().map(|a| {
                let def = Adaptive::default();
                Adaptive {
                    threshold: a.threshold.unwrap_or(def.threshold),
                    max_level: a.max_level.unwrap_or(def.max_level),
                }
            }),
            bvh_quality: r.bvh_quality.unwrap_or_default(),
            light_samples: r.light_samples.unwrap_or(d.light_samples),
        };
        s.validate().map_err(|m| {
            let field = [
                "width",
                "height",
                "samples_per_pixel",
                "max_depth",
                "min_weight",
                "light_samples",
                "exposure",
            ]
            .into_iter()
            .find(|f| m.contains(f))
            // Only the image-size message names no field.
            .unwrap_or("width");
            self.err(Locus::Section("render"), field, m)
        })?;
        Ok(s)
    }

    pub fn camera(&self, c: &CameraDesc) -> Result<Camera> {
        let l = Locus::Section("camera");
        let position = self.vec3(l, "position", c.position)?;
        let look_at = self.vec3(l, "look_at", c.look_at)?;
        let up = match c.up {
            Some(u) => self.direction(l, "up", u)?,
            None => DVec3::Y,
        };
        let vfov_deg = self.finite(l, "vfov_deg", c.vfov_deg.unwrap_or(40.0))?;
        if !(vfov_deg > 0.0 && vfov_deg < 180.0) {
            return Err(self.err(l, "vfov_deg", format!("{vfov_deg} must be in (0, 180)")));
        }
        let forward = look_at - position;
        if !(forward.length() > 0.0) {
            return Err(self.err(l, "look_at", "look_at coincides with position"));
        }
        if forward.normalize().cross(up).length() < 1e-9 {
            return Err(self.err(l, "up", "up is parallel to the viewing direction"));
        }
        Ok(Camera {
            position,
            look_at,
            up,
            vfov_deg,
        })
    }

    pub fn material(&self, name: &str, m: &MaterialDesc) -> Result<Material> {
        let l = Locus::Material(name);
        let albedo = match &m.albedo {
            None => Albedo::Solid(Vec3::splat(0.8)),
            Some(AlbedoDesc::Solid(c)) => Albedo::Solid(self.colour(l, "albedo", *c)?),
            Some(AlbedoDesc::Texture(TextureDesc::Checker { size, a, b })) => {
                let size = self.finite(l, "albedo.size", *size)?;
                if !(size > 0.0) {
                    return Err(self.err(l, "albedo.size", format!("{size} must be > 0")));
                }
                Albedo::Checker {
                    size,
                    a: self.colour(l, "albedo.a", *a)?,
                    b: self.colour(l, "albedo.b", *b)?,
                }
            }
        };
        let transmit = match m.transmit {
            Some(c) => self.weight(l, "transmit", c)?,
            None => Vec3::ZERO,
        };
        let fresnel = m.fresnel.unwrap_or(false);
        let diffuse = match m.diffuse {
            Some(kd) => self.non_negative(l, "diffuse", kd)?,
            // A transmissive material gets no direct light unless asked.
            None if transmit != Vec3::ZERO => 0.0,
            None => 1.0,
        };
        let ambient = match m.ambient {
            Some(ka) => self.non_negative(l, "ambient", ka)?,
            None => diffuse,
        };
        let reflect = match m.reflect {
            Some(c) => self.weight(l, "reflect", c)?,
            // With Fresnel on, reflection is weighted by F, untinted.
            None if fresnel => Vec3::ONE,
            None => Vec3::ZERO,
        };
        let ior = m.ior.unwrap_or(1.5);
        self.finite(l, "ior", ior as f64)?;
        if !(ior >= 1.0) {
            return Err(self.err(l, "ior", format!("{ior} must be >= 1")));
        }
        let shininess = self.positive(l, "shininess", m.shininess.unwrap_or(32.0))?;
        Ok(Material {
            albedo,
            albedo_texture: None,
            emission_texture: None,
            ambient,
            diffuse,
            specular: self.non_negative(l, "specular", m.specular.unwrap_or(0.0))?,
            shininess,
            reflect,
            transmit,
            ior,
            fresnel,
            emission: match m.emission {
                Some(c) => self.colour(l, "emission", c)?,
                None => Vec3::ZERO,
            },
            double_sided: true,
            ..Material::default()
        })
    }

    pub fn light(&self, i: usize, desc: &LightDesc) -> Result<Light> {
        let l = Locus::Light(i);
        Ok(match *desc {
            LightDesc::Directional {
                direction,
                irradiance,
            } => Light::Directional {
                direction: self.direction(l, "direction", direction)?,
                irradiance: self.colour(l, "irradiance", irradiance)?,
            },
            LightDesc::Point {
                position,
                intensity,
            } => Light::Point {
                position: self.vec3(l, "position", position)?,
                intensity: self.colour(l, "intensity", intensity)?,
            },
            LightDesc::Spot {
                position,
                direction,
                intensity,
                inner_angle_deg,
                outer_angle_deg,
            } => {
                let outer = self.finite(l, "outer_angle_deg", outer_angle_deg)?;
                if !(outer > 0.0 && outer <= 90.0) {
                    return Err(self.err(
                        l,
                        "outer_angle_deg",
                        format!("{outer} must be in (0, 90]"),
                    ));
                }
                let inner = self.finite(l, "inner_angle_deg", inner_angle_deg.unwrap_or(0.0))?;
                if !(inner >= 0.0 && inner < outer) {
                    return Err(self.err(
                        l,
                        "inner_angle_deg",
                        format!("{inner} must be in [0, outer_angle_deg = {outer})"),
                    ));
                }
                Light::Spot {
                    position: self.vec3(l, "position", position)?,
                    direction: self.direction(l, "direction", direction)?,
                    intensity: self.colour(l, "intensity", intensity)?,
                    cos_inner: inner.to_radians().cos() as f32,
                    cos_outer: outer.to_radians().cos() as f32,
                }
            }
        })
    }

    pub fn transform(&self, l: Locus, t: &TransformDesc) -> Result<Transform> {
        let translation = match t.translation {
            Some(p) => self.vec3(l, "transform.translation", p)?,
            None => DVec3::ZERO,
        };
        let rotation = match t.rotation {
            Some(r) => {
                let r = self.vec3(l, "transform.rotation", r)?;
                // R = Rz Ry Rx: x is applied first.
                DQuat::from_euler(
                    EulerRot::ZYX,
                    r.z.to_radians(),
                    r.y.to_radians(),
                    r.x.to_radians(),
                )
            }
            None => DQuat::IDENTITY,
        };
        let scale = match t.scale {
            Some(s) => {
                let s = self.vec3(l, "transform.scale", s)?;
                if s.x == 0.0 || s.y == 0.0 || s.z == 0.0 {
                    return Err(self.err(
                        l,
                        "transform.scale",
                        "a zero scale component makes the object degenerate",
                    ));
                }
                s
            }
            None => DVec3::ONE,
        };
        Ok(Transform {
            translation,
            rotation,
            scale,
        })
    }

    pub fn shape(&self, l: Locus, s: &ShapeDesc, world: &mut World) -> Result<Shape> {
        Ok(match s {
            ShapeDesc::Sphere { radius } => Shape::Sphere {
                radius: self.positive(l, "radius", *radius)?,
            },
            ShapeDesc::Quad { half_size } => Shape::Quad {
                half_x: self.positive(l, "half_size", half_size.0)?,
                half_z: self.positive(l, "half_size", half_size.1)?,
            },
            ShapeDesc::Plane => Shape::Plane,
            ShapeDesc::Gltf { .. } | ShapeDesc::Obj(_) | ShapeDesc::Ply(_) => {
                unreachable!("file shapes are spawned by spawn.rs")
            }
            ShapeDesc::Mesh {
                positions,
                indices,
                normals,
            } => {
                let positions = positions
                    .iter()
                    .map(|p| {
                        self.vec3(l, "positions", (p.0 as f64, p.1 as f64, p.2 as f64))
                            .map(|v| v.as_vec3())
                    })
                    .collect::<Result<Vec<_>>>()?;
                if indices.is_empty() || indices.len() % 3 != 0 {
                    return Err(self.err(
                        l,
                        "indices",
                        format!(
                            "{} indices: need a non-zero multiple of 3 (three per triangle)",
                            indices.len()
                        ),
                    ));
                }
                if let Some(&bad) = indices.iter().find(|&&i| i as usize >= positions.len()) {
                    return Err(self.err(
                        l,
                        "indices",
                        format!(
                            "index {bad} is out of range: there are {} positions",
                            positions.len()
                        ),
                    ));
                }
                let normals = match normals {
                    None => None,
                    Some(n) => {
                        if n.len() != positions.len() {
                            return Err(self.err(
                                l,
                                "normals",
                                format!(
                                    "{} normals for {} positions: need one per position",
                                    n.len(),
                                    positions.len()
                                ),
                            ));
                        }
                        Some(
                            n.iter()
                                .map(|p| {
                                    self.vec3(l, "normals", (p.0 as f64, p.1 as f64, p.2 as f64))
                                        .map(|v| v.as_vec3())
                                })
                                .collect::<Result<Vec<_>>>()?,
                        )
                    }
                };
                let geometry = MeshGeometry {
                    positions,
                    normals,
                    indices: indices
                        .chunks_exact(3)
                        .map(|c| [c[0], c[1], c[2]])
                        .collect(),
                    ..Default::default()
                };
                Shape::Mesh(world.spawn((geometry,)))
            }
        })
    }
}
