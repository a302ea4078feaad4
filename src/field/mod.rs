//! Fields over a medium's object space: scalar density and RGB colour.
//!
//! A material's density `d(x)` scales both `sigma_a` and `sigma_s`, so `sigma_t(x) =
//! sigma_t d(x)`; its colour `c(x)` tints the scattering albedo only, `sigma_s(x) = sigma_s
//! d(x) c(x)` (the paper's "colour function"), with the remainder absorbed, so extinction and
//! therefore every shadow ray needs density alone.
//!
//! Positions are in the object's local frame: world position minus the object's origin (for a
//! sphere, its centre), in scene units, so a field moves with its object (the paper transforms
//! to object space before calling `fbm`).
//!
//! Closed sets are enums ([`DensityField`], [`ColourField`]); the integrator matches once per
//! ray and runs a loop monomorphised for the concrete field type through the [`ScalarField`]
//! and [`VectorField`] traits (pbrt-v4's `SampleT_maj` idea), so every step is a static call.

pub mod cache_file;
pub(crate) mod colour;
pub(crate) mod constant;
pub mod fbm;
pub mod grid;
pub mod texture;
pub mod vdb_export;
pub mod vdb_import;

use std::sync::Arc;

use glam::Vec3;
use half::f16;

use crate::spectrum::Rgb;
use grid::{SparseGrid, Voxel};

pub use colour::BlendColour;
pub use constant::{ConstantColour, ConstantDensity};
pub use fbm::{FbmDensity, FbmNoise};
pub use texture::{TextureColour, TextureDensity};

/// How an evaluation is counted: defined by the statistics that count it (a lower layer).
pub use crate::stats::EvalKind;

/// A scalar field (density) over object space.
pub trait ScalarField: Sync {
    /// How one evaluation is counted.
    const KIND: EvalKind;
    /// The value at object-space point `p`.
    fn eval(&self, p: Vec3) -> f32;

    /// The sum of the field at the points `origin + step * (k + u)` for `k = 0, 1, ...,
    /// steps - 1`, in order, stopping once the running sum exceeds `stop` (this default right
    /// after that point; a faster loop may finish its block of a few points first). Returns
    /// the sum and the number of points evaluated, which is what the statistics count.
    ///
    /// This is the inner loop of every march ([`crate::integrator::march`]). A field may
    /// override it with a faster loop over the same points (the sparse grid steps through
    /// its index space, see [`grid::march`]); this default is the reference.
    #[inline]
    fn sum_along(&self, origin: Vec3, step: Vec3, u: f32, steps: u32, stop: f32) -> (f32, u32) {
        let mut sum = 0.0f32;
        for k in 0..steps {
            sum += self.eval(origin + step * (k as f32 + u));
            if sum > stop {
                return (sum, k + 1);
            }
        }
        (sum, steps)
    }
}

/// An RGB field (colour) over object space.
pub trait VectorField: Sync {
    /// How one evaluation is counted.
    const KIND: EvalKind;
    /// The value at object-space point `p`.
    fn eval(&self, p: Vec3) -> Rgb;
}

/// The density fields a material can hold.
#[derive(Clone, Debug)]
pub enum DensityField {
    /// Homogeneous medium.
    Constant(ConstantDensity),
    /// Remapped fractional Brownian motion, evaluated procedurally.
    Fbm(FbmDensity),
    /// An image texture read at the nearest surface point (issue 27), evaluated procedurally.
    Texture(TextureDensity),
    /// A baked cache or imported grid, f32 voxels.
    Grid(Arc<SparseGrid<f32>>),
    /// A baked cache or imported grid, f16 voxels.
    GridHalf(Arc<SparseGrid<f16>>),
}

/// The colour fields a material can hold.
#[derive(Clone, Debug)]
pub enum ColourField {
    /// One colour everywhere.
    Constant(ConstantColour),
    /// Blend between two colours driven by fbm noise.
    Blend(BlendColour),
    /// An image texture read at the nearest surface point (issue 27), evaluated procedurally.
    Texture(TextureColour),
    /// A baked cache, f32 voxels.
    Grid(Arc<SparseGrid<[f32; 3]>>),
    /// A baked cache, f16 voxels.
    GridHalf(Arc<SparseGrid<[f16; 3]>>),
}

impl DensityField {
    /// Evaluates through the enum; for tests and tools, not for inner loops.
    pub fn eval(&self, p: Vec3) -> f32 {
        crate::with_density!(self, |d| d.eval(p))
    }

    /// Adds this field's parameters to a cache key when it is procedural (a cache can stand
    /// in for it); false for constants and grids, which are not baked.
    pub fn add_to_key(&self, k: &mut grid::CacheKey) -> bool {
        match self {
            DensityField::Fbm(f) => {
                f.add_to_key(k);
                true
            }
            DensityField::Texture(f) => {
                f.add_to_key(k);
                true
            }
            DensityField::Constant(_) | DensityField::Grid(_) | DensityField::GridHalf(_) => false,
        }
    }

