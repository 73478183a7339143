//! Meshes as users have them: Wavefront OBJ (with its MTL materials) and
//! PLY (ASCII and binary), read into one [`MeshGeometry`] each and spawned
//! as one instance, in a RON scene (`Obj(path)`, `Ply(path)`) or on their
//! own.

pub mod obj;
pub mod ply;
pub mod raw;

use std::path::Path;

use glam::Vec3;
use hecs::{Entity, World};

use super::components::{
    GlobalTransform, MaterialRef, MaterialSlots, MeshGeometry, Name, Shape, Transform,
};
use crate::error::{Error, Result};
use crate::material::Material;
use crate::scene::limits::{MAX_MAGNITUDE, in_range};

/// A mesh file's contents.
pub struct MeshFile {
    pub geometry: MeshGeometry,
    /// Materials by slot (`geometry.slots`); empty: the scene's default.
    pub materials: Vec<Material>,
    /// Things skipped and why.
    pub warnings: Vec<String>,
}

/// The mesh formats, by extension.
pub fn is_mesh_file(path: &Path) -> bool {
    matches!(extension(path).as_deref(), Some("obj" | "ply"))
}

fn extension(path: &Path) -> Option<String> {
    path.extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
}

pub(crate) fn err(file: &Path, message: impl Into<String>) -> Error {
    Error::Mesh {
        file: file.to_path_buf(),
        message: message.into(),
    }
}

/// Reads an OBJ or PLY file, by its extension.
pub fn read_mesh_file(path: &Path) -> Result<MeshFile> {
    let file = match extension(path).as_deref() {
        Some("obj") => obj::read_obj(path)?,
        Some("ply") => ply::read_ply(path)?,
        _ => return Err(err(path, "not an .obj or .ply file")),
    };
    check(path, &file.geometry)?;
    Ok(file)
}

/// What every mesh needs: triangles, finite positions, indices in range,
/// one normal per position when there are normals.
fn check(path: &Path, g: &MeshGeometry) -> Result<()> {
    if g.indices.is_empty() {
        return Err(err(path, "has no triangles to render"));
    }
    if let Some(i) = g.positions.iter().position(|p| !p.is_finite()) {
        return Err(err(path, format!("vertex {i} has a non-finite position")));
    }
    if let Some(i) = g
        .positions
        .iter()
        .position(|p| !p.as_dvec3().to_array().iter().all(|&c| in_range(c)))
    {
        return Err(err(
            path,
            format!("vertex {i} lies beyond the limit of {MAX_MAGNITUDE:e}"),
        ));
    }
    let n = g.positions.len();
    if let Some(t) = g
        .indices
        .iter()
        .position(|t| t.iter().any(|&i| i as usize >= n))
    {
        return Err(err(
            path,
            format!("triangle {t} names a vertex beyond the {n} vertices"),
        ));
    }
    if g.normals.as_ref().is_some_and(|v| v.len() != n) {
        return Err(err(path, "normals and positions differ in number"));
    }
    Ok(())
}

/// Spawns the mesh and one instance of it named `name`, placed by
/// `transform`: with `material` for every triangle if given, else the
/// file's materials, else `default_material`.
pub fn spawn_mesh_file(
    world: &mut World,
    file: MeshFile,
    (name, transform): (String, Transform),
    material: Option<Entity>,
    default_material: impl FnOnce(&mut World) -> Entity,
) -> Entity {
    let mesh = world.spawn((Name(format!("{name} mesh")), file.geometry));
    let base = (
        Name(name),
        transform,
        GlobalTransform(transform.to_affine()),
        Shape::Mesh(mesh),
    );
    match (material, file.materials.is_empty()) {
        (Some(m), _) => world.spawn((base.0, base.1, base.2, base.3, MaterialRef(m))),
        (None, true) => {
            let m = default_material(world);
            world.spawn((base.0, base.1, base.2, base.3, MaterialRef(m)))
        }
        (None, false) => {
            let slots: Vec<Entity> = file
                .materials
                .into_iter()
                .map(|m| world.spawn((Name("mesh file material".into()), m)))
                .collect();
            let (a, b, c, d) = base;
            world.spawn((a, b, c, d, MaterialRef(slots[0]), MaterialSlots(slots)))
        }
    }
}

/// Fan triangulation of a polygon's vertex indices (a PLY face or an OBJ
/// face tobj did not triangulate).
pub fn fan(polygon: &[u32]) -> impl Iterator<Item = [u32; 3]> + '_ {
    (1..polygon.len().saturating_sub(1)).map(|i| [polygon[0], polygon[i], polygon[i + 1]])
}

/// Rec. 709 luminance.
fn luminance(c: Vec3) -> f32 {
    c.dot(Vec3::new(0.2126, 0.7152, 0.0722))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fans_triangulate_polygons() {
        assert_eq!(fan(&[4, 5, 6]).collect::<Vec<_>>(), [[4, 5, 6]]);
        assert_eq!(
            fan(&[0, 1, 2, 3, 4]).collect::<Vec<_>>(),
            [[0, 1, 2], [0, 2, 3], [0, 3, 4]]
        );
        assert!(fan(&[0, 1]).next().is_none());
    }
}
