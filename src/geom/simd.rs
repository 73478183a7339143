//! Which vector instructions the eight-lane kernels run: the levels a
//! kernel is built at ([`Level`]: the baseline, AVX2 with FMA, AVX-512),
//! the CPU check ([`Level::active`]), the dispatch
//! ([`with_isa!`](crate::with_isa!)), and each instruction set as a value
//! ([`Simd`]) that the kernels take, so that their lane masks are one
//! instruction in the SIMD builds and two in the baseline one.
//!
//! A kernel is compiled once per level over one `#[inline(always)]` body,
//! in a function built for that level's target features, and the body
//! cannot tell which it was inlined into. Where a loop over eight lanes
//! ends in a bit mask, that mask's instructions decide how wide the
//! compiler makes the loop: SSE's four-lane `movmskps` splits it into two
//! four-wide halves even in the AVX2 build, where AVX's eight-lane
//! `vmovmskps` keeps it whole, and AVX-512's comparisons write a mask
//! register directly. So each build passes its instruction set as a
//! token: [`Baseline`] (SSE2, part of every x86-64 CPU), [`Avx2`] or
//! [`Avx512`], which exist only where the CPU has been found to support
//! them (the way `pulp` and `std::simd`'s users make run-time dispatch
//! sound). All give the same masks, bit for bit, and the same arithmetic:
//! nothing is contracted into a fused multiply-add, and an explicit
//! `mul_add` is one correctly rounded operation in every build (an
//! instruction in the SIMD builds, a call to libm in the baseline).
//!
//! The AVX-512 build keeps the eight-lane packets and vectors (256-bit
//! registers, AVX-512VL): it gains mask registers (a comparison is one
//! instruction to a lane mask), 32 vector registers instead of 16, and
//! the compiler's use of the wider forms where it finds them (eight
//! doubles at once in the `f64` steps).

/// An instruction-set level the kernels are built at, lowest first.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Level {
    /// The baseline CPU: SSE2 on x86-64, plain code elsewhere.
    Baseline,
    /// AVX2 with FMA (x86-64), and the bit-manipulation sets every AVX2
    /// CPU has (BMI1, BMI2, LZCNT, POPCNT: with them, x86-64-v3), so that
    /// a lane mask's bits are walked with `tzcnt` and `blsr`.
    Avx2,
    /// AVX-512 F, VL, BW and DQ with [`Level::Avx2`]'s sets (x86-64), on
    /// eight lanes of 256 bits: the ray kernels' build. The shading stage,
    /// the camera rays and the BVH build's passes run their AVX2 build
    /// here (`with_isa!`'s `at_most_avx2`): on this project's AMD EPYC
    /// (Zen 4) the AVX-512 build of shading took 1.39x the samples of the
    /// AVX2 one (its loops compiled to gathers), and those of the others
    /// were no faster.
    Avx512,
}

impl Level {
    /// Every level, lowest first.
    pub const ALL: [Level; 3] = [Level::Baseline, Level::Avx2, Level::Avx512];

    /// The highest level this CPU runs, whatever `WAVETRACE_SIMD` says
    /// (detected once).
    pub fn supported() -> Level {
        use std::sync::OnceLock;
        static SUPPORTED: OnceLock<Level> = OnceLock::new();
        *SUPPORTED.get_or_init(|| {
            #[cfg(target_arch = "x86_64")]
            {
                if Avx512::detect().is_some() {
                    return Level::Avx512;
                }
                if Avx2::detect().is_some() {
                    return Level::Avx2;
                }
            }
            Level::Baseline
        })
    }

