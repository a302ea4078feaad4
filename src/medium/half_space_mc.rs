//! The project's own Monte Carlo of the searchlight problem: a pencil beam entering a
//! semi-infinite homogeneous medium along its normal, traced through Henyey-Greenstein
//! scattering and a smooth Fresnel boundary, with the exit radii of the light that leaves
//! binned into a radial profile. The tabulated diffusion profile ([`super::profile_table`],
//! `examples/profile_table.rs`) is computed with it.
//!
//! Why a simulator of its own rather than the reference renderer
//! ([`crate::integrator::reference`]): the renderer's scenes are finite objects seen by a camera,
//! while the profile is a property of the half-space (no curvature, no far side) and is needed as
//! exit flux per radius, which a camera does not measure; a dedicated loop over one geometry is
//! also a hundred times faster, which the table (a hundred albedos per boundary) needs. The
//! physics is the reference's: exponential free paths, HG sampling (pbrt's sign convention,
//! `g > 0` forward), Fresnel reflection and transmission of unpolarised light.
//!
//! Units are optical: lengths in mean free paths (`sigma_t = 1`), depth `z >= 0` into the
//! medium. The beam is the *transmitted* one: every path starts at the origin heading straight
//! down (`+z`) with weight 1, so the results are per unit flux that entered the medium (at normal
//! incidence the entry does not bend the beam; the entry transmission `1 - F_r(1)` is the
//! renderer's, see `integrator::dipole_points`).
//!
//! Estimator (unbiased, not analog, for less noise at low albedo): at each scattering the weight
//! is multiplied by the albedo instead of ending the path with probability `1 - albedo`
//! ("implicit capture"); at the boundary the weight splits into the transmitted part `w (1 - F)`,
//! which is tallied, and the reflected part `w F`, which goes on (total internal reflection past
//! the critical angle); a path whose weight falls below 0.01 survives Russian roulette with
//! probability 0.1. A path that is still inside after [`MAX_EVENTS`] events is counted as lost
//! (its weight is reported; it matters only for albedo 1).
//!
//! The radial grid is pbrt-v4's (`BSSRDFTable`): `r_0 = 0`, `r_j = r_1 m^(j - 1)`. Exits are
//! binned in `ln r` around the nodes `j >= 1` (edges `r_j m^(+-1/2)`), so a bin's weight over
//! `ln m` estimates `dF/d ln r = 2 pi r^2 R(r)` at its node up to second order in `ln m`, and
//! `R(r_j)` (exit flux per unit area per unit entered flux, per mean free path squared) follows.
//!
//! The angular tally (the radiance the multiply scattered light leaves with, per bin of the exit
//! cosine outside) is kept per group of the exit radius ([`EXIT_GROUP_EDGES`]: under 0.5 mean
//! free paths, 0.5 to 1, doubling to 16, beyond), because the shape depends on how far the light
//! went: light leaving near its entry is of low order and leaves closer to the normal. Each bin
//! and group has its standard error from the spread of the batches.

use rayon::prelude::*;

use crate::sampling::{mix64, Pcg32};

/// Bins of the exit cosine (outside, uniform in `mu_o` over `[0, 1]`) of the angular tally.
pub const EXIT_BINS: usize = 16;

/// The edges (mean free paths) between the groups of the exit radius over which the angular
/// tally is kept apart (table format 3): the light leaving within half a mean free path of its
/// entry is lower-order and leaves closer to the normal than the light from farther out
/// (docs/dipole.md, "The radial profile"). Doubling widths, so each group holds a comparable
/// share of the flux at high albedo.
pub const EXIT_GROUP_EDGES: [f64; 6] = [0.5, 1.0, 2.0, 4.0, 8.0, 16.0];

/// The number of exit-radius groups (`r < 0.5`, `0.5..1`, ..., `8..16`, `r >= 16`).
pub const EXIT_GROUPS: usize = EXIT_GROUP_EDGES.len() + 1;

/// The exit-radius group of a distance `r` (mean free paths) from the entry.
pub fn exit_group(r: f64) -> usize {
    EXIT_GROUP_EDGES.partition_point(|&e| e <= r)
}

/// The cosine-weighted solid angle `pi (b^2 - a^2)` of exit bin `k` (its radiance times this is
/// its flux).
pub fn exit_bin_weight(k: usize) -> f64 {
    let (a, b) = (k as f64 / EXIT_BINS as f64, (k + 1) as f64 / EXIT_BINS as f64);
    std::f64::consts::PI * (b * b - a * a)
}

