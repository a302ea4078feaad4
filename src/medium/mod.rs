//! Media and boundaries: phase function, Fresnel, the inside light path, boundary highlights,
//! the dipole diffusion profile, measured presets, and the material set.

pub mod dipole;
pub mod fresnel;
pub mod light_path;
pub mod material;
pub mod microfacet;
pub mod phase;
pub mod presets;

pub use material::{Material, MultipleScattering, Translucent};
