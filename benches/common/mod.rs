//! Geometry shared by the benchmarks.

use glam::Vec3;
use wavetrace::scene::components::MeshGeometry;

/// A UV sphere of `n x n` quads: 2 n (n - 1) triangles.
pub fn sphere_mesh(n: u32) -> MeshGeometry {
    let mut positions = Vec::new();
    for r in 0..=n {
        let theta = std::f32::consts::PI * r as f32 / n as f32;
        for s in 0..n {
            let phi = 2.0 * std::f32::consts::PI * s as f32 / n as f32;
            positions.push(Vec3::new(
                theta.sin() * phi.cos(),
                theta.cos(),
                theta.sin() * phi.sin(),
            ));
        }
    }
    let v = |r: u32, s: u32| r * n + s % n;
    let mut indices = Vec::new();
    for r in 0..n {
        for s in 0..n {
            if r > 0 {
                indices.push([v(r, s), v(r, s + 1), v(r + 1, s + 1)]);
            }
            if r + 1 < n {
                indices.push([v(r, s), v(r + 1, s + 1), v(r + 1, s)]);
            }
        }
    }
    MeshGeometry {
        positions,
        normals: None,
        indices,
        ..Default::default()
    }
}