    /// Bounds of the density per region, for delta and ratio tracking: a grid's own
    /// [`grid::MajorantGrid`] (built on first use, see `grid/majorant.rs`), one bound over all
    /// space otherwise (exact for a constant; the global bounds of a procedural field, which
    /// has no cheap conservative local bound).
    pub fn majorants(&self) -> std::borrow::Cow<'_, grid::MajorantGrid> {
        use grid::{DensityBounds, MajorantGrid};
        use std::borrow::Cow;
        match self {
            DensityField::Grid(g) => Cow::Borrowed(g.majorants()),
            DensityField::GridHalf(g) => Cow::Borrowed(g.majorants()),
            DensityField::Constant(f) => Cow::Owned(MajorantGrid::uniform(DensityBounds::point(f.value))),
            // The clamp bounds the fbm density below; textures' densities are >= 0.
            DensityField::Fbm(f) => Cow::Owned(MajorantGrid::uniform(DensityBounds::range(
                f.min.min(f.max_value()),
                f.max_value(),
            ))),
            DensityField::Texture(f) => Cow::Owned(MajorantGrid::uniform(DensityBounds::range(0.0, f.max_value()))),
        }
    }

    /// An upper bound of the density over all space (used for majorants and early exits).
    pub fn max_value(&self) -> f32 {
        match self {
            DensityField::Constant(f) => f.value,
            DensityField::Fbm(f) => f.max_value(),
            DensityField::Texture(f) => f.max_value(),
            DensityField::Grid(g) => g.max_channel(0),
            DensityField::GridHalf(g) => g.max_channel(0),
        }
    }
}

impl ColourField {
    /// Evaluates through the enum; for tests and tools, not for inner loops.
    pub fn eval(&self, p: Vec3) -> Rgb {
        crate::with_colour!(self, |c| c.eval(p))
    }

    /// Adds this field's parameters to a cache key when it is procedural; false otherwise.
    pub fn add_to_key(&self, k: &mut grid::CacheKey) -> bool {
        match self {
            ColourField::Blend(c) => {
                c.add_to_key(k);
                true
            }
            ColourField::Texture(c) => {
                c.add_to_key(k);
                true
            }
            ColourField::Constant(_) | ColourField::Grid(_) | ColourField::GridHalf(_) => false,
        }
    }
}

impl<S: Voxel<Value = f32>> ScalarField for SparseGrid<S> {
    const KIND: EvalKind = EvalKind::Cache;
    #[inline(always)]
    fn eval(&self, p: Vec3) -> f32 {
        self.sample(p)
    }
    #[inline]
    fn sum_along(&self, origin: Vec3, step: Vec3, u: f32, steps: u32, stop: f32) -> (f32, u32) {
        self.march_sum(origin, step, u, steps, stop)
    }
}

impl<S: Voxel<Value = Vec3>> VectorField for SparseGrid<S> {
    const KIND: EvalKind = EvalKind::Cache;
    #[inline(always)]
    fn eval(&self, p: Vec3) -> Rgb {
        self.sample(p)
    }
}

impl<T: ScalarField + Send> ScalarField for Arc<T> {
    const KIND: EvalKind = T::KIND;
    #[inline(always)]
    fn eval(&self, p: Vec3) -> f32 {
        (**self).eval(p)
    }
    #[inline(always)]
    fn sum_along(&self, origin: Vec3, step: Vec3, u: f32, steps: u32, stop: f32) -> (f32, u32) {
        (**self).sum_along(origin, step, u, steps, stop)
    }
}

impl<T: VectorField + Send> VectorField for Arc<T> {
    const KIND: EvalKind = T::KIND;
    #[inline(always)]
    fn eval(&self, p: Vec3) -> Rgb {
        (**self).eval(p)
    }
}

/// Runs `$body` with `$d` bound to the concrete density field: the single place where the
/// density enum is dispatched (once per ray).
#[macro_export]
macro_rules! with_density {
    ($density:expr, |$d:ident| $body:expr) => {{
        use $crate::field::DensityField as __D;
        match $density {
            __D::Constant($d) => $body,
            __D::Fbm($d) => $body,
            __D::Texture($d) => $body,
            __D::Grid($d) => $body,
            __D::GridHalf($d) => $body,
        }
    }};
}

/// Runs `$body` with `$c` bound to the concrete colour field.
#[macro_export]
macro_rules! with_colour {
    ($colour:expr, |$c:ident| $body:expr) => {{
        use $crate::field::ColourField as __C;
        match $colour {
            __C::Constant($c) => $body,
            __C::Blend($c) => $body,
            __C::Texture($c) => $body,
            __C::Grid($c) => $body,
            __C::GridHalf($c) => $body,
        }
    }};
}

/// Runs `$body` with `$d` and `$c` bound to a material's concrete density and colour fields:
/// one monomorphised instance of `$body` per combination.
#[macro_export]
macro_rules! with_fields {
    ($density:expr, $colour:expr, |$d:ident, $c:ident| $body:expr) => {{
        let __colour = $colour;
        $crate::with_density!($density, |$d| $crate::with_colour!(__colour, |$c| $body))
    }};
}
