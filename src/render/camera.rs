//! Camera rays: CONVENTIONS' pinhole through the k x k sub-pixel centres.

use glam::Vec3A;

use super::scene::CameraRays;

/// Direction through film point (`fx`, `fy`) in pixels, (0, 0) the top-left
/// corner of the image: `normalize(f + (2s - 1) R + (1 - 2t) U)` with
/// `s = fx / W`, `t = fy / H`.
#[inline]
pub fn direction(cam: &CameraRays, fx: f32, fy: f32, inv_w: f32, inv_h: f32) -> Vec3A {
    let s = fx * inv_w;
    let t = fy * inv_h;
    (cam.forward + (2.0 * s - 1.0) * cam.right + (1.0 - 2.0 * t) * cam.up).normalize()
}

/// Film position of sub-pixel sample (a, b) of pixel (x, y) on a k x k grid.
#[inline]
pub fn sample_position(x: u32, y: u32, a: u32, b: u32, k: u32) -> (f32, f32) {
    let inv_k = 1.0 / k as f32;
    (
        x as f32 + (a as f32 + 0.5) * inv_k,
        y as f32 + (b as f32 + 0.5) * inv_k,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centre_ray_is_forward_and_corners_span_fov() {
        let tan = (20f32).to_radians().tan();
        let cam = CameraRays {
            forward: Vec3A::Z,
            right: Vec3A::X * tan * 2.0,
            up: Vec3A::Y * tan,
        };
        let (w, h) = (200.0, 100.0);
        let c = direction(&cam, 100.0, 50.0, 1.0 / w, 1.0 / h);
        assert!((c - Vec3A::Z).length() < 1e-7);
        // Top edge centre: 20 degrees up from forward.
        let top = direction(&cam, 100.0, 0.0, 1.0 / w, 1.0 / h);
        assert!((top.y.atan2(top.z).to_degrees() - 20.0).abs() < 1e-4);
        // Left edge: -x (image left), horizontal extent follows the aspect.
        let left = direction(&cam, 0.0, 50.0, 1.0 / w, 1.0 / h);
        assert!((left.x / left.z + 2.0 * tan).abs() < 1e-6);
    }

    #[test]
    fn sub_pixel_grid_is_centred() {
        assert_eq!(sample_position(3, 7, 0, 0, 1), (3.5, 7.5));
        assert_eq!(sample_position(0, 0, 0, 0, 4), (0.125, 0.125));
        assert_eq!(sample_position(0, 0, 3, 1, 4), (0.875, 0.375));
    }
}
