//! Floating-point error analysis helpers (pbrt-v4, section 6.8).

/// Half the machine epsilon: the relative error bound of one correctly
/// rounded f32 operation.
pub const MACHINE_EPSILON: f32 = f32::EPSILON * 0.5;

/// `gamma(n) = n u / (1 - n u)`: bounds the relative error accumulated by `n`
/// successive rounded operations.
#[inline(always)]
pub const fn gamma(n: i32) -> f32 {
    let nu = n as f32 * MACHINE_EPSILON;
    nu / (1.0 - nu)
}

/// `a * b - c * d` with one rounding error fewer than the naive form
/// (Kahan's algorithm, as in pbrt-v4's `DifferenceOfProducts`).
#[inline(always)]
pub fn difference_of_products(a: f32, b: f32, c: f32, d: f32) -> f32 {
    let cd = c * d;
    let err = (-c).mul_add(d, cd);
    let dop = a.mul_add(b, -cd);
    dop + err
}

/// Whether `x` is finite, as `x - x == 0`: zero for every finite `x`, NaN
/// for an infinity or a NaN. It stays one floating-point comparison, where
/// `x > 0 && x.is_finite()` (or `|x| < inf`) is merged by the compiler into
/// integer arithmetic on `x`'s bits, made lane by lane in scalar code in the
/// eight-lane loops.
#[inline(always)]
#[allow(clippy::eq_op)]
pub fn finite_by_difference<T: Copy + PartialEq + Default + std::ops::Sub<Output = T>>(
    x: T,
) -> bool {
    x - x == T::default()
}

/// `x.floor() as i64`, without a call: the x86-64 baseline has no
/// rounding instruction, so `floor` is a libm call there. Truncation and one
/// correction give the same integer for every `x`, NaN (0) and values past
/// the `i64` range (saturated) included (tested as the baseline's
/// [`Simd::floor_i64`](crate::geom::simd::Simd::floor_i64)).
#[inline(always)]
pub fn floor_i64(x: f64) -> i64 {
    let i = x as i64;
    if (i as f64) > x {
        i.saturating_sub(1)
    } else {
        i
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gamma_matches_definition() {
        let u = f32::EPSILON as f64 * 0.5;
        for n in 1..10 {
            let exact = n as f64 * u / (1.0 - n as f64 * u);
            assert!(((gamma(n) as f64) - exact).abs() / exact < 1e-6);
        }
    }

    #[test]
    fn difference_of_products_beats_naive_form() {
        // a*b - c*d where the products nearly cancel: the exact answer in f64.
        let (a, b, c, d) = (33962.035f32, 41563.4f32, 7706.415f32, 183165.69f32);
        let exact = a as f64 * b as f64 - c as f64 * d as f64;
        let kahan = difference_of_products(a, b, c, d) as f64;
        let naive = (a * b - c * d) as f64;
        assert!((kahan - exact).abs() <= (naive - exact).abs());
        assert!((kahan - exact).abs() <= exact.abs() * 1e-6 + 1.0);
    }
}
