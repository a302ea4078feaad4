//! The samplers and the view estimator against the exact single-scattering image of an
//! index-matched, constant-density sphere lit by point lights ([`super::exact_single_scatter`]):
//! - both samplers are unbiased (the mean image over many seeds within 3 standard errors of
//!   the exact one, over the whole image and over the silhouette's pixels);
//! - the Sobol sampler's error at equal spp is lower (one fixed seed);
//! - with a point light close to the surface, equiangular sampling by MIS is unbiased and has
//!   a lower variance than the view-transmittance strata alone.
//!
//! The images are 12 x 12 pixels at 8 view steps: the whole file runs in about a second.
//! The shadow march of a constant density is exact and `min_transmittance = 0`, so the
//! estimators' only bias is the surface offset of the view segment's start (1e-4 units of a
//! chord of about 2), far below the tolerances.

use glam::DVec3;
use translucent::prepare::Prepared;
use translucent::render::render;
use translucent::sampling::{SamplerKind, ViewSampling};
use translucent::scene::Scene;

use super::exact_single_scatter::{Density, ExactSphere};
use super::scene;

const SIZE: u32 = 12;

/// A sphere of radius 1 at the origin, eta 1, constant density, `lights` as (position,
/// intensity), seen from z = 4 at 36 degrees (the sphere fills about 80 % of the image).
fn sphere_scene(lights: &[(DVec3, f64)]) -> (Scene, ExactSphere<'static>) {
    let mut src = format!(
        "[camera]\nposition = [0, 0, 4]\nlook_at = [0, 0, 0]\nfov = 36\nresolution = [{SIZE}, {SIZE}]\n\
         [render]\nview_steps = 8\nshadow_steps = 4\nspp = 4\nmin_transmittance = 0\n\
         [materials.m]\ntype = \"translucent\"\nsigma_s = [1.5, 1.5, 1.5]\nsigma_a = [0.3, 0.3, 0.3]\n\
         g = 0.3\neta = 1.0\nroughness = 0\nmultiple_scattering = \"none\"\n\
         [[objects]]\ntype = \"sphere\"\nradius = 1\nmaterial = \"m\"\n"
    );
    for (p, i) in lights {
        src += &format!(
            "[[lights]]\ntype = \"point\"\nposition = [{}, {}, {}]\nintensity = [{i}, {i}, {i}]\n",
            p.x, p.y, p.z
        );
    }
    let exact = ExactSphere {
        centre: DVec3::ZERO,
        radius: 1.0,
        sigma_s: 1.5,
        sigma_t: 1.8,
        g: 0.3,
        density: Density::Constant(1.0),
        lights: lights.to_vec(),
        panels: 12,
        depth_panels: 1,
    };
    (scene(&src).scene, exact)
}

/// Key light front left, back light behind the sphere.
fn two_lights() -> Vec<(DVec3, f64)> {
    vec![(DVec3::new(-2.0, 2.0, 3.0), 10.0), (DVec3::new(1.0, 1.0, -2.5), 20.0)]
}

/// A dim light 0.06 units outside the sphere's front, where camera rays pass it closely.
fn close_light() -> Vec<(DVec3, f64)> {
    vec![(DVec3::new(0.35, 0.25, 0.9).normalize() * 1.06, 0.05)]
}

/// The combined image's first channel, row by row.
fn render_image(scene: &Scene, sampler: SamplerKind, view: ViewSampling, seed: u64, spp: u32) -> Vec<f64> {
    let mut s = scene.clone();
    s.settings.sampler = sampler;
    s.settings.view_sampling = view;
    s.settings.seed = seed;
    s.settings.spp = spp;
    let out = render(&Prepared::procedural(s), None);
    out.film.layers[0].1.iter().map(|p| p.x as f64).collect()
}

