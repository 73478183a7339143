//! Floating-point error bounds on hit points, and ray origins offset past
//! them (pbrt-v4 sections 6.8.5-6.8.6).
//!
//! A computed hit point `p` lies within `p_err` (per axis, absolute) of the
//! true surface. Moving it along the geometric normal by `dot(|n|, p_err)` and
//! rounding away from the surface puts a spawned ray's origin strictly on the
//! requested side, whatever the scene's scale.

use glam::{Affine3A, Mat3A, Vec3A};

use super::float::gamma;

/// Transforms `p` (with absolute error `p_err`) by `m`, returning the point
/// and a conservative bound on its new absolute error.
#[inline(always)]
pub fn transform_point_with_error(m: &Affine3A, p: Vec3A, p_err: Vec3A) -> (Vec3A, Vec3A) {
    let q = m.transform_point3a(p);
    let ax = m.matrix3.x_axis.abs();
    let ay = m.matrix3.y_axis.abs();
    let az = m.matrix3.z_axis.abs();
    let abs_mul = |v: Vec3A| ax * v.x + ay * v.y + az * v.z;
    let err =
        (gamma(3) + 1.0) * abs_mul(p_err) + gamma(3) * (abs_mul(p.abs()) + m.translation.abs());
    (q, err)
}

/// Transforms a ray by `m` and moves its origin forward to the edge of the
/// transform's rounding error, so a ray that starts just off a surface in one
/// frame is still off it in the other (pbrt-v4's `Transform::operator()(Ray)`).
/// Returns the new origin, direction and the parameter shift `dt`: a hit at
/// `t` on the transformed ray is at `t + dt` on the original one.
#[inline(always)]
pub fn transform_ray(m: &Affine3A, o: Vec3A, d: Vec3A) -> (Vec3A, Vec3A, f32) {
    let (o2, o_err) = transform_point_with_error(m, o, Vec3A::ZERO);
    finish_ray(o2, o_err, m.transform_vector3a(d))
}

/// The end of [`transform_ray`]: the transformed origin `o2` (error
/// `o_err`) moved along the transformed direction `d2` to the edge of its
/// error.
#[inline(always)]
fn finish_ray(o2: Vec3A, o_err: Vec3A, d2: Vec3A) -> (Vec3A, Vec3A, f32) {
    let len2 = d2.length_squared();
    if len2 > 0.0 {
        let dt = d2.abs().dot(o_err) / len2;
        (o2 + d2 * dt, d2, dt)
    } else {
        (o2, d2, 0.0)
    }
}

/// An affine transform prepared for rays and points, knowing whether its
/// linear part is exactly the identity: then a ray or point is moved by
/// additions alone, with [`transform_ray`]'s and
/// [`transform_point_with_error`]'s results bit for bit (for finite
/// inputs), instead of three matrix products. Objects placed by a
/// translation (the classic scene's spheres and floor) are the common case.
#[derive(Clone, Copy, Debug)]
pub struct RayTransform {
    pub affine: Affine3A,
    /// Whether `affine.matrix3` is the identity, bit for bit (a `-0.0` off
    /// the diagonal changes the signs of zeros, so it does not count).
    translation_only: bool,
}

impl RayTransform {
    pub fn new(affine: Affine3A) -> Self {
        Self {
            affine,
            translation_only: is_identity(&affine.matrix3),
        }
    }

    /// Whether the linear part is exactly the identity.
    #[inline]
    pub fn is_translation(&self) -> bool {
        self.translation_only
    }

    /// [`transform_ray`] by this transform.
    #[inline(always)]
    pub fn ray(&self, o: Vec3A, d: Vec3A) -> (Vec3A, Vec3A, f32) {
        if self.translation_only {
            let (o2, o_err) = self.point_with_error(o, Vec3A::ZERO);
            finish_ray(o2, o_err, identity_times(d))
        } else {
            transform_ray(&self.affine, o, d)
        }
    }

