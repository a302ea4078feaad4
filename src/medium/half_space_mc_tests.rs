//! Tests of the half-space Monte Carlo ([`super`]): against Chandrasekhar's exact reflectance at
//! eta 1, the closed-form once-scattered light behind a Fresnel boundary, energy at albedo 1, and
//! the consistency of its radial and angular tallies.

use super::*;
use crate::medium::chandrasekhar::{normal_incidence_reflectance, normal_incidence_single_reflectance};

/// At eta 1 and isotropic scattering the total reflectance is `1 - H(1) sqrt(1 - w)` and
/// the once-scattered part `(w/2)(1 - ln 2)`: both within 3 standard errors (per-path
/// variance of 4000 paths; plus 1e-4 absolute for the radial bins' nothing and rounding).
#[test]
fn monte_carlo_matches_chandrasekhars_reflectance_at_eta_one() {
    for (k, albedo) in [0.3, 0.8, 0.99].into_iter().enumerate() {
        let m = HalfSpace {
            albedo,
            g: 0.0,
            eta: 1.0,
        };
        let e = estimate(m, RadialGrid::PBRT, 4, 1000, 29 + k as u64);
        let exact = normal_incidence_reflectance(albedo);
        let (r, se) = e.total;
        assert!(se > 0.0 && se < 0.05 * exact, "albedo {albedo}: se {se}");
        assert!((r - exact).abs() < 3.0 * se, "albedo {albedo}: {r} +- {se} vs {exact}");
        let single = normal_incidence_single_reflectance(albedo);
        assert!(
            (e.single.0 - single).abs() < 3.0 * e.single.1,
            "albedo {albedo}: single {:?} vs {single}",
            e.single
        );
        assert!((e.single.0 + e.multiple.0 - r).abs() < 1e-12);
        assert_eq!(e.lost, 0.0);
    }
}

/// The angular tally holds the multiply scattered flux, and at eta 1 its most normal bin
/// (cosines 15/16 to 1) is near the exact head-on radiance `w (H(1)^2 - 1) / (8 pi)` (within
/// 5 %: the bin's average, and its noise).
#[test]
fn exit_radiance_adds_up_and_is_chandrasekhars_head_on() {
    use crate::medium::chandrasekhar::normal_exit_multiple_radiance;
    let e = estimate(
        HalfSpace {
            albedo: 0.9,
            g: 0.0,
            eta: 1.0,
        },
        RadialGrid::PBRT,
        16,
        4000,
        5,
    );
    let flux: f64 = (0..EXIT_BINS)
        .map(|k| {
            let (a, b) = (k as f64 / EXIT_BINS as f64, (k + 1) as f64 / EXIT_BINS as f64);
            e.exit_all(k) * std::f64::consts::PI * (b * b - a * a)
        })
        .sum();
    assert!((flux - e.multiple.0).abs() < 1e-9, "{flux} vs {:?}", e.multiple);
    let exact = normal_exit_multiple_radiance(0.9);
    let top = e.exit_all(EXIT_BINS - 1);
    // The groups' fluxes add up to it.
    let groups: f64 = (0..EXIT_GROUPS).map(|g| e.group_flux(g)).sum();
    assert!((groups - e.multiple.0).abs() < 1e-9, "{groups} vs {:?}", e.multiple);
    assert!((top - exact).abs() < 0.05 * exact, "{top} vs {exact}");
}

/// Behind a Fresnel boundary the once-scattered reflectance has a closed form (a photon
/// scattered at depth `z` toward `mu` leaves with `e^(-z/mu) (1 - F(mu))`, isotropic phase):
/// `(w/2) integral_0^1 mu / (1 + mu) (1 - F(mu)) dmu`; the Monte Carlo matches it within 3
/// standard errors at eta 1.3 and 1.5, a check of its boundary.
#[test]
fn once_scattered_light_matches_its_closed_form_behind_a_fresnel_boundary() {
    for eta in [1.3, 1.5] {
        let albedo = 0.6;
        let n = 20000;
        let exact: f64 = (0..n)
            .map(|i| {
                let mu = (i as f64 + 0.5) / n as f64;
                mu / (1.0 + mu) * (1.0 - fresnel_inside(mu, eta)) / n as f64
            })
            .sum::<f64>()
            * albedo
            / 2.0;
        let e = estimate(HalfSpace { albedo, g: 0.0, eta }, RadialGrid::PBRT, 4, 5000, 11);
        let (s, se) = e.single;
        assert!((s - exact).abs() < 3.0 * se, "eta {eta}: {s} +- {se} vs {exact}");
    }
}

