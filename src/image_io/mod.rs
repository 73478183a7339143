//! Image output: PNG (8- or 16-bit sRGB), EXR (linear f32), HDR (Radiance
//! RGBE), chosen by extension. Files are written to a temporary sibling and
//! renamed into place, so a failed or interrupted write leaves no partial
//! image and never clobbers an existing file with a broken one.

pub mod compare;

use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::{Path, PathBuf};

use image::{ImageBuffer, ImageFormat, Rgb};
use rayon::prelude::*;

use crate::color::{Look, Srgb8, srgb_decode, srgb_encode};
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
    /// The format's name, for messages.
    pub fn name(self) -> &'static str {
        match self {
            Self::Png8 => "8-bit PNG",
            Self::Png16 => "16-bit PNG",
            Self::Exr => "EXR",
            Self::Hdr => "HDR",
        }
    }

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
/// extension, not a folder, a folder that exists (it is created if
/// missing, as Blender does for render paths) and takes a new file, and
/// no read-only file of that name unless `replace_read_only`. Errors name
/// `path`.
pub fn check_output(path: &Path, png16: bool, replace_read_only: bool) -> Result<OutputFormat> {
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
    if !replace_read_only {
        refuse_read_only(path)?;
    }
    Ok(format)
}

/// Refuses to replace an existing read-only file at `path`: a user who
/// protected an image keeps it unless they pass `--replace-read-only`.
pub fn refuse_read_only(path: &Path) -> Result<()> {
    if std::fs::metadata(path).is_ok_and(|m| m.permissions().readonly()) {
        return Err(Error::Io {
            path: path.to_path_buf(),
            source: std::io::Error::new(
                std::io::ErrorKind::PermissionDenied,
                "exists and is read-only: wavetrace will not replace it (make it writable, remove it, or pass --replace-read-only)",
            ),
        });
    }
    Ok(())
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
    write_atomically(path, |out| {
        encode_to(film, out, format, look).map_err(|e| encode_error(path, format, e))
    })
}