    /// [`ray`](Self::ray)'s origin and direction for a ray whose parameter
    /// shift `dt` [`ray`](Self::ray) has already given (a hit records it):
    /// the same bits, without the error bound and the division that give
    /// `dt`.
    #[inline(always)]
    pub fn ray_shifted(&self, o: Vec3A, d: Vec3A, dt: f32) -> (Vec3A, Vec3A) {
        let (o2, d2) = if self.translation_only {
            (
                identity_times(o) + self.affine.translation,
                identity_times(d),
            )
        } else {
            (
                self.affine.transform_point3a(o),
                self.affine.transform_vector3a(d),
            )
        };
        if d2.length_squared() > 0.0 {
            (o2 + d2 * dt, d2)
        } else {
            (o2, d2)
        }
    }

    /// [`ray`](Self::ray) for eight rays in structure-of-arrays lanes
    /// (`o[axis][lane]`): the new origins, directions and parameter shifts,
    /// lane for lane [`ray`](Self::ray)'s, bit for bit: each line of
    /// [`ray`](Self::ray)'s arithmetic, in the same order, as one lane-wise
    /// loop (eight-wide instructions under the AVX2 dispatch). A
    /// translation takes [`ray`](Self::ray)'s shortcut, any other transform
    /// [`transform_ray`]'s products.
    #[inline(always)]
    pub fn ray8(&self, o: &[[f32; 8]; 3], d: &[[f32; 8]; 3]) -> Rays8Moved {
        let mut out = Rays8Moved::default();
        if !self.translation_only {
            let m = &self.affine;
            let (x, y, z, t) = (
                m.matrix3.x_axis.to_array(),
                m.matrix3.y_axis.to_array(),
                m.matrix3.z_axis.to_array(),
                m.translation.to_array(),
            );
            let (ax, ay, az) = (x.map(f32::abs), y.map(f32::abs), z.map(f32::abs));
            // `transform_point_with_error`'s `abs_mul(p_err)` with a zero
            // error: the same for every lane.
            let zero_err: [f32; 3] = std::array::from_fn(|a| {
                (gamma(3) + 1.0) * (ax[a] * 0.0 + ay[a] * 0.0 + az[a] * 0.0)
            });
            for i in 0..8 {
                let (o0, o1, o2) = (o[0][i], o[1][i], o[2][i]);
                let (d0, d1, d2) = (d[0][i], d[1][i], d[2][i]);
                let mut err = [0.0f32; 3];
                for a in 0..3 {
                    // glam's `Mat3A * Vec3A`: the axes' products summed in
                    // order, then the translation.
                    out.o[a][i] = x[a] * o0 + y[a] * o1 + z[a] * o2 + t[a];
                    let abs_o = ax[a] * o0.abs() + ay[a] * o1.abs() + az[a] * o2.abs();
                    err[a] = zero_err[a] + gamma(3) * (abs_o + t[a].abs());
                    out.d[a][i] = x[a] * d0 + y[a] * d1 + z[a] * d2;
                }
                finish8(&mut out, i, &err);
            }
            return out;
        }
        let t = self.affine.translation;
        // `identity_times`, lane by lane: `v` where all three components
        // have their sign bit set, else `v + 0.0`.
        let all_negative = |v: &[[f32; 8]; 3], i: usize| {
            (v[0][i].to_bits() & v[1][i].to_bits() & v[2][i].to_bits()) >> 31 != 0
        };
        for i in 0..8 {
            let (o_neg, d_neg) = (all_negative(o, i), all_negative(d, i));
            let mut err = [0.0f32; 3];
            for a in 0..3 {
                let oi = if o_neg { o[a][i] } else { o[a][i] + 0.0 };
                out.o[a][i] = oi + t[a];
                // `point_with_error` with a zero error in: the error of
                // `|o|` (never all negative) plus the translation's.
                err[a] = (gamma(3) + 1.0) * 0.0 + gamma(3) * ((o[a][i].abs() + 0.0) + t[a].abs());
                out.d[a][i] = if d_neg { d[a][i] } else { d[a][i] + 0.0 };
            }
            finish8(&mut out, i, &err);
        }
        out
    }

