//! Geometry kernels: ray/shape intersection, floating-point error bounds and
//! robust ray-origin offsets, and the optics of reflection and refraction.
//!
//! Everything here is pure and allocation-free; it knows nothing about the
//! scene, the ECS world or the wave loop.

pub mod float;
pub mod intersect;
pub mod offset;
pub mod optics;
