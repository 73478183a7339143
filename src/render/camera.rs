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

/// [`direction`] through eight film points `(fx[i], fy[i])` at once, as
/// columns (`[axis][lane]`): lane for lane its bits, from the same
/// operations in the same order (glam's sum `(x² + y²) + z²`, then one
/// square root and a division per component, each correctly rounded), in
/// loops that compile to vector code: one ray at a time, the square root
/// and the division ran one after the other on every ray.
#[inline(always)]
pub fn directions8(
    cam: &CameraRays,
    fx: &[f32; 8],
    fy: &[f32; 8],
    inv_w: f32,
    inv_h: f32,
) -> [[f32; 8]; 3] {
    let mut d = [[0.0f32; 8]; 3];
    for i in 0..8 {
        let a = 2.0 * (fx[i] * inv_w) - 1.0;
        let b = 1.0 - 2.0 * (fy[i] * inv_h);
        for (c, dc) in d.iter_mut().enumerate() {
            dc[i] = cam.forward[c] + a * cam.right[c] + b * cam.up[c];
        }
    }
    for i in 0..8 {
        let (x, y, z) = (d[0][i], d[1][i], d[2][i]);
        let len = (x * x + y * y + z * z).sqrt();
        for dc in &mut d {
            dc[i] /= len;
        }
    }
    d
}

/// Film position of sub-pixel sample (a, b) of pixel (x, y) on a k x k grid.
#[inline]
pub fn sample_position(x: u32, y: u32, a: u32, b: u32, k: u32) -> (f32, f32) {
    grid_position(x, y, a, b, 1.0 / k as f32)
}

/// [`sample_position`] with the grid's `1 / k` given, for loops over many
/// samples of one grid.
#[inline(always)]
pub fn grid_position(x: u32, y: u32, a: u32, b: u32, inv_k: f32) -> (f32, f32) {
    (
        grid_coordinate(x as f32, a, inv_k),
        grid_coordinate(y as f32, b, inv_k),
    )
}

/// One coordinate of [`grid_position`]: sub-sample `a` of the pixel whose
/// coordinate (an integer) is `x`.
#[inline(always)]
pub fn grid_coordinate(x: f32, a: u32, inv_k: f32) -> f32 {
    x + (a as f32 + 0.5) * inv_k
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

    /// Eight lanes at once give [`direction`]'s bits: film points across
    /// and beyond a film, at the corners and centres of pixels and of
    /// sub-pixels, for a camera not aligned with any axis.
    #[test]
    fn eight_lanes_give_one_rays_bits() {
        let cam = CameraRays {
            forward: Vec3A::new(0.31, -0.22, 0.92),
            right: Vec3A::new(0.71, 0.013, -0.24) * 0.83,
            up: Vec3A::new(0.05, 0.97, 0.23) * 0.47,
        };
        let (w, h) = (641.0f32, 479.0f32);
        let points: Vec<(f32, f32)> = (0..1203u32)
            .map(|k| {
                let fx = (k % 97) as f32 * 6.77 - 12.5 + (k % 7) as f32 / 7.0;
                let fy = (k / 97) as f32 * 39.3 + (k % 5) as f32 * 0.125;
                (fx, fy)
            })
            .collect();
        for c in points.chunks(8) {
            let mut fx = [0.0f32; 8];
            let mut fy = [0.0f32; 8];
            for (i, p) in c.iter().enumerate() {
                (fx[i], fy[i]) = (p.0, p.1);
            }
            let d = directions8(&cam, &fx, &fy, 1.0 / w, 1.0 / h);
            for i in 0..8 {
                let one = direction(&cam, fx[i], fy[i], 1.0 / w, 1.0 / h);
                for a in 0..3 {
                    assert_eq!(
                        d[a][i].to_bits(),
                        one[a].to_bits(),
                        "({}, {})",
                        fx[i],
                        fy[i]
                    );
                }
            }
        }
    }

    #[test]
    fn sub_pixel_grid_is_centred() {
        assert_eq!(sample_position(3, 7, 0, 0, 1), (3.5, 7.5));
        assert_eq!(sample_position(0, 0, 0, 0, 4), (0.125, 0.125));
        assert_eq!(sample_position(0, 0, 3, 1, 4), (0.875, 0.375));
    }
}
