//! The limits every loaded value is held to, so that nothing the loaders
//! accept can overflow the f32 arithmetic of BVH builds and rendering.
//!
//! A scene's coordinates, sizes, scales and other numbers may be at most
//! [`MAX_MAGNITUDE`] in size: 1e12 is far past any real scene (a light year
//! in millimetres is 1e19; a planet in metres 1e7), and keeps the squares
//! and products the BVH builder forms (surface areas of bounds, up to
//! (2e12 x a scale)^2) well inside f32's 3.4e38. Reflection and
//! transmission weights may be at most [`MAX_WEIGHT`] per channel, so that
//! 64 bounces cannot overflow a path weight. Animations may span at most
//! [`MAX_FRAMES`] frames.

/// Largest magnitude of any coordinate, size, scale or other number.
pub const MAX_MAGNITUDE: f64 = 1e12;

/// Largest reflection or transmission weight per channel: 2^64 after the
/// deepest path still fits f32 with room for radiance.
pub const MAX_WEIGHT: f32 = 2.0;

/// Most frames an animation's own range may span.
pub const MAX_FRAMES: u32 = 10_000_000;

/// Whether `x` is finite and within [`MAX_MAGNITUDE`].
pub fn in_range(x: f64) -> bool {
    x.is_finite() && x.abs() <= MAX_MAGNITUDE
}

/// The frame count `ceil(duration * fps) + 1` of an animation of
/// `duration` seconds, if it is at most [`MAX_FRAMES`].
pub fn frame_count(duration: f64, fps: f64) -> Option<u32> {
    let last = (duration * fps).ceil();
    (last.is_finite() && last >= 0.0 && last < MAX_FRAMES as f64).then(|| last as u32 + 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits() {
        assert!(in_range(1e12) && in_range(-1e12) && !in_range(1.1e12) && !in_range(f64::NAN));
        assert_eq!(frame_count(1.0, 24.0), Some(25));
        assert_eq!(frame_count(0.0, 24.0), Some(1));
        assert_eq!(frame_count(3e38, 24.0), None);
        assert_eq!(frame_count(1.0, 1e300), None);
    }
}
