//! Chandrasekhar's H function for isotropic scattering, to near double precision, and the exact
//! total diffuse reflectance of a semi-infinite medium that it gives: the noise-free check of the
//! tabulated diffusion profile ([`super::profile_table`]) and of its Monte Carlo
//! ([`super::half_space_mc`]).
//!
//! For single-scattering albedo `w` in `[0, 1]` (characteristic function `Psi = w / 2`), `H(mu)`
//! on `mu` in `[0, 1]` solves Chandrasekhar's nonlinear integral equation (Chandrasekhar 1950,
//! *Radiative Transfer*, chapter V, eq. 5 of section 36 with `Psi = w/2`):
//!
//! `H(mu) = 1 + (w/2) mu H(mu) integral_0^1 H(mu') / (mu + mu') dmu'`.
//!
//! It is evaluated here by the closed-form integral representation (Chandrasekhar 1950 chapter
//! V section 41, for a characteristic function that is a constant; used to 11 digits by
//! Kawabata and Limaye 2011, "Rational approximation formula for Chandrasekhar's H-function for
//! isotropic scattering", Astrophys. Space Sci. 332, arXiv:1010.4839, their eq. 4):
//!
//! `ln H(mu) = -(mu/pi) integral_0^(pi/2) ln(1 - w theta cot theta) / (cos^2 theta + mu^2 sin^2
//! theta) dtheta`,
//!
//! by tanh-sinh (double-exponential) quadrature, which copes with the logarithmic endpoint
//! singularity of the conservative case `w = 1` (where `1 - theta cot theta ~ theta^2 / 3`).
//!
//! The checks (tests below): the zeroth moment `H_0 = integral_0^1 H dmu = (2/w)(1 - sqrt(1 -
//! w))` (Chandrasekhar 1950 section 37, eq. 24), the conservative first moment `H_1 = 2 /
//! sqrt(3)`, the integral equation itself at several `mu` and `w`, and the tabulated `H(1) =
//! 2.90781` of the conservative case (Chandrasekhar 1950 table XIII).
//!
//! The albedo problem: a semi-infinite, isotropically scattering medium with an index-matched
//! boundary (eta 1) under a collimated beam at incidence cosine `mu_0` reflects the fraction
//! `1 - H(mu_0) sqrt(1 - w)` of the incident flux (the plane albedo; Chandrasekhar 1950 section
//! 47, or van de Hulst 1980, *Multiple Light Scattering*, eq. 12.70); at normal incidence
//! [`normal_incidence_reflectance`] `= 1 - H(1) sqrt(1 - w)`.

use std::f64::consts::PI;

/// `1 - theta cot theta`, accurate for small `theta` (where it is `theta^2/3 + theta^4/45 +
/// 2 theta^6/945 + ...`, so the direct form would cancel).
fn one_minus_theta_cot(theta: f64) -> f64 {
    if theta < 0.05 {
        let t2 = theta * theta;
        t2 * (1.0 / 3.0 + t2 * (1.0 / 45.0 + t2 * (2.0 / 945.0 + t2 / 4725.0)))
    } else {
        1.0 - theta * theta.cos() / theta.sin()
    }
}

/// Tanh-sinh quadrature of `f` over `[0, b]`: `f` gets `(x, distance to 0, distance to b)` so
/// that it can form endpoint-relative quantities without cancellation.
fn tanh_sinh(b: f64, f: impl Fn(f64, f64, f64) -> f64) -> f64 {
    // Step 1/64 over |t| <= 4 (513 nodes): the weights fall below 1e-300 beyond, and the error of
    // the trapezoidal rule in t decays like exp(-c / h) for integrands analytic inside.
    let h = 1.0 / 64.0;
    let half = 0.5 * b;
    let mut sum = 0.0;
    for k in -256i32..=256 {
        let t = k as f64 * h;
        let u = 0.5 * PI * t.sinh();
        let cosh_u = u.cosh();
        let w = 0.5 * PI * t.cosh() / (cosh_u * cosh_u);
        if w < 1e-300 {
            continue;
        }
        // 1 + tanh(u) = 2 / (1 + e^(-2u)) and 1 - tanh(u) = 2 / (1 + e^(2u)), both without
        // cancellation near the ends.
        let from_a = half * 2.0 / (1.0 + (-2.0 * u).exp());
        let from_b = half * 2.0 / (1.0 + (2.0 * u).exp());
        if from_a <= 0.0 || from_b <= 0.0 {
            continue;
        }
        sum += w * f(from_a, from_a, from_b);
    }
    sum * half * h
}

