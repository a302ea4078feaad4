//! Integrators: the march, single scattering, dipole multiple scattering (irradiance points
//! and their octree), surface lighting, the camera-path driver, and the brute-force Monte
//! Carlo reference that checks them ([`reference`](mod@reference)).

pub mod dipole_points;
pub mod layers;
pub mod march;
#[cfg(test)]
mod mesh_tests;
pub mod octree;
pub mod path;
pub mod reference;
pub mod shading;
pub mod single_scatter;
pub mod surface;
pub mod visibility;

pub use layers::Layers;
pub use path::trace;