/// The binned profile integrates back to the multiple-scattering reflectance: the bins cover
/// `r_1 / sqrt(m)` to `r_63 sqrt(m)`, and (midpoint rule in `ln r`) integrate exactly what
/// fell into them.
#[test]
fn profile_integrates_to_the_binned_reflectance() {
    let grid = RadialGrid::PBRT;
    let m = HalfSpace {
        albedo: 0.9,
        g: 0.0,
        eta: 1.3,
    };
    let e = estimate(m, grid, 4, 500, 7);
    let integral: f64 = (1..grid.n)
        .map(|j| {
            let r = grid.radius(j);
            e.profile[j] * 2.0 * std::f64::consts::PI * r * r * grid.ratio.ln()
        })
        .sum();
    // Nearly all of the multiply scattered light lands inside [r_1/sqrt(m), r_63 sqrt(m)].
    assert!(
        integral <= e.multiple.0 * (1.0 + 1e-12) && integral > 0.99 * e.multiple.0,
        "{integral} vs {:?}",
        e.multiple
    );
    assert!(e.profile_se.iter().all(|s| s.is_finite() && *s >= 0.0));
}

/// Nothing absorbs at albedo 1, so everything that enters leaves (or is reported lost):
/// exactly at eta 1, where no weight is split; within 3 standard errors behind a Fresnel
/// boundary, where Russian roulette makes the per-path weight vary.
#[test]
fn conservative_medium_returns_all_light() {
    let e = estimate(
        HalfSpace {
            albedo: 1.0,
            g: 0.5,
            eta: 1.0,
        },
        RadialGrid::PBRT,
        2,
        200,
        3,
    );
    assert!((e.total.0 + e.lost - 1.0).abs() < 1e-9, "{:?} lost {}", e.total, e.lost);
    let e = estimate(
        HalfSpace {
            albedo: 1.0,
            g: 0.0,
            eta: 1.5,
        },
        RadialGrid::PBRT,
        2,
        400,
        3,
    );
    assert!(
        (e.total.0 + e.lost - 1.0).abs() < 3.0 * e.total.1,
        "{:?} lost {}",
        e.total,
        e.lost
    );
}

#[test]
fn fresnel_inside_is_continuous_and_total_past_the_critical_angle() {
    let eta = 1.5f64;
    let critical = (1.0 - 1.0 / (eta * eta)).sqrt();
    assert_eq!(fresnel_inside(critical * 0.999, eta), 1.0);
    let normal = ((eta - 1.0) / (eta + 1.0)).powi(2);
    assert!((fresnel_inside(1.0, eta) - normal).abs() < 1e-12);
    // Agrees with the renderer's Fresnel (relative index outside over inside).
    for c in [0.8f64, 0.9, 0.99] {
        let r = crate::medium::fresnel::fr_dielectric(c as f32, 1.0 / eta as f32) as f64;
        assert!((fresnel_inside(c, eta) - r).abs() < 1e-5, "{c}");
    }
}

/// The radiance leaving a uniformly lit half-space along the normal, outside, per unit entered
/// flux, of the light scattered twice or more, by a collision estimator independent of the exit
/// tally: the source function toward the normal, `w p e^(-z)` (isotropic `p = 1 / (4 pi)`),
/// summed over the collisions of order >= 2 of the pencil beam's paths (their lateral offsets
/// integrate the uniform light), then `(1 - F(1)) / eta^2` across the boundary. Mean and
/// standard error.
fn head_on_multiple_radiance(m: HalfSpace, paths: u64, seed: u64) -> (f64, f64) {
    assert_eq!(m.g, 0.0, "isotropic only");
    let mut rng = Pcg32::new(seed, 29);
    let (mut s1, mut s2) = (0.0, 0.0);
    for _ in 0..paths {
        let (mut z, mut dz, mut w, mut order, mut acc) = (0.0f64, 1.0f64, 1.0f64, 0u32, 0.0f64);
        while w > 0.0 {
            let s = -uniform(&mut rng).ln();
            if z + s * dz < 0.0 {
                // At the boundary: the transmitted part leaves, the reflected part goes on.
                w *= fresnel_inside(-dz, m.eta);
                (z, dz) = (0.0, -dz);
            } else {
                z += s * dz;
                order += 1;
                if order >= 2 {
                    acc += w * m.albedo / (4.0 * std::f64::consts::PI) * (-z).exp();
                }
                w *= m.albedo;
                dz = 1.0 - 2.0 * uniform(&mut rng);
            }
            if w < 0.01 {
                w = if uniform(&mut rng) < 0.1 { w * 10.0 } else { 0.0 };
            }
        }
        s1 += acc;
        s2 += acc * acc;
    }
    let n = paths as f64;
    let (mean, var) = (s1 / n, (s2 / n - (s1 / n).powi(2)).max(0.0));
    let f = (1.0 - fresnel_inside(1.0, m.eta)) / (m.eta * m.eta);
    (mean * f, (var / n).sqrt() * f)
}