/// Chandrasekhar's `H(mu)` for isotropic scattering of single-scattering albedo `albedo`, both
/// in `[0, 1]`.
pub fn h_function(mu: f64, albedo: f64) -> f64 {
    debug_assert!((0.0..=1.0).contains(&mu) && (0.0..=1.0).contains(&albedo));
    if albedo == 0.0 || mu == 0.0 {
        return 1.0;
    }
    let integral = tanh_sinh(0.5 * PI, |theta, _, to_end| {
        // theta cot theta = 1 - q; near pi/2 it is ~ (pi/2) to_end, taken from the distance to
        // the end for accuracy.
        let theta_cot = if to_end < 0.05 {
            theta * to_end.tan()
        } else {
            1.0 - one_minus_theta_cot(theta)
        };
        let arg = if theta < 0.5 {
            (1.0 - albedo) + albedo * one_minus_theta_cot(theta)
        } else {
            1.0 - albedo * theta_cot
        };
        let (s, c) = theta.sin_cos();
        arg.ln() / (c * c + mu * mu * s * s)
    });
    (-mu / PI * integral).exp()
}

/// The total diffuse reflectance of a semi-infinite, isotropically scattering medium of
/// single-scattering albedo `albedo` with an index-matched boundary, under normal incidence:
/// `1 - H(1) sqrt(1 - albedo)`, as a fraction of the incident flux (all scattering orders).
pub fn normal_incidence_reflectance(albedo: f64) -> f64 {
    1.0 - h_function(1.0, albedo) * (1.0 - albedo).max(0.0).sqrt()
}

/// The single-scattering part of [`normal_incidence_reflectance`]: the once-scattered flux that
/// leaves, `(w/2) integral_0^1 mu / (1 + mu) dmu = (w/2)(1 - ln 2)` (isotropic phase function,
/// exit through the depth `z` with attenuation `e^(-z - z/mu)`).
pub fn normal_incidence_single_reflectance(albedo: f64) -> f64 {
    0.5 * albedo * (1.0 - std::f64::consts::LN_2)
}

