//! Sampling the distance from the point of exit by the tabulated profile's CDF (issue 29),
//! per RGB channel, as pbrt-v4's `TabulatedBSSRDF::Sample_Sr` / `Pdf_Sr` do (Pharr, Jakob and
//! Humphreys, *Physically Based Rendering*, 4th ed., section 11.4.3), for the probe-ray
//! estimator of [`crate::integrator::probe_sampling`].
//!
//! The planar density sampled for channel `c` is `p_c(r) = R~_c(r) / Z_c` per unit area (scene
//! units^-2, uniform azimuth), where `R~_c` is the profile [`TabulatedProfile::rd`] made
//! piecewise linear in `u = ln r` as a mass density: with `dA = 2 pi r^2 du`, the mass per unit
//! `u` is `m(u) = 2 pi r^2 R(r)`, taken at [`SUBSTEPS`] points per interval of the table's
//! radial nodes (`r_1` to `r_63`) and joined linearly; inside `r_1` the profile is constant
//! (the lookup's own rule), so that disc's mass is `pi r_1^2 R(r_1)`, sampled uniformly over the
//! disc; beyond `r_63` the profile is zero. `Z_c` is the total mass, within the linear
//! interpolation's error of the profile's integral (`multiple / c`). pbrt-v4 inverts the
//! Catmull-Rom spline's integral itself (`SampleCatmullRom2D`); the piecewise-linear pieces here
//! are sampled and evaluated exactly, so the estimator's `f / pdf` is unbiased whatever the
//! interpolation's error (it only adds variance: `R / p` is then not exactly `Z`).

use super::tabulated_profile::{TabulatedProfile, RADII};

/// Pieces per interval of the table's radial grid.
pub const SUBSTEPS: usize = 4;

/// Pieces of the piecewise-linear mass in `u = ln r`.
const PIECES: usize = (RADII - 2) * SUBSTEPS;

/// One channel's sampling table.
#[derive(Clone, Debug)]
struct Channel {
    /// `ln r` of the piece boundaries (`PIECES + 1`), scene units.
    u: Vec<f32>,
    /// The mass density `m(u) = 2 pi r^2 R(r)` at the boundaries.
    m: Vec<f32>,
    /// The mass below each boundary, the inner disc's first (`PIECES + 1`, increasing).
    cdf: Vec<f64>,
    /// `R(r_1)`: the profile inside the first radius.
    inner: f32,
    /// The total mass `Z`.
    total: f64,
}

/// Per channel, the CDF of the distance from the exit point under the tabulated profile.
#[derive(Clone, Debug)]
pub struct RadiusSampler {
    channels: [Option<Channel>; 3],
}

impl RadiusSampler {
    /// The sampler of `profile`'s three channels (an empty channel, `sigma_t' = 0` or a zero
    /// profile, has none).
    pub fn new(profile: &TabulatedProfile) -> RadiusSampler {
        RadiusSampler {
            channels: [0, 1, 2].map(|c| Channel::new(profile, c)),
        }
    }

    /// True when channel `c` has a profile to sample.
    pub fn has(&self, c: usize) -> bool {
        self.channels[c].is_some()
    }

    /// The total mass `Z_c` of channel `c`'s sampled density (0 for an empty channel): the
    /// piecewise-linear profile's integral over the plane.
    pub fn total(&self, c: usize) -> f32 {
        self.channels[c].as_ref().map_or(0.0, |ch| ch.total as f32)
    }

    /// A distance from the exit point (scene units) for channel `c` from a uniform `u` in
    /// `[0, 1)`; the azimuth is the caller's, uniform. `None` for an empty channel.
    pub fn sample(&self, c: usize, u: f32) -> Option<f32> {
        self.channels[c].as_ref().map(|ch| ch.sample(u))
    }

    /// The planar density (per scene unit squared, azimuth uniform) of a point at distance `r`
    /// from the exit point under channel `c`'s sampling; 0 for an empty channel.
    pub fn pdf_area(&self, c: usize, r: f32) -> f32 {
        self.channels[c].as_ref().map_or(0.0, |ch| ch.pdf_area(r))
    }
}