    /// The level the dispatched kernels run: [`Level::supported`], capped
    /// by the environment variable `WAVETRACE_SIMD` (`scalar`, `avx2` or
    /// `avx512`, for comparisons; any other value is reported once on
    /// standard error and ignored). Read once.
    pub fn active() -> Level {
        use std::sync::OnceLock;
        static ACTIVE: OnceLock<Level> = OnceLock::new();
        *ACTIVE.get_or_init(|| {
            let cap = match std::env::var("WAVETRACE_SIMD") {
                Err(_) => Level::Avx512,
                Ok(v) => Level::parse(&v).unwrap_or_else(|| {
                    eprintln!(
                        "warning: WAVETRACE_SIMD={v:?} is not one of scalar, avx2, avx512; ignored"
                    );
                    Level::Avx512
                }),
            };
            cap.min(Level::supported())
        })
    }

    /// The level a `WAVETRACE_SIMD` value names: `scalar` (the baseline),
    /// `avx2` or `avx512`.
    pub fn parse(name: &str) -> Option<Level> {
        match name {
            "scalar" => Some(Level::Baseline),
            "avx2" => Some(Level::Avx2),
            "avx512" => Some(Level::Avx512),
            _ => None,
        }
    }

    /// The level's `WAVETRACE_SIMD` name.
    pub fn name(self) -> &'static str {
        match self {
            Level::Baseline => "scalar",
            Level::Avx2 => "avx2",
            Level::Avx512 => "avx512",
        }
    }
}

/// Evaluates `$body` with `$isa` bound to the token of the build at level
/// `$level` (a [`Level`], lowered to [`Level::supported`] where the CPU
/// runs less), inlined into a function built for that level's target
/// features; the result is the body's. The body is compiled once per
/// level: it must not name the token's type. Only what is inlined into it
/// is built for the level: what it calls must be `#[inline(always)]` (a
/// closure or function the optimiser keeps out of line is built for the
/// baseline).
///
/// `with_isa!(level, at_most_avx2, |isa| body)` builds the body for the
/// AVX2 and baseline levels only, and runs the AVX2 build where `level`
/// is AVX-512: for the stages whose AVX-512 build does not pay (see
/// [`Level::Avx512`]).
#[macro_export]
macro_rules! with_isa {
    ($level:expr, |$isa:ident| $body:expr) => {{
        match ::std::cmp::min($level, $crate::geom::simd::Level::supported()) {
            #[cfg(target_arch = "x86_64")]
            $crate::geom::simd::Level::Avx512 => $crate::with_isa!(@avx512 |$isa| $body),
            #[cfg(target_arch = "x86_64")]
            $crate::geom::simd::Level::Avx2 => $crate::with_isa!(@avx2 |$isa| $body),
            _ => {
                let $isa = $crate::geom::simd::Baseline;
                $body
            }
        }
    }};
    ($level:expr, at_most_avx2, |$isa:ident| $body:expr) => {{
        let level = ::std::cmp::min($level, $crate::geom::simd::Level::Avx2);
        match ::std::cmp::min(level, $crate::geom::simd::Level::supported()) {
            #[cfg(target_arch = "x86_64")]
            $crate::geom::simd::Level::Avx2 => $crate::with_isa!(@avx2 |$isa| $body),
            _ => {
                let $isa = $crate::geom::simd::Baseline;
                $body
            }
        }
    }};
    (@avx512 |$isa:ident| $body:expr) => {{
        /// `f` built for AVX-512 (F, VL, BW, DQ) and `Level::Avx2`'s sets.
        ///
        /// # Safety
        /// The CPU must support them.
        #[target_feature(
            enable = "avx512f,avx512vl,avx512bw,avx512dq,avx2,fma,bmi1,bmi2,lzcnt,popcnt"
        )]
        unsafe fn avx512<R>(f: impl FnOnce($crate::geom::simd::Avx512) -> R) -> R {
            // SAFETY: this function's callers guarantee AVX-512.
            f(unsafe { $crate::geom::simd::Avx512::new_unchecked() })
        }
        // SAFETY: the CPU supports AVX-512 (the level is at most
        // `Level::supported`).
        unsafe {
            avx512(
                #[inline(always)]
                |$isa| $body,
            )
        }
    }};
    (@avx2 |$isa:ident| $body:expr) => {{
        /// `f` built for AVX2, FMA, BMI1, BMI2, LZCNT and POPCNT.
        ///
        /// # Safety
        /// The CPU must support them.
        #[target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
        unsafe fn avx2<R>(f: impl FnOnce($crate::geom::simd::Avx2) -> R) -> R {
            // SAFETY: this function's callers guarantee these sets.
            f(unsafe { $crate::geom::simd::Avx2::new_unchecked() })
        }
        // SAFETY: the CPU supports these sets (the level is at most
        // `Level::supported`).
        unsafe {
            avx2(
                #[inline(always)]
                |$isa| $body,
            )
        }
    }};
}

