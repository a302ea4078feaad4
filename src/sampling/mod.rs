//! Explicit randomness: where every sample value of a camera sample comes from.
//!
//! Every random decision in the renderer takes its sample values as arguments (`u: f32` or
//! `u: Vec2`), so physics functions stay pure and testable. The values come from one of two
//! samplers, chosen by `[render] sampler`:
//! - [`SamplerKind::Sobol`] (the default): Owen-scrambled Sobol points (Burley 2020), one
//!   stream per use listed in the dimension table ([`dimensions`]), seeded per pixel
//!   ([`camera_sample`]);
//! - [`SamplerKind::Independent`]: every value from the pixel's [`Pcg32`] ([`pcg`]), in the
//!   order the integrator asks for them (the renderer's only sampler before the Sobol one;
//!   its images are unchanged).
//!
//! `[render] view_sampling` ([`ViewSampling`]) chooses the view segment's estimator; it lives
//! here, beside the sampler, because the scene format names both.
//!
//! Both samplers depend on (scene seed, pixel x, pixel y, sample index) only, so an image is
//! bit-identical for any thread count or tile split.

pub mod camera_sample;
pub mod dimensions;
pub mod light_net;
pub mod pcg;

pub use camera_sample::{draw1d, CameraSample, Stream};
pub use dimensions::Dim;
pub use pcg::{mix64, Pcg32};

/// A unit direction uniform over the sphere from `u` in `[0, 1)^2` (pdf `1 / (4 pi)`): `z`
/// uniform in `[-1, 1]`, the azimuth about `+z` uniform.
#[inline]
pub fn uniform_sphere(u: glam::Vec2) -> glam::Vec3 {
    let z = 1.0 - 2.0 * u.x;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = std::f32::consts::TAU * u.y;
    glam::Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

/// Which sampler gives a camera sample's values (`[render] sampler`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SamplerKind {
    /// Owen-scrambled Sobol points per table dimension, padded per pixel (the default).
    Sobol,
    /// Independent uniform values from the pixel's PCG32 stream.
    Independent,
}

/// How a view segment places its scattering points (`[render] view_sampling`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ViewSampling {
    /// The view-transmittance strata combined by multiple importance sampling with
    /// equiangular samples toward each point light (the default; see
    /// `integrator::single_scatter`).
    Mis,
    /// The view-transmittance strata alone (the renderer before equiangular sampling).
    Transmittance,
}
