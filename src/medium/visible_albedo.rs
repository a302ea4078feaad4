//! The visible diffuse colour of a medium: what the `albedo` AOV holds for a translucent
//! object (the colour a denoiser such as OIDN is given, and a lookdev TD reads as the
//! material's colour), from the local coefficients at a point.
//!
//! The single-scattering albedo `sigma_s / sigma_t` is not that colour: green jade's
//! (0.92, 0.99, 0.97) is near white, yet the stone looks green, because the colour comes from
//! absorption over many scattering events. So, per the material's multiple-scattering model:
//!
//! - `dipole`: the dipole's total diffuse reflectance `Rd(alpha')` (Jensen et al. 2001,
//!   eq. 4 integrated; [`super::dipole::total_diffuse_reflectance`]) with the boundary's `A`:
//!   for a material given as `diffuse_reflectance` it is that value.
//! - `tabulated`: the table's total reflectance (all orders, per unit entered flux,
//!   [`super::tabulated_profile`]), the quantity its `diffuse_reflectance` inverts.
//! - `cache` (the path-traced multiple-scattering cache, all orders): the tabulated profile's
//!   total reflectance where the table has the boundary's `eta` (it is the same transport,
//!   measured by Monte Carlo on a half-space), the dipole's elsewhere.
//! - `none` (single scattering only): the first-order reflectance of a half-space of the
//!   medium lit and seen along the normal, boundary ignored: light entering straight down,
//!   scattered once at depth `z` into exit cosine `mu`, leaves with radiance
//!   `alpha p(mu) / (1 + mu)` (`p` in pbrt's convention, [`super::phase`]: `mu` is the cosine
//!   between the exit direction and the direction back to the light) (the two attenuations `e^(-sigma_t z)` and `e^(-sigma_t z / mu)`
//!   integrated over depth), so the directional-hemispherical reflectance is
//!   `2 pi alpha integral_0^1 p(mu) mu / (1 + mu) dmu` (HG phase `p`); isotropic:
//!   `alpha (1 - ln 2) / 2`, about 0.153 `alpha`. That is what such a render shows: single
//!   scattering alone is dark.
//!
//! Inputs are the local coefficients (density and colour applied), inverse scene units; the
//! result does not depend on the density's scale, only on the ratios.
//!
//! [`albedo_for_reflectance`] is the inverse, per channel, for a painted reflectance map
//! (`diffuse_reflectance = { type = "texture", ... }`, issue 27): the single-scattering albedo
//! `alpha` whose reduced albedo `alpha' = alpha (1 - g) / (1 - g alpha)` the dipole (or the
//! table) reflects as the texel, so `alpha = alpha' / (1 - g + g alpha')`. Under `none` it is
//! the dipole's inversion, as for a material's `diffuse_reflectance`: turning the multiple
//! layer on or off keeps the medium.

use super::dipole::{alpha_prime_from_reflectance, boundary_a, total_diffuse_reflectance};
use super::material::MultipleScattering;
use super::phase::hg;
use super::tabulated_profile::TabulatedProfile;
use crate::spectrum::Rgb;

/// The visible diffuse colour of a medium with local `sigma_a`, `sigma_s`, HG `g`, boundary
/// index `eta` and multiple-scattering model `multiple` (see the module doc), each channel in
/// `[0, 1]`.
pub fn visible_albedo(sigma_a: Rgb, sigma_s: Rgb, g: f32, eta: f32, multiple: MultipleScattering) -> Rgb {
    let sigma_t = sigma_a + sigma_s;
    let per_channel = |f: &dyn Fn(usize) -> f32| {
        Rgb::from_array([0, 1, 2].map(|c| if sigma_t[c] > 0.0 { f(c).clamp(0.0, 1.0) } else { 0.0 }))
    };
    match multiple {
        MultipleScattering::Dipole => {
            let a = boundary_a(eta) as f64;
            per_channel(&|c| {
                let sp = sigma_s[c] * (1.0 - g);
                let alpha_prime = sp / (sigma_a[c] + sp);
                total_diffuse_reflectance(alpha_prime as f64, a) as f32
            })
        }
        MultipleScattering::Tabulated | MultipleScattering::Burley | MultipleScattering::Cache => {
            match TabulatedProfile::new(sigma_a, sigma_s, g, eta) {
                Ok(t) => per_channel(&|c| t.total[c]),
                // The scene builder checks the table has `eta`; were it missing, the dipole's.
                Err(_) => visible_albedo(sigma_a, sigma_s, g, eta, MultipleScattering::Dipole),
            }
        }
        MultipleScattering::None => {
            let first = first_order_reflectance(g);
            per_channel(&|c| sigma_s[c] / sigma_t[c] * first)
        }
    }
}

/// The single-scattering albedo `sigma_s / sigma_t` in [0, 1] whose visible diffuse colour
/// under `multiple` (the dipole's total diffuse reflectance, or the table's total reflectance;
/// the dipole's under `none`) is `reflectance` (in [0, 1]), for HG `g` and index `eta` (see
/// the module doc).
pub fn albedo_for_reflectance(reflectance: f64, g: f32, eta: f32, multiple: MultipleScattering) -> f32 {
    let r = reflectance.clamp(0.0, 1.0);
    let table = super::profile_table::embedded();
    let alpha_prime = match (multiple, super::profile_table::embedded_rows(eta)) {
        (MultipleScattering::Tabulated | MultipleScattering::Burley, Ok(rows)) => table.albedo_for(&rows, r),
        // The scene builder checks the table has `eta`; were it missing, the dipole's.
        _ => alpha_prime_from_reflectance(r, boundary_a(eta) as f64),
    }
    .clamp(0.0, 1.0);
    let g = g as f64;
    (alpha_prime / (1.0 - g + g * alpha_prime)).clamp(0.0, 1.0) as f32
}

