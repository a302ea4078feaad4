//! A reference-style estimator of the tabulated profile's sum (issue 29): probe points on the
//! surface drawn by the profile's CDF, per channel and along three projection axes, as pbrt-v4's
//! `TabulatedBSSRDF::SampleSp` / `PdfSp` do (Pharr, Jakob and Humphreys, *Physically Based
//! Rendering*, 4th ed., section 11.4.3), beside the hierarchical sum over irradiance points of
//! Jensen and Buhler 2002 ([`super::dipole_points`], [`super::octree`]), which it checks.
//!
//! Both estimate, at a surface point `x_o` (world space), `M(x_o) = integral_A R(|x - x_o|)
//! E(x) dA(x)` with `E` the transmitted irradiance ([`transmitted_irradiance_shaded`], the
//! cloud's own), `R` the profile in inverse scene units squared. One probe: a channel `c`
//! uniformly among those with a profile, an axis of the frame `(n_o, t, b)` with probability
//! 1/2, 1/4, 1/4, a distance `r` from [`RadiusSampler`] and a uniform azimuth in the plane
//! through `x_o` perpendicular to the axis; the line through that point along the axis meets
//! the shape at hits `x_k`, each of which adds `R(|x_k - x_o|) E(x_k) / p(x_k)`, with the
//! one-sample balance-heuristic density over every (channel, axis) that could have made it,
//! `p(x) = sum_{c,a} P_c P_a p_c(r_a(x)) |n(x) . a|` (`r_a` the distance from `x_o` in the
//! plane perpendicular to `a`, `p_c` per unit area). Summing every hit of the line (pbrt-v4
//! keeps one, chosen uniformly, and divides by their count) is unbiased too: the expected
//! number of hits in `dA` at `x` is `p(x) dA`. Hits where `R` is zero (beyond the table's last
//! radius in every channel) cost no shadow ray.
//!
//! Not a render mode: it is the oracle of the hierarchical sum (tests; one probe costs a line
//! through the shape and a shadow ray per light per hit).

use glam::Vec3;

use super::context::Context;
use super::dipole_points::transmitted_irradiance_shaded;
use crate::geometry::{Ray, Shape};
use crate::medium::profile_sampling::RadiusSampler;
use crate::medium::tabulated_profile::TabulatedProfile;
use crate::spectrum::Rgb;

/// The probability of each projection axis: the normal, then the two tangents (pbrt-v4's).
pub const AXIS_PROBABILITY: [f32; 3] = [0.5, 0.25, 0.25];

/// The most hits one probe line collects (a closed mesh folded many times along the line).
const MAX_HITS: usize = 64;

/// A Monte Carlo estimate of `M(x_o)` with its standard error, per channel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProbeEstimate {
    /// The mean over the probes.
    pub mean: Rgb,
    /// The standard error of the mean.
    pub standard_error: Rgb,
    /// Surface hits the probe lines found.
    pub hits: u64,
}

/// What the probes of one object need: its shape, boundary index, profile and that profile's
/// [`RadiusSampler`].
#[derive(Clone, Copy, Debug)]
pub struct ProbeEstimator<'a> {
    /// The object's surface.
    pub shape: &'a Shape,
    /// The boundary's index (inside over outside), for the entry Fresnel of `E`.
    pub eta: f32,
    /// The profile summed.
    pub profile: &'a TabulatedProfile,
    /// `profile`'s sampler.
    pub sampler: &'a RadiusSampler,
}

impl ProbeEstimator<'_> {
    /// `M(x)` at surface point `x` (outward normal `n`) by `probes` probes, with the random
    /// numbers of `ctx`.
    pub fn exitance(&self, ctx: &mut Context, x: Vec3, n: Vec3, probes: u32) -> ProbeEstimate {
        sampled_exitance(ctx, self, x, n, probes)
    }
}

