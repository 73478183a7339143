//! Raw binary meshes, the layout of the shared ray-throughput data
//! (`../shared/peers/perf`): `PREFIX_verts.f32`, little-endian float32
//! `x y z` per vertex, and `PREFIX_tris.u32`, little-endian uint32 `i j k`
//! per triangle.

use std::path::{Path, PathBuf};

use glam::Vec3;

use super::{MeshFile, err};
use crate::scene::components::MeshGeometry;

/// The two files of the raw mesh `prefix`.
pub fn raw_paths(prefix: &Path) -> (PathBuf, PathBuf) {
    let with = |suffix: &str| {
        let mut s = prefix.as_os_str().to_owned();
        s.push(suffix);
        PathBuf::from(s)
    };
    (with("_verts.f32"), with("_tris.u32"))
}

/// Reads `file` as whole little-endian 32-bit words in groups of `group`.
pub fn read_words(file: &Path, group: usize) -> crate::error::Result<Vec<[u8; 4]>> {
    let bytes = std::fs::read(file).map_err(|source| crate::error::Error::Io {
        path: file.to_path_buf(),
        source,
    })?;
    if bytes.is_empty() || bytes.len() % (4 * group) != 0 {
        return Err(err(
            file,
            format!(
                "holds {} bytes, not a whole number of {group} 32-bit values",
                bytes.len()
            ),
        ));
    }
    Ok(bytes
        .chunks_exact(4)
        .map(|w| [w[0], w[1], w[2], w[3]])
        .collect())
}

/// Reads the raw mesh `prefix` (checked like every mesh file).
pub fn read_raw(prefix: &Path) -> crate::error::Result<MeshFile> {
    let (verts, tris) = raw_paths(prefix);
    let positions: Vec<Vec3> = read_words(&verts, 3)?
        .chunks_exact(3)
        .map(|v| Vec3::from_array([0, 1, 2].map(|i| f32::from_le_bytes(v[i]))))
        .collect();
    let indices: Vec<[u32; 3]> = read_words(&tris, 3)?
        .chunks_exact(3)
        .map(|t| [0, 1, 2].map(|i| u32::from_le_bytes(t[i])))
        .collect();
    let geometry = MeshGeometry {
        positions,
        normals: None,
        indices,
        uvs: [None, None],
        colors: None,
        slots: None,
    };
    // The checks name the triangle file for index errors, else the vertices.
    super::check(&tris, &geometry)?;
    Ok(MeshFile {
        geometry,
        materials: Vec::new(),
        warnings: Vec::new(),
    })
}