/// Writes `path` through `.NAME.PID.tmp` beside it, flushed to disk and
/// renamed into place: a failed write (a full disk, an encoder error, a
/// kill) never leaves a partial `path` and keeps the file it would have
/// replaced. Stale temporaries of `path` from killed runs are removed
/// first. Errors name `path`, never the temporary.
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> Result<()>,
) -> Result<()> {
    let io_err = |source| Error::Io {
        path: path.to_path_buf(),
        source,
    };
    let name = path
        .file_name()
        .map_or("image".into(), |n| n.to_string_lossy().into_owned());
    remove_stale_temporaries(path);
    let tmp = parent_dir(path).join(format!(".{name}.{}.tmp", std::process::id()));
    let result = File::create(&tmp).map_err(io_err).and_then(|file| {
        let mut out = BufWriter::new(file);
        write(&mut out)?;
        let file = out.into_inner().map_err(|e| io_err(e.into_error()))?;
        file.sync_all().map_err(io_err)?;
        std::fs::rename(&tmp, path).map_err(io_err)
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

/// Encodes `film` into `out`.
fn encode_to<W: Write + Seek>(
    film: &Film,
    out: &mut W,
    format: OutputFormat,
    look: Look,
) -> image::ImageResult<()> {
    let (exposure, curve) = match format {
        OutputFormat::Png8 | OutputFormat::Png16 => (look.scale(&film.pixels), look.tonemap),
        _ => (1.0, crate::color::Tonemap::Clamp),
    };
    let (w, h) = (film.width, film.height);
    let encoded = |v: f32| srgb_encode(curve.apply(v * exposure));
    match format {
        OutputFormat::Png8 => {
            let srgb8 = Srgb8::new();
            let raw = per_channel(film, |v| srgb8.code(curve.apply(v * exposure)));
            rgb_image::<u8>(w, h, raw).write_to(out, ImageFormat::Png)
        }
        OutputFormat::Png16 => {
            let raw = per_channel(film, |v| (encoded(v) * 65535.0 + 0.5) as u16);
            rgb_image::<u16>(w, h, raw).write_to(out, ImageFormat::Png)
        }
        OutputFormat::Exr | OutputFormat::Hdr => {
            let img =
                ImageBuffer::<Rgb<f32>, _>::from_fn(w, h, |x, y| Rgb(film.get(x, y).to_array()));
            let f = if format == OutputFormat::Exr {
                ImageFormat::OpenExr
            } else {
                ImageFormat::Hdr
            };
            img.write_to(out, f)
        }
    }
}

/// `f` of every channel of `film`, pixel after pixel, row-major; on the
/// rayon workers, a row at a time (the transfer curve a channel is most of
/// an image's writing: a `powf` for 16 bits, [`Srgb8`]'s table for 8).
fn per_channel<T: Copy + Default + Send>(film: &Film, f: impl Fn(f32) -> T + Sync) -> Vec<T> {
    let mut raw = vec![T::default(); film.pixels.len() * 3];
    // A row of pixels (at least one: a chunk size is never zero).
    let w = (film.width as usize).max(1);
    raw.par_chunks_mut(3 * w)
        .zip(film.pixels.par_chunks(w))
        .for_each(|(out, pixels)| {
            for (o, c) in out.chunks_exact_mut(3).zip(pixels) {
                for (o, v) in o.iter_mut().zip(c.to_array()) {
                    *o = f(v);
                }
            }
        });
    raw
}

/// The `w x h` RGB image of the row-major channels `raw` (as
/// [`per_channel`] makes them, of the film's size).
fn rgb_image<T>(w: u32, h: u32, raw: Vec<T>) -> ImageBuffer<Rgb<T>, Vec<T>>
where
    Rgb<T>: image::Pixel<Subpixel = T>,
{
    ImageBuffer::from_raw(w, h, raw).expect("per_channel makes three channels a pixel")
}

/// An encoder's error as the user should read it, naming `path`. The
/// `image` crate reports every OpenEXR failure, writes included, as a
/// "Format error decoding" one; while writing, it is an encoding error, so
/// it is said so here, with the underlying cause (a full disk, say).
fn encode_error(path: &Path, format: OutputFormat, e: image::ImageError) -> Error {
    let name = format.name();
    let message = match e {
        image::ImageError::IoError(source) => {
            return Error::Io {
                path: path.to_path_buf(),
                source,
            };
        }
        image::ImageError::Decoding(d) => match std::error::Error::source(&d) {
            Some(cause) => format!("cannot encode {name}: {cause}"),
            None => format!("cannot encode {name}"),
        },
        other => format!("cannot encode {name}: {other}"),
    };
    Error::Image {
        path: path.to_path_buf(),
        message,
    }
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

    /// A disk that fills after `room` bytes.
    struct FullDisk {
        data: std::io::Cursor<Vec<u8>>,
        room: usize,
    }

    impl Write for FullDisk {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            let left = self.room.saturating_sub(self.data.get_ref().len());
            if left == 0 {
                return Err(std::io::Error::from(std::io::ErrorKind::StorageFull));
            }
            self.data.write(&buf[..buf.len().min(left)])
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    impl Seek for FullDisk {
        fn seek(&mut self, pos: std::io::SeekFrom) -> std::io::Result<u64> {
            self.data.seek(pos)
        }
    }

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("wavetrace-io-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn a_full_disk_is_an_encoding_error_naming_the_output_for_every_format() {
        let mut film = Film::new(64, 48);
        for (i, p) in film.pixels.iter_mut().enumerate() {
            *p = glam::Vec3::splat(i as f32 * 0.37).fract();
        }
        let path = Path::new("/renders/out.img");
        for format in [
            OutputFormat::Png8,
            OutputFormat::Png16,
            OutputFormat::Exr,
            OutputFormat::Hdr,
        ] {
            let mut disk = FullDisk {
                data: Default::default(),
                room: 100,
            };
            let e = encode_to(&film, &mut disk, format, Look::default())
                .map_err(|e| encode_error(path, format, e))
                .expect_err("a full disk must fail the write");
            let text = e.to_string();
            assert!(text.starts_with("/renders/out.img: "), "{format:?}: {text}");
            assert!(!text.contains("decoding"), "{format:?}: {text}");
            assert!(
                text.to_lowercase().contains("space") || text.contains("full"),
                "{format:?} does not give the cause: {text}"
            );
        }
    }

    #[test]
    fn a_failed_write_keeps_the_old_file_and_leaves_no_temporary() {
        let dir = scratch("keep");
        let path = dir.join("frame.png");
        std::fs::write(&path, b"the user's image").unwrap();
        let e = write_atomically(&path, |out| {
            out.write_all(&[7; 10_000]).unwrap();
            Err(Error::Io {
                path: path.clone(),
                source: std::io::Error::from(std::io::ErrorKind::StorageFull),
            })
        })
        .unwrap_err();
        assert!(e.to_string().contains("frame.png"), "{e}");
        assert_eq!(std::fs::read(&path).unwrap(), b"the user's image");
        let left: Vec<_> = std::fs::read_dir(&dir).unwrap().flatten().collect();
        assert_eq!(left.len(), 1, "a temporary was left: {left:?}");
        // And a write that succeeds replaces it whole.
        write_atomically(&path, |out| {
            out.write_all(b"new").unwrap();
            Ok(())
        })
        .unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"new");
        let _ = std::fs::remove_dir_all(&dir);
    }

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
