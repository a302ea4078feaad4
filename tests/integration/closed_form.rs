//! The whole integrator against closed forms.
//!
//! **Lommel-Seeliger.** For an index-matched (eta = 1, no Fresnel, no refraction),
//! constant-density, semi-infinite medium under a distant light of irradiance `E` (measured
//! perpendicular to the light), the single-scattered radiance toward a viewer is
//!
//! `L_o = integral_0^inf sigma_s p E exp(-sigma_t s mu_o / mu_i) exp(-sigma_t s) ds
//!      = E albedo p(theta) mu_i / (mu_i + mu_o)`
//!
//! (s along the view ray, depth `s mu_o`, light path `depth / mu_i`), with `p` the HG phase
//! for `cos theta = wo . wi` (pbrt convention, both pointing away from the point).
//!
//! The semi-infinite slab is a sphere of radius `R = 1000` scene units touching the origin
//! from below, with a mean free path `l = 1 / sigma_t = 0.1`. What this does to accuracy, and
//! why the 1 % test is meaningful:
//! - curvature: a point at depth `z` and lateral offset `x` has true depth `z - x^2 / 2R`,
//!   and a shadow ray leaving at cosine `mu` is shortened by a relative `z (1 - mu^2) /
//!   (2 mu^2 R)`; the light reaching the viewer comes from `z ~ l`, so both stay below
//!   `l / (mu^2 R) ~ 1e-3` even at `mu = 0.3`;
//! - rounding: the sphere's quadratic is solved in f64 (`geometry::sphere`); the points are
//!   f32 near the origin, exact to ~1e-7 units;
//! - the surface offset starts the view march `1e-4 = 1e-3 l` below the surface, which scales
//!   the result by `exp(-1e-3 / mu_i)`: a bias of at most 0.33 % at `mu_i = 0.3`;
//! - steps: with `view_step = shadow_step = h = l / 20` the stratified, jittered view march is
//!   unbiased (the shadow march of a constant density is exact); its relative noise per
//!   sample is about `2 (h / l)^1.5 / sqrt(12) = 0.65 %` (one uniform jitter per stratum
//!   over an exponential), 0.13 % for the mean of 24 samples;
//! - early termination: `min_transmittance = 1e-6` truncates the view integral at 13.8 mean
//!   free paths, a relative bias below `1e-6`.
//!
//! So the expected agreement is a few tenths of a percent, inside the 1 % bound, and a wrong
//! factor (a missing `mu_i`, a phase with the paper's sign, a view transmittance off by a
//! step) fails it.
//!
//! **Beer-Lambert.** A shadow ray through a constant-density sphere is attenuated by
//! `exp(-sigma_t d)` over the chord `d`, times `(1 - F)` at each boundary it crosses.

use glam::Vec3;
use translucent::geometry::ray::SURFACE_EPSILON;
use translucent::geometry::Ray;
use translucent::integrator::visibility::transmittance_to;
use translucent::integrator::Context;
use translucent::medium::fresnel::fr_dielectric;
use translucent::medium::phase::hg;
use translucent::prepare::Prepared;
use translucent::sampling::Pcg32;
use translucent::stats::Stats;

use super::scene;

const RADIUS: f32 = 1000.0;
const SIGMA_T: f32 = 10.0;
const ALBEDO: f32 = 0.8;
const IRRADIANCE: f32 = 3.0;

/// A unit vector at cosine `mu` to +y (the surface normal at the origin), azimuth `phi_deg`.
fn direction(mu: f32, phi_deg: f32) -> Vec3 {
    let sin = (1.0 - mu * mu).sqrt();
    let phi = phi_deg.to_radians();
    Vec3::new(sin * phi.cos(), mu, sin * phi.sin())
}

/// The half-space of radius `radius` with extinction `sigma_t`, its shadow rays marched at a
/// twentieth of the mean free path, its view steps given by `view` (a `view_step` or
/// `view_steps` key).
fn half_space_scene_with(
    to_light: Vec3,
    g: f32,
    radius: f32,
    sigma_t: f32,
    view: &str,
) -> translucent::scene::LoadedScene {
    let d = -to_light;
    let step = 0.05 / sigma_t;
    scene(&format!(
        r#"
[camera]
position = [0.0, 10.0, 0.0]
look_at = [0.0, 0.0, 0.0]
up = [1.0, 0.0, 0.0]
resolution = [1, 1]

[render]
{view}
shadow_step = {step:?}
min_transmittance = 1e-6

[[lights]]
type = "directional"
direction = [{:?}, {:?}, {:?}]
irradiance = [{IRRADIANCE:?}, {IRRADIANCE:?}, {IRRADIANCE:?}]

[materials.half_space]
type = "translucent"
sigma_t = [{sigma_t:?}, {sigma_t:?}, {sigma_t:?}]
albedo = [{ALBEDO:?}, {ALBEDO:?}, {ALBEDO:?}]
g = {g:?}
eta = 1.0
roughness = 0.0

[[objects]]
type = "sphere"
centre = [0.0, {:?}, 0.0]
radius = {radius:?}
material = "half_space"
"#,
        d.x, d.y, d.z, -radius
    ))
}

