//! The fast integrator and the state it reads: single scattering by marching
//! ([`super::single_scatter`]) plus, where materials ask for it, the dipole from irradiance
//! clouds built once per scene ([`super::dipole_points`]) or the multiple-scattering cache
//! ([`super::ms_cache`]) baked in the prepare stage.
//!
//! The prepare stage ([`crate::prepare`]) builds this state from a validated scene; every
//! pixel then reads it and nothing writes it (pbrt-v4's integrator `Preprocess`, Mitsuba
//! 0.6's `Subsurface::preprocess`, which owns its irradiance octree).

use std::sync::Arc;

use super::context::Context;
use super::dipole_points::{build_clouds, DipoleCloud};
use super::layers::Layers;
use super::light_cache::LightCache;
use super::ms_cache::MsCache;
use super::path;
use super::sh_light_cache::ShLightCache;
use crate::geometry::Ray;
use crate::scene::Scene;

/// A light's cache over one object: what replaces its shadow rays there.
#[derive(Clone, Debug)]
pub enum CachedLight {
    /// A delta light's `(D, B)` grid ([`super::light_cache`]).
    Delta(LightCache),
    /// An area or environment light's spherical-harmonics grid ([`super::sh_light_cache`]).
    Sh(ShLightCache),
}

/// Per object, per light of the scene: the light cache that replaces that light's shadow rays
/// (`None`, or an empty list for the object, where the light is marched).
pub type LightCaches = Vec<Vec<Option<CachedLight>>>;

/// Per object, its dipole cloud (`None` where the material sums no irradiance points).
pub type DipoleClouds = Vec<Option<Arc<DipoleCloud>>>;

/// Per object, its multiple-scattering cache (`None` where the material asks for none).
pub type MsCaches = Vec<Option<Arc<MsCache>>>;

/// The prepared state of the fast integrator.
#[derive(Clone, Debug, Default)]
pub struct FastIntegrator {
    dipoles: DipoleClouds,
    lights: LightCaches,
    multiple: MsCaches,
}

impl FastIntegrator {
    /// Builds the state for `scene` on the current rayon pool: the irradiance cloud of every
    /// dipole-lit object, from the scene's fields as they are now (baked caches, once the
    /// prepare stage has put them in place).
    pub fn prepare(scene: &Scene) -> Self {
        FastIntegrator {
            dipoles: build_clouds(scene),
            lights: Vec::new(),
            multiple: Vec::new(),
        }
    }

    /// Sets the light caches: per object, one entry per light of the scene.
    pub fn set_light_caches(&mut self, lights: LightCaches) {
        self.lights = lights;
    }

    /// The light caches of object `object`, one entry per light (empty without caches).
    #[inline]
    pub fn light_caches(&self, object: usize) -> &[Option<CachedLight>] {
        self.lights.get(object).map_or(&[], Vec::as_slice)
    }

    /// Sets the multiple-scattering caches, per object (`None` where the material asks for
    /// none).
    pub fn set_ms_caches(&mut self, caches: MsCaches) {
        self.multiple = caches;
    }

    /// The multiple-scattering cache of object `object`, if its material asks for one.
    #[inline]
    pub fn ms_cache(&self, object: usize) -> Option<&MsCache> {
        self.multiple.get(object).and_then(|c| c.as_deref())
    }

    /// The dipole cloud of object `object`, if its material asks for the dipole.
    #[inline]
    pub fn dipole(&self, object: usize) -> Option<&DipoleCloud> {
        self.dipoles.get(object).and_then(|d| d.as_deref())
    }

    /// The dipole clouds, per object.
    pub fn dipoles(&self) -> &[Option<Arc<DipoleCloud>>] {
        &self.dipoles
    }

    /// Replaces the dipole clouds (tests and measurements that compare summation settings).
    pub fn set_dipoles(&mut self, dipoles: DipoleClouds) {
        self.dipoles = dipoles;
    }

    /// Radiance along the camera ray `ray`, by layer.
    #[inline]
    pub fn trace(&self, ctx: &mut Context, ray: &Ray) -> Layers {
        path::trace(ctx, self, ray, 0)
    }
}