/// An instruction set the eight-lane kernels are built for: the two lane
/// masks every kernel's loops end in, and the one rounding step (a floor)
/// that the baseline has no instruction for.
pub trait Simd: Copy {
    /// The lanes where `a[i] <= b[i]` (never where either is NaN), as a
    /// bit mask.
    fn le_mask(self, a: &[f32; 8], b: &[f32; 8]) -> u8;

    /// The lanes of `v` whose sign bit is set, as a bit mask.
    fn sign_mask(self, v: &[i32; 8]) -> u8;

    /// `x.floor() as i64`, for every `x` (NaN 0, saturated past the `i64`
    /// range).
    fn floor_i64(self, x: f64) -> i64;

    /// The least and the greatest of the lanes of `x` in `lanes` (at least
    /// one, none of them NaN); of a zero and a negative zero, either.
    fn range(self, x: &[f32; 8], lanes: u8) -> (f32, f32);

    /// The level this instruction set is built at, so that a kernel can
    /// call another at its own level.
    fn level(self) -> Level;
}

/// The baseline instruction set: SSE2 on x86-64 (four lanes per mask
/// instruction), plain code elsewhere.
#[derive(Clone, Copy, Debug, Default)]
pub struct Baseline;

impl Simd for Baseline {
    #[inline(always)]
    fn level(self) -> Level {
        Level::Baseline
    }

    #[inline(always)]
    fn le_mask(self, a: &[f32; 8], b: &[f32; 8]) -> u8 {
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::x86_64::{_mm_cmple_ps, _mm_loadu_ps, _mm_movemask_ps};
            // SAFETY: SSE is part of the x86-64 baseline, and every load
            // reads four floats inside an eight-float array.
            unsafe {
                let lo = _mm_cmple_ps(_mm_loadu_ps(a.as_ptr()), _mm_loadu_ps(b.as_ptr()));
                let hi = _mm_cmple_ps(
                    _mm_loadu_ps(a.as_ptr().add(4)),
                    _mm_loadu_ps(b.as_ptr().add(4)),
                );
                (_mm_movemask_ps(lo) | (_mm_movemask_ps(hi) << 4)) as u8
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            let mut m = 0;
            for i in 0..8 {
                m |= ((a[i] <= b[i]) as u8) << i;
            }
            m
        }
    }

    #[inline(always)]
    fn sign_mask(self, v: &[i32; 8]) -> u8 {
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::x86_64::{_mm_castsi128_ps, _mm_loadu_si128, _mm_movemask_ps};
            // SAFETY: SSE2 is part of the x86-64 baseline, and both loads
            // read four integers inside an eight-integer array.
            unsafe {
                let p = v.as_ptr().cast();
                let lo = _mm_movemask_ps(_mm_castsi128_ps(_mm_loadu_si128(p)));
                let hi = _mm_movemask_ps(_mm_castsi128_ps(_mm_loadu_si128(p.add(1))));
                (lo | (hi << 4)) as u8
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            let mut m = 0;
            for (i, &x) in v.iter().enumerate() {
                m |= ((x < 0) as u8) << i;
            }
            m
        }
    }

    /// [`float::floor_i64`](crate::geom::float::floor_i64)'s truncation
    /// and correction: the baseline has no rounding instruction, and
    /// `floor` would be a call to libm.
    #[inline(always)]
    fn floor_i64(self, x: f64) -> i64 {
        crate::geom::float::floor_i64(x)
    }