    /// [`transform_point_with_error`] by this transform.
    #[inline(always)]
    pub fn point_with_error(&self, p: Vec3A, p_err: Vec3A) -> (Vec3A, Vec3A) {
        if self.translation_only {
            // The general formula with every product by the identity (and
            // by its absolute value, the identity too) replaced by its value.
            // In the error, `identity_times` would only change the sign of a
            // zero of `p_err` (then added to a term that is `+0.0` or more)
            // or quiet a signalling NaN of `|p|` (which the sum with `|t|`
            // quiets anyway), so the same bits come without it.
            let t = self.affine.translation;
            let err = (gamma(3) + 1.0) * p_err + gamma(3) * (p.abs() + t.abs());
            (identity_times(p) + t, err)
        } else {
            transform_point_with_error(&self.affine, p, p_err)
        }
    }
}

/// [`finish_ray`] for lane `i` of `out`, whose origin and direction are
/// moved and whose origin's error is `err`.
#[inline(always)]
fn finish8(out: &mut Rays8Moved, i: usize, err: &[f32; 3]) {
    let (dx, dy, dz) = (out.d[0][i], out.d[1][i], out.d[2][i]);
    let len2 = dx * dx + dy * dy + dz * dz;
    let dt = (dx.abs() * err[0] + dy.abs() * err[1] + dz.abs() * err[2]) / len2;
    let moved = len2 > 0.0;
    for a in 0..3 {
        let shifted = out.o[a][i] + out.d[a][i] * dt;
        out.o[a][i] = if moved { shifted } else { out.o[a][i] };
    }
    out.dt[i] = if moved { dt } else { 0.0 };
}

/// Eight rays moved by [`RayTransform::ray8`]: origins and directions
/// (`[axis][lane]`) and each lane's parameter shift.
#[derive(Clone, Copy, Debug, Default)]
pub struct Rays8Moved {
    pub o: [[f32; 8]; 3],
    pub d: [[f32; 8]; 3],
    pub dt: [f32; 8],
}

/// Whether `m` is the identity, bit for bit (a `-0.0` off the diagonal
/// changes the signs of zeros in products, so it does not count).
fn is_identity(m: &Mat3A) -> bool {
    m.to_cols_array().map(f32::to_bits) == Mat3A::IDENTITY.to_cols_array().map(f32::to_bits)
}

/// The inverse transpose of a transform's linear part, for normals,
/// knowing whether it is exactly the identity (an object placed by a
/// translation): then a normal is moved without the matrix product.
#[derive(Clone, Copy, Debug)]
pub struct NormalTransform {
    pub matrix: Mat3A,
    identity: bool,
}

impl NormalTransform {
    pub fn new(matrix: Mat3A) -> Self {
        Self {
            matrix,
            identity: is_identity(&matrix),
        }
    }

    /// Whether the matrix is exactly the identity.
    #[inline]
    pub fn is_identity(&self) -> bool {
        self.identity
    }

    /// `matrix * n`, bit for bit where `n` is finite. Where it is not, the
    /// result is not finite either (the identity's shortcut keeps `n`'s
    /// infinite or NaN component where the product would also turn its
    /// zeros into NaNs), so a normalisation that maps every non-finite
    /// vector to zero gives the same answer from both.
    #[inline(always)]
    pub fn apply(&self, n: Vec3A) -> Vec3A {
        if self.identity {
            identity_times(n)
        } else {
            self.matrix * n
        }
    }
}

/// `I v`, rounded as glam's matrix product rounds it, for finite `v`: each
/// component is the sum of `1 * v_i` and two zeros carrying the other
/// components' signs, so it is `v_i` except where `v_i` is a zero, which
/// is `-0.0` only when all three components are negative.
#[inline(always)]
fn identity_times(v: Vec3A) -> Vec3A {
    if v.is_negative_bitmask() == 0b111 {
        v
    } else {
        v + Vec3A::ZERO
    }
}

/// The origin for a ray leaving hit point `p` (error `p_err`, geometric
/// normal `n`) in direction `w`: offset to the side of the surface that `w`
/// points into, and rounded away from the surface.
#[inline(always)]
pub fn offset_ray_origin(p: Vec3A, p_err: Vec3A, n: Vec3A, w: Vec3A) -> Vec3A {
    RayOrigins::new(p, p_err, n).toward(w)
}

