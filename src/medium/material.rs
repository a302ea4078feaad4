//! Materials: the closed set a shape can carry, with their coefficients in world units.
//!
//! Coefficients are in inverse scene units. A translucent material's local extinction is
//! `sigma_t d(x)` and its local scattering `sigma_s d(x) c(x)` (see the `field` module).

use crate::field::{ColourField, DensityField};
use crate::spectrum::Rgb;

/// A participating medium behind a smooth-or-rough dielectric boundary.
#[derive(Clone, Debug)]
pub struct Translucent {
    /// Absorption coefficient at density 1, inverse scene units.
    pub sigma_a: Rgb,
    /// Scattering coefficient at density 1, inverse scene units.
    pub sigma_s: Rgb,
    /// `sigma_a + sigma_s`.
    pub sigma_t: Rgb,
    /// Henyey-Greenstein asymmetry, |g| < 1, pbrt sign convention.
    pub g: f32,
    /// Inside over outside index of refraction.
    pub eta: f32,
    /// GGX roughness of the boundary's highlight, [0, 1].
    pub roughness: f32,
    /// Density multiplier.
    pub density: DensityField,
    /// Scattering albedo tint.
    pub colour: ColourField,
    /// The multiple-scattering term added at the boundary.
    pub multiple: MultipleScattering,
    /// Upper bound of the density as the scene describes it, fixed at load: sets where the
    /// view march places its samples (`integrator::single_scatter`). It is not updated when a
    /// baked cache replaces the field, so cached and procedural renders sample alike.
    pub density_bound: f32,
}

/// Which multiple-scattering model a translucent material adds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MultipleScattering {
    /// Single scattering only.
    #[default]
    None,
    /// Jensen et al. 2001's dipole, integrated hierarchically (Jensen and Buhler 2002).
    Dipole,
}

/// A material.
#[derive(Clone, Debug)]
pub enum Material {
    /// Participating medium; its shape must be closed.
    Translucent(Box<Translucent>),
    /// Opaque Lambertian reflector.
    Diffuse {
        /// Reflectance, [0, 1].
        albedo: Rgb,
    },
}

impl Material {
    /// The medium, when translucent.
    pub fn translucent(&self) -> Option<&Translucent> {
        match self {
            Material::Translucent(t) => Some(t),
            Material::Diffuse { .. } => None,
        }
    }
}