fn sampled_exitance(ctx: &mut Context, est: &ProbeEstimator, x: Vec3, n: Vec3, probes: u32) -> ProbeEstimate {
    let ProbeEstimator {
        shape,
        eta,
        profile,
        sampler,
    } = *est;
    let channels: Vec<usize> = (0..3).filter(|&c| sampler.has(c)).collect();
    let (mut sum, mut sum2, mut hits) = (Rgb::ZERO, Rgb::ZERO, 0u64);
    let Some(bounds) = shape.bounds() else {
        return ProbeEstimate {
            mean: Rgb::ZERO,
            standard_error: Rgb::ZERO,
            hits: 0,
        };
    };
    if channels.is_empty() || probes == 0 {
        return ProbeEstimate {
            mean: Rgb::ZERO,
            standard_error: Rgb::ZERO,
            hits: 0,
        };
    }
    let (t, b) = n.any_orthonormal_pair();
    let axes = [n, t, b];
    let p_channel = 1.0 / channels.len() as f32;
    let extent = (bounds.max - bounds.min).length();
    let mut found = Vec::with_capacity(MAX_HITS);
    for _ in 0..probes {
        let (u_channel, u_axis) = (ctx.rng.next_f32(), ctx.rng.next_f32());
        let (u_r, u_phi) = (ctx.rng.next_f32(), ctx.rng.next_f32());
        let c = channels[((u_channel * channels.len() as f32) as usize).min(channels.len() - 1)];
        let a = if u_axis < AXIS_PROBABILITY[0] {
            0
        } else if u_axis < AXIS_PROBABILITY[0] + AXIS_PROBABILITY[1] {
            1
        } else {
            2
        };
        let r = sampler.sample(c, u_r).expect("a channel with a profile");
        let phi = std::f32::consts::TAU * u_phi;
        let (e1, e2) = (axes[(a + 1) % 3], axes[(a + 2) % 3]);
        let q = x + r * (phi.cos() * e1 + phi.sin() * e2);
        line_hits(
            shape,
            q,
            axes[a],
            extent + (q - 0.5 * (bounds.min + bounds.max)).length(),
            &mut found,
        );
        let mut value = Rgb::ZERO;
        for &(xk, nk, nsk) in &found {
            hits += 1;
            let d = xk - x;
            let rd = profile.rd_squared(d.length_squared());
            if rd.max_element() <= 0.0 {
                continue;
            }
            let pdf: f32 = channels
                .iter()
                .map(|&c| {
                    (0..3)
                        .map(|a| {
                            let along = d.dot(axes[a]);
                            let r_a = (d.length_squared() - along * along).max(0.0).sqrt();
                            AXIS_PROBABILITY[a] * sampler.pdf_area(c, r_a) * nk.dot(axes[a]).abs()
                        })
                        .sum::<f32>()
                        * p_channel
                })
                .sum();
            if pdf <= 0.0 || pdf.is_nan() {
                continue;
            }
            let e = transmitted_irradiance_shaded(ctx, xk, nk, nsk, eta);
            value += rd * e / pdf;
        }
        sum += value;
        sum2 += value * value;
    }
    let k = probes as f32;
    let mean = sum / k;
    let var = ((sum2 / k - mean * mean) / (k - 1.0).max(1.0)).max(Rgb::ZERO);
    ProbeEstimate {
        mean,
        standard_error: var.powf(0.5),
        hits,
    }
}

