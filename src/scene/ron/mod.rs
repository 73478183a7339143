//! RON scene files: the schema ([`format`](mod@format)), where an item stands in the
//! text ([`locate`], over [`scan`]), value checks ([`validate`]), conversion of each item
//! ([`convert`]), animation tracks ([`tracks`]) and spawning ([`spawn`]).

pub mod convert;
pub mod format;
pub mod locate;
pub mod scan;
pub mod spawn;
pub mod tracks;
pub mod validate;

use std::path::Path;

use super::Scene;
use crate::error::{Error, Result};
use format::SceneFile;
use locate::Locator;
use validate::Validator;

/// Loads a scene from RON text; `path` is used in messages and to resolve
/// the glTF files it names.
pub fn parse_scene(text: &str, path: &Path) -> Result<Scene> {
    let options =
        ron::Options::default().with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME);
    let file: SceneFile = options.from_str(text).map_err(|e| Error::Parse {
        file: path.to_path_buf(),
        line: e.span.start.line,
        column: e.span.start.col,
        message: e.code.to_string(),
    })?;
    Validator {
        file: path,
        locator: Locator::new(text),
    }
    .build(file)
}

/// Reads and loads a RON scene file.
pub fn read_scene(path: &Path) -> Result<Scene> {
    let io = |source| Error::Io {
        path: path.to_path_buf(),
        source,
    };
    let bytes = crate::scene::files::read_regular(path).map_err(io)?;
    let text = String::from_utf8(bytes).map_err(|e| {
        io(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!(
                "not UTF-8 text (byte {}); a RON scene is text",
                e.utf8_error().valid_up_to()
            ),
        ))
    })?;
    parse_scene(&text, path)
}