/// Events after which a path still inside is given up (and its weight reported as lost).
pub const MAX_EVENTS: u32 = 1 << 24;

/// A homogeneous half-space in optical units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HalfSpace {
    /// Single-scattering albedo `sigma_s / sigma_t`, in `[0, 1]`.
    pub albedo: f64,
    /// Henyey-Greenstein asymmetry, `|g| < 1`.
    pub g: f64,
    /// Relative index of the boundary, inside over outside, `>= 1`.
    pub eta: f64,
}

/// The geometric radius grid: `r_0 = 0`, `r_j = r1 ratio^(j - 1)` for `j` in `1..n`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RadialGrid {
    /// The first non-zero radius, mean free paths.
    pub r1: f64,
    /// The ratio of neighbouring radii, `> 1`.
    pub ratio: f64,
    /// The number of nodes, `r_0 = 0` included.
    pub n: usize,
}

impl RadialGrid {
    /// pbrt-v4's grid: 64 radii from 0 and 2.5e-3 up by factors of 1.2 (to about 203).
    pub const PBRT: RadialGrid = RadialGrid {
        r1: 2.5e-3,
        ratio: 1.2,
        n: 64,
    };

    /// Radius of node `j`.
    pub fn radius(&self, j: usize) -> f64 {
        if j == 0 {
            0.0
        } else {
            self.r1 * self.ratio.powi(j as i32 - 1)
        }
    }

    /// The bin (node index `>= 1`) whose `ln r` interval holds `r`, if any.
    fn bin(&self, r: f64) -> Option<usize> {
        if r <= 0.0 {
            return None;
        }
        let k = ((r / self.r1).ln() / self.ratio.ln()).round();
        (k >= 0.0 && k < (self.n - 1) as f64).then(|| k as usize + 1)
    }
}

/// The sums of a set of paths.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Tally {
    /// Paths traced.
    pub paths: u64,
    /// Per path, exited weight of all orders: sum and sum of squares.
    pub total: (f64, f64),
    /// The same for light scattered exactly once.
    pub single: (f64, f64),
    /// The same for light scattered twice or more.
    pub multiple: (f64, f64),
    /// Weight of paths given up after [`MAX_EVENTS`].
    pub lost: f64,
    /// Exited weight scattered twice or more, per radial bin (index = node, 0 unused).
    pub bins: Vec<f64>,
    /// Exited weight scattered twice or more, per exit-radius group and bin of the exit cosine
    /// outside.
    pub exit: [[f64; EXIT_BINS]; EXIT_GROUPS],
    /// Scattering events, all paths.
    pub events: u64,
}

/// Uniform in the open interval (0, 1).
#[inline]
fn uniform(rng: &mut Pcg32) -> f64 {
    (rng.next_u32() as f64 + 0.5) * (1.0 / 4_294_967_296.0)
}