/// Mean and standard error over seeds of the mean of the pixels `select` picks.
fn mean_and_error(images: &[Vec<f64>], select: &dyn Fn(usize) -> bool) -> (f64, f64) {
    let per_seed: Vec<f64> = images
        .iter()
        .map(|img| {
            let (sum, n) = img
                .iter()
                .enumerate()
                .filter(|(i, _)| select(*i))
                .fold((0.0, 0), |(s, n), (_, v)| (s + v, n + 1));
            sum / n as f64
        })
        .collect();
    let n = per_seed.len() as f64;
    let mean = per_seed.iter().sum::<f64>() / n;
    let var = per_seed.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

/// Relative RMSE of `img` against `exact`.
fn relative_rmse(img: &[f64], exact: &[(f64, bool)]) -> f64 {
    let num: f64 = img.iter().zip(exact).map(|(a, (b, _))| (a - b).powi(2)).sum();
    let den: f64 = exact.iter().map(|(b, _)| b * b).sum();
    (num / den).sqrt()
}

/// Asserts that the mean image over `seeds` is within 3 standard errors of `exact`, over
/// every pixel and over the silhouette's pixels; returns each pixel's variance over seeds.
fn assert_unbiased(
    label: &str,
    scene: &Scene,
    exact: &[(f64, bool)],
    sampler: SamplerKind,
    view: ViewSampling,
) -> Vec<f64> {
    let images: Vec<Vec<f64>> = (1..=48)
        .map(|seed| render_image(scene, sampler, view, seed, 4))
        .collect();
    let edge = |i: usize| exact[i].1;
    for (part, select) in [
        ("image", &(|_: usize| true) as &dyn Fn(usize) -> bool),
        ("silhouette", &edge),
    ] {
        let (mean, se) = mean_and_error(&images, select);
        let (sum, n) = exact
            .iter()
            .enumerate()
            .filter(|(i, _)| select(*i))
            .fold((0.0, 0), |(s, n), (_, (v, _))| (s + v, n + 1));
        let want = sum / n as f64;
        assert!(n > 0 && want > 0.0, "{label} {part}: empty");
        assert!(
            (mean - want).abs() < 3.0 * se,
            "{label} {part}: mean {mean} vs exact {want} (standard error {se})"
        );
    }
    let n = images.len() as f64;
    (0..exact.len())
        .map(|i| {
            let m = images.iter().map(|img| img[i]).sum::<f64>() / n;
            images.iter().map(|img| (img[i] - m).powi(2)).sum::<f64>() / (n - 1.0)
        })
        .collect()
}

#[test]
fn both_samplers_are_unbiased_and_sobol_has_the_lower_error_at_equal_spp() {
    let (scene, sphere) = sphere_scene(&two_lights());
    let exact = sphere.image(&scene.camera, 16, 48);
    assert!(
        exact.iter().filter(|p| p.1).count() >= 8,
        "too few silhouette pixels to test"
    );
    for sampler in [SamplerKind::Sobol, SamplerKind::Independent] {
        for view in [ViewSampling::Mis, ViewSampling::Transmittance] {
            assert_unbiased(&format!("{sampler:?} {view:?}"), &scene, &exact, sampler, view);
        }
    }
    let sobol = relative_rmse(
        &render_image(&scene, SamplerKind::Sobol, ViewSampling::Mis, 7, 32),
        &exact,
    );
    let independent = relative_rmse(
        &render_image(&scene, SamplerKind::Independent, ViewSampling::Mis, 7, 32),
        &exact,
    );
    eprintln!("relative RMSE at 32 spp: sobol {sobol:.5}, independent {independent:.5}");
    assert!(sobol < independent, "sobol {sobol} vs independent {independent}");
}

#[test]
fn equiangular_mis_is_unbiased_near_a_close_light_with_less_variance_than_the_strata() {
    let (scene, sphere) = sphere_scene(&close_light());
    let exact = sphere.image(&scene.camera, 16, 48);
    let mis = assert_unbiased("mis", &scene, &exact, SamplerKind::Independent, ViewSampling::Mis);
    let strata = assert_unbiased(
        "strata",
        &scene,
        &exact,
        SamplerKind::Independent,
        ViewSampling::Transmittance,
    );
    // Where the close light dominates: the brightest quarter of the pixels (none on the
    // silhouette, whose variance is the pixel position's, the same for both).
    let mut order: Vec<usize> = (0..exact.len()).filter(|&i| !exact[i].1).collect();
    order.sort_by(|&a, &b| exact[b].0.total_cmp(&exact[a].0));
    let bright = &order[..exact.len() / 4];
    let (mis, strata) = (
        bright.iter().map(|&i| mis[i]).sum::<f64>(),
        bright.iter().map(|&i| strata[i]).sum::<f64>(),
    );
    // Measured: mis / strata = 0.51 (the rest is the pixel position's variance, which the
    // view estimator cannot touch; the independent sampler isolates the view estimator).
    eprintln!("summed variance of the brightest quarter of the pixels: mis {mis:.4e}, strata {strata:.4e}");
    assert!(mis < 0.7 * strata, "mis {mis} vs strata {strata}");
}