/// [`offset_ray_origin`] for the several rays that leave one hit point:
/// the offset along the normal, which depends only on the surface, worked
/// out once, and each ray's side and rounding. The same operations, so
/// the same bits.
#[derive(Clone, Copy, Debug)]
pub struct RayOrigins {
    p: Vec3A,
    n: Vec3A,
    /// The offset to the side `n` points to.
    offset: Vec3A,
}

impl RayOrigins {
    /// The origins for rays leaving hit point `p` (error `p_err`,
    /// geometric normal `n`).
    #[inline(always)]
    pub fn new(p: Vec3A, p_err: Vec3A, n: Vec3A) -> Self {
        let dist = n.abs().dot(p_err);
        Self {
            p,
            n,
            offset: dist * n,
        }
    }

    /// The origin for the ray leaving in direction `w`.
    #[inline(always)]
    pub fn toward(&self, w: Vec3A) -> Vec3A {
        let mut offset = self.offset;
        if w.dot(self.n) < 0.0 {
            offset = -offset;
        }
        round_away(self.p + offset, offset)
    }
}

/// Each component of `x` one float further toward the side its `offset`
/// points to: `next_up` where the offset is positive, `next_down` where it
/// is negative, unchanged where it is zero or NaN.
#[inline(always)]
fn round_away(x: Vec3A, offset: Vec3A) -> Vec3A {
    #[cfg(target_arch = "x86_64")]
    {
        round_away_sse2(x, offset)
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        round_away_scalar(x, offset)
    }
}

/// The last step of [`RayOrigins::toward`] for one component: `x` one
/// float further toward the side `offset` points to (`next_up` where it is
/// positive, `next_down` where negative, `x` where zero or NaN). The
/// three-component SSE2 form's integer arithmetic on the float's bits,
/// written for one lane, so that a loop over eight lanes runs as vector
/// code (the shading of eight hits at once, `render::shade8`): the same
/// bits as `next_up` and `next_down` for every input (`tests`).
#[inline(always)]
pub fn round_away_lane(x: f32, offset: f32) -> f32 {
    let (up, down) = (offset > 0.0, offset < 0.0);
    // +1 up, -1 down, 0 for no step; negated in the bits of a negative
    // float, whose magnitude a step up makes smaller.
    let step = up as i32 - down as i32;
    let bits = x.to_bits() as i32;
    let neg = bits >> 31;
    let stepped = bits.wrapping_add((step ^ neg) - neg);
    // From a zero: the smallest subnormal, with the step's sign.
    let tiny = if down { i32::MIN | 1 } else { 1 };
    let y = f32::from_bits(if bits & i32::MAX == 0 { tiny } else { stepped } as u32);
    // `x` itself where there is no step, where `x` is a NaN, and where the
    // step went past an infinity (into a NaN).
    #[allow(clippy::eq_op)]
    let keep = (step == 0) | (x != x) | (y != y);
    if keep { x } else { y }
}

/// [`round_away`] component by component, with the standard library's
/// `next_up` and `next_down`: the definition the SSE2 form is held to.
#[cfg_attr(target_arch = "x86_64", allow(dead_code))]
#[inline(always)]
fn round_away_scalar(mut x: Vec3A, offset: Vec3A) -> Vec3A {
    for i in 0..3 {
        if offset[i] > 0.0 {
            x[i] = x[i].next_up();
        } else if offset[i] < 0.0 {
            x[i] = x[i].next_down();
        }
    }
    x
}

