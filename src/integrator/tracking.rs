//! The reference's free-flight and transmittance estimators (`reference.rs`), in two sets
//! chosen by [`Tracking`]; both unbiased, the second with fewer density lookups.
//!
//! - [`Tracking::Global`], the seed's: delta tracking (Woodcock; pbrt-v4 `SampleT_maj`, eq.
//!   14.3 of pbrt 4th ed.) against one majorant `mu = sigma_t[c] max d` over all space, and
//!   ratio tracking (Novak et al. 2014, "Residual ratio tracking for estimating attenuation
//!   in participating media", sec. 3) against `max_c sigma_t[c] max d` ([`RatioTracking`]).
//!   Null collisions scale with max / mean density (Mitsuba 3's `volpath` does the same).
//! - [`Tracking::MajorantGrid`], the default: the density's [`MajorantGrid`] (per brick-sized
//!   cell a lower and an upper bound and a mean, `field/grid/majorant.rs`) walked by a 3D DDA
//!   along the ray (pbrt-v4's `DDAMajorantIterator`) where its cells save enough tentative
//!   collisions ([`MIN_SAVED_LOOKUPS_PER_CELL`]), else its one global bound. Delta tracking samples each piece against its
//!   cell's `mu = sigma_t[c] d_max(cell)`: the optical depth to the next tentative collision,
//!   `-ln(1 - u)`, is drawn once and consumed piece by piece (`mu` times each piece's length;
//!   pbrt-v4 draws a new exponential per piece instead, the same distribution but one
//!   logarithm per piece, which cost more than the lookups saved here), and empty cells
//!   (`d_max = 0`) cost no lookup. The transmittance is *residual* ratio tracking
//!   (Novak et al. 2014, sec. 4, eq. 11) with a control density `d_c` per cell:
//!   `T = exp(-sigma_t integral d_c) * prod_i (1 - sigma_t (d(x_i) - d_c) / mu_r)`, tentative
//!   collisions at rate `mu_r = max_c sigma_t[c] (d_max - d_min)` per piece
//!   ([`ResidualRatioTracking`]). The control is the cell's mean over its support voxels
//!   ([`crate::field::grid::DensityBounds::control`]), so `|d - d_c| <= d_max - d_min` and
//!   every factor lies in [0, 2]: every channel stays unbiased and non-negative.
//!
//!   Why this control and this rate (measured; Novak et al. recommend a control near the
//!   mean). A residual `r = d - d_c` adds about `sigma^2 E[r^2] / mu_r` per unit length to the
//!   log of the estimate's second moment, at `mu_r` lookups per unit length. The cell
//!   minimum as control (factors in [0, 1], the residual always >= 0) keeps `E[r^2]` large:
//!   in `tests::both_ratio_trackings_are_unbiased_in_a_linear_grid`'s three rays it made 65 %
//!   of the plain estimator's lookups at 1.1 to 1.4x its standard error. The mean (or the
//!   middle, the same for that linear field) with the tightest rate `max_c sigma_t[c]
//!   max(d_max - d_c, d_c - d_min)` made 35 to 52 % of its lookups at 0.05 to 0.35x its
//!   standard error, but was noisier than the plain estimator in the thick VDB cloud of
//!   `benches/reference.rs` (variance 1.11x, BENCHMARKS.md); the rate over the whole range
//!   `d_max - d_min` (here, up to twice as many collisions, each factor nearer 1) makes 65
//!   to 89 % of the lookups at 0.04 to 0.24x the standard error on those rays and 1.02x the
//!   variance in the thick cloud, and was faster at equal noise than the tightest rate on three
//!   of the benchmark's four scenes (the thin cloud: 0.97x against 1.02x, within noise). A constant density (`d_min = d_max`) gives the exact `exp(-sigma_t d L)` with
//!   no lookup at all, and a smooth grid pays only for its variation within a cell.
//!
//! Both transmittance estimators end by Russian roulette once the estimate falls below 0.1
//! (survival 1/2, weight 2), so thick media cost a bounded number of lookups. Delta and ratio
//! tracking draw a variable number of values per flight and take them from the per-pixel
//! [`Pcg32`] (past the dimension table, `sampling/dimensions.rs`).

use std::borrow::Cow;

use glam::Vec3;

