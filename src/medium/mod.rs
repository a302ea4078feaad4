//! Media and boundaries: phase function, Fresnel, the inside light path, boundary highlights
//! and the rough dielectric boundary (reflection and transmission),
//! the dipole diffusion profile, Burley's normalized diffusion, the tabulated profile (its Monte Carlo, Chandrasekhar's exact
//! check, the table and its Catmull-Rom lookup, sampling radii by its CDF), measured presets, the material set and each object's medium.

pub mod burley;
pub mod catmull_rom;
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
pub mod profile_sampling;
pub mod profile_table;
pub(crate) mod rough_dielectric;
pub mod rough_transmission;
pub mod sh;
pub mod tabulated_profile;
pub mod visible_albedo;

pub use interior::Medium;
pub use material::{Material, MultipleScattering, Translucent};
