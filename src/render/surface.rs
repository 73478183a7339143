//! Hit reconstruction: the surface point, normals, texture coordinates,
//! vertex colour and material of a hit, from the ray and what the
//! intersection found; and the albedo there.

use glam::{Vec2, Vec3, Vec3A, Vec4};

use super::scene::{Blas, InstanceShape, RenderScene};
use super::trace::Hit;
use crate::geom::float::{finite_by_difference, gamma};
use crate::geom::simd::Simd;
use crate::material::{Albedo, Material};

/// A surface point in render space.
#[derive(Clone, Copy, Debug)]
pub struct Surface {
    pub p: Vec3A,
    /// Absolute error bound of `p`, per axis.
    pub p_err: Vec3A,
    /// Unit geometric normal: outward for spheres, +y for quads and planes,
    /// counter-clockwise for triangles.
    pub ng: Vec3A,
    /// Unit shading normal, in `ng`'s hemisphere.
    pub ns: Vec3A,
    pub material: u32,
    /// Texture coordinates, sets 0 and 1 (zero where the mesh has none).
    pub uv: [Vec2; 2],
    /// Vertex colour (white where the mesh has none).
    pub color: Vec3,
    /// Vertex alpha (1 where the mesh has none).
    pub alpha: f32,
}

/// Reconstructs the surface point of `hit` for the ray `o + t d`. Always
/// inlined, so that it is compiled for its caller's target features (the
/// wave loop's shading stage has an AVX2 build).
#[inline(always)]
pub fn surface(scene: &RenderScene, o: Vec3A, d: Vec3A, hit: &Hit) -> Surface {
    let inst = &scene.instances[hit.instance as usize];
    // The hit's local ray, for the analytic shapes (a triangle's point
    // comes from its barycentrics), moved by the shift the hit kept.
    let local = || {
        let (ol, dl) = inst.to_local.ray_shifted(o, d, hit.u);
        (ol, dl, hit.t - hit.u)
    };
    let mut slot = 0;
    let mut uv = [Vec2::ZERO; 2];
    let mut color = Vec3::ONE;
    let mut alpha = 1.0;
    // The local normals; the shading one only where it differs from the
    // geometric one (a mesh's vertex normals), since where they are equal
    // the two come out of the transform and normalisation alike.
    let (pl, err_l, ngl, nsl) = match inst.shape {
        InstanceShape::Sphere { radius } => {
            let (ol, dl, tl) = local();
            let p = ol + tl * dl;
            // Re-project onto the sphere: the error is then a few ulps of |p|.
            let p = p * (radius / p.length());
            (p, gamma(5) * p.abs(), p, None)
        }
        InstanceShape::Quad { .. } | InstanceShape::Plane => {
            let (ol, dl, tl) = local();
            let mut p = ol + tl * dl;
            let err = gamma(5) * (ol.abs() + (tl * dl).abs());
            p.y = 0.0;
            (p, Vec3A::new(err.x, 0.0, err.z), Vec3A::Y, None)
        }
        InstanceShape::Mesh(m) => {
            let blas = &scene.meshes[m as usize];
            let [p0, p1, p2] = blas.triangles[hit.prim as usize];
            let (b1, b2) = (hit.u, hit.v);
            let b0 = 1.0 - b1 - b2;
            let p = b0 * p0 + b1 * p1 + b2 * p2;
            let err = gamma(7) * ((b0 * p0).abs() + (b1 * p1).abs() + (b2 * p2).abs());
            let ng = (p1 - p0).cross(p2 - p0);
            let prim = hit.prim as usize;
            let attributes = triangle_attributes(blas, hit.prim, b1, b2);
            uv = attributes.uv;
            if let Some(rgba) = attributes.color {
                color = rgba.truncate();
                alpha = rgba.w;
            }
            if let Some(s) = &blas.slots {
                slot = s[prim];
            }
            let ns = blas.normals.as_ref().and_then(|normals| {
                let [n0, n1, n2] = normals[hit.prim as usize];
                let n = b0 * n0 + b1 * n1 + b2 * n2;
                // Zero or NaN vertex normals fall back to the geometric one.
                (n.length_squared() > 0.0 && n.is_finite()).then_some(n)
            });
            (p, err, ng, ns)
        }
    };
    let (p, p_err) = inst.to_world.point_with_error(pl, err_l);
    let ng = unit_or_zero(inst.normal_to_world.apply(ngl));
    let ns = match nsl {
        None => ng,
        Some(nsl) => {
            let ns = unit_or_zero(inst.normal_to_world.apply(nsl));
            if ns == Vec3A::ZERO {
                ng
            } else if ns.dot(ng) < 0.0 {
                -ns
            } else {
                ns
            }
        }
    };
    Surface {
        p,
        p_err,
        ng,
        ns,
        material: scene.material_slots
            [(inst.materials + slot.min(inst.material_count - 1)) as usize],
        uv,
        color,
        alpha,
    }
}

