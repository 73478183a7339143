//! Geometry kernels: ray/shape intersection, floating-point error bounds and
//! robust ray-origin offsets, the optics of reflection and refraction, and
//! area lights' exact irradiance and direction sampling; [`prefetch`], the
//! cache hint the BVH walks and builds use; and [`simd`], the CPU check
//! that picks their AVX2 builds and the instruction sets the eight-lane
//! kernels take.
//!
//! Everything here is pure and allocation-free; it knows nothing about the
//! scene, the ECS world or the wave loop.

pub mod float;
pub mod intersect;
pub mod irradiance;
pub mod offset;
pub mod optics;
pub mod sampling;
pub mod simd;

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