impl Channel {
    fn new(p: &TabulatedProfile, c: usize) -> Option<Channel> {
        if p.sigma_t_prime[c] <= 0.0 || p.sigma_t_prime[c].is_nan() {
            return None;
        }
        let (u0, u1) = (p.node_radius(c, 1).ln(), p.node_radius(c, RADII - 1).ln());
        let h = (u1 - u0) / PIECES as f32;
        let u: Vec<f32> = (0..=PIECES).map(|k| u0 + k as f32 * h).collect();
        let m: Vec<f32> = u
            .iter()
            .map(|&x| {
                let r2 = (2.0 * x).exp();
                2.0 * std::f32::consts::PI * r2 * p.rd_squared(r2)[c]
            })
            .collect();
        let inner = p.rd_squared((2.0 * u0).exp())[c];
        let mut cdf = Vec::with_capacity(PIECES + 1);
        let mut acc = 0.5 * inner as f64 * (2.0 * std::f32::consts::PI * (2.0 * u0).exp()) as f64;
        cdf.push(acc);
        for k in 0..PIECES {
            acc += 0.5 * (m[k] + m[k + 1]) as f64 * h as f64;
            cdf.push(acc);
        }
        (acc > 0.0).then_some(Channel {
            u,
            m,
            cdf,
            inner,
            total: acc,
        })
    }

    fn sample(&self, xi: f32) -> f32 {
        let target = xi.clamp(0.0, 1.0) as f64 * self.total;
        let r1 = self.u[0].exp();
        if target < self.cdf[0] {
            // Uniform over the inner disc.
            return r1 * (target / self.cdf[0]).sqrt() as f32;
        }
        // The piece whose mass holds the target (cdf[k] <= target < cdf[k + 1]).
        let k = (self.cdf.partition_point(|&c| c <= target).max(1) - 1).min(PIECES - 1);
        let (m0, m1) = (self.m[k] as f64, self.m[k + 1] as f64);
        let h = (self.u[k + 1] - self.u[k]) as f64;
        let want = (target - self.cdf[k]).max(0.0);
        // Mass from the piece's start to t h: m0 t h + (m1 - m0) t^2 h / 2 = want.
        let (a, b) = (0.5 * (m1 - m0) * h, m0 * h);
        let t = if a.abs() < 1e-9 * b.max(1e-300) {
            want / b.max(1e-300)
        } else {
            // The root in [0, 1] of a t^2 + b t - want, in the form that does not cancel.
            2.0 * want / (b + (b * b + 4.0 * a * want).max(0.0).sqrt())
        };
        (self.u[k] as f64 + t.clamp(0.0, 1.0) * h).exp() as f32
    }

