//! Media and boundaries: phase function, Fresnel, the inside light path, boundary highlights,
//! and the material set.

pub mod fresnel;
pub mod light_path;
pub mod material;
pub mod microfacet;
pub mod phase;

pub use material::{Material, Translucent};