use super::context::Context;
use super::light_connection::InsideTransmittance;
use crate::field::grid::MajorantGrid;
use crate::field::ScalarField;
use crate::geometry::{FieldFrame, Ray};
use crate::medium::Medium;
use crate::sampling::Pcg32;
use crate::spectrum::Rgb;

/// Which free-flight and transmittance estimators the reference uses (see the module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Tracking {
    /// One global majorant; plain ratio tracking: the seed's estimators, kept as the check
    /// of the others and the benchmark's baseline.
    Global,
    /// The majorant grid walked by DDA; residual ratio tracking against each cell's mean.
    #[default]
    MajorantGrid,
}

/// The majorants of `m`'s density that `tracking` samples against for extinction `sigma`
/// (per unit density): `None` for the seed's global one. Under [`Tracking::MajorantGrid`],
/// the grid, or its one global bound ([`MajorantGrid::collapsed`], with the grid's mean as
/// the residual's control) where walking the cells would save fewer than
/// [`MIN_SAVED_LOOKUPS_PER_CELL`] tentative collisions per cell crossed: `(1 - fill) sigma
/// d_max h` ([`MajorantGrid::fill`], `h` the cell's edge), the global majorant's collisions
/// along a cell edge that the cells' own maxima avoid. There a DDA step costs more than the
/// lookups it saves.
pub(super) fn majorants_of(m: &Medium, tracking: Tracking, sigma: f32) -> Option<Cow<'_, MajorantGrid>> {
    if tracking == Tracking::Global {
        return None;
    }
    let grid = m.density().majorants();
    let saved = (1.0 - grid.fill()) * sigma * grid.global().max * grid.cell_length();
    // A uniform grid (fill 1, infinite cells: NaN) is its own collapse.
    Some(if saved < MIN_SAVED_LOOKUPS_PER_CELL {
        Cow::Owned(grid.collapsed())
    } else {
        grid
    })
}

/// Tentative collisions saved per cell crossed below which the majorant grid is not walked
/// (see [`majorants_of`]). Measured on `benches/reference.rs`'s scenes against the global
/// estimators at equal noise (BENCHMARKS.md): the 64^3-grid sphere 8x thicker (2.1 saved per
/// cell) 1.10x faster through its cells, 1.36x with the global bound; the grid sphere (0.26)
/// slower through its cells, 1.16x with the global bound; the thin VDB cloud (1.0) 0.96x
/// either way; the thick VDB cloud (7.9) 1.3 to 1.4x through its cells.
pub const MIN_SAVED_LOOKUPS_PER_CELL: f32 = 4.0;

/// Delta tracking along `ray` inside medium `m` (fields in `frame`) up to `t_max` for a
/// channel of extinction `sigma_track` (per unit density): the first real collision and its
/// weight `d / (mu P_real)` (times `sigma_s c(x)` it is the collision estimator, in both
/// sets `1 / sigma_track`), or `None` at `t_max`. Against `grid` when given, else the global
/// majorant `sigma_track max d`.
pub(super) fn delta_tracking(
    ctx: &mut Context,
    m: &Medium,
    frame: FieldFrame,
    ray: &Ray,
    t_max: f32,
    sigma_track: f32,
    grid: Option<&MajorantGrid>,
) -> Option<(Vec3, f32)> {
    let (hit, evals) = match grid {
        None => delta_tracking_global(m, frame, ray, t_max, sigma_track, ctx.rng),
        Some(g) => crate::with_density!(m.density(), |d| delta_tracking_grid(
            d,
            frame,
            ray,
            t_max,
            sigma_track,
            g,
            ctx.rng
        )),
    };
    ctx.stats.density_evals += evals;
    hit
}

/// [`delta_tracking`] against the global majorant; also returns the lookups made.
fn delta_tracking_global(
    m: &Medium,
    frame: FieldFrame,
    ray: &Ray,
    t_max: f32,
    sigma_track: f32,
    rng: &mut Pcg32,
) -> (Option<(Vec3, f32)>, u64) {
    let d_max = m.density().max_value();
    let mu = sigma_track * d_max;
    if mu <= 0.0 {
        return (None, 0);
    }
    let mut t = 0.0f32;
    let mut evals = 0;
    loop {
        t -= (1.0 - rng.next_f32()).ln() / mu;
        if t >= t_max {
            return (None, evals);
        }
        let x = ray.at(t);
        let d = m.density().eval(frame.point(x));
        evals += 1;
        let p_real = (d / d_max).clamp(0.0, 1.0);
        if rng.next_f32() < p_real {
            return (Some((x, d / (mu * p_real))), evals);
        }
    }
}