/// The radiance leaving along the normal, per unit incident flux per unit area, of the light
/// scattered twice or more, under normal incidence at eta 1: `w (H(1)^2 - 1) / (8 pi)`, from
/// Chandrasekhar's reflection law `I(mu, mu_0) = (w/4) F mu_0 / (mu + mu_0) H(mu) H(mu_0)` (all
/// orders; Chandrasekhar 1950 section 47) less its single-scattering part `(w/4) F mu_0 / (mu +
/// mu_0)`, with `pi F = 1`. A model that exits this flux as a cosine lobe gives
/// `R_multiple / pi` instead: the ratio of the two is the head-on error of that assumption.
pub fn normal_exit_multiple_radiance(albedo: f64) -> f64 {
    let h = h_function(1.0, albedo);
    albedo * (h * h - 1.0) / (8.0 * PI)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `integral_0^1 f(mu) dmu` by the same double-exponential rule, which also copes with
    /// `H`'s infinite slope at `mu = 0` (`H ~ 1 + (w/2) mu ln(1/mu)`).
    fn over_unit(f: impl Fn(f64) -> f64) -> f64 {
        tanh_sinh(1.0, |mu, _, _| f(mu))
    }

    const ALBEDOS: [f64; 8] = [0.01, 0.1, 0.3, 0.5, 0.7, 0.9, 0.99, 1.0];

    #[test]
    fn zeroth_moment_is_the_closed_form() {
        for w in ALBEDOS {
            let h0 = over_unit(|mu| h_function(mu, w));
            let exact = 2.0 / w * (1.0 - (1.0 - w).sqrt());
            assert!((h0 - exact).abs() < 1e-9 * exact, "w {w}: {h0} vs {exact}");
        }
    }

    #[test]
    fn conservative_case_matches_its_first_moment_and_chandrasekhars_table() {
        let h1 = over_unit(|mu| mu * h_function(mu, 1.0));
        assert!((h1 - 2.0 / 3f64.sqrt()).abs() < 1e-9, "{h1}");
        // Chandrasekhar 1950, table XIII: H(1) = 2.90781 for w = 1.
        assert!(
            (h_function(1.0, 1.0) - 2.90781).abs() < 6e-6,
            "{}",
            h_function(1.0, 1.0)
        );
        assert_eq!(normal_incidence_reflectance(1.0), 1.0);
    }

    #[test]
    fn h_solves_chandrasekhars_integral_equation() {
        for w in ALBEDOS {
            for mu in [0.05, 0.3, 0.7, 1.0] {
                let h = h_function(mu, w);
                let integral = over_unit(|m| h_function(m, w) / (mu + m));
                let rhs = 1.0 + 0.5 * w * mu * h * integral;
                assert!((h - rhs).abs() < 1e-8 * h, "w {w} mu {mu}: {h} vs {rhs}");
            }
        }
    }

    /// Prints, for docs/dipole.md, what a flat, uniformly lit half-space at eta 1 gives head-on:
    /// the exact multiple radiance and that of a cosine lobe carrying the exact multiple flux
    /// (the tabulated profile's assumption), and their ratio; not a check.
    /// `cargo test --lib chandrasekhar::tests::head_on_table -- --ignored --nocapture`
    #[test]
    #[ignore = "prints a table for the docs"]
    fn head_on_table() {
        for w in [0.3, 0.5, 0.7, 0.9, 0.95, 0.99] {
            let exact = normal_exit_multiple_radiance(w);
            let lobe = (normal_incidence_reflectance(w) - normal_incidence_single_reflectance(w)) / PI;
            println!(
                "albedo {w}: head-on multiple radiance {exact:.5}, cosine lobe {lobe:.5}, lobe / exact {:.3}",
                lobe / exact
            );
        }
    }

    /// The reflection law's normalisation (used by [`normal_exit_multiple_radiance`]): its
    /// flux over the hemisphere, `2 pi integral I(mu, 1) mu dmu` with `pi F = 1`, is the plane
    /// albedo `1 - H(1) sqrt(1 - w)`.
    #[test]
    fn reflection_law_integrates_to_the_plane_albedo() {
        for w in ALBEDOS {
            let h1 = h_function(1.0, w);
            let flux = 2.0 * PI * over_unit(|mu| w / (4.0 * PI) / (mu + 1.0) * h_function(mu, w) * h1 * mu);
            let r = normal_incidence_reflectance(w);
            assert!((flux - r).abs() < 1e-9, "w {w}: {flux} vs {r}");
        }
    }

    #[test]
    fn reflectance_grows_with_albedo_and_exceeds_single_scattering() {
        let mut prev = 0.0;
        for i in 1..=100 {
            let w = i as f64 / 100.0;
            let r = normal_incidence_reflectance(w);
            assert!(r > prev, "{w}");
            assert!(r > normal_incidence_single_reflectance(w), "{w}");
            prev = r;
        }
        // Weak scattering: the reflectance tends to its single-scattering part.
        let w = 1e-4;
        let ratio = normal_incidence_reflectance(w) / normal_incidence_single_reflectance(w);
        assert!((ratio - 1.0).abs() < 1e-3, "{ratio}");
    }
}
