//! glTF meshes: every triangle primitive of a mesh into one
//! [`MeshGeometry`] (so one BLAS however many nodes use it), with normals,
//! two UV sets, vertex colours and a material slot per triangle.

use glam::{Vec2, Vec3, Vec4};
use hecs::{Entity, World};

use super::{Importer, accessors, err};
use crate::error::Result;
use crate::scene::components::{MeshGeometry, Name};
use crate::scene::limits::{MAX_MAGNITUDE, in_range};

impl Importer<'_> {
    /// Checks every accessor a primitive's readers will read.
    fn check_attributes(&self, prim: &gltf::Primitive, mesh_name: &str) -> Result<()> {
        use gltf::Semantic;
        let what = |s: &str| format!("{mesh_name} primitive {} {s}", prim.index());
        let position = prim
            .get(&Semantic::Positions)
            .ok_or_else(|| err(&self.file.path, format!("{} is missing", what("POSITION"))))?;
        accessors::check(
            self.file,
            &position,
            &what("POSITION"),
            &accessors::POSITION,
        )?;
        if let Some(a) = prim.indices() {
            accessors::check(self.file, &a, &what("indices"), &accessors::INDICES)?;
        }
        for (semantic, a) in prim.attributes() {
            let allowed = match semantic {
                Semantic::Normals => &accessors::NORMAL,
                Semantic::TexCoords(_) => &accessors::TEXCOORD,
                Semantic::Colors(_) => &accessors::COLOR,
                _ => continue,
            };
            accessors::check(self.file, &a, &what(&semantic.to_string()), allowed)?;
        }
        Ok(())
    }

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
            self.check_attributes(&prim, &mesh_name)?;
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
            if let Some(p) = positions.iter().find(|p| !p.is_finite()) {
                return Err(err(
                    path,
                    format!(
                        "{mesh_name} primitive {} has a non-finite position {p}",
                        prim.index()
                    ),
                ));
            }
            if let Some(p) = positions
                .iter()
                .find(|p| !p.as_dvec3().to_array().iter().all(|&c| in_range(c)))
            {
                return Err(err(
                    path,
                    format!(
                        "{mesh_name} primitive {} has a position {p} beyond the limit of {MAX_MAGNITUDE:e}",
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
            // Every attribute must give one value per position.
            let counted = |what: &str, got: usize| {
                if got == n {
                    Ok(())
                } else {
                    Err(err(
                        path,
                        format!(
                            "{mesh_name} primitive {}: {what} has {got} values for {n} positions",
                            prim.index()
                        ),
                    ))
                }
            };
            match reader.read_normals() {
                Some(it) => {
                    any_normals = true;
                    let before = normals.len();
                    normals.extend(it.map(Vec3::from));
                    counted("NORMAL", normals.len() - before)?;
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
                        let before = dst.len();
                        dst.extend(it.into_f32().map(Vec2::from));
                        counted(&format!("TEXCOORD_{set}"), dst.len() - before)?;
                    }
                    None => dst.extend(std::iter::repeat_n(Vec2::ZERO, n)),
                }
            }
            match reader.read_colors(0) {
                Some(it) => {
                    any_colors = true;
                    let before = colors.len();
                    colors.extend(it.into_rgba_f32().map(Vec4::from));
                    counted("COLOR_0", colors.len() - before)?;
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