    fn pdf_area(&self, r: f32) -> f32 {
        let r1 = self.u[0].exp();
        if r < r1 {
            return (self.inner as f64 / self.total) as f32;
        }
        let x = r.ln();
        let h = self.u[1] - self.u[0];
        let s = (x - self.u[0]) / h;
        if s >= PIECES as f32 || s.is_nan() {
            return 0.0;
        }
        let k = (s as usize).min(PIECES - 1);
        let t = s - k as f32;
        let m = self.m[k] * (1.0 - t) + self.m[k + 1] * t;
        (m as f64 / (self.total * 2.0 * std::f64::consts::PI * (r as f64) * (r as f64))) as f32
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::Pcg32;
    use crate::spectrum::Rgb;

    fn profile() -> TabulatedProfile {
        // Skin-like reduced albedos (about 0.99, 0.9, 0.3) at eta 1.3.
        TabulatedProfile::new(Rgb::new(0.05, 0.5, 7.0), Rgb::new(5.0, 4.5, 3.0), 0.0, 1.3).unwrap()
    }

    /// The sampled density integrates to 1 over the plane and, up to the piecewise-linear
    /// interpolation, is the profile over its integral: `Z_c` within 1 % of `multiple / c`, and
    /// `Z p(r)` within 1 % of `R(r)` where the profile holds 99 % of its mass.
    #[test]
    fn the_sampled_density_is_the_normalised_profile() {
        let p = profile();
        let s = RadiusSampler::new(&p);
        for c in 0..3 {
            let z = s.total(c) as f64;
            let want = p.multiple[c] as f64 / p.c as f64;
            assert!((z - want).abs() < 0.01 * want, "channel {c}: {z} vs {want}");
            // The integral of the pdf over the plane, midpoint rule in ln r.
            let (lo, hi, n) = (1e-7f64, 1e3f64, 40_000);
            let h = (hi / lo).ln() / n as f64;
            let integral: f64 = (0..n)
                .map(|k| {
                    let r = lo * ((k as f64 + 0.5) * h).exp();
                    2.0 * std::f64::consts::PI * r * r * h * s.pdf_area(c, r as f32) as f64
                })
                .sum();
            assert!((integral - 1.0).abs() < 2e-3, "channel {c}: {integral}");
            for j in [4usize, 10, 20, 30, 40] {
                let r = p.node_radius(c, j) * 1.1;
                let (rd, zp) = (p.rd(r)[c] as f64, z * s.pdf_area(c, r) as f64);
                assert!((zp - rd).abs() < 0.01 * rd, "channel {c} r {r}: {zp} vs {rd}");
            }
        }
    }

    /// The radii drawn follow the pdf: per bin of `ln r` (24 bins over the support, the inner
    /// disc one more) the count is within 4 standard deviations of `N` times the pdf's mass in
    /// the bin (by fine quadrature of [`RadiusSampler::pdf_area`]), and a chi-square over the
    /// bins stays below its 1e-4 quantile.
    #[test]
    fn sampled_radii_match_the_pdf_histogram() {
        let p = profile();
        let s = RadiusSampler::new(&p);
        let n = 400_000usize;
        for c in 0..3 {
            let (r1, r63) = (p.node_radius(c, 1), p.node_radius(c, RADII - 1));
            let bins = 24usize;
            let edge = |k: usize| (r1.ln() + (r63 / r1).ln() * k as f32 / bins as f32).exp();
            let mut counts = vec![0usize; bins + 1];
            let mut rng = Pcg32::new(29, c as u64);
            for _ in 0..n {
                let r = s.sample(c, rng.next_f32()).unwrap();
                assert!(r.is_finite() && r >= 0.0 && r <= r63 * 1.0001, "{r}");
                let k = if r < r1 {
                    0
                } else {
                    1 + (((r / r1).ln() / (r63 / r1).ln() * bins as f32) as usize).min(bins - 1)
                };
                counts[k] += 1;
            }
            let mass = |a: f32, b: f32| -> f64 {
                let m = 200;
                let h = (b / a).ln() as f64 / m as f64;
                (0..m)
                    .map(|k| {
                        let r = a as f64 * ((k as f64 + 0.5) * h).exp();
                        2.0 * std::f64::consts::PI * r * r * h * s.pdf_area(c, r as f32) as f64
                    })
                    .sum()
            };
            let mut chi2 = 0.0;
            let mut dof = 0;
            for (k, &count) in counts.iter().enumerate() {
                let q = if k == 0 {
                    std::f64::consts::PI * (r1 as f64).powi(2) * s.pdf_area(c, 0.5 * r1) as f64
                } else {
                    mass(edge(k - 1), edge(k))
                };
                let expect = q * n as f64;
                let sd = (expect * (1.0 - q)).sqrt().max(1.0);
                assert!(
                    (count as f64 - expect).abs() < 4.0 * sd + 1.0,
                    "channel {c} bin {k}: {count} drawn, {expect:.1} expected"
                );
                if expect > 5.0 {
                    chi2 += (count as f64 - expect).powi(2) / expect;
                    dof += 1;
                }
            }
            // Wilson-Hilferty: the chi-square quantile for p = 1e-4 (z = 3.719).
            let k = (dof - 1) as f64;
            let critical = k * (1.0 - 2.0 / (9.0 * k) + 3.719 * (2.0 / (9.0 * k)).sqrt()).powi(3);
            assert!(
                chi2 < critical,
                "channel {c}: chi-square {chi2} over {dof} bins, critical {critical}"
            );
        }
    }

    #[test]
    fn an_empty_channel_has_no_sampler() {
        let p = TabulatedProfile::new(Rgb::new(0.0, 1.0, 1.0), Rgb::new(0.0, 1.0, 1.0), 0.0, 1.0).unwrap();
        let s = RadiusSampler::new(&p);
        assert!(!s.has(0) && s.has(1));
        assert_eq!(s.sample(0, 0.5), None);
        assert_eq!(s.pdf_area(0, 0.1), 0.0);
    }
}
