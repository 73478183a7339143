//! Image output: PNG (8- or 16-bit sRGB), EXR (linear f32), HDR (Radiance
//! RGBE), chosen by extension. Files are written to a temporary sibling and
//! renamed into place, so a failed or interrupted write leaves no partial
//! image and never clobbers an existing file with a broken one.

pub mod compare;

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use image::{ImageBuffer, ImageFormat, Rgb};

use crate::color::{Look, srgb_decode, srgb_encode};
use crate::error::{Error, Result};
use crate::render::film::Film;

/// Output encodings.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutputFormat {
    Png8,
    Png16,
    Exr,
    Hdr,
}

impl OutputFormat {
    /// The format for `path`'s extension; `png16` picks 16-bit PNG.
    pub fn from_path(path: &Path, png16: bool) -> Result<Self> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase());
        match ext.as_deref() {
            Some("png") if png16 => Ok(Self::Png16),
            Some("png") => Ok(Self::Png8),
            Some("exr") => Ok(Self::Exr),
            Some("hdr") => Ok(Self::Hdr),
            _ => Err(Error::Image {
                path: path.to_path_buf(),
                message: "unsupported output extension: use .png, .exr or .hdr".into(),
            }),
        }
    }
}

/// Checks, before any rendering, that `path` can be written: a known
/// extension, not a folder, and a folder that exists (it is created if
/// missing, as Blender does for render paths) and takes a new file. Errors
/// name `path`.
pub fn check_output(path: &Path, png16: bool) -> Result<OutputFormat> {
    let format = OutputFormat::from_path(path, png16)?;
    if path.is_dir() {
        return Err(Error::Io {
            path: path.to_path_buf(),
            source: std::io::Error::new(
                std::io::ErrorKind::IsADirectory,
                "is a folder, not an image file",
            ),
        });
    }
    prepare_folder(&parent_dir(path)).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    if std::fs::metadata(path).is_ok_and(|m| m.permissions().readonly()) {
        return Err(Error::Io {
            path: path.to_path_buf(),
            source: std::io::Error::new(
                std::io::ErrorKind::PermissionDenied,
                "exists and is read-only: wavetrace will not replace it (make it writable or remove it first)",
            ),
        });
    }
    Ok(format)
}

/// Creates `dir` (and its parents) if missing and checks that a new file
/// can be made in it, by making and removing an empty one.
pub fn prepare_folder(dir: &Path) -> std::io::Result<()> {
    let explain = |what: &str, e: std::io::Error| {
        std::io::Error::new(e.kind(), format!("{what} {}: {e}", dir.display()))
    };
    std::fs::create_dir_all(dir).map_err(|e| explain("cannot create the folder", e))?;
    let probe = dir.join(format!(".wavetrace-probe.{}.tmp", std::process::id()));
    std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&probe)
        .map_err(|e| explain("cannot write in the folder", e))?;
    std::fs::remove_file(&probe).map_err(|e| explain("cannot write in the folder", e))
}