/// [`delta_tracking`] against the pieces of `grid` along the ray, through the concrete
/// density `density`; also returns the lookups made.
fn delta_tracking_grid<D: ScalarField>(
    density: &D,
    frame: FieldFrame,
    ray: &Ray,
    t_max: f32,
    sigma_track: f32,
    grid: &MajorantGrid,
    rng: &mut Pcg32,
) -> (Option<(Vec3, f32)>, u64) {
    if sigma_track <= 0.0 {
        return (None, 0);
    }
    let mut evals = 0;
    // The optical depth (against the majorant) to the next tentative collision, consumed
    // piece by piece: one exponential per collision, not per piece (the same distribution,
    // the exponential being memoryless).
    let mut tau = -(1.0 - rng.next_f32()).ln();
    for seg in grid.walk(frame.point(ray.o), frame.vector(ray.d), t_max) {
        let d_max = seg.bounds.max;
        if d_max <= 0.0 {
            continue;
        }
        let mu = sigma_track * d_max;
        let mut t = seg.t0;
        loop {
            let next = t + tau / mu;
            if next >= seg.t1 {
                tau = (tau - (seg.t1 - t) * mu).max(0.0);
                break;
            }
            t = next;
            let x = ray.at(t);
            let d = density.eval(frame.point(x));
            evals += 1;
            // Rounding in the trilinear weights may pass the cell's bound by an ulp.
            let p_real = (d / d_max).clamp(0.0, 1.0);
            if rng.next_f32() < p_real {
                return (Some((x, d / (mu * p_real))), evals);
            }
            tau = -(1.0 - rng.next_f32()).ln();
        }
    }
    (None, evals)
}

/// Russian roulette of a transmittance estimate `tr` once its largest channel is below 0.1:
/// false when the estimate ends (zero), else `tr` doubled on survival.
#[inline]
fn roulette(tr: &mut Rgb, rng: &mut Pcg32) -> bool {
    let big = tr.max_element();
    if big < 0.1 {
        if big <= 0.0 || rng.next_f32() >= 0.5 {
            return false;
        }
        *tr *= 2.0;
    }
    true
}

/// The seed's inside estimate: ratio tracking (Novak et al. 2014) against the
/// max-channel global majorant: every factor `1 - sigma_t d / mu` lies in [0, 1], so every
/// channel stays unbiased. The path is sampled on the scaled length `scale * length` and
/// looked up at the unscaled position, which scales the optical depth.
pub struct RatioTracking;

impl InsideTransmittance for RatioTracking {
    fn estimate(
        &mut self,
        ctx: &mut Context,
        m: &Medium,
        frame: FieldFrame,
        x: Vec3,
        w: Vec3,
        length: f32,
        scale: f32,
    ) -> Rgb {
        let mu = m.sigma_t().max_element() * m.density().max_value();
        let end = length * scale;
        ctx.stats.shadow_marches += 1;
        if mu <= 0.0 || end <= 0.0 || !end.is_finite() {
            return Rgb::ONE;
        }
        let rng = &mut *ctx.rng;
        let mut tr = Rgb::ONE;
        let mut t = 0.0f32;
        let mut evals = 0;
        loop {
            t -= (1.0 - rng.next_f32()).ln() / mu;
            if t >= end {
                break;
            }
            let d = m.density().eval(frame.point(x + w * (t / scale)));
            evals += 1;
            tr *= (Rgb::ONE - m.sigma_t() * (d / mu)).max(Rgb::ZERO);
            if !roulette(&mut tr, rng) {
                tr = Rgb::ZERO;
                break;
            }
        }
        ctx.stats.density_evals += evals;
        tr
    }
}

/// The default inside estimate: residual ratio tracking over the density's majorant grid,
/// each cell's mean as the control (see the module docs), `scale`
/// multiplying the optical depth as for [`RatioTracking`].
pub struct ResidualRatioTracking;

