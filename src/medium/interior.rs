//! The medium inside one object: its material's coefficients and boundary, and the density
//! and colour fields that vary them, in that object's space (pbrt-v4's `MediumInterface` on
//! a `GeometricPrimitive`, Tungsten's `Primitive::_intMedium`).
//!
//! A material in the scene file is shared by the objects that name it; a medium is not: each
//! object owns its own, so the prepare stage can put a baked cache (a grid over that object's
//! bounds) in place of a procedural field without copying the material. Local coefficients
//! are `sigma_t(x) = sigma_t d(x)` and `sigma_s(x) = sigma_s d(x) c(x)` (see [`crate::field`]).

use std::ops::Deref;
use std::path::{Path, PathBuf};

use super::Translucent;
use crate::field::{ColourField, DensityField};

/// A participating medium inside one object.
#[derive(Clone, Debug)]
pub struct Medium {
    material: Translucent,
    density: DensityField,
    colour: ColourField,
    density_bound: f32,
    density_floor: f32,
    density_cache: Option<PathBuf>,
    colour_cache: Option<PathBuf>,
}

impl Medium {
    /// The medium of `material` with fields `density` and `colour`; `density_cache` and
    /// `colour_cache` name baked files the scene asks for explicitly (`cache = "..."`).
    pub fn new(
        material: Translucent,
        density: DensityField,
        colour: ColourField,
        density_cache: Option<PathBuf>,
        colour_cache: Option<PathBuf>,
    ) -> Self {
        Medium {
            material,
            density_bound: density.max_value(),
            density_floor: density_floor(&density),
            density,
            colour,
            density_cache,
            colour_cache,
        }
    }

    /// The coefficients and boundary.
    #[inline]
    pub fn material(&self) -> &Translucent {
        &self.material
    }

    /// The density multiplier field (object space).
    #[inline]
    pub fn density(&self) -> &DensityField {
        &self.density
    }

    /// The scattering albedo tint field (object space).
    #[inline]
    pub fn colour(&self) -> &ColourField {
        &self.colour
    }

    /// Upper bound of the density as the scene describes it, fixed at load: sets where the
    /// view march places its samples (`integrator::single_scatter`). It is not updated when a
    /// baked cache replaces the field, so cached and procedural renders sample alike.
    #[inline]
    pub fn density_bound(&self) -> f32 {
        self.density_bound
    }

    /// Lower bound of the density as the scene describes it, fixed at load like
    /// [`Medium::density_bound`]: `density_bound - density_floor` is the range the derived
    /// step counts resolve (`integrator::step_density`; 0 for a constant density).
    #[inline]
    pub fn density_floor(&self) -> f32 {
        self.density_floor
    }

    /// The density cache file named in the scene, if any.
    pub fn density_cache(&self) -> Option<&Path> {
        self.density_cache.as_deref()
    }

    /// The colour cache file named in the scene, if any.
    pub fn colour_cache(&self) -> Option<&Path> {
        self.colour_cache.as_deref()
    }

    /// The same medium with the coefficients and boundary of `material`.
    pub fn with_material(&self, material: Translucent) -> Self {
        Medium {
            material,
            ..self.clone()
        }
    }

    /// Puts a baked grid in place of the density field (the prepare stage).
    pub(crate) fn set_density(&mut self, density: DensityField) {
        self.density = density;
    }

    /// Sets the filter footprint of texture fields to `footprint` scene units (the prepare
    /// stage, to the cache's voxel size before baking: see [`crate::field::texture`]).
    pub fn set_texture_footprint(&mut self, footprint: f32) {
        if let DensityField::Texture(t) = &mut self.density {
            t.lookup = t.lookup.with_footprint(footprint);
        }
        if let ColourField::Texture(t) = &mut self.colour {
            t.lookup = t.lookup.with_footprint(footprint);
        }
    }

    /// Puts a baked grid in place of the colour field (the prepare stage).
    pub(crate) fn set_colour(&mut self, colour: ColourField) {
        self.colour = colour;
    }
}

/// A medium reads as its material: `m.sigma_t()`, `m.eta()`, `m.g()`.
impl Deref for Medium {
    type Target = Translucent;
    #[inline]
    fn deref(&self) -> &Translucent {
        &self.material
    }
}

/// A cheap lower bound of `density` over all space: a constant's value, an fbm's clamp, 0 for
/// textures and grids (whose minimum would need a pass over the voxels; a grid's background
/// is usually 0 anyway).
fn density_floor(density: &DensityField) -> f32 {
    match density {
        DensityField::Constant(f) => f.value,
        DensityField::Fbm(f) => f.min.min(f.max_value()).max(0.0),
        DensityField::Texture(_) | DensityField::Grid(_) | DensityField::GridHalf(_) => 0.0,
    }
}