fn parent_dir(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Writes `film` to `path`, atomically: 8- and 16-bit PNG through `look`
/// (exposure, tone curve, sRGB), EXR and HDR linear as rendered.
pub fn write_image(film: &Film, path: &Path, format: OutputFormat, look: Look) -> Result<()> {
    let name = path
        .file_name()
        .map_or("image".into(), |n| n.to_string_lossy().into_owned());
    remove_stale_temporaries(path);
    let tmp = parent_dir(path).join(format!(".{name}.{}.tmp", std::process::id()));
    let result = encode(film, path, &tmp, format, look).and_then(|()| {
        std::fs::rename(&tmp, path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })
    });
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Removes the temporary files an earlier, killed write of `path` left
/// (`.NAME.PID.tmp` whose process no longer runs). Writes by live
/// processes (two shards of one frame at once) are left alone; where
/// `/proc` cannot tell, nothing is removed.
pub fn remove_stale_temporaries(path: &Path) {
    let Some(name) = path.file_name().map(|n| n.to_string_lossy().into_owned()) else {
        return;
    };
    if !Path::new("/proc/self").exists() {
        return;
    }
    let prefix = format!(".{name}.");
    let Ok(entries) = std::fs::read_dir(parent_dir(path)) else {
        return;
    };
    for entry in entries.flatten() {
        let file = entry.file_name().to_string_lossy().into_owned();
        let Some(pid) = file
            .strip_prefix(&prefix)
            .and_then(|rest| rest.strip_suffix(".tmp"))
            .and_then(|pid| pid.parse::<u32>().ok())
        else {
            continue;
        };
        if pid != std::process::id() && !Path::new(&format!("/proc/{pid}")).exists() {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}

/// Encodes into the temporary file `tmp`; errors name the target `path`.
fn encode(film: &Film, path: &Path, tmp: &Path, format: OutputFormat, look: Look) -> Result<()> {
    let io_err = |source| Error::Io {
        path: path.to_path_buf(),
        source,
    };
    let image_err = |e: image::ImageError| Error::Image {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let file = File::create(tmp).map_err(io_err)?;
    let mut out = BufWriter::new(file);
    let (exposure, curve) = match format {
        OutputFormat::Png8 | OutputFormat::Png16 => (look.scale(&film.pixels), look.tonemap),
        _ => (1.0, crate::color::Tonemap::Clamp),
    };
    let (w, h) = (film.width, film.height);
    match format {
        OutputFormat::Png8 => {
            let img = ImageBuffer::<Rgb<u8>, _>::from_fn(w, h, |x, y| {
                let c = film.get(x, y) * exposure;
                Rgb(c
                    .to_array()
                    .map(|v| (srgb_encode(curve.apply(v)) * 255.0 + 0.5) as u8))
            });
            img.write_to(&mut out, ImageFormat::Png)
                .map_err(image_err)?;
        }
        OutputFormat::Png16 => {
            let img = ImageBuffer::<Rgb<u16>, _>::from_fn(w, h, |x, y| {
                let c = film.get(x, y) * exposure;
                Rgb(c
                    .to_array()
                    .map(|v| (srgb_encode(curve.apply(v)) * 65535.0 + 0.5) as u16))
            });
            img.write_to(&mut out, ImageFormat::Png)
                .map_err(image_err)?;
        }
        OutputFormat::Exr | OutputFormat::Hdr => {
            let img =
                ImageBuffer::<Rgb<f32>, _>::from_fn(w, h, |x, y| Rgb(film.get(x, y).to_array()));
            let f = if format == OutputFormat::Exr {
                ImageFormat::OpenExr
            } else {
                ImageFormat::Hdr
            };
            img.write_to(&mut out, f).map_err(image_err)?;
        }
    }
    let file = out.into_inner().map_err(|e| io_err(e.into_error()))?;
    file.sync_all().map_err(io_err)?;
    Ok(())
}

/// Reads a linear float image (EXR or HDR) into a film; PNG is sRGB-decoded.
pub fn read_image(path: &Path) -> Result<Film> {
    let img = image::open(path).map_err(|e| Error::Image {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    let is_png = matches!(ImageFormat::from_path(path), Ok(ImageFormat::Png));
    let rgb = img.into_rgb32f();
    let mut film = Film::new(rgb.width(), rgb.height());
    for (x, y, p) in rgb.enumerate_pixels() {
        let mut c = glam::Vec3::from_array(p.0);
        if is_png {
            c = glam::Vec3::from_array(c.to_array().map(srgb_decode));
        }
        film.set(x, y, c);
    }
    Ok(film)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_extension_is_rejected() {
        assert!(OutputFormat::from_path(Path::new("a.jpg"), false).is_err());
        assert!(OutputFormat::from_path(Path::new("a"), false).is_err());
        assert_eq!(
            OutputFormat::from_path(Path::new("a.PNG"), true).unwrap(),
            OutputFormat::Png16
        );
    }
}
