//! How many steps a view or shadow march takes when the scene leaves `render.view_steps`
//! and `render.shadow_steps` (and their `_step` lengths) out: derived per ray from the
//! medium's optical depth along it (issue 26: a fixed 100 and 100 are slow where the medium is
//! homogeneous or thin and blotchy where it is dense), and `info`'s warning of a given count
//! too sparse for the medium.
//!
//! The bounds are the medium's, fixed at load ([`Medium::density_bound`] `d_max` and
//! [`Medium::density_floor`] `d_min`), so a baked cache and its procedural field march alike
//! (as they place their view strata alike). `sigma` is the most extinguishing channel's
//! `sigma_t`, `L` the segment's length.
//!
//! **Shadow rays** ([`super::march`]: equal strata, one offset) integrate the density exactly
//! where it is constant, so their error comes only from its variation: its optical depth per
//! step, `tau_s = sigma (d_max - d_min) L / n`, sets it. Measured (relative RMS error of the
//! transmittance of one march against an 8192-step one, 200 shadow rays from inside an fbm
//! unit sphere, `sigma` 0.75 to 75; `cargo test --release --lib step_density::tests::shadow_error_table
//! -- --ignored --nocapture`; docs/scene-format.md, "How many steps", has both tables) the error
//! is about `0.065 tau_s`, whatever the density's scale, so the derived count keeps `tau_s` at
//! [`SHADOW_TAU_PER_STEP`] (about 1 %): one step through a homogeneous medium.
//!
//! **View rays** ([`super::single_scatter`]: strata of the view transmittance) also sample
//! the light along them, which varies in a homogeneous medium too; past a few optical depths
//! the strata cover the same transmittance and the error stops growing with `L` (measured:
//! relative RMS of one march's single-scattered radiance against a 1024-step one, 24 chords of
//! a unit sphere under a point light, homogeneous and fbm, `sigma` 0.25 to 250;
//! `step_density::tests::view_error_table`). The derived count
//! `n = VIEW_MIN_STEPS + VIEW_STEPS_PER_E_FOLD ln(1 + tau_v)`, with
//! `tau_v = min(sigma (2 d_max - d_min) L, VIEW_SATURATION sigma / sigma_min)` (the
//! segment's optical depth and its variation's, at most where the least extinguishing
//! channel's strata saturate), keeps that error within [`VIEW_ERROR_BOUND`].
//!
//! A given count is warned of as sparse ([`StepDensity::view_is_sparse`]) when it is below
//! [`SPARSE_FRACTION`] of the derived one over the object's largest chord (error then about
//! two to three times the derived count's, `step_density::tests`).

use crate::medium::Medium;
use crate::scene::{Scene, StepRule, MAX_STEPS};

/// The density variation's optical depth per derived shadow step (about 1 % relative error
/// of a march's transmittance).
pub const SHADOW_TAU_PER_STEP: f32 = 0.15;

/// The fewest derived view steps (a thin homogeneous medium: about 2 %, and the rule gives
/// 10 at an optical depth of 0.3).
pub const VIEW_MIN_STEPS: f32 = 4.0;

/// Derived view steps per e-fold of `1 + tau_v`.
pub const VIEW_STEPS_PER_E_FOLD: f32 = 20.0;

/// The least extinguishing channel's optical depth past which the view strata saturate (the
/// march stops at `-ln(min_transmittance)`, 9.2 by default, and the strata follow half that
/// channel's transmittance).
pub const VIEW_SATURATION: f32 = 10.0;

/// The relative RMS error of one view march's single scattering the derived count keeps
/// (measured, see the module docs; a pixel's error falls further with its samples).
pub const VIEW_ERROR_BOUND: f32 = 0.03;

/// The relative RMS error of one shadow march's transmittance the derived count keeps.
pub const SHADOW_ERROR_BOUND: f32 = 0.01;

/// A given count below this fraction of the derived one is warned of as sparse.
pub const SPARSE_FRACTION: f32 = 0.4;

/// The extinction of `m`'s most and least extinguishing channels at unit density.
fn sigma_range(m: &Medium) -> (f32, f32) {
    let s = m.sigma_t();
    (s.max_element(), s.min_element())
}

