//! Media and boundaries: phase function, Fresnel, the inside light path, boundary highlights,
//! the dipole diffusion profile, measured presets, the material set and each object's medium.

pub mod chandrasekhar;
pub mod dipole;
pub mod fresnel;
pub mod half_space_mc;
mod interior;
pub mod light_path;
pub(crate) mod material;
pub(crate) mod microfacet;
pub mod phase;
pub mod presets;
pub mod sh;

pub use interior::Medium;
pub use material::{Material, MultipleScattering, Translucent};