/// Every hit `(point, geometric normal, shading normal)` of the line through `q` along `axis`
/// with `shape`, within `half` of `q` on either side, into `out` (cleared first).
fn line_hits(shape: &Shape, q: Vec3, axis: Vec3, half: f32, out: &mut Vec<(Vec3, Vec3, Vec3)>) {
    out.clear();
    let ray = Ray::new(q - half * axis, axis);
    // A step past each hit, relative to the line's length (f32 positions).
    let step = 1e-5 * half;
    let mut t_min = 0.0;
    while out.len() < MAX_HITS {
        let Some(h) = shape.intersect(&ray, t_min, 2.0 * half) else {
            break;
        };
        out.push((ray.at(h.t), h.n, h.ns));
        t_min = h.t + step;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrator::dipole_points::{build_clouds, DipoleCloud};
    use crate::sampling::Pcg32;
    use crate::scene::parse_scene;
    use crate::stats::Stats;

    /// Runs `f` with the cloud of the one-sphere scene `src` (tabulated profile, eta 1.3), the
    /// probe estimator over it and a context whose generator has stream `stream`.
    fn with_estimator(src: &str, stream: u64, f: impl FnOnce(&DipoleCloud, &ProbeEstimator, &mut Context)) {
        let scene = parse_scene("test.toml", src).unwrap_or_else(|e| panic!("{e}")).scene;
        let clouds = build_clouds(&scene);
        let cloud = clouds[0].as_ref().expect("a cloud");
        let profile = cloud.tabulated.as_ref().expect("the tabulated profile");
        let sampler = RadiusSampler::new(profile);
        let est = ProbeEstimator {
            shape: scene.objects()[0].shape(),
            eta: 1.3,
            profile,
            sampler: &sampler,
        };
        let (mut rng, mut stats) = (Pcg32::new(29, stream), Stats::default());
        f(cloud, &est, &mut Context::new(&scene, &mut rng, &mut stats));
    }

    /// The sampled estimator agrees with the hierarchical sum over irradiance points (issue
    /// 29) on a unit sphere lit from +z, tabulated profile, at the lit pole, half-way down and
    /// near the terminator: within 4 standard errors plus 2 % (the cloud's quadrature error at
    /// 200 000 points, 0.16 `z_r` apart).
    #[test]
    fn sampled_exitance_agrees_with_the_hierarchical_sum() {
        let src = "[camera]\nposition = [0, 0, 5]\nfov = 30\nresolution = [8, 8]\n\n[render]\nspp = 1\n\
                   dipole_points = 200000\n\n[[lights]]\ntype = \"directional\"\ndirection = [0, 0, -1]\n\
                   irradiance = [1, 1, 1]\n\n[materials.m]\ntype = \"translucent\"\nroughness = 0\n\
                   sigma_a = [0.5, 2, 6]\nsigma_s = [19.5, 18, 14]\neta = 1.3\nmultiple_scattering = \"tabulated\"\n\n\
                   [[objects]]\ntype = \"sphere\"\nradius = 1\nmaterial = \"m\"\n";
        with_estimator(src, 2, |cloud, est, ctx| {
            for x in [Vec3::Z, Vec3::new(0.6, 0.0, 0.8), Vec3::new(0.98, 0.0, 0.2)] {
                let hier = cloud.radiant_exitance(x);
                let s = est.exitance(ctx, x, x, 20_000);
                for c in 0..3 {
                    assert!(
                        (s.mean[c] - hier[c]).abs() < 4.0 * s.standard_error[c] + 0.02 * hier[c],
                        "{x} channel {c}: sampled {} +- {}, hierarchical {}",
                        s.mean[c],
                        s.standard_error[c],
                        hier[c]
                    );
                    // Importance sampling by the profile's CDF: a few per cent of noise per 20 000
                    // probes where the light is smooth.
                    assert!(s.standard_error[c] < 0.02 * s.mean[c], "{x} channel {c}: {s:?}");
                }
            }
            // The dark side: what diffuses round the sphere, 2e-5 of the pole's, in both.
            let (pole, dark) = (cloud.radiant_exitance(Vec3::Z), cloud.radiant_exitance(-Vec3::Z));
            let s = est.exitance(ctx, -Vec3::Z, -Vec3::Z, 2000);
            assert!(dark.x < 1e-4 * pole.x, "{dark} vs {pole}");
            assert!(
                (s.mean - dark).abs().max_element() < 1e-5 * pole.max_element(),
                "sampled {s:?}, hierarchical {dark}"
            );
        });
    }

    /// Where the surface curves away within the profile's reach (a unit sphere of 2.2 diffuse
    /// mean free paths' radius, at the terminator and the unlit pole, light diffused round from
    /// the lit side) the probe lines meet the surface steeply along the tangent axes, and the
    /// estimate still agrees with the cloud. With the `|n . a|` factor left out of the density
    /// both tests fail (sampled 0.021 against 0.041 here, 0.153 against 0.458 at the pole).
    #[test]
    fn three_axes_cover_a_strongly_curved_surface() {
        let src = "[camera]\nposition = [0, 0, 5]\nfov = 30\nresolution = [8, 8]\n\n[render]\nspp = 1\n\
                   dipole_points = 100000\n\n[[lights]]\ntype = \"directional\"\ndirection = [0, 0, -1]\n\
                   irradiance = [1, 1, 1]\n\n[materials.m]\ntype = \"translucent\"\nroughness = 0\n\
                   sigma_a = [0.2, 0.2, 0.2]\nsigma_s = [8, 8, 8]\neta = 1.3\nmultiple_scattering = \"tabulated\"\n\n\
                   [[objects]]\ntype = \"sphere\"\nradius = 1\nmaterial = \"m\"\n";
        with_estimator(src, 3, |cloud, est, ctx| {
            for x in [Vec3::X, -Vec3::Z] {
                let hier = cloud.radiant_exitance(x);
                let s = est.exitance(ctx, x, x, 20_000);
                assert!(
                    (s.mean.x - hier.x).abs() < 4.0 * s.standard_error.x + 0.02 * hier.x,
                    "{x}: sampled {} +- {}, hierarchical {}",
                    s.mean.x,
                    s.standard_error.x,
                    hier.x
                );
                assert!(hier.x > 0.0, "{x}");
            }
        });
    }
}