/// `2 pi integral_0^1 p(mu) mu / (1 + mu) dmu` for the HG phase of `g` (per unit albedo):
/// 64-point midpoint rule (the integrand is smooth; error below 1e-4 for |g| <= 0.9).
pub fn first_order_reflectance(g: f32) -> f32 {
    const N: usize = 64;
    let mut sum = 0.0f64;
    for i in 0..N {
        let mu = (i as f64 + 0.5) / N as f64;
        // pbrt's convention (`super::phase`): `wi` points back up toward the light, `wo` up
        // out at cosine `mu`, so `dot(wo, wi) = mu` (the deflection from straight down is
        // `-mu`, backward).
        sum += hg(mu as f32, g) as f64 * mu / (1.0 + mu);
    }
    (2.0 * std::f64::consts::PI * sum / N as f64) as f32
}

#[cfg(test)]
mod tests {
    use super::super::dipole::from_diffuse_reflectance;
    use super::*;

    /// A dipole material given by its diffuse reflectance shows that reflectance.
    #[test]
    fn a_dipole_material_shows_its_diffuse_reflectance() {
        let want = Rgb::new(0.8, 0.45, 0.1);
        let (sigma_a, sigma_s) = from_diffuse_reflectance(want, Rgb::splat(0.3), 1.3);
        let got = visible_albedo(sigma_a, sigma_s, 0.0, 1.3, MultipleScattering::Dipole);
        assert!((got - want).abs().max_element() < 1e-4, "{got} vs {want}");
        // Not the single-scattering albedo, which is much paler.
        let ssa = sigma_s / (sigma_a + sigma_s);
        assert!((ssa - want).min_element() > 0.1, "{ssa}");
    }

    /// A tabulated material given by its reflectance through the table shows it too.
    #[test]
    fn a_tabulated_material_shows_its_reflectance() {
        let want = Rgb::new(0.7, 0.4, 0.2);
        let (sigma_a, sigma_sp) =
            super::super::tabulated_profile::from_diffuse_reflectance(want, Rgb::splat(0.5), 1.3).unwrap();
        let got = visible_albedo(sigma_a, sigma_sp, 0.0, 1.3, MultipleScattering::Tabulated);
        assert!((got - want).abs().max_element() < 2e-3, "{got} vs {want}");
    }

    /// The isotropic first-order reflectance is `(1 - ln 2) / 2`; forward scattering sends
    /// less light back.
    #[test]
    fn single_scattering_reflectance_matches_the_isotropic_closed_form() {
        let iso = first_order_reflectance(0.0);
        let exact = 0.5 * (1.0 - std::f32::consts::LN_2);
        assert!((iso - exact).abs() < 1e-4, "{iso} vs {exact}");
        assert!(first_order_reflectance(0.6) < iso && first_order_reflectance(-0.6) > iso);
        let got = visible_albedo(Rgb::new(0.0, 1.0, 3.0), Rgb::ONE, 0.0, 1.3, MultipleScattering::None);
        let want = Rgb::new(1.0, 0.5, 0.25) * exact;
        assert!((got - want).abs().max_element() < 1e-4, "{got}");
    }

    /// The inverse for painted maps: the albedo it gives is visible as the reflectance asked,
    /// for the dipole and the table, forward and backward scattering.
    #[test]
    fn albedo_for_reflectance_inverts_the_visible_colour() {
        for multiple in [MultipleScattering::Dipole, MultipleScattering::Tabulated] {
            for g in [0.0, 0.6, -0.3] {
                for want in [0.0, 0.05, 0.2, 0.5, 0.8, 0.95] {
                    let alpha = albedo_for_reflectance(want, g, 1.3, multiple);
                    let (sigma_a, sigma_s) = (Rgb::splat(4.0 * (1.0 - alpha)), Rgb::splat(4.0 * alpha));
                    let got = visible_albedo(sigma_a, sigma_s, g, 1.3, multiple).x as f64;
                    let tol = if multiple == MultipleScattering::Dipole {
                        1e-5
                    } else {
                        2e-3
                    };
                    assert!((got - want).abs() < tol, "{multiple:?} g {g}: {got} vs {want}");
                }
            }
        }
        // `none` inverts through the dipole, like a material's `diffuse_reflectance`.
        let none = albedo_for_reflectance(0.5, 0.2, 1.3, MultipleScattering::None);
        assert_eq!(none, albedo_for_reflectance(0.5, 0.2, 1.3, MultipleScattering::Dipole));
    }

    #[test]
    fn an_empty_channel_is_black_and_values_stay_in_range() {
        let got = visible_albedo(
            Rgb::new(0.0, 0.0, 1.0),
            Rgb::new(0.0, 5.0, 0.0),
            0.0,
            1.0,
            MultipleScattering::Dipole,
        );
        assert_eq!(got[0], 0.0);
        assert!((got[1] - 1.0).abs() < 1e-6 && got[2] == 0.0, "{got}");
    }
}
