//! The one error type of the library: every message names the file, and where
//! it can, the line, the column, the object and the field at fault.

use std::fmt;
use std::path::PathBuf;

#[derive(Debug)]
pub enum Error {
    /// The file is not valid RON for the scene schema.
    Parse {
        file: PathBuf,
        line: usize,
        column: usize,
        message: String,
    },
    /// The file parses but describes an impossible scene.
    Invalid {
        file: PathBuf,
        /// 1-based line of the offending item, when it can be located.
        line: Option<usize>,
        /// What holds the field: `object "mirror"`, `material "glass"`, `light 0`.
        item: String,
        field: String,
        message: String,
    },
    /// Reading or writing a file failed.
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// A glTF file is unreadable, invalid or unsupported.
    Gltf { file: PathBuf, message: String },
    /// An OBJ or PLY mesh file is unreadable or invalid.
    Mesh { file: PathBuf, message: String },
    /// Encoding an image failed.
    Image { path: PathBuf, message: String },
    /// A setting (command line or API) is out of range.
    Settings(String),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Parse {
                file,
                line,
                column,
                message,
            } => write!(f, "{}:{line}:{column}: {message}", file.display()),
            Error::Invalid {
                file,
                line,
                item,
                field,
                message,
            } => {
                write!(f, "{}", file.display())?;
                if let Some(line) = line {
                    write!(f, ":{line}")?;
                }
                write!(f, ": {item}, field `{field}`: {message}")
            }
            Error::Io { path, source } => write!(f, "{}: {source}", path.display()),
            Error::Image { path, message } => write!(f, "{}: {message}", path.display()),
            Error::Gltf { file, message } | Error::Mesh { file, message } => {
                write!(f, "{}: {message}", file.display())
            }
            Error::Settings(message) => write!(f, "{message}"),
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Error::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}

pub type Result<T> = std::result::Result<T, Error>;
