//! Render statistics: counted per pixel row, summed at the end, so they are exact and cost
//! no atomics in the inner loops.
//!
//! A *shaded point* is one refracted view-ray segment marched through a medium (the paper's
//! "point P"). *Noise evaluations* are calls of a procedural field (fbm density or colour);
//! *cache lookups* are trilinear lookups in a baked grid. *Density evaluations* are the
//! density's share of both (the paper's count: its colour function is extra). Constant
//! fields are not counted.

use std::ops::AddAssign;

/// How a field evaluation is counted in the render statistics (each field type names its
/// kind: `field::ScalarField::KIND`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EvalKind {
    /// Free: a constant, not counted.
    Constant,
    /// A procedural noise evaluation (fbm).
    Noise,
    /// A lookup in a baked cache grid.
    Cache,
}

/// Counters of one render (or one part of it).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Camera samples traced.
    pub camera_samples: u64,
    /// Refracted view segments marched through a medium.
    pub shaded_points: u64,
    /// Procedural field evaluations (density and colour).
    pub noise_evals: u64,
    /// Baked-grid lookups (density and colour).
    pub cache_lookups: u64,
    /// Density field evaluations (noise or cache), a subset of the two counts above.
    pub density_evals: u64,
    /// Shadow-ray marches through a medium.
    pub shadow_marches: u64,
    /// Light-cache lookups: one replaces the shadow ray of one light at one view step.
    pub light_cache_lookups: u64,
    /// Light-cache lookups whose corners straddled an edge of what lies beyond the exit, which
    /// was then computed exactly (a subset of `light_cache_lookups`).
    pub light_cache_exact: u64,
    /// Samples dropped because they were not finite (always 0 unless there is a bug).
    pub nonfinite_samples: u64,
}

impl Stats {
    /// Counts `n` evaluations of a field of kind `kind`.
    #[inline]
    pub fn count(&mut self, kind: EvalKind, n: u64) {
        match kind {
            EvalKind::Constant => {}
            EvalKind::Noise => self.noise_evals += n,
            EvalKind::Cache => self.cache_lookups += n,
        }
    }

    /// Counts `n` evaluations of a density field of kind `kind`.
    #[inline]
    pub fn count_density(&mut self, kind: EvalKind, n: u64) {
        if kind != EvalKind::Constant {
            self.density_evals += n;
        }
        self.count(kind, n);
    }

    /// Density evaluations per shaded point.
    pub fn density_evals_per_shaded_point(&self) -> f64 {
        if self.shaded_points == 0 {
            0.0
        } else {
            self.density_evals as f64 / self.shaded_points as f64
        }
    }

    /// Field evaluations (noise or cache, density and colour) per shaded point.
    pub fn evals_per_shaded_point(&self) -> f64 {
        if self.shaded_points == 0 {
            0.0
        } else {
            (self.noise_evals + self.cache_lookups) as f64 / self.shaded_points as f64
        }
    }
}

impl AddAssign for Stats {
    fn add_assign(&mut self, o: Stats) {
        self.camera_samples += o.camera_samples;
        self.shaded_points += o.shaded_points;
        self.noise_evals += o.noise_evals;
        self.cache_lookups += o.cache_lookups;
        self.density_evals += o.density_evals;
        self.shadow_marches += o.shadow_marches;
        self.light_cache_lookups += o.light_cache_lookups;
        self.light_cache_exact += o.light_cache_exact;
        self.nonfinite_samples += o.nonfinite_samples;
    }
}