/// The derived view steps over a segment of `length` through `m`.
#[inline]
pub fn auto_view_steps(m: &Medium, length: f32) -> u32 {
    let (hi, lo) = sigma_range(m);
    let (d_max, d_min) = (m.density_bound(), m.density_floor());
    let tau = hi * (2.0 * d_max - d_min).max(0.0) * length.max(0.0);
    let cap = if lo > 0.0 {
        VIEW_SATURATION * hi / lo
    } else {
        f32::INFINITY
    };
    let n = VIEW_MIN_STEPS + VIEW_STEPS_PER_E_FOLD * tau.min(cap).ln_1p();
    if n.is_finite() {
        (n.ceil() as u32).clamp(1, MAX_STEPS)
    } else {
        MAX_STEPS
    }
}

/// The derived shadow steps over a segment of `length` through `m`.
#[inline]
pub fn auto_shadow_steps(m: &Medium, length: f32) -> u32 {
    let (hi, _) = sigma_range(m);
    let tau = hi * (m.density_bound() - m.density_floor()).max(0.0) * length.max(0.0);
    let n = (tau / SHADOW_TAU_PER_STEP).ceil();
    if n.is_finite() {
        (n as u32).clamp(1, MAX_STEPS)
    } else {
        MAX_STEPS
    }
}

/// The view steps of `rule` over a segment of `length` through `m`.
#[inline]
pub fn view_steps(rule: StepRule, m: &Medium, length: f32) -> u32 {
    match rule {
        StepRule::Auto => auto_view_steps(m, length),
        r => r.steps(length),
    }
}

/// The shadow steps of `rule` over a segment of `length` through `m`.
#[inline]
pub fn shadow_steps(rule: StepRule, m: &Medium, length: f32) -> u32 {
    match rule {
        StepRule::Auto => auto_shadow_steps(m, length),
        r => r.steps(length),
    }
}

/// The step counts of one translucent object over its largest chord (its bounds' largest
/// extent, a sphere's diameter) and half of it (a shadow ray from inside): what `info`
/// prints and the guard rail compares.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepDensity {
    /// The chord, world units.
    pub chord: f32,
    /// View steps the scene's rule gives over the chord.
    pub view: u32,
    /// View steps derived over the chord.
    pub view_auto: u32,
    /// Shadow steps the scene's rule gives over half the chord.
    pub shadow: u32,
    /// Shadow steps derived over half the chord.
    pub shadow_auto: u32,
    /// The view rule is derived.
    pub view_derived: bool,
    /// The shadow rule is derived.
    pub shadow_derived: bool,
}

impl StepDensity {
    /// The given view count is below [`SPARSE_FRACTION`] of the derived one.
    pub fn view_is_sparse(&self) -> bool {
        !self.view_derived && (self.view as f32) < SPARSE_FRACTION * self.view_auto as f32
    }

    /// The given shadow count is below [`SPARSE_FRACTION`] of the derived one.
    pub fn shadow_is_sparse(&self) -> bool {
        !self.shadow_derived && (self.shadow as f32) < SPARSE_FRACTION * self.shadow_auto as f32
    }
}

/// The step counts of object `object` ([`StepDensity`]); `None` without a medium or bounds.
pub fn step_density(scene: &Scene, object: usize) -> Option<StepDensity> {
    let obj = &scene.objects()[object];
    let m = obj.medium()?;
    let b = obj.shape().bounds()?;
    let chord = (b.max - b.min).max_element();
    if !chord.is_finite() {
        return None;
    }
    let s = &scene.settings;
    Some(StepDensity {
        chord,
        view: view_steps(s.view, m, chord),
        view_auto: auto_view_steps(m, chord),
        shadow: shadow_steps(s.shadow, m, 0.5 * chord),
        shadow_auto: auto_shadow_steps(m, 0.5 * chord),
        view_derived: s.view == StepRule::Auto,
        shadow_derived: s.shadow == StepRule::Auto,
    })
}

#[cfg(test)]
#[path = "step_density_tests.rs"]
mod tests;