    #[inline(always)]
    fn range(self, x: &[f32; 8], lanes: u8) -> (f32, f32) {
        let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
        for (i, &x) in x.iter().enumerate() {
            if lanes & (1 << i) != 0 {
                (lo, hi) = (lo.min(x), hi.max(x));
            }
        }
        (lo, hi)
    }
}

/// AVX2 with FMA (and BMI1, BMI2, LZCNT and POPCNT, see [`Level::Avx2`]):
/// eight lanes per mask instruction. A value of this type is the proof
/// that the CPU supports them, which makes its methods safe; outside a
/// function built for AVX2 they still run correctly, as calls.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy, Debug)]
pub struct Avx2(());

#[cfg(target_arch = "x86_64")]
impl Avx2 {
    /// The token, unchecked.
    ///
    /// # Safety
    /// The CPU must support AVX2, FMA, BMI1, BMI2, LZCNT and POPCNT.
    #[inline(always)]
    pub unsafe fn new_unchecked() -> Self {
        Self(())
    }

    /// The token, where this CPU supports AVX2, FMA, BMI1, BMI2, LZCNT and
    /// POPCNT (whatever `WAVETRACE_SIMD` says).
    pub fn detect() -> Option<Self> {
        (std::is_x86_feature_detected!("avx2")
            && std::is_x86_feature_detected!("fma")
            && std::is_x86_feature_detected!("bmi1")
            && std::is_x86_feature_detected!("bmi2")
            && std::is_x86_feature_detected!("lzcnt")
            && std::is_x86_feature_detected!("popcnt"))
        .then_some(Self(()))
    }
}

#[cfg(target_arch = "x86_64")]
impl Simd for Avx2 {
    #[inline(always)]
    fn level(self) -> Level {
        Level::Avx2
    }

    #[inline(always)]
    fn le_mask(self, a: &[f32; 8], b: &[f32; 8]) -> u8 {
        use std::arch::x86_64::{_CMP_LE_OQ, _mm256_cmp_ps, _mm256_loadu_ps, _mm256_movemask_ps};
        // SAFETY: `self` exists only where the CPU supports AVX2 (see
        // `new_unchecked`), and each load reads one eight-float array.
        unsafe {
            let le = _mm256_cmp_ps::<_CMP_LE_OQ>(
                _mm256_loadu_ps(a.as_ptr()),
                _mm256_loadu_ps(b.as_ptr()),
            );
            _mm256_movemask_ps(le) as u8
        }
    }

    #[inline(always)]
    fn sign_mask(self, v: &[i32; 8]) -> u8 {
        use std::arch::x86_64::{_mm256_castsi256_ps, _mm256_loadu_si256, _mm256_movemask_ps};
        // SAFETY: as in `le_mask`; the load reads one eight-integer array.
        unsafe {
            _mm256_movemask_ps(_mm256_castsi256_ps(_mm256_loadu_si256(v.as_ptr().cast()))) as u8
        }
    }

    /// The definition itself: one rounding instruction (SSE4.1's, which
    /// every AVX2 CPU has) in a function built for AVX2.
    #[inline(always)]
    fn floor_i64(self, x: f64) -> i64 {
        x.floor() as i64
    }

    /// The other lanes made +inf (-inf) by one blend, and then a tree of
    /// three minima (maxima): about 20 instructions for both ends, where
    /// the loop over the lanes took about 50 (300 for a packet's interval,
    /// its six ranges).
    #[inline(always)]
    fn range(self, x: &[f32; 8], lanes: u8) -> (f32, f32) {
        use std::arch::x86_64::{
            _mm256_and_si256, _mm256_blendv_ps, _mm256_castsi256_ps, _mm256_cmpeq_epi32,
            _mm256_loadu_ps, _mm256_set1_epi32, _mm256_set1_ps, _mm256_setr_epi32,
            _mm256_setzero_si256,
        };
        // SAFETY: as in `le_mask`; the load reads one eight-float array.
        unsafe {
            let v = _mm256_loadu_ps(x.as_ptr());
            let bit = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
            let lane = _mm256_and_si256(_mm256_set1_epi32(lanes as i32), bit);
            let off = _mm256_castsi256_ps(_mm256_cmpeq_epi32(lane, _mm256_setzero_si256()));
            let lo8 = _mm256_blendv_ps(v, _mm256_set1_ps(f32::INFINITY), off);
            let hi8 = _mm256_blendv_ps(v, _mm256_set1_ps(f32::NEG_INFINITY), off);
            min_max(lo8, hi8)
        }
    }
}