/// `v.normalize_or_zero()`, bit for bit: glam's reciprocal length, and its
/// test that the reciprocal is finite and positive as two floating-point
/// comparisons ([`finite_by_difference`]); glam's `is_finite() && > 0` is
/// compiled to integer arithmetic on the float's bits.
#[inline(always)]
fn unit_or_zero(v: Vec3A) -> Vec3A {
    let r = v.length_recip();
    if (r > 0.0) & finite_by_difference(r) {
        v * r
    } else {
        Vec3A::ZERO
    }
}

/// Texture coordinates and vertex colour of a mesh's triangle at
/// barycentrics `(b1, b2)`.
pub struct TriangleAttributes {
    /// Sets 0 and 1 (zero where the mesh has none).
    pub uv: [Vec2; 2],
    /// RGB and alpha, where the mesh has vertex colours.
    pub color: Option<Vec4>,
}

/// Interpolates triangle `prim`'s vertex attributes at `(b1, b2)`.
#[inline]
pub fn triangle_attributes(blas: &Blas, prim: u32, b1: f32, b2: f32) -> TriangleAttributes {
    let b0 = 1.0 - b1 - b2;
    let prim = prim as usize;
    let mut uv = [Vec2::ZERO; 2];
    for (set, uvs) in uv.iter_mut().zip(&blas.uvs) {
        if let Some(t) = uvs {
            let [a, b, c] = t[prim];
            *set = b0 * a + b1 * b + b2 * c;
        }
    }
    let color = blas.colors.as_ref().map(|c| {
        let [a, b, cc] = c[prim];
        b0 * a + b1 * b + b2 * cc
    });
    TriangleAttributes { uv, color }
}

/// The material's alpha at a point with UV sets `uv` and vertex alpha
/// `vertex_alpha`: its factor times its albedo texture's alpha and the
/// vertex alpha (glTF's base colour alpha).
#[inline]
pub fn alpha(m: &Material, uv: &[Vec2; 2], vertex_alpha: f32) -> f32 {
    let mut a = m.alpha * vertex_alpha;
    if let Some(t) = &m.albedo_texture {
        a *= t.sample_alpha(uv);
    }
    a
}

/// The material's albedo at a surface point: its colour or checker, times
/// its texture and the vertex colour. Always inlined, as [`surface`] is: left
/// to the compiler, the shading stage's AVX2 build called it, with the
/// surface written out to memory for it (classic scene, 320x180, 9 spp:
/// 680.8 M instructions in all against 657.4 M inlined; glass_floor at
/// 4 spp: 752.4 M against 733.7 M).
#[inline(always)]
pub fn albedo(isa: impl Simd, scene: &RenderScene, m: &Material, s: &Surface) -> Vec3 {
    let mut a = base_albedo(isa, scene, m, s.p) * s.color;
    if let Some(t) = &m.albedo_texture {
        a *= t.sample(&s.uv);
    }
    a
}

#[inline(always)]
fn base_albedo(isa: impl Simd, scene: &RenderScene, m: &Material, p: Vec3A) -> Vec3 {
    match m.albedo {
        Albedo::Solid(c) => c,
        Albedo::Checker { size, a, b } => {
            // World coordinates in f64: the checker is anchored to the world.
            let x = scene.origin.x + p.x as f64;
            let z = scene.origin.z + p.z as f64;
            let cell = isa
                .floor_i64(x / size)
                .wrapping_add(isa.floor_i64(z / size));
            if cell.rem_euclid(2) == 0 { a } else { b }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `unit_or_zero` is glam's `normalize_or_zero`, bit for bit, where the
    /// reciprocal length is ordinary, zero (an infinite or overflowing
    /// length), infinite (a zero or underflowing one) or NaN.
    #[test]
    fn unit_or_zero_is_normalize_or_zero_bit_for_bit() {
        let (inf, nan) = (f32::INFINITY, f32::NAN);
        let mut cases = vec![
            Vec3A::ZERO,
            Vec3A::new(-0.0, 0.0, -0.0),
            Vec3A::new(1e-30, 0.0, 0.0),
            Vec3A::new(1e-20, -3e-21, 2e-22),
            Vec3A::new(3e38, 3e38, 0.0),
            Vec3A::new(1e19, 1e19, 1e19),
            Vec3A::new(inf, 0.0, 1.0),
            Vec3A::new(nan, 1.0, 0.0),
            Vec3A::new(0.3, -0.8, 0.52),
        ];
        // Random bit patterns, from the crate's integer hash.
        let mut state = 0x2545_f491u32;
        for _ in 0..10_000 {
            let mut c = [0.0f32; 3];
            for x in &mut c {
                state = crate::geom::sampling::hash(state);
                *x = f32::from_bits(state);
            }
            cases.push(Vec3A::from_array(c));
        }
        for v in cases {
            let bits = |v: Vec3A| v.to_array().map(f32::to_bits);
            assert_eq!(bits(unit_or_zero(v)), bits(v.normalize_or_zero()), "{v:?}");
        }
    }
}