/// Mean single-scattered radiance over `samples` for the light at (`mu_i`, azimuth `phi`), the
/// viewer at `mu_o`, against the closed form; returns the relative error of each channel.
fn lommel_seeliger_error(radius: f32, sigma_t: f32, mu_i: f32, mu_o: f32, phi: f32, g: f32, seed: u64) -> [f64; 3] {
    let step = 0.05 / sigma_t;
    lommel_seeliger_error_with(
        radius,
        sigma_t,
        mu_i,
        mu_o,
        phi,
        g,
        seed,
        &format!("view_step = {step:?}"),
    )
}

#[allow(clippy::too_many_arguments)]
fn lommel_seeliger_error_with(
    radius: f32,
    sigma_t: f32,
    mu_i: f32,
    mu_o: f32,
    phi: f32,
    g: f32,
    seed: u64,
    view: &str,
) -> [f64; 3] {
    let wi = direction(mu_i, phi);
    let wo = direction(mu_o, 0.0);
    let loaded = half_space_scene_with(wi, g, radius, sigma_t, view);
    let expected = (IRRADIANCE * ALBEDO * hg(wo.dot(wi), g) * mu_i / (mu_i + mu_o)) as f64;
    let ray = Ray::new(wo * (2.0 / sigma_t), -wo);
    let samples = 24;
    let mut rng = Pcg32::new(17, seed);
    let mut stats = Stats::default();
    let mut sum = Vec3::ZERO.as_dvec3();
    let prepared = Prepared::procedural(loaded.scene.clone());
    for _ in 0..samples {
        sum += prepared.shade_point(&ray, &mut rng, &mut stats).as_dvec3();
    }
    assert_eq!(stats.shaded_points, samples);
    let mean = sum / samples as f64;
    [0, 1, 2].map(|c| (mean[c] / expected - 1.0).abs())
}

#[test]
fn single_scattering_of_a_half_space_is_lommel_seeliger() {
    // (mu_i, mu_o, azimuth between light and viewer in degrees, g)
    let cases = [
        (1.0, 1.0, 0.0, 0.0),
        (0.5, 0.9, 0.0, 0.0),
        (0.8, 0.3, 90.0, 0.5),
        (0.35, 0.6, 180.0, -0.3),
        (0.6, 0.6, 180.0, 0.8),
        (0.3, 1.0, 45.0, -0.6),
        (0.9, 0.4, 120.0, 0.3),
    ];
    for (i, &(mu_i, mu_o, phi, g)) in cases.iter().enumerate() {
        let err = lommel_seeliger_error(RADIUS, SIGMA_T, mu_i, mu_o, phi, g, i as u64);
        assert!(
            err.iter().all(|&e| e < 0.01),
            "mu_i={mu_i} mu_o={mu_o} phi={phi} g={g}: relative errors {err:?}"
        );
    }
}

#[test]
fn a_sphere_ten_thousand_units_wide_is_a_half_space_too() {
    // Regression: in f32 the sphere's quadratic is rounded at ~1e-3 units at this scale, ten
    // times the surface offset, so refracted rays re-hit the entry point and marched nothing.
    // With a mean free path of 1 the offset and the curvature biases are both 1e-4, so what
    // is left is the 0.13 % noise of the mean.
    for (i, &(mu_i, mu_o, phi, g)) in [(1.0, 1.0, 0.0, 0.0), (0.8, 0.3, 90.0, 0.5), (0.3, 0.7, 30.0, -0.4)]
        .iter()
        .enumerate()
    {
        let err = lommel_seeliger_error(1.0e4, 1.0, mu_i, mu_o, phi, g, i as u64);
        assert!(
            err.iter().all(|&e| e < 0.005),
            "mu_i={mu_i} mu_o={mu_o} phi={phi} g={g}: relative errors {err:?}"
        );
    }
}

