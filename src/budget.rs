//! Memory a frame will need, estimated before anything is allocated, and
//! checked against what the machine has: a frame too large for it is
//! refused with both figures instead of dying half-way in the allocator.

use crate::error::{Error, Result};
use crate::image_io::OutputFormat;
use crate::render::tiles::rays_per_tile;
use crate::settings::RenderSettings;

/// Bytes per pixel held at once while a frame is rendered and written:
/// the film (RGB f32), the tiles' blocks before they are copied into it
/// (RGB f32), and the encoded image the writer builds.
fn bytes_per_pixel(format: OutputFormat) -> u64 {
    let film = 12;
    let blocks = 12;
    let encoded = match format {
        OutputFormat::Png8 => 3,
        OutputFormat::Png16 => 6,
        // RGB f32 and the encoder's own copy.
        OutputFormat::Exr | OutputFormat::Hdr => 24,
    };
    film + blocks + encoded
}

/// Bytes of a worker's wave buffers: rays, paths, hits and shadow rays for
/// a tile's camera rays, two waves deep.
const BYTES_PER_TILE_RAY: u64 = 2 * (7 * 4 + 18) + 20 + (7 * 4 + 16);

/// The estimated peak memory of rendering and writing one frame, bytes.
pub fn frame_bytes(settings: &RenderSettings, format: OutputFormat, threads: usize) -> u64 {
    let pixels = settings.width as u64 * settings.height as u64;
    pixels * bytes_per_pixel(format)
        + threads as u64 * rays_per_tile(settings) as u64 * BYTES_PER_TILE_RAY
}

/// Memory available to this process, bytes: `MemAvailable` of
/// `/proc/meminfo`, plus the freed blocks the process allocator keeps for
/// reuse ([`crate::alloc::cached_bytes`]), or `None` where `/proc/meminfo`
/// cannot be read.
pub fn available_bytes() -> Option<u64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024 + crate::alloc::cached_bytes() as u64)
}

fn gib(bytes: u64) -> f64 {
    bytes as f64 / (1u64 << 30) as f64
}

/// Refuses a frame whose estimate exceeds the available memory (when that
/// is known), naming both.
pub fn check_frame_memory(
    settings: &RenderSettings,
    format: OutputFormat,
    threads: usize,
) -> Result<()> {
    let need = frame_bytes(settings, format, threads);
    match available_bytes() {
        Some(have) if need > have => Err(Error::Settings(format!(
            "a {}x{} frame needs about {:.1} GiB ({} bytes per pixel for the film, its tiles and the encoded image), but only {:.1} GiB is available",
            settings.width,
            settings.height,
            gib(need),
            bytes_per_pixel(format),
            gib(have)
        ))),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_estimate_grows_with_pixels_and_format() {
        let s = RenderSettings {
            width: 1000,
            height: 500,
            ..Default::default()
        };
        let png = frame_bytes(&s, OutputFormat::Png8, 1);
        let exr = frame_bytes(&s, OutputFormat::Exr, 1);
        // 500,000 pixels at 27 and 48 bytes, plus one worker's buffers.
        let worker = rays_per_tile(&s) as u64 * BYTES_PER_TILE_RAY;
        assert_eq!(png, 500_000 * 27 + worker);
        assert_eq!(exr, 500_000 * 48 + worker);
        let huge = RenderSettings {
            width: 65536,
            height: 65536,
            ..Default::default()
        };
        // 2^32 pixels: over 100 GiB, more than any machine here has.
        assert!(frame_bytes(&huge, OutputFormat::Png8, 2) > 100 << 30);
        assert!(
            check_frame_memory(&huge, OutputFormat::Png8, 2).is_err_and(|e| {
                let m = e.to_string();
                m.contains("GiB") && m.contains("available") && m.contains("65536x65536")
            }) || available_bytes().is_none()
        );
    }
}
