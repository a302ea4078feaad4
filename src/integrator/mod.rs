//! Integrators: the march, single scattering, the light connection both integrators share,
//! dipole multiple scattering (irradiance points and their octree), surface lighting, the
//! camera-path driver, and the brute-force Monte Carlo reference that checks them
//! ([`reference`](mod@reference)).
//!
//! An [`Integrator`] holds what its integrator reads while rendering (the fast one's dipole
//! clouds); the prepare stage builds it, the renderer only reads it. Every function that
//! follows a sample takes one [`Context`] (scene, random numbers, statistics).

pub mod aovs;
pub mod cell_error;
pub(crate) mod context;
mod dipole_build;
pub mod dipole_density;
pub mod dipole_points;
pub mod equiangular;
pub mod exact_light_cache;
pub(crate) mod fast;
pub(crate) mod layers;
pub mod light_cache;
pub mod light_connection;
pub mod light_groups;
pub(crate) mod march;
#[cfg(test)]
mod mesh_tests;
pub mod ms_cache;
pub mod ms_walk;
pub mod octree;
pub(crate) mod path;
pub mod probe_sampling;
pub mod reference;
mod reference_hit;
pub mod refracted_path;
pub mod rough_connection;
pub(crate) mod rough_crossing;
pub mod rough_lobe_cache;
pub mod sh_cell_error;
pub mod sh_light_cache;
pub(crate) mod shading;
pub mod single_scatter;
pub mod step_density;
pub(crate) mod surface;
pub mod tracking;
pub mod visibility;

pub use context::Context;
pub use fast::{CachedLight, FastIntegrator};
pub use layers::Layers;

use crate::geometry::Ray;

/// Which integrator renders an image, with the state it reads.
#[derive(Clone, Debug)]
pub enum Integrator {
    /// Single scattering by marching, plus the dipole where materials ask for it.
    Fast(FastIntegrator),
    /// The brute-force volumetric path tracer, with at most `max_scatter` scattering events.
    Reference {
        /// Scattering events per path (`u32::MAX`: unlimited; 1: single scattering only).
        max_scatter: u32,
    },
}

impl Integrator {
    /// Radiance along the camera ray `ray`, by layer. Dispatched once per camera sample.
    #[inline]
    pub fn trace(&self, ctx: &mut Context, ray: &Ray) -> Layers {
        match self {
            Integrator::Fast(f) => f.trace(ctx, ray),
            Integrator::Reference { max_scatter } => reference::trace(ctx, ray, *max_scatter),
        }
    }
}