fn sphere_scene(eta: f32, density: f32) -> translucent::scene::LoadedScene {
    scene(&format!(
        r#"
[camera]
position = [0.0, 0.0, 10.0]
resolution = [1, 1]

[render]
shadow_steps = 7

[materials.glass]
type = "translucent"
sigma_a = [0.2, 0.5, 1.0]
sigma_s = [0.3, 0.5, 0.9]
eta = {eta:?}
density = {{ type = "constant", value = {density:?} }}

[[objects]]
type = "sphere"
centre = [0.5, 0.0, 0.0]
radius = 1.0
material = "glass"
"#
    ))
}

/// Transmittance of the straight ray from `(0.5 + b, y0, -5)` toward +z through the sphere of
/// radius 1 at (0.5, 0, 0), for impact parameter `b`.
fn chord_transmittance(eta: f32, density: f32, b: f32) -> (Vec3, Vec3) {
    let loaded = sphere_scene(eta, density);
    let p = Vec3::new(0.5 + b, 0.0, -5.0);
    let mut rng = Pcg32::new(3, 4);
    let mut stats = Stats::default();
    let t = transmittance_to(&mut Context::new(&loaded.scene, &mut rng, &mut stats), p, Vec3::Z, 10.0);
    let sigma_t = Vec3::new(0.5, 1.0, 1.9) * density;
    let chord = 2.0 * (1.0 - b * b).sqrt();
    let cos = (1.0 - b * b).sqrt();
    let fresnel = (1.0 - fr_dielectric(cos, eta)).powi(2);
    (t, Vec3::splat(fresnel) * (-sigma_t * chord).exp())
}

#[test]
fn transmittance_through_a_constant_sphere_is_beer_lambert() {
    for (density, b) in [(1.0, 0.0), (2.5, 0.0), (1.0, 0.6), (0.4, 0.95)] {
        let (t, expected) = chord_transmittance(1.0, density, b);
        // Both boundary points are offset by at most SURFACE_EPSILON * (1 + |p|) along the
        // normal, which shortens the chord by at most twice that over the cosine.
        let cos = (1.0 - b * b).sqrt();
        let sigma_t = Vec3::new(0.5, 1.0, 1.9) * density;
        let tau_tol = sigma_t * (2.0 * SURFACE_EPSILON * 3.0 / cos);
        for c in 0..3 {
            let err = (t[c].ln() - expected[c].ln()).abs();
            assert!(err <= tau_tol[c] + 1e-6, "density {density}, b {b}: {t} vs {expected}");
        }
    }
}

#[test]
fn transmittance_through_a_dielectric_sphere_includes_both_fresnel_factors() {
    for (eta, b) in [(1.5, 0.0), (1.33, 0.5), (1.5, 0.9)] {
        let (t, expected) = chord_transmittance(eta, 1.0, b);
        assert!(
            ((t / expected) - Vec3::ONE).abs().max_element() < 2e-3,
            "eta {eta} b {b}: {t} vs {expected}"
        );
    }
}

#[test]
fn transmittance_from_a_light_inside_the_sphere_crosses_one_boundary() {
    // From outside at (0.5, 0, -5) to a light at the sphere's centre: one entry, half a chord.
    let loaded = sphere_scene(1.3, 1.0);
    let mut rng = Pcg32::new(3, 4);
    let mut stats = Stats::default();
    let t = transmittance_to(
        &mut Context::new(&loaded.scene, &mut rng, &mut stats),
        Vec3::new(0.5, 0.0, -5.0),
        Vec3::Z,
        5.0,
    );
    let expected = (1.0 - fr_dielectric(1.0, 1.3)) * (-Vec3::new(0.5, 1.0, 1.9)).exp();
    assert!(
        ((t / expected) - Vec3::ONE).abs().max_element() < 2e-3,
        "{t} vs {expected}"
    );
}

#[test]
fn a_step_count_resolves_a_thick_half_space() {
    // `view_steps = 100` over chords up to 2,000 mean free paths long: equal strata would put
    // the first sample 20 mean free paths deep. The count rule's strata follow the view
    // transmittance (see `integrator::single_scatter::Strata`), so 100 samples suffice.
    for (i, &(mu_i, mu_o, phi, g)) in [(1.0, 1.0, 0.0, 0.0), (0.5, 0.9, 0.0, 0.3), (0.8, 0.4, 120.0, -0.5)]
        .iter()
        .enumerate()
    {
        let err = lommel_seeliger_error_with(RADIUS, SIGMA_T, mu_i, mu_o, phi, g, 40 + i as u64, "view_steps = 100");
        assert!(
            err.iter().all(|&e| e < 0.01),
            "mu_i={mu_i} mu_o={mu_o} phi={phi} g={g}: relative errors {err:?}"
        );
    }
}
