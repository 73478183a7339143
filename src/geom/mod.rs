//! Geometry kernels: ray/shape intersection, floating-point error bounds and
//! robust ray-origin offsets, the optics of reflection and refraction, and
//! area lights' exact irradiance and direction sampling; and [`prefetch`],
//! the cache hint the BVH walks and builds use, and [`simd_enabled`], the
//! CPU check that picks their AVX2 builds.
//!
//! Everything here is pure and allocation-free; it knows nothing about the
//! scene, the ECS world or the wave loop.

pub mod float;
pub mod intersect;
pub mod irradiance;
pub mod offset;
pub mod optics;
pub mod sampling;

/// Asks the memory system for the cache lines of `x`: one prefetch every
/// 64 bytes, and one for its last byte where its alignment lets that byte
/// fall in a further line (so a 224-byte BVH node, aligned to 32, takes
/// four).
#[inline(always)]
pub fn prefetch<T>(x: &T) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        let size = size_of::<T>();
        let p = (x as *const T).cast::<i8>();
        let mut offset = 0;
        // SAFETY: a prefetch reads and writes nothing, and every address
        // lies inside `x`.
        unsafe {
            while offset < size {
                _mm_prefetch::<_MM_HINT_T0>(p.add(offset));
                offset += 64;
            }
            if size > 0 && size - 1 - (offset - 64) >= align_of::<T>() {
                _mm_prefetch::<_MM_HINT_T0>(p.add(size - 1));
            }
        }
    }
}

/// Whether this CPU runs the AVX2 + FMA build of the kernels (detected
/// once; `WAVETRACE_SIMD=scalar` forces the baseline build, for
/// comparisons).
#[cfg(target_arch = "x86_64")]
#[inline]
pub fn simd_enabled() -> bool {
    use std::sync::OnceLock;
    static ENABLED: OnceLock<bool> = OnceLock::new();
    *ENABLED.get_or_init(|| {
        std::env::var("WAVETRACE_SIMD").map_or(true, |v| v != "scalar")
            && std::is_x86_feature_detected!("avx2")
            && std::is_x86_feature_detected!("fma")
    })
}

/// Whether this CPU runs a SIMD build of the kernels: never off x86-64.
#[cfg(not(target_arch = "x86_64"))]
#[inline]
pub fn simd_enabled() -> bool {
    false
}