/// Fresnel reflectance of unpolarised light meeting the boundary from inside at cosine `cos_i`,
/// for relative index `eta` (inside over outside): 1 past the critical angle.
fn fresnel_inside(cos_i: f64, eta: f64) -> f64 {
    if eta == 1.0 {
        return 0.0;
    }
    let sin2_t = (1.0 - cos_i * cos_i).max(0.0) * eta * eta;
    if sin2_t >= 1.0 {
        return 1.0;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    // Outside over inside is 1 / eta.
    let e = 1.0 / eta;
    let r_parl = (e * cos_i - cos_t) / (e * cos_i + cos_t);
    let r_perp = (cos_i - e * cos_t) / (cos_i + e * cos_t);
    0.5 * (r_parl * r_parl + r_perp * r_perp)
}

/// A direction at cosine `cos_t` and azimuth `phi` from unit `d`.
fn deflect(d: [f64; 3], cos_t: f64, phi: f64) -> [f64; 3] {
    let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
    // Frisvad-style basis (Duff et al. 2017's branchless form).
    let s = 1f64.copysign(d[2]);
    let a = -1.0 / (s + d[2]);
    let b = d[0] * d[1] * a;
    let t1 = [1.0 + s * d[0] * d[0] * a, s * b, -s * d[0]];
    let t2 = [b, s + d[1] * d[1] * a, -d[1]];
    let (sp, cp) = phi.sin_cos();
    let (x, y) = (sin_t * cp, sin_t * sp);
    [
        x * t1[0] + y * t2[0] + cos_t * d[0],
        x * t1[1] + y * t2[1] + cos_t * d[1],
        x * t1[2] + y * t2[2] + cos_t * d[2],
    ]
}

/// HG cosine between the old and new directions for sample `u` (pbrt's convention).
fn hg_cos(g: f64, u: f64) -> f64 {
    if g.abs() < 1e-3 {
        return 1.0 - 2.0 * u;
    }
    let s = (1.0 - g * g) / (1.0 - g + 2.0 * g * u);
    ((1.0 + g * g - s * s) / (2.0 * g)).clamp(-1.0, 1.0)
}

/// Traces `paths` paths with the generator `(seed, stream)`.
pub fn trace(medium: HalfSpace, grid: RadialGrid, paths: u64, seed: u64, stream: u64) -> Tally {
    let mut rng = Pcg32::new(seed, stream);
    let mut t = Tally {
        bins: vec![0.0; grid.n],
        ..Tally::default()
    };
    for _ in 0..paths {
        let (mut p, mut d) = ([0.0f64; 3], [0.0, 0.0, 1.0f64]);
        let (mut w, mut order) = (1.0f64, 0u32);
        let (mut single, mut multiple) = (0.0f64, 0.0f64);
        let mut events = 0u32;
        loop {
            let s = -uniform(&mut rng).ln();
            let z = p[2] + s * d[2];
            if z < 0.0 {
                // Reaches the boundary: transmit w (1 - F), reflect w F.
                let t_hit = p[2] / -d[2];
                p = [p[0] + t_hit * d[0], p[1] + t_hit * d[1], 0.0];
                let f = fresnel_inside(-d[2], medium.eta);
                let out = w * (1.0 - f);
                if out > 0.0 {
                    if order == 1 {
                        single += out;
                    } else if order >= 2 {
                        multiple += out;
                        let r = p[0].hypot(p[1]);
                        if let Some(k) = grid.bin(r) {
                            t.bins[k] += out;
                        }
                        // Snell: the cosine outside of the direction leaving.
                        let sin2_o = (1.0 - d[2] * d[2]).max(0.0) * medium.eta * medium.eta;
                        let mu_o = (1.0 - sin2_o).max(0.0).sqrt();
                        t.exit[exit_group(r)][((mu_o * EXIT_BINS as f64) as usize).min(EXIT_BINS - 1)] += out;
                    }
                }
                w *= f;
                d[2] = -d[2];
                if w <= 0.0 {
                    break;
                }
            } else {
                p = [p[0] + s * d[0], p[1] + s * d[1], z];
                w *= medium.albedo;
                order += 1;
                let cos_t = hg_cos(medium.g, uniform(&mut rng));
                d = deflect(d, cos_t, 2.0 * std::f64::consts::PI * uniform(&mut rng));
            }
            events += 1;
            if w < 0.01 {
                if uniform(&mut rng) < 0.1 {
                    w *= 10.0;
                } else {
                    break;
                }
            }
            if events >= MAX_EVENTS {
                t.lost += w;
                break;
            }
        }
        let total = single + multiple;
        t.paths += 1;
        t.events += events as u64;
        t.total.0 += total;
        t.total.1 += total * total;
        t.single.0 += single;
        t.single.1 += single * single;
        t.multiple.0 += multiple;
        t.multiple.1 += multiple * multiple;
    }
    t
}

/// A mean and its standard error from a per-path sum and sum of squares over `n` paths.
pub fn mean_se(sums: (f64, f64), n: u64) -> (f64, f64) {
    let n = n as f64;
    let mean = sums.0 / n;
    let var = (sums.1 / n - mean * mean).max(0.0);
    (mean, (var / (n - 1.0).max(1.0)).sqrt())
}

/// A profile estimated from batches of paths.
#[derive(Clone, Debug, PartialEq)]
pub struct Estimate {
    /// Paths traced.
    pub paths: u64,
    /// Scattering events traced.
    pub events: u64,
    /// Total reflectance (all orders) per unit entered flux, and its standard error.
    pub total: (f64, f64),
    /// Once-scattered reflectance and its standard error.
    pub single: (f64, f64),
    /// Reflectance of light scattered twice or more and its standard error.
    pub multiple: (f64, f64),
    /// Fraction of the entered flux given up after [`MAX_EVENTS`] events.
    pub lost: f64,
    /// `R(r_j)` of light scattered twice or more, per unit area (mean free paths^-2) per unit
    /// entered flux, node `j = 0` copied from `j = 1`.
    pub profile: Vec<f64>,
    /// The standard error of each `profile` entry, from the spread of the batches.
    pub profile_se: Vec<f64>,
    /// The radiance leaving a uniformly lit plane per unit entered irradiance, orders `>= 2`,
    /// averaged (cosine-weighted) over each bin of the exit cosine `mu_o`, of the light that
    /// left at a distance from its entry in each exit-radius group ([`EXIT_GROUP_EDGES`]): bin
    /// weight over `2 pi integral mu dmu = pi (mu_(k+1)^2 - mu_k^2)`, per path. Summed over the
    /// groups it is the plane's whole multiply scattered radiance.
    pub exit: [[f64; EXIT_BINS]; EXIT_GROUPS],
    /// The standard error of each `exit` entry, from the spread of the batches.
    pub exit_se: [[f64; EXIT_BINS]; EXIT_GROUPS],
}

impl Estimate {
    /// The whole multiply scattered radiance in exit bin `k` (all groups).
    pub fn exit_all(&self, k: usize) -> f64 {
        self.exit.iter().map(|g| g[k]).sum()
    }

    /// The flux of exit-radius group `g` per path (its radiance integrated over the bins).
    pub fn group_flux(&self, g: usize) -> f64 {
        (0..EXIT_BINS).map(|k| self.exit[g][k] * exit_bin_weight(k)).sum()
    }
}

/// `batches` batches of `per_batch` paths, in parallel, each with its own stream of `seed`:
/// the result does not depend on the thread count.
pub fn estimate(medium: HalfSpace, grid: RadialGrid, batches: u64, per_batch: u64, seed: u64) -> Estimate {
    let tallies: Vec<Tally> = (0..batches)
        .into_par_iter()
        .map(|b| trace(medium, grid, per_batch, mix64(seed), b))
        .collect();
    let mut sum = Tally {
        bins: vec![0.0; grid.n],
        ..Tally::default()
    };
    for t in &tallies {
        sum.paths += t.paths;
        sum.events += t.events;
        sum.lost += t.lost;
        for (a, b) in [
            (&mut sum.total, t.total),
            (&mut sum.single, t.single),
            (&mut sum.multiple, t.multiple),
        ] {
            a.0 += b.0;
            a.1 += b.1;
        }
        for (a, b) in sum.bins.iter_mut().zip(&t.bins) {
            *a += b;
        }
        for (a, b) in sum.exit.iter_mut().flatten().zip(t.exit.iter().flatten()) {
            *a += b;
        }
    }
    // Bin weight per path per ln r, then per unit area: dF/dln r = 2 pi r^2 R.
    let to_profile = |j: usize, w: f64, n: f64| {
        let r = grid.radius(j);
        w / (n * grid.ratio.ln() * 2.0 * std::f64::consts::PI * r * r)
    };
    let mut profile = vec![0.0; grid.n];
    let mut profile_se = vec![0.0; grid.n];
    let n = sum.paths as f64;
    for j in 1..grid.n {
        profile[j] = to_profile(j, sum.bins[j], n);
        if batches > 1 {
            let per: Vec<f64> = tallies
                .iter()
                .map(|t| to_profile(j, t.bins[j], t.paths as f64))
                .collect();
            let var = per.iter().map(|v| (v - profile[j]).powi(2)).sum::<f64>() / (batches - 1) as f64;
            profile_se[j] = (var / batches as f64).sqrt();
        }
    }
    profile[0] = profile[1];
    profile_se[0] = profile_se[1];
    let mut exit = [[0.0; EXIT_BINS]; EXIT_GROUPS];
    let mut exit_se = [[0.0; EXIT_BINS]; EXIT_GROUPS];
    for g in 0..EXIT_GROUPS {
        for k in 0..EXIT_BINS {
            let to_radiance = |w: f64, n: f64| w / (n * exit_bin_weight(k));
            exit[g][k] = to_radiance(sum.exit[g][k], n);
            if batches > 1 {
                let var = tallies
                    .iter()
                    .map(|t| (to_radiance(t.exit[g][k], t.paths as f64) - exit[g][k]).powi(2))
                    .sum::<f64>()
                    / (batches - 1) as f64;
                exit_se[g][k] = (var / batches as f64).sqrt();
            }
        }
    }
    Estimate {
        paths: sum.paths,
        events: sum.events,
        total: mean_se(sum.total, sum.paths),
        single: mean_se(sum.single, sum.paths),
        multiple: mean_se(sum.multiple, sum.paths),
        lost: sum.lost / n,
        profile,
        profile_se,
        exit,
        exit_se,
    }
}

#[cfg(test)]
#[path = "half_space_mc_tests.rs"]
mod tests;
