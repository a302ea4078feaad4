//! Henyey-Greenstein phase function (Henyey and Greenstein 1941).
//!
//! Convention (pbrt-v4, `util/scattering.h`): both `wo` and `wi` point *away* from the
//! scattering point. Light arrives travelling along `-wi` and leaves along `wo`, so forward
//! scattering means `wo ~ -wi`, i.e. `cos(wo, wi) ~ -1`:
//!
//! `p(wo, wi) = (1 - g^2) / (4 pi (1 + g^2 + 2 g cos(wo, wi))^1.5)`
//!
//! and `g > 0` is forward scattering, `g` is the mean cosine of the deflection angle.
//!
//! **The paper states the opposite sign** ("Positive g = backward scattering"): it measures the
//! angle between the refracted view ray and the shadow ray as both point into the medium's
//! propagation differently. A scene written for the paper's shader must negate `g`.
//! Units: per steradian. `|g| < 1` is validated at scene load.

use glam::{Vec2, Vec3};
use std::f32::consts::PI;

/// Henyey-Greenstein phase function value for `cos_theta = dot(wo, wi)` (pbrt convention).
#[inline]
pub fn hg(cos_theta: f32, g: f32) -> f32 {
    let denom = 1.0 + g * g + 2.0 * g * cos_theta;
    (1.0 - g * g) / (4.0 * PI * denom * denom.max(1e-12).sqrt())
}

/// Samples `wi` given `wo` with density `hg(dot(wo, wi), g)`; returns `(wi, pdf)`.
///
/// Inverts the HG CDF in the cosine of the deflection angle (pbrt-v4 `SampleHenyeyGreenstein`).
pub fn sample_hg(wo: Vec3, g: f32, u: Vec2) -> (Vec3, f32) {
    // Inverse CDF of HG in cos_theta = dot(wo, wi) (pbrt convention: g > 0 puts wi near -wo).
    let cos_theta = if g.abs() < 1e-3 {
        1.0 - 2.0 * u.x
    } else {
        let sq = (1.0 - g * g) / (1.0 + g - 2.0 * g * u.x);
        -(1.0 + g * g - sq * sq) / (2.0 * g)
    };
    let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
    let phi = 2.0 * PI * u.y;
    let (t, b) = wo.any_orthonormal_pair();
    let wi = t * (sin_theta * phi.cos()) + b * (sin_theta * phi.sin()) + wo * cos_theta;
    (wi, hg(cos_theta, g))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Integrates `f(cos)` over the sphere with a fine midpoint rule in cos (azimuth is free).
    fn integrate_over_sphere(f: impl Fn(f32) -> f64) -> f64 {
        let n = 200_000;
        let mut sum = 0.0;
        for i in 0..n {
            let mu = -1.0 + 2.0 * (i as f64 + 0.5) / n as f64;
            sum += f(mu as f32);
        }
        sum * 2.0 / n as f64 * 2.0 * std::f64::consts::PI
    }

    #[test]
    fn integrates_to_one() {
        for g in [-0.9, -0.5, 0.0, 0.3, 0.8, 0.95] {
            let total = integrate_over_sphere(|mu| hg(mu, g) as f64);
            assert!((total - 1.0).abs() < 2e-3, "g={g}: {total}");
        }
    }

    #[test]
    fn mean_cosine_of_deflection_equals_g() {
        // Deflection angle between propagation directions -wi and wo: cos = -dot(wo, wi).
        for g in [-0.7, -0.2, 0.0, 0.4, 0.85] {
            let mean = integrate_over_sphere(|mu| -(mu as f64) * hg(mu, g) as f64);
            assert!((mean - g as f64).abs() < 2e-3, "g={g}: {mean}");
        }
    }

    #[test]
    fn positive_g_scatters_forward() {
        // Light travelling +z (wi = -z, pointing back at the source) continuing along +z (wo = +z).
        let wi = Vec3::NEG_Z;
        let forward = hg(Vec3::Z.dot(wi), 0.6);
        let backward = hg(Vec3::NEG_Z.dot(wi), 0.6);
        assert!(forward > 10.0 * backward);
    }

    #[test]
    fn sampled_pdf_matches_value_and_mean_cosine() {
        let wo = Vec3::new(0.3, -0.4, 0.866).normalize();
        let g = 0.7;
        let mut rng = crate::sampling::Pcg32::new(3, 1);
        let mut mean = 0.0;
        let n = 200_000;
        for _ in 0..n {
            let (wi, pdf) = sample_hg(wo, g, rng.next_vec2());
            assert!((wi.length() - 1.0).abs() < 1e-4);
            assert!((pdf - hg(wo.dot(wi), g)).abs() <= 1e-3 * pdf.max(1.0));
            mean += -wo.dot(wi) as f64;
        }
        assert!((mean / n as f64 - g as f64).abs() < 5e-3);
    }
}
