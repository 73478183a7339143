//! Wavefront OBJ through `tobj`: every object and group into one mesh
//! (faces triangulated, positions, normals and texture coordinates on one
//! index), MTL materials mapped to Whitted weights. Material libraries
//! must lie inside the OBJ file's folder.

use std::path::Path;

use glam::{Vec2, Vec3};

use super::{MeshFile, err, luminance};
use crate::error::Result;
use crate::material::{Albedo, Material};
use crate::scene::components::MeshGeometry;
use crate::scene::files::{inside_folder, read_inside, read_regular};

/// Reads an OBJ file and the MTL files it names.
pub fn read_obj(path: &Path) -> Result<MeshFile> {
    let file = read_regular(path).map_err(|e| err(path, format!("cannot read: {e}")))?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let options = tobj::LoadOptions {
        single_index: true,
        triangulate: true,
        ignore_points: true,
        ignore_lines: true,
    };
    let refused = std::cell::RefCell::new(Vec::new());
    let (models, materials) =
        tobj::load_obj_buf(&mut std::io::Cursor::new(file), &options, |name: &Path| {
            let name = name.to_string_lossy();
            let rel = inside_folder(&name).map_err(|why| {
                refused
                    .borrow_mut()
                    .push(format!("material library `{name}` {why}"));
                tobj::LoadError::OpenFileFailed
            })?;
            let bytes = read_inside(dir, &rel).map_err(|why| {
                refused
                    .borrow_mut()
                    .push(format!("material library `{name}`: {why}"));
                tobj::LoadError::OpenFileFailed
            })?;
            tobj::load_mtl_buf(&mut std::io::Cursor::new(bytes))
        })
        .map_err(|e| err(path, format!("not a readable OBJ file: {e}")))?;
    if let Some(why) = refused.borrow().first() {
        return Err(err(path, why.clone()));
    }
    let mut warnings = Vec::new();
    let mtl = materials.unwrap_or_else(|e| {
        warnings.push(format!(
            "{}: its material library cannot be read ({e}); default materials used",
            path.display()
        ));
        Vec::new()
    });
    let mut g = MeshGeometry::default();
    let (mut normals, mut uvs, mut slots) = (Vec::new(), Vec::new(), Vec::new());
    let (mut any_normals, mut any_uvs) = (false, false);
    let default_slot = mtl.len() as u32;
    let mut uses_default = false;
    for model in &models {
        let m = &model.mesh;
        let base = g.positions.len() as u32;
        let n = m.positions.len() / 3;
        g.positions.extend(
            m.positions
                .chunks_exact(3)
                .map(|p| Vec3::new(p[0], p[1], p[2])),
        );
        if m.normals.len() == 3 * n {
            any_normals = true;
            normals.extend(
                m.normals
                    .chunks_exact(3)
                    .map(|p| Vec3::new(p[0], p[1], p[2])),
            );
        } else {
            normals.extend(std::iter::repeat_n(Vec3::ZERO, n));
        }
        if m.texcoords.len() == 2 * n {
            any_uvs = true;
            // OBJ's v points up; glTF's (and the textures') down.
            uvs.extend(
                m.texcoords
                    .chunks_exact(2)
                    .map(|t| Vec2::new(t[0], 1.0 - t[1])),
            );
        } else {
            uvs.extend(std::iter::repeat_n(Vec2::ZERO, n));
        }
        let slot = match m.material_id {
            Some(id) if id < mtl.len() => id as u32,
            _ => {
                uses_default = true;
                default_slot
            }
        };
        let tris = m.indices.len() / 3;
        g.indices.extend(
            m.indices
                .chunks_exact(3)
                .map(|t| [t[0] + base, t[1] + base, t[2] + base]),
        );
        slots.extend(std::iter::repeat_n(slot, tris));
    }
    g.normals = any_normals.then_some(normals);
    g.uvs = [any_uvs.then_some(uvs), None];
    let mut materials: Vec<Material> = mtl
        .iter()
        .map(|m| convert(m, path, &mut warnings))
        .collect();
    if !materials.is_empty() {
        if uses_default {
            materials.push(Material::default());
        }
        g.slots = (materials.len() > 1).then_some(slots);
    }
    Ok(MeshFile {
        geometry: g,
        materials,
        warnings,
    })
}

/// MTL to Whitted: Kd the albedo, Ks's luminance the highlight weight, Ns
/// its exponent, Ke the emission. Textures are not read.
fn convert(m: &tobj::Material, path: &Path, warnings: &mut Vec<String>) -> Material {
    let rgb =
        |c: Option<[f32; 3]>, d: f32| c.map_or(Vec3::splat(d), |c| Vec3::from(c).max(Vec3::ZERO));
    if m.diffuse_texture.is_some() || m.normal_texture.is_some() {
        warnings.push(format!(
            "{}: material \"{}\": textures are not read",
            path.display(),
            m.name
        ));
    }
    let emission = rgb(m.emissive, 0.0);
    Material {
        albedo: Albedo::Solid(rgb(m.diffuse, 0.8)),
        specular: luminance(rgb(m.specular, 0.0)).min(1.0),
        shininess: m.shininess.unwrap_or(32.0).clamp(1.0, 4096.0),
        emission: if emission.is_finite() {
            emission
        } else {
            Vec3::ZERO
        },
        ..Material::default()
    }
}
