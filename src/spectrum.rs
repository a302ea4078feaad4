//! Linear RGB radiometric quantities.
//!
//! translucent renders in linear RGB (Rec. 709 primaries, no transfer curve): every radiance,
//! irradiance, intensity, albedo and coefficient is a triple of independent channels. We use
//! `glam::Vec3` as the storage type so that per-channel arithmetic (`sigma_t * d`, `(-tau).exp()`)
//! is the natural vector arithmetic; `Rgb` names the role.

use glam::Vec3;

/// A linear RGB triple: radiance, irradiance, albedo or a per-channel coefficient.
pub type Rgb = Vec3;

/// Per-channel exponential, `exp(-tau)` for a per-channel optical depth `tau`.
#[inline]
pub fn transmittance(tau: Rgb) -> Rgb {
    Rgb::new((-tau.x).exp(), (-tau.y).exp(), (-tau.z).exp())
}

/// Rec. 709 luminance of a linear RGB value.
#[inline]
pub fn luminance(c: Rgb) -> f32 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}

/// True when all three channels are finite.
#[inline]
pub fn is_finite(c: Rgb) -> bool {
    c.is_finite()
}