/// The least lane of `lo8` and the greatest of `hi8`: a tree of three
/// minima (maxima).
///
/// # Safety
/// The CPU must support AVX; inlined into a function built for it.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn min_max(lo8: std::arch::x86_64::__m256, hi8: std::arch::x86_64::__m256) -> (f32, f32) {
    use std::arch::x86_64::{
        _mm_cvtss_f32, _mm_max_ps, _mm_min_ps, _mm_movehl_ps, _mm_shuffle_ps,
        _mm256_castps256_ps128, _mm256_extractf128_ps,
    };
    // SAFETY: the caller guarantees AVX.
    unsafe {
        let lo4 = _mm_min_ps(_mm256_castps256_ps128(lo8), _mm256_extractf128_ps::<1>(lo8));
        let hi4 = _mm_max_ps(_mm256_castps256_ps128(hi8), _mm256_extractf128_ps::<1>(hi8));
        let lo2 = _mm_min_ps(lo4, _mm_movehl_ps(lo4, lo4));
        let hi2 = _mm_max_ps(hi4, _mm_movehl_ps(hi4, hi4));
        let lo1 = _mm_min_ps(lo2, _mm_shuffle_ps::<0b01>(lo2, lo2));
        let hi1 = _mm_max_ps(hi2, _mm_shuffle_ps::<0b01>(hi2, hi2));
        (_mm_cvtss_f32(lo1), _mm_cvtss_f32(hi1))
    }
}

/// AVX-512 (F, VL, BW and DQ) with AVX2 and FMA, on 256-bit vectors:
/// comparisons straight to mask registers. A value of this type is the
/// proof that the CPU supports them, as for [`Avx2`].
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy, Debug)]
pub struct Avx512(());

#[cfg(target_arch = "x86_64")]
impl Avx512 {
    /// The token, unchecked.
    ///
    /// # Safety
    /// The CPU must support AVX-512 F, VL, BW and DQ and [`Avx2`]'s sets.
    #[inline(always)]
    pub unsafe fn new_unchecked() -> Self {
        Self(())
    }

    /// The token, where this CPU supports them (whatever `WAVETRACE_SIMD`
    /// says).
    pub fn detect() -> Option<Self> {
        (Avx2::detect().is_some()
            && std::is_x86_feature_detected!("avx512f")
            && std::is_x86_feature_detected!("avx512vl")
            && std::is_x86_feature_detected!("avx512bw")
            && std::is_x86_feature_detected!("avx512dq"))
        .then_some(Self(()))
    }
}

#[cfg(target_arch = "x86_64")]
impl Simd for Avx512 {
    #[inline(always)]
    fn level(self) -> Level {
        Level::Avx512
    }

    /// One comparison, to a mask register.
    #[inline(always)]
    fn le_mask(self, a: &[f32; 8], b: &[f32; 8]) -> u8 {
        use std::arch::x86_64::{_CMP_LE_OQ, _mm256_cmp_ps_mask, _mm256_loadu_ps};
        // SAFETY: `self` exists only where the CPU supports AVX-512 F and
        // VL (see `new_unchecked`), and each load reads one eight-float
        // array.
        unsafe {
            _mm256_cmp_ps_mask::<_CMP_LE_OQ>(
                _mm256_loadu_ps(a.as_ptr()),
                _mm256_loadu_ps(b.as_ptr()),
            )
        }
    }

