//! Geometry kernels: ray/shape intersection, floating-point error bounds and
//! robust ray-origin offsets, the optics of reflection and refraction, and
//! area lights' exact irradiance and direction sampling.
//!
//! Everything here is pure and allocation-free; it knows nothing about the
//! scene, the ECS world or the wave loop.

pub mod float;
pub mod intersect;
pub mod irradiance;
pub mod offset;
pub mod optics;
pub mod sampling;
