//! PLY meshes (ASCII, binary little- and big-endian) through `ply-rs-bw`:
//! the `vertex` element's x, y, z (and nx, ny, nz when present), the
//! `face` element's `vertex_indices` (or `vertex_index`) lists, polygons
//! fan-triangulated.

use std::path::Path;

use glam::Vec3;
use ply_rs_bw::parser::Parser;
use ply_rs_bw::ply::{DefaultElement, Property};

use super::{MeshFile, err, fan};
use crate::error::Result;
use crate::scene::components::MeshGeometry;
use crate::scene::files::read_regular;

/// A scalar property as f64, if it is one.
fn scalar(p: &Property) -> Option<f64> {
    Some(match *p {
        Property::Char(v) => v as f64,
        Property::UChar(v) => v as f64,
        Property::Short(v) => v as f64,
        Property::UShort(v) => v as f64,
        Property::Int(v) => v as f64,
        Property::UInt(v) => v as f64,
        Property::Float(v) => v as f64,
        Property::Double(v) => v,
        _ => return None,
    })
}

/// A list property as vertex indices, if it is a list of whole numbers
/// that fit.
fn indices(p: &Property) -> Option<Vec<u32>> {
    fn to_u32<T: Copy + TryInto<u32>>(v: &[T]) -> Option<Vec<u32>> {
        v.iter().map(|&x| x.try_into().ok()).collect()
    }
    match p {
        Property::ListChar(v) => to_u32(v),
        Property::ListUChar(v) => to_u32(v),
        Property::ListShort(v) => to_u32(v),
        Property::ListUShort(v) => to_u32(v),
        Property::ListInt(v) => to_u32(v),
        Property::ListUInt(v) => to_u32(v),
        _ => None,
    }
}

/// Reads a PLY file.
pub fn read_ply(path: &Path) -> Result<MeshFile> {
    let file = read_regular(path).map_err(|e| err(path, format!("cannot read: {e}")))?;
    let ply = Parser::<DefaultElement>::new()
        .read_ply(&mut std::io::Cursor::new(file))
        .map_err(|e| err(path, format!("not a readable PLY file: {e}")))?;
    let vertices = ply
        .payload
        .get("vertex")
        .ok_or_else(|| err(path, "has no `vertex` element"))?;
    let faces = ply
        .payload
        .get("face")
        .ok_or_else(|| err(path, "has no `face` element"))?;
    let get = |v: &DefaultElement, i: usize, key: &str| -> Result<Option<f64>> {
        match v.get(key) {
            None => Ok(None),
            Some(p) => scalar(p).map(Some).ok_or_else(|| {
                err(
                    path,
                    format!("vertex {i}: property `{key}` is not a number"),
                )
            }),
        }
    };
    let mut g = MeshGeometry::default();
    let mut normals = Vec::with_capacity(vertices.len());
    for (i, v) in vertices.iter().enumerate() {
        let mut p = [0.0f32; 3];
        for (c, key) in p.iter_mut().zip(["x", "y", "z"]) {
            *c = get(v, i, key)?.ok_or_else(|| err(path, format!("vertex {i} has no `{key}`")))?
                as f32;
        }
        g.positions.push(Vec3::from(p));
        let n = [get(v, i, "nx")?, get(v, i, "ny")?, get(v, i, "nz")?];
        if let [Some(x), Some(y), Some(z)] = n {
            normals.push(Vec3::new(x as f32, y as f32, z as f32));
        }
    }
    if normals.len() == g.positions.len() {
        g.normals = Some(normals);
    }
    for (i, f) in faces.iter().enumerate() {
        let list = f
            .get("vertex_indices")
            .or_else(|| f.get("vertex_index"))
            .ok_or_else(|| err(path, format!("face {i} has no `vertex_indices` list")))?;
        let polygon = indices(list).ok_or_else(|| {
            err(
                path,
                format!("face {i}: `vertex_indices` is not a list of vertex numbers"),
            )
        })?;
        g.indices.extend(fan(&polygon));
    }
    Ok(MeshFile {
        geometry: g,
        materials: Vec::new(),
        warnings: Vec::new(),
    })
}