    /// The sign bits, to a mask register (AVX-512 DQ).
    #[inline(always)]
    fn sign_mask(self, v: &[i32; 8]) -> u8 {
        use std::arch::x86_64::{_mm256_loadu_si256, _mm256_movepi32_mask};
        // SAFETY: as in `le_mask` (DQ and VL); the load reads one
        // eight-integer array.
        unsafe { _mm256_movepi32_mask(_mm256_loadu_si256(v.as_ptr().cast())) }
    }

    /// As [`Avx2`]'s: one rounding instruction.
    #[inline(always)]
    fn floor_i64(self, x: f64) -> i64 {
        x.floor() as i64
    }

    /// The other lanes made +inf (-inf) by a masked move from the lane
    /// mask itself, then [`Avx2`]'s tree of minima (maxima).
    #[inline(always)]
    fn range(self, x: &[f32; 8], lanes: u8) -> (f32, f32) {
        use std::arch::x86_64::{_mm256_loadu_ps, _mm256_mask_mov_ps, _mm256_set1_ps};
        // SAFETY: as in `le_mask`; the load reads one eight-float array.
        unsafe {
            let v = _mm256_loadu_ps(x.as_ptr());
            let lo8 = _mm256_mask_mov_ps(_mm256_set1_ps(f32::INFINITY), lanes, v);
            let hi8 = _mm256_mask_mov_ps(_mm256_set1_ps(f32::NEG_INFINITY), lanes, v);
            min_max(lo8, hi8)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The values where a comparison is easy to get wrong.
    const SPECIAL: [f32; 12] = [
        0.0,
        -0.0,
        1.0,
        -1.0,
        f32::INFINITY,
        f32::NEG_INFINITY,
        f32::NAN,
        -f32::NAN,
        f32::MIN_POSITIVE / 2.0,
        f32::MAX,
        f32::MIN,
        1.0 + f32::EPSILON,
    ];

    /// A xorshift stream of 64-bit words from `seed` (not zero).
    fn xorshift(mut state: u64) -> impl FnMut() -> u64 {
        move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        }
    }

    /// The masks by their definitions, lane by lane.
    fn le_reference(a: &[f32; 8], b: &[f32; 8]) -> u8 {
        (0..8).fold(0, |m, i| m | (((a[i] <= b[i]) as u8) << i))
    }

    fn sign_reference(v: &[i32; 8]) -> u8 {
        (0..8).fold(0, |m, i| m | (((v[i] < 0) as u8) << i))
    }

    /// The levels this CPU runs, each of which the tests check (on a CPU
    /// with AVX-512, all three).
    fn levels() -> impl Iterator<Item = Level> {
        Level::ALL.into_iter().filter(|&l| l <= Level::supported())
    }

    /// Every instruction set's masks against the definitions, on random
    /// bits and on the values where a comparison is easy to get wrong:
    /// signed zeros, infinities, NaNs (quiet, signalling, negative),
    /// subnormals and ties; each in a function built for its level.
    #[test]
    fn masks_are_the_definitions_in_every_instruction_set() {
        let signalling = f32::from_bits(0x7f80_0001);
        let mut next = xorshift(0x2545_f491_4f6c_dd1d);
        let mut cases = Vec::new();
        for case in 0..20_000 {
            let (mut a, mut b, mut v) = ([0.0f32; 8], [0.0f32; 8], [0i32; 8]);
            for i in 0..8 {
                let r = next();
                (a[i], b[i]) = match case % 3 {
                    0 => (f32::from_bits(r as u32), f32::from_bits((r >> 32) as u32)),
                    1 => (SPECIAL[r as usize % 12], SPECIAL[(r >> 8) as usize % 12]),
                    _ => {
                        let x = SPECIAL[r as usize % 12];
                        (x, if r & 0x100 != 0 { x } else { signalling })
                    }
                };
                v[i] = (r >> 16) as i32;
            }
            cases.push((a, b, v));
        }
        for level in levels() {
            let got: Vec<(u8, u8)> = crate::with_isa!(level, |isa| cases
                .iter()
                .map(|(a, b, v)| (isa.le_mask(a, b), isa.sign_mask(v)))
                .collect());
            for (case, ((a, b, v), got)) in cases.iter().zip(got).enumerate() {
                let want = (le_reference(a, b), sign_reference(v));
                assert_eq!(got, want, "{level:?}, case {case}: {a:?} <= {b:?}, {v:?}");
            }
        }
    }

    /// Every instruction set's `range` against the least and greatest of
    /// the lanes by their definition, for every mask and on random finite
    /// values, infinities, signed zeros, subnormals and ties (a zero and a
    /// negative zero compare equal, and either may be taken).
    #[test]
    fn ranges_are_the_definition_in_every_instruction_set() {
        let special: Vec<f32> = SPECIAL.into_iter().filter(|x| !x.is_nan()).collect();
        let mut next = xorshift(0x9e37_79b9_7f4a_7c15);
        let mut cases = Vec::new();
        for case in 0..20_000 {
            let mut x = [0.0f32; 8];
            for v in &mut x {
                let r = next();
                *v = match case % 3 {
                    0 => (r as u32 as f32 - 2e9) * 1e-3,
                    1 => special[r as usize % special.len()],
                    _ => [2.5, -2.5][r as usize % 2],
                };
            }
            cases.push((x, (next() as u8).max(1)));
        }
        for level in levels() {
            let got: Vec<(f32, f32)> = crate::with_isa!(level, |isa| cases
                .iter()
                .map(|(x, lanes)| isa.range(x, *lanes))
                .collect());
            for (case, ((x, lanes), got)) in cases.iter().zip(got).enumerate() {
                let on = (0..8).filter(|i| lanes & (1 << i) != 0).map(|i| x[i]);
                let lo = on.clone().fold(f32::INFINITY, f32::min);
                let hi = on.fold(f32::NEG_INFINITY, f32::max);
                assert_eq!(got, (lo, hi), "{level:?}, case {case}: {x:?} {lanes:#b}");
            }
        }
    }

    /// A `WAVETRACE_SIMD` value names its level, and nothing else does.
    #[test]
    fn level_names_parse_back() {
        for level in Level::ALL {
            assert_eq!(Level::parse(level.name()), Some(level));
        }
        for name in ["", "AVX2", "sse2", "avx512 ", "baseline"] {
            assert_eq!(Level::parse(name), None, "{name:?}");
        }
        assert!(Level::active() <= Level::supported());
    }

    /// Every instruction set's floor against `floor() as i64` (the
    /// baseline's is `float::floor_i64`): halves, integers and their
    /// neighbours, the ends of the `i64` range, NaN, infinities,
    /// subnormals, and random bits.
    #[test]
    fn floors_are_the_definition_in_every_instruction_set() {
        let mut xs = vec![
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            -1.0 - f64::EPSILON,
            1.0 - f64::EPSILON / 2.0,
            2f64.powi(52) + 0.5,
            -(2f64.powi(52)) - 1.5,
            2f64.powi(63),
            -(2f64.powi(63)),
            -(2f64.powi(63)) - 4096.0,
            1e300,
            -1e300,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            -f64::NAN,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
            f64::MIN_POSITIVE / 4.0,
        ];
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        for k in 0..20_000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            // Random bits, and values of ordinary size.
            xs.push(if k % 2 == 0 {
                f64::from_bits(state)
            } else {
                (state >> 11) as f64 / (1u64 << 20) as f64 - 4096.0
            });
        }
        let want: Vec<i64> = xs.iter().map(|x| x.floor() as i64).collect();
        for level in levels() {
            let got: Vec<i64> =
                crate::with_isa!(level, |isa| xs.iter().map(|&x| isa.floor_i64(x)).collect());
            assert_eq!(got, want, "{level:?}");
        }
    }
}