/// The collision estimator is exact: at eta 1 Chandrasekhar's head-on `w (H(1)^2 - 1) / (8 pi)`
/// within 3 standard errors. At eta 1.3 the table's most normal exit bin (the cosine-weighted
/// average over 15/16 to 1, about 1.3 % above the value at 1, as at eta 1) is within 3 % of it:
/// the table's exit radiance is the half-space's (docs/dipole.md, "The eta 1.3 gap").
#[test]
fn collision_estimate_of_the_head_on_radiance_matches_chandrasekhar_and_the_table() {
    use crate::medium::chandrasekhar::normal_exit_multiple_radiance;
    use crate::medium::profile_table::embedded;
    for albedo in [0.3, 0.9] {
        let (l, se) = head_on_multiple_radiance(
            HalfSpace {
                albedo,
                g: 0.0,
                eta: 1.0,
            },
            20_000,
            3,
        );
        let exact = normal_exit_multiple_radiance(albedo);
        assert!((l - exact).abs() < 3.0 * se, "albedo {albedo}: {l} +- {se} vs {exact}");
    }
    let t = embedded();
    let e = t.eta_index(1.3).unwrap();
    for i in [5, 20, 40] {
        let albedo = t.albedos[i];
        let (l, se) = head_on_multiple_radiance(
            HalfSpace {
                albedo,
                g: 0.0,
                eta: 1.3,
            },
            20_000,
            5,
        );
        let bin = t.rows_of(e)[i].exit_all(EXIT_BINS - 1) as f64;
        assert!(se < 0.01 * l, "albedo {albedo}: {l} +- {se}");
        assert!(
            (bin / l - 1.0).abs() < 0.03,
            "albedo {albedo}: table {bin} vs {l} +- {se}"
        );
    }
}

/// The head-on values docs/dipole.md quotes: `cargo test --release --lib
/// half_space_mc::tests::head_on_table -- --ignored --nocapture`.
#[test]
#[ignore = "measurement for docs/dipole.md; run with --ignored --nocapture"]
fn head_on_table() {
    for eta in [1.0, 1.3] {
        for albedo in [0.3, 0.5, 0.7, 0.9, 0.95, 0.99] {
            let (l, se) = head_on_multiple_radiance(HalfSpace { albedo, g: 0.0, eta }, 400_000, 11);
            println!("eta {eta} albedo {albedo}: head-on multiple radiance {l:.5} +- {se:.5} per unit entered flux");
        }
    }
}

/// Whether the exit distribution is separable (the table assumes so): the multiply scattered
/// radiance at exit cosines 0.97 and 0.91 over a cosine lobe's, for exits within 1, 1 to 3 and 3
/// to 10 mean free paths of the entry and for all (eta 1, isotropic): `cargo test --release
/// --lib half_space_mc::tests::exit_distribution_by_radius -- --ignored --nocapture`
/// (docs/dipole.md, "The radial profile").
#[test]
#[ignore = "measurement for docs/dipole.md; run with --ignored --nocapture"]
fn exit_distribution_by_radius() {
    let groups = [(0.0, 1.0), (1.0, 3.0), (3.0, 10.0), (0.0, f64::INFINITY)];
    for albedo in [0.95, 0.99] {
        let mut rng = Pcg32::new(5, 1);
        let mut t = [[0.0f64; EXIT_BINS]; 4];
        for _ in 0..400_000 {
            let (mut p, mut d, mut w, mut order) = ([0.0f64; 3], [0.0, 0.0, 1.0f64], 1.0f64, 0u32);
            while w > 0.0 {
                let s = -uniform(&mut rng).ln();
                if p[2] + s * d[2] < 0.0 {
                    let th = p[2] / -d[2];
                    let r = (p[0] + th * d[0]).hypot(p[1] + th * d[1]);
                    let bin = ((-d[2] * EXIT_BINS as f64) as usize).min(EXIT_BINS - 1);
                    for (g, &(a, b)) in groups.iter().enumerate() {
                        if order >= 2 && r >= a && r < b {
                            t[g][bin] += w;
                        }
                    }
                    break;
                }
                p = [p[0] + s * d[0], p[1] + s * d[1], p[2] + s * d[2]];
                (w, order) = (w * albedo, order + 1);
                d = deflect(
                    d,
                    hg_cos(0.0, uniform(&mut rng)),
                    2.0 * std::f64::consts::PI * uniform(&mut rng),
                );
                if w < 0.01 {
                    w = if uniform(&mut rng) < 0.1 { w * 10.0 } else { 0.0 };
                }
            }
        }
        for (g, row) in t.iter().enumerate() {
            let flux: f64 = row.iter().sum();
            let n = EXIT_BINS as f64;
            let over_lobe = |k: usize| row[k] / ((((k + 1) as f64 / n).powi(2) - (k as f64 / n).powi(2)) * flux);
            println!(
                "albedo {albedo} r {:?} mfp: radiance / cosine lobe's at mu 0.97 {:.3}, 0.91 {:.3}",
                groups[g],
                over_lobe(EXIT_BINS - 1),
                over_lobe(EXIT_BINS - 2)
            );
        }
    }
}