impl InsideTransmittance for ResidualRatioTracking {
    fn estimate(
        &mut self,
        ctx: &mut Context,
        m: &Medium,
        frame: FieldFrame,
        x: Vec3,
        w: Vec3,
        length: f32,
        scale: f32,
    ) -> Rgb {
        ctx.stats.shadow_marches += 1;
        let sigma = m.sigma_t() * scale;
        let sigma_max = sigma.max_element();
        if sigma_max <= 0.0 || length <= 0.0 || !length.is_finite() || !scale.is_finite() {
            return Rgb::ONE;
        }
        let grid = majorants_of(m, Tracking::MajorantGrid, sigma_max).expect("the grid's tracking");
        residual_ratio_over(ctx, m, frame, x, w, length, sigma, &grid)
    }
}

/// [`ResidualRatioTracking`] over the majorants `grid`, dispatched to the concrete density.
#[allow(clippy::too_many_arguments)]
fn residual_ratio_over(
    ctx: &mut Context,
    m: &Medium,
    frame: FieldFrame,
    x: Vec3,
    w: Vec3,
    length: f32,
    sigma: Rgb,
    grid: &MajorantGrid,
) -> Rgb {
    let (tr, evals) = crate::with_density!(m.density(), |d| residual_ratio(
        d, frame, x, w, length, sigma, grid, ctx.rng
    ));
    ctx.stats.density_evals += evals;
    tr
}

/// [`ResidualRatioTracking`] through the concrete density `density`, extinction `sigma` per
/// unit density and length; also returns the lookups made.
#[allow(clippy::too_many_arguments)]
fn residual_ratio<D: ScalarField>(
    density: &D,
    frame: FieldFrame,
    x: Vec3,
    w: Vec3,
    length: f32,
    sigma: Rgb,
    grid: &MajorantGrid,
    rng: &mut Pcg32,
) -> (Rgb, u64) {
    let (sigma_max, sigma_min) = (sigma.max_element(), sigma.min_element());
    // The control's optical depth so far per unit sigma: the integral of d_c.
    let mut control = 0.0f32;
    // `exp(-sigma_min control)` and the `control` it was taken at.
    let (mut bound, mut bound_at) = (1.0f32, 0.0f32);
    let mut tr = Rgb::ONE;
    let mut evals = 0;
    let (o, v) = (frame.point(x), frame.vector(w));
    // The residual's optical depth (against its majorant) to the next tentative collision,
    // consumed piece by piece, as in delta tracking.
    let mut tau = -(1.0 - rng.next_f32()).ln();
    for seg in grid.walk(o, v, length) {
        let (min, max, c) = (seg.bounds.min, seg.bounds.max, seg.bounds.control);
        control += c * (seg.t1 - seg.t0);
        // The whole range, not the tightest `max(max - c, c - min)`: see the module docs.
        let mu = sigma_max * (max - min);
        if mu <= 0.0 {
            continue;
        }
        let mut t = seg.t0;
        loop {
            let next = t + tau / mu;
            if next >= seg.t1 {
                tau = (tau - (seg.t1 - t) * mu).max(0.0);
                break;
            }
            t = next;
            let d = density.eval(o + v * t);
            evals += 1;
            tr *= (Rgb::ONE - sigma * ((d - c) / mu)).max(Rgb::ZERO);
            // Roulette on the whole estimate (the control's factor included) where the
            // residual's product changes: the lookups it bounds happen only here. It is tried
            // only where `max tr * exp(-sigma_min control)`, which bounds every channel's
            // estimate from above, is below the threshold (exact for grey media; in chromatic
            // ones a little later than the per-channel test: roulette is optional, either is
            // unbiased), so the three exponentials are rarely taken.
            if control != bound_at {
                (bound, bound_at) = ((-sigma_min * control).exp(), control);
            }
            if tr.max_element() * bound < 0.1 {
                let big = (tr * exp_rgb(-sigma * control)).max_element();
                if big < 0.1 {
                    if big <= 0.0 || rng.next_f32() >= 0.5 {
                        return (Rgb::ZERO, evals);
                    }
                    tr *= 2.0;
                }
            }
            tau = -(1.0 - rng.next_f32()).ln();
        }
    }
    (tr * exp_rgb(-sigma * control), evals)
}

/// `exp` per channel; one exponential for a grey argument.
#[inline]
fn exp_rgb(v: Rgb) -> Rgb {
    if v.x == v.y && v.y == v.z {
        Rgb::splat(v.x.exp())
    } else {
        v.exp()
    }
}

#[cfg(test)]
#[path = "tracking_tests.rs"]
mod tests;