/// [`round_away`] on the three components at once, in SSE2 integer
/// arithmetic on the floats' bits and without a branch: the same bits as
/// [`round_away_scalar`] for every input (`tests` check special values and
/// random bit patterns). The scalar form extracts, tests and reinserts each
/// component, on a step that every spawned ray and shadow ray takes; this
/// form took 1.8% off the classic scene's instructions (callgrind, 834.0 M
/// to 819.2 M) and about as much off its time.
///
/// A finite float's bits step by one unit toward or away from zero (away
/// where the direction of the step and the float's sign agree), with three
/// exceptions that the standard library defines and that are handled as
/// selects: a zero of either sign steps to the smallest subnormal of the
/// step's sign; a NaN stays itself; and a step past an infinity, which the
/// bit arithmetic would turn into a NaN, leaves it where it is.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn round_away_sse2(x: Vec3A, offset: Vec3A) -> Vec3A {
    use std::arch::x86_64::*;
    let (xf, of): (__m128, __m128) = (x.into(), offset.into());
    // SAFETY: SSE and SSE2 are part of the x86_64 baseline, so every CPU
    // this code runs on has them; the intrinsics only compute on values in
    // registers (no memory is read or written).
    unsafe {
        let zero = _mm_setzero_ps();
        // All ones in the components that step up, and in those that step down.
        let up = _mm_castps_si128(_mm_cmpgt_ps(of, zero));
        let down = _mm_castps_si128(_mm_cmplt_ps(of, zero));
        // +1 up, -1 down, 0 for no step.
        let step = _mm_sub_epi32(down, up);
        let bits = _mm_castps_si128(xf);
        // All ones where the sign bit is set: there the step in the bits is
        // the opposite of the step in value (`(step ^ neg) - neg` negates it).
        let neg = _mm_srai_epi32::<31>(bits);
        let stepped = _mm_add_epi32(bits, _mm_sub_epi32(_mm_xor_si128(step, neg), neg));
        // From a zero: the smallest subnormal, with the step's sign.
        let magnitude = _mm_and_si128(bits, _mm_set1_epi32(i32::MAX));
        let at_zero = _mm_cmpeq_epi32(magnitude, _mm_setzero_si128());
        let tiny = _mm_or_si128(
            _mm_and_si128(down, _mm_set1_epi32(i32::MIN)),
            _mm_set1_epi32(1),
        );
        let y = _mm_castsi128_ps(_mm_or_si128(
            _mm_and_si128(at_zero, tiny),
            _mm_andnot_si128(at_zero, stepped),
        ));
        // `x` itself where there is no step, where `x` is a NaN, and where the
        // step went past an infinity (into a NaN).
        let still = _mm_castsi128_ps(_mm_cmpeq_epi32(step, _mm_setzero_si128()));
        let keep = _mm_or_ps(
            still,
            _mm_or_ps(_mm_cmpunord_ps(xf, xf), _mm_cmpunord_ps(y, y)),
        );
        Vec3A::from(_mm_or_ps(_mm_and_ps(keep, xf), _mm_andnot_ps(keep, y)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{Quat, Vec3, vec3a};

    #[test]
    fn offset_is_on_requested_side_finite_and_moved() {
        let n = vec3a(0.3, 0.8, -0.52).normalize();
        for e in -30..=30 {
            let s = 10f32.powi(e);
            let p = vec3a(1.3, -0.7, 2.9) * s;
            let err = p.abs() * gamma(5);
            for w in [n, -n] {
                let po = offset_ray_origin(p, err, n, w);
                assert!(po.is_finite(), "scale 1e{e}");
                assert_ne!(po, p, "scale 1e{e}");
                // Measured in f64, the offset point is on w's side of the
                // plane through p, beyond the error box.
                let dp: Vec3 = (po - p).into();
                let side = dp.as_dvec3().dot(Vec3::from(n).as_dvec3());
                assert!(side * w.dot(n) as f64 > 0.0, "scale 1e{e}");
            }
        }
    }

    #[test]
    fn transform_error_bounds_cover_the_exact_point() {
        let m = Affine3A::from_scale_rotation_translation(
            Vec3::new(3.0, 0.5, 7.0),
            Quat::from_euler(glam::EulerRot::XYZ, 0.3, -1.1, 2.0),
            Vec3::new(1234.5, -77.25, 98765.0),
        );
        let p = vec3a(0.123, -4.56, 7.89);
        let (q, err) = transform_point_with_error(&m, p, Vec3A::ZERO);
        // Exact in f64 from the same f32 matrix entries.
        let md = glam::DMat3::from_cols(
            Vec3::from(m.matrix3.x_axis).as_dvec3(),
            Vec3::from(m.matrix3.y_axis).as_dvec3(),
            Vec3::from(m.matrix3.z_axis).as_dvec3(),
        );
        let exact = md * Vec3::from(p).as_dvec3() + Vec3::from(m.translation).as_dvec3();
        let diff = (Vec3::from(q).as_dvec3() - exact).abs();
        let e = Vec3::from(err).as_dvec3();
        assert!(
            diff.x <= e.x && diff.y <= e.y && diff.z <= e.z,
            "{diff} vs {e}"
        );
    }

    /// A tiny deterministic generator (xorshift), so the test needs no
    /// dependency and fails the same way every time.
    struct Rng(u32);
    impl Rng {
        fn next(&mut self) -> u32 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 17;
            self.0 ^= self.0 << 5;
            self.0
        }
        /// A finite value of any sign and scale, often a signed zero, a
        /// subnormal or an exact integer.
        fn value(&mut self) -> f32 {
            let sign = if self.next() & 1 == 0 { 1.0 } else { -1.0 };
            sign * match self.next() % 6 {
                0 => 0.0,
                1 => f32::from_bits(self.next() % 0x0080_0000),
                2 => (self.next() % 9) as f32,
                _ => {
                    let e = (self.next() % 80) as i32 - 40;
                    (self.next() as f32 / u32::MAX as f32) * 2f32.powi(e)
                }
            }
        }
        fn vec(&mut self) -> Vec3A {
            vec3a(self.value(), self.value(), self.value())
        }
    }

    fn bits(v: Vec3A) -> [u32; 3] {
        v.to_array().map(f32::to_bits)
    }

    #[test]
    fn translations_move_rays_and_points_as_the_full_transform_bit_for_bit() {
        let mut rng = Rng(0x9e37_79b9);
        let mut zeros = 0;
        for k in 0..200_000 {
            let t = rng.vec();
            let m = Affine3A::from_translation(t.into());
            let rt = RayTransform::new(m);
            assert!(rt.is_translation());
            let (o, d) = (rng.vec(), rng.vec());
            // Error bounds, and (the shortcut holds for them too) vectors
            // of any sign.
            let e = if k % 2 == 0 {
                rng.vec().abs()
            } else {
                rng.vec()
            };
            zeros += (d.cmpeq(Vec3A::ZERO).bitmask() != 0) as u32;
            let (o1, d1, dt1) = rt.ray(o, d);
            let (o2, d2, dt2) = transform_ray(&m, o, d);
            assert_eq!(
                (bits(o1), bits(d1), dt1.to_bits()),
                (bits(o2), bits(d2), dt2.to_bits()),
                "t {t} o {o} d {d}"
            );
            let (p1, e1) = rt.point_with_error(o, e);
            let (p2, e2) = transform_point_with_error(&m, o, e);
            assert_eq!((bits(p1), bits(e1)), (bits(p2), bits(e2)), "t {t} p {o}");
        }
        // The signs of zeros are what the shortcut has to get right.
        assert!(zeros > 50_000, "{zeros}");
        // Points and error bounds of special components, NaNs (quiet,
        // negative, signalling) and infinities among them: the error the
        // same bits as with the identity's product in it (the general
        // formula's own product spreads an infinity to the other
        // components as NaNs, so for these it is not the reference).
        let special = [
            0.0,
            -0.0,
            1.5,
            -2.0,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            -f32::NAN,
            f32::from_bits(0x7f80_0001),
        ];
        let triples = || {
            (0..special.len().pow(3)).map(move |k| {
                let n = special.len();
                vec3a(special[k % n], special[k / n % n], special[k / (n * n)])
            })
        };
        for t in [Vec3A::ZERO, vec3a(-0.0, 3.0, -1e-3)] {
            let m = Affine3A::from_translation(t.into());
            let rt = RayTransform::new(m);
            for p in triples() {
                for e in triples() {
                    let (_, e1) = rt.point_with_error(p, e);
                    let e2 = (gamma(3) + 1.0) * identity_times(e)
                        + gamma(3) * (identity_times(p.abs()) + t.abs());
                    assert_eq!(bits(e1), bits(e2), "t {t} p {p} e {e}");
                }
            }
        }
    }

    #[test]
    fn a_known_shift_moves_rays_as_the_full_transform_bit_for_bit() {
        let mut rng = Rng(0x6a09_e667);
        for case in 0..100_000 {
            let t = rng.vec();
            let m = match case % 3 {
                0 => Affine3A::from_translation(t.into()),
                1 => Affine3A::from_scale_rotation_translation(
                    Vec3::new(0.3, 2.0, 5.0),
                    Quat::from_euler(glam::EulerRot::XYZ, -0.7, 0.4, 1.3),
                    t.into(),
                ),
                _ => Affine3A::from_scale_rotation_translation(
                    Vec3::splat(1e-3),
                    Quat::IDENTITY,
                    t.into(),
                ),
            };
            let rt = RayTransform::new(m);
            let (o, mut d) = (rng.vec(), rng.vec());
            if case % 7 == 0 {
                d = Vec3A::ZERO;
            }
            let (o1, d1, dt) = rt.ray(o, d);
            let (o2, d2) = rt.ray_shifted(o, d, dt);
            assert_eq!(
                (bits(o2), bits(d2)),
                (bits(o1), bits(d1)),
                "case {case}: t {t} o {o} d {d}"
            );
        }
    }

    /// A normal through the identity is the matrix product's, bit for bit,
    /// for finite normals (signed zeros and subnormals among them), and
    /// not finite where the normal is not; any other matrix is the product.
    #[test]
    fn normals_through_the_identity_are_the_product() {
        let mut rng = Rng(0x9e37_79b9);
        let rotated = Mat3A::from_quat(Quat::from_euler(glam::EulerRot::XYZ, 0.3, -1.1, 2.0));
        let (identity, other) = (
            NormalTransform::new(Mat3A::IDENTITY),
            NormalTransform::new(rotated),
        );
        let mut off_diagonal = Mat3A::IDENTITY;
        off_diagonal.y_axis.x = -0.0;
        let signed_zero = NormalTransform::new(off_diagonal);
        for case in 0..100_000 {
            let n = rng.vec();
            assert_eq!(
                bits(identity.apply(n)),
                bits(Mat3A::IDENTITY * n),
                "{case}: {n}"
            );
            assert_eq!(bits(other.apply(n)), bits(rotated * n), "{case}: {n}");
            assert_eq!(
                bits(signed_zero.apply(n)),
                bits(off_diagonal * n),
                "{case}: {n}"
            );
        }
        let special = [0.0, -0.0, 1.0, f32::INFINITY, f32::NEG_INFINITY, f32::NAN];
        for &x in &special {
            for &y in &special {
                for &z in &special {
                    let n = vec3a(x, y, z);
                    let (short, full) = (identity.apply(n), Mat3A::IDENTITY * n);
                    if n.is_finite() {
                        assert_eq!(bits(short), bits(full), "{n}");
                    } else {
                        assert!(!short.is_finite() && !full.is_finite(), "{n}");
                    }
                }
            }
        }
    }

    #[test]
    fn eight_lanes_move_rays_as_one_ray_bit_for_bit() {
        let mut rng = Rng(0x2545_f491);
        let mut zeros = 0;
        for case in 0..40_000 {
            let t = rng.vec();
            let m = if case % 4 == 3 {
                Affine3A::from_scale_rotation_translation(
                    Vec3::new(3.0, 0.5, 7.0),
                    Quat::from_euler(glam::EulerRot::XYZ, 0.3, -1.1, 2.0),
                    t.into(),
                )
            } else {
                Affine3A::from_translation(t.into())
            };
            let rt = RayTransform::new(m);
            let (mut o, mut d) = ([[0.0f32; 8]; 3], [[0.0f32; 8]; 3]);
            for i in 0..8 {
                let (oi, mut di) = (rng.vec(), rng.vec());
                if i == 7 {
                    di = Vec3A::ZERO;
                }
                for a in 0..3 {
                    o[a][i] = oi[a];
                    d[a][i] = di[a];
                }
            }
            let moved = rt.ray8(&o, &d);
            for i in 0..8 {
                let oi = vec3a(o[0][i], o[1][i], o[2][i]);
                let di = vec3a(d[0][i], d[1][i], d[2][i]);
                zeros += (di.cmpeq(Vec3A::ZERO).bitmask() != 0) as u32;
                let (o1, d1, dt1) = rt.ray(oi, di);
                let o8 = vec3a(moved.o[0][i], moved.o[1][i], moved.o[2][i]);
                let d8 = vec3a(moved.d[0][i], moved.d[1][i], moved.d[2][i]);
                assert_eq!(
                    (bits(o8), bits(d8), moved.dt[i].to_bits()),
                    (bits(o1), bits(d1), dt1.to_bits()),
                    "case {case} lane {i}: t {t} o {oi} d {di}"
                );
            }
        }
        assert!(zeros > 100_000, "{zeros}");
    }

    #[test]
    fn only_an_exact_identity_counts_as_a_translation() {
        let t = Vec3::new(1.0, 2.0, 3.0);
        assert!(
            !RayTransform::new(Affine3A::from_scale_rotation_translation(
                Vec3::splat(2.0),
                Quat::IDENTITY,
                t
            ))
            .is_translation()
        );
        assert!(
            !RayTransform::new(Affine3A::from_rotation_translation(
                Quat::from_rotation_y(1e-3),
                t
            ))
            .is_translation()
        );
        // A -0.0 off the diagonal turns the sign of some zero results.
        let mut m = Affine3A::from_translation(t);
        m.matrix3.x_axis.y = -0.0;
        assert!(!RayTransform::new(m).is_translation());
        let (o, d) = (vec3a(0.0, -0.0, 1.0), vec3a(1.0, -0.0, -1.0));
        let (_, d_full, _) = transform_ray(&m, o, d);
        assert_ne!(
            bits(d_full),
            bits(Affine3A::from_translation(t).transform_vector3a(d))
        );
    }

    /// The SSE2 rounding step and the one-lane step give the standard
    /// library's `next_up` / `next_down` bits for every kind of float and
    /// offset: zeros of both
    /// signs, subnormals, the largest finite floats, infinities and NaNs
    /// (these are where bit arithmetic on floats goes wrong), then random
    /// bit patterns.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn rounding_steps_are_next_up_and_next_down_bit_for_bit() {
        let mut specials = vec![
            0.0f32,
            f32::from_bits(1),
            f32::from_bits(2),
            f32::from_bits(0x007f_ffff),
            f32::MIN_POSITIVE,
            1.0,
            1.5,
            f32::MAX,
            f32::INFINITY,
            f32::NAN,
            f32::from_bits(0x7f80_0001),
            f32::from_bits(0x7fff_ffff),
        ];
        specials.extend(specials.clone().iter().map(|x| -x));
        let offsets = [
            1e-3f32,
            -1e-3,
            0.0,
            -0.0,
            f32::NAN,
            f32::INFINITY,
            -f32::INFINITY,
        ];
        let same = |x: Vec3A, o: Vec3A| {
            let (a, b) = (round_away_sse2(x, o), round_away_scalar(x, o));
            let bits = |v: Vec3A| v.to_array().map(f32::to_bits);
            assert_eq!(bits(a), bits(b), "x = {x:?}, offset = {o:?}");
            let lane = Vec3A::from_array(std::array::from_fn(|i| round_away_lane(x[i], o[i])));
            assert_eq!(bits(lane), bits(b), "lane: x = {x:?}, offset = {o:?}");
        };
        for &x in &specials {
            for &o in &offsets {
                // Each component on its own, beside ordinary neighbours.
                same(Vec3A::new(x, 2.0, -3.0), Vec3A::new(o, 1e-3, -1e-3));
                same(Vec3A::new(-3.0, x, 2.0), Vec3A::new(0.0, o, 1e-3));
                same(Vec3A::new(2.0, -3.0, x), Vec3A::new(-1e-3, 0.0, o));
            }
        }
        // Random bit patterns, from the module's test generator.
        let mut rng = Rng(0x9e37_79b9);
        let mut bits3 = || Vec3A::new(0.0, 0.0, 0.0).map(|_| f32::from_bits(rng.next()));
        for _ in 0..100_000 {
            let x = bits3();
            let o = bits3();
            same(x, o);
        }
    }
}
