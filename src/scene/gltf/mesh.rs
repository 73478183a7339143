//! glTF meshes: every triangle primitive of a mesh into one
//! [`MeshGeometry`] (so one BLAS however many nodes use it), with normals,
//! two UV sets, vertex colours and a material slot per triangle.

use glam::{Vec2, Vec3, Vec4};
use hecs::{Entity, World};

use super::{Importer, err};
use crate::error::Result;
use crate::scene::components::{MeshGeometry, Name};

impl Importer<'_> {
    /// Builds a mesh entity from every triangle primitive of `mesh`;
    /// `None` when it has no triangles.
    pub(super) fn mesh(
        &mut self,
        world: &mut World,
        mesh: &gltf::Mesh,
    ) -> Result<Option<(Entity, Vec<Entity>)>> {
        let path = &self.file.path;
        let mut geometry = MeshGeometry::default();
        let (mut normals, mut uv0, mut uv1, mut colors, mut slots) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let (mut any_normals, mut any_uv0, mut any_uv1, mut any_colors) =
            (false, false, false, false);
        let mut material_slots: Vec<gltf::Material> = Vec::new();
        let mesh_name = mesh.name().map_or_else(
            || format!("mesh {}", mesh.index()),
            |n| format!("mesh \"{n}\""),
        );
        for prim in mesh.primitives() {
            use gltf::mesh::Mode;
            let mode = prim.mode();
            if !matches!(
                mode,
                Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
            ) {
                self.out.warnings.push(format!(
                    "{}: {mesh_name} primitive {}: {mode:?} skipped (a ray tracer renders only triangles)",
                    path.display(),
                    prim.index()
                ));
                continue;
            }
            let reader = prim.reader(|b| self.file.buffers.get(b.index()).map(|d| d.as_slice()));
            let positions: Vec<Vec3> = reader
                .read_positions()
                .ok_or_else(|| {
                    err(
                        path,
                        format!("{mesh_name} primitive {} has no POSITION", prim.index()),
                    )
                })?
                .map(Vec3::from)
                .collect();
            if positions.iter().any(|p| !p.is_finite()) {
                return Err(err(
                    path,
                    format!(
                        "{mesh_name} primitive {} has non-finite positions",
                        prim.index()
                    ),
                ));
            }
            let n = positions.len();
            let base = geometry.positions.len() as u32;
            let indices: Vec<u32> = match reader.read_indices() {
                Some(i) => i.into_u32().collect(),
                None => (0..n as u32).collect(),
            };
            if let Some(&bad) = indices.iter().find(|&&i| i as usize >= n) {
                return Err(err(
                    path,
                    format!(
                        "{mesh_name} primitive {}: index {bad} out of range ({n} vertices)",
                        prim.index()
                    ),
                ));
            }
            let tris: Vec<[u32; 3]> = match mode {
                Mode::Triangles => indices
                    .chunks_exact(3)
                    .map(|c| [c[0], c[1], c[2]])
                    .collect(),
                Mode::TriangleStrip => (0..indices.len().saturating_sub(2))
                    .map(|i| {
                        if i % 2 == 0 {
                            [indices[i], indices[i + 1], indices[i + 2]]
                        } else {
                            [indices[i], indices[i + 2], indices[i + 1]]
                        }
                    })
                    .collect(),
                _ => (1..indices.len().saturating_sub(1))
                    .map(|i| [indices[i], indices[i + 1], indices[0]])
                    .collect(),
            };
            let slot = match material_slots
                .iter()
                .position(|m| m.index() == prim.material().index())
            {
                Some(s) => s,
                None => {
                    material_slots.push(prim.material());
                    material_slots.len() - 1
                }
            } as u32;
            match reader.read_normals() {
                Some(it) => {
                    any_normals = true;
                    normals.extend(it.map(Vec3::from));
                }
                None => normals.extend(std::iter::repeat_n(Vec3::ZERO, n)),
            }
            for (set, (dst, any)) in [(&mut uv0, &mut any_uv0), (&mut uv1, &mut any_uv1)]
                .into_iter()
                .enumerate()
            {
                match reader.read_tex_coords(set as u32) {
                    Some(it) => {
                        *any = true;
                        dst.extend(it.into_f32().map(Vec2::from));
                    }
                    None => dst.extend(std::iter::repeat_n(Vec2::ZERO, n)),
                }
            }
            match reader.read_colors(0) {
                Some(it) => {
                    any_colors = true;
                    colors.extend(it.into_rgba_f32().map(Vec4::from));
                }
                None => colors.extend(std::iter::repeat_n(Vec4::ONE, n)),
            }
            geometry.positions.extend(positions);
            geometry
                .indices
                .extend(tris.iter().map(|t| t.map(|i| i + base)));
            slots.extend(std::iter::repeat_n(slot, tris.len()));
        }
        if geometry.indices.is_empty() {
            return Ok(None);
        }
        // Primitives without normals get zero ones: the renderer then uses
        // the geometric normal there (flat shading, as the spec says).
        geometry.normals = any_normals.then_some(normals);
        geometry.uvs = [any_uv0.then_some(uv0), any_uv1.then_some(uv1)];
        geometry.colors = any_colors.then_some(colors);
        geometry.slots = (material_slots.len() > 1).then_some(slots);
        let mut materials = Vec::with_capacity(material_slots.len());
        for m in &material_slots {
            materials.push(self.material(world, m)?);
        }
        let entity = world.spawn((Name(mesh_name), geometry));
        Ok(Some((entity, materials)))
    }
}
