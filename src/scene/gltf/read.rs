//! Reading a glTF file: the JSON or GLB container, its validation and
//! required extensions, and the bytes its buffers and images name. Data
//! URIs are base64-decoded here; other URIs are percent-decoded and must
//! stay inside the model's own folder.

use std::path::Path;

use super::{GltfFile, SUPPORTED_EXTENSIONS, err};
use crate::error::{Error, Result};
use crate::scene::files::{inside_folder, read_inside, read_regular};

/// Reads, parses and validates a .gltf or .glb file and loads its buffers.
pub fn read_gltf(path: &Path) -> Result<GltfFile> {
    let bytes = read_regular(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    check_before_validation(path, &bytes)?;
    let gltf = match gltf::Gltf::from_slice(&bytes) {
        Ok(g) => g,
        Err(gltf::Error::Validation(errors)) => {
            // Name an unsupported required extension plainly.
            let raw = gltf::Gltf::from_slice_without_validation(&bytes).ok();
            if let Some(raw) = raw {
                for ext in raw.extensions_required() {
                    if !SUPPORTED_EXTENSIONS.contains(&ext) {
                        return Err(err(
                            path,
                            format!(
                                "requires the glTF extension {ext}, which wavetrace does not support"
                            ),
                        ));
                    }
                }
            }
            let list: Vec<String> = errors.iter().map(|(p, e)| format!("{p}: {e}")).collect();
            return Err(err(path, format!("invalid glTF: {}", list.join("; "))));
        }
        Err(e) => return Err(err(path, format!("not a readable glTF file: {e}"))),
    };
    for ext in gltf.extensions_required() {
        if !SUPPORTED_EXTENSIONS.contains(&ext) {
            return Err(err(
                path,
                format!("requires the glTF extension {ext}, which wavetrace does not support"),
            ));
        }
    }
    let dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
    let mut buffers = Vec::new();
    for buffer in gltf.buffers() {
        let data = match buffer.source() {
            gltf::buffer::Source::Bin => gltf.blob.clone().ok_or_else(|| {
                err(
                    path,
                    format!(
                        "buffer {} refers to a GLB chunk that is missing",
                        buffer.index()
                    ),
                )
            })?,
            gltf::buffer::Source::Uri(uri) => resolve_uri(path, &dir, uri)?,
        };
        if data.len() < buffer.length() {
            return Err(err(
                path,
                format!(
                    "buffer {} holds {} bytes, {} expected",
                    buffer.index(),
                    data.len(),
                    buffer.length()
                ),
            ));
        }
        buffers.push(data);
    }
    Ok(GltfFile {
        path: path.to_path_buf(),
        doc: gltf.document,
        buffers,
    })
}

/// What gltf-json's own validation indexes without checking: a primitive's
/// POSITION accessor (found by the `gltf_file` fuzz target: an index past
/// the accessors panics inside `Gltf::from_slice`).
fn check_before_validation(path: &Path, bytes: &[u8]) -> Result<()> {
    let Ok(raw) = gltf::Gltf::from_slice_without_validation(bytes) else {
        return Ok(()); // unreadable: `from_slice` says why
    };
    let json = raw.document.as_json();
    let position = gltf::json::validation::Checked::Valid(gltf::json::mesh::Semantic::Positions);
    for (m, mesh) in json.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            if let Some(a) = prim.attributes.get(&position)
                && a.value() >= json.accessors.len()
            {
                return Err(err(
                    path,
                    format!(
                        "meshes[{m}].primitives[{p}].attributes.POSITION: accessor {} does not exist ({} accessors)",
                        a.value(),
                        json.accessors.len()
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// The bytes a URI names: a base64 data URI, or a file inside `dir`.
pub(super) fn resolve_uri(file: &Path, dir: &Path, uri: &str) -> Result<Vec<u8>> {
    if let Some(rest) = uri.strip_prefix("data:") {
        let (meta, data) = rest
            .split_once(',')
            .ok_or_else(|| err(file, "malformed data URI (no comma)"))?;
        if !meta.ends_with(";base64") {
            return Err(err(file, format!("data URI `{meta}` is not base64")));
        }
        return base64_decode(data).ok_or_else(|| err(file, "data URI holds invalid base64"));
    }
    if uri.contains("://") {
        return Err(err(
            file,
            format!("URI `{uri}` is not a file next to the model"),
        ));
    }
    let decoded =
        percent_decode(uri).ok_or_else(|| err(file, format!("URI `{uri}` has a bad %-escape")))?;
    let rel = inside_folder(&decoded).map_err(|why| err(file, format!("URI `{uri}` {why}")))?;
    read_inside(dir, &rel).map_err(|why| err(file, format!("URI `{uri}`: {why}")))
}

fn percent_decode(s: &str) -> Option<String> {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = std::str::from_utf8(bytes.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

fn base64_decode(s: &str) -> Option<Vec<u8>> {
    let value = |c: u8| -> Option<u32> {
        Some(match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' | b'-' => 62,
            b'/' | b'_' => 63,
            _ => return None,
        } as u32)
    };
    let clean: Vec<u8> = s
        .bytes()
        .filter(|c| !c.is_ascii_whitespace() && *c != b'=')
        .collect();
    let mut out = Vec::with_capacity(clean.len() * 3 / 4);
    for chunk in clean.chunks(4) {
        let mut acc = 0u32;
        for (k, &c) in chunk.iter().enumerate() {
            acc |= value(c)? << (18 - 6 * k);
        }
        let n = match chunk.len() {
            4 => 3,
            3 => 2,
            2 => 1,
            _ => return None,
        };
        out.extend_from_slice(&acc.to_be_bytes()[1..1 + n]);
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_and_percent_decoding() {
        assert_eq!(base64_decode("aGVsbG8=").unwrap(), b"hello");
        assert_eq!(base64_decode("aGVsbG8h").unwrap(), b"hello!");
        assert_eq!(base64_decode("AAEC").unwrap(), [0, 1, 2]);
        assert!(base64_decode("a$b=").is_none());
        assert_eq!(
            percent_decode("Box%20With%20Spaces.bin").unwrap(),
            "Box With Spaces.bin"
        );
        assert!(percent_decode("bad%2").is_none());
    }

    #[test]
    fn uris_may_not_escape_the_model_folder() {
        let dir = std::env::temp_dir();
        let f = Path::new("model.gltf");
        for uri in [
            "../secret.bin",
            "a/../../secret.bin",
            "/etc/passwd",
            "http://example.com/x.bin",
        ] {
            let e = resolve_uri(f, &dir, uri).unwrap_err().to_string();
            assert!(
                e.contains("model.gltf")
                    && (e.contains("escapes")
                        || e.contains("absolute")
                        || e.contains("not a file")),
                "{uri}: {e}"
            );
        }
    }
}
