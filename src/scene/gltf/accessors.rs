//! Accessors checked before the `gltf` crate's readers touch them: a
//! component type and layout the spec allows for the attribute, every
//! element (and every sparse index and value) inside its buffer view and
//! buffer. The readers panic or silently truncate on anything else.

use gltf::accessor::{DataType, Dimensions};

use super::{GltfFile, err};
use crate::error::Result;

/// What an attribute may be.
pub struct Allowed {
    pub types: &'static [DataType],
    pub dims: &'static [Dimensions],
    /// Integer types must be normalized (texture coordinates, colours).
    pub normalized_ints: bool,
}

use DataType::{F32, U8, U16, U32};
use Dimensions::{Scalar, Vec2, Vec3, Vec4};

pub const POSITION: Allowed = Allowed {
    types: &[F32],
    dims: &[Vec3],
    normalized_ints: false,
};
pub const NORMAL: Allowed = POSITION;
pub const TEXCOORD: Allowed = Allowed {
    types: &[F32, U8, U16],
    dims: &[Vec2],
    normalized_ints: true,
};
pub const COLOR: Allowed = Allowed {
    types: &[F32, U8, U16],
    dims: &[Vec3, Vec4],
    normalized_ints: true,
};
pub const INDICES: Allowed = Allowed {
    types: &[U8, U16, U32],
    dims: &[Scalar],
    normalized_ints: false,
};
pub const KEY_TIMES: Allowed = Allowed {
    types: &[F32],
    dims: &[Scalar],
    normalized_ints: false,
};
pub const TRANSLATION: Allowed = POSITION;
pub const ROTATION: Allowed = Allowed {
    types: &[F32, DataType::I8, U8, DataType::I16, U16],
    dims: &[Vec4],
    normalized_ints: true,
};
/// Morph target weights: float, or normalized integers (glTF 2.0, 5.23).
pub const WEIGHTS: Allowed = Allowed {
    types: &[F32, DataType::I8, U8, DataType::I16, U16],
    dims: &[Scalar],
    normalized_ints: true,
};
pub const INSTANCE_ROTATION: Allowed = Allowed {
    types: &[F32],
    dims: &[Vec4],
    normalized_ints: false,
};

/// Most elements of an accessor with no buffer view (all zeros but for
/// its sparse values): its count is bounded by no buffer.
pub const MAX_UNBACKED: usize = 1 << 24;

fn data_size(t: DataType) -> usize {
    t.size()
}

/// Checks `accessor` for use as `what` (named in errors).
pub fn check(
    file: &GltfFile,
    accessor: &gltf::Accessor,
    what: &str,
    allowed: &Allowed,
) -> Result<()> {
    let path = &file.path;
    let name = format!("accessor {} ({what})", accessor.index());
    let (t, d) = (accessor.data_type(), accessor.dimensions());
    if !allowed.types.contains(&t) || !allowed.dims.contains(&d) {
        return Err(err(
            path,
            format!("{name} is {d:?} of {t:?}, which glTF does not allow for {what}"),
        ));
    }
    if allowed.normalized_ints && t != F32 && !accessor.normalized() {
        return Err(err(
            path,
            format!("{name}: integer {what} must be normalized"),
        ));
    }
    let elem = data_size(t) * d.multiplicity();
    if let Some(view) = accessor.view() {
        in_buffer(
            file,
            &view,
            accessor.offset(),
            accessor.count(),
            elem,
            &name,
        )?;
    }
    if let Some(sparse) = accessor.sparse() {
        let n = sparse.count();
        if n > accessor.count() {
            return Err(err(
                path,
                format!(
                    "{name}: {n} sparse values for {} elements",
                    accessor.count()
                ),
            ));
        }
        let index_size = match sparse.indices().index_type() {
            gltf::accessor::sparse::IndexType::U8 => 1,
            gltf::accessor::sparse::IndexType::U16 => 2,
            gltf::accessor::sparse::IndexType::U32 => 4,
        };
        let indices = sparse.indices();
        in_buffer(
            file,
            &indices.view(),
            indices.offset(),
            n,
            index_size,
            &format!("{name} sparse indices"),
        )?;
        let values = sparse.values();
        in_buffer(
            file,
            &values.view(),
            values.offset(),
            n,
            elem,
            &format!("{name} sparse values"),
        )?;
    } else if accessor.view().is_none() {
        return Err(err(
            path,
            format!("{name} has neither a buffer view nor sparse values"),
        ));
    }
    if accessor.view().is_none() && accessor.count() > MAX_UNBACKED {
        return Err(err(
            path,
            format!(
                "{name}: {} elements with no buffer view behind them (the limit is {MAX_UNBACKED})",
                accessor.count()
            ),
        ));
    }
    Ok(())
}

/// `count` elements of `elem` bytes from `offset` in `view` lie inside it
/// and it inside its buffer.
fn in_buffer(
    file: &GltfFile,
    view: &gltf::buffer::View,
    offset: usize,
    count: usize,
    elem: usize,
    name: &str,
) -> Result<()> {
    let path = &file.path;
    let stride = view.stride().unwrap_or(elem);
    if stride < elem {
        return Err(err(
            path,
            format!("{name}: byteStride {stride} is shorter than its {elem}-byte elements"),
        ));
    }
    let buffer_len = file.buffers.get(view.buffer().index()).map_or(0, Vec::len);
    let view_end = view.offset().checked_add(view.length());
    if view_end.is_none_or(|e| e > buffer_len) {
        return Err(err(
            path,
            format!(
                "{name}: buffer view {} lies outside its buffer",
                view.index()
            ),
        ));
    }
    let need = match count {
        0 => Some(0),
        n => (n - 1)
            .checked_mul(stride)
            .and_then(|b| b.checked_add(elem))
            .and_then(|b| b.checked_add(offset)),
    };
    if need.is_none_or(|n| n > view.length()) {
        return Err(err(
            path,
            format!(
                "{name}: {count} elements from byte {offset} do not fit buffer view {} ({} bytes)",
                view.index(),
                view.length()
            ),
        ));
    }
    Ok(())
}
