//! The rough boundary's light cache model (`exact_light_cache`, "A rough boundary": the smooth
//! exact paths with the lobe's share `Q` of their transmission, the phase function at the
//! Snell direction) against the rough connection's unbiased estimator
//! ([`super::super::rough_connection::in_scattered`]) point by point, without interpolation:
//! what the model leaves out (the lobe's width) measured on its own, away from the grid.

use glam::{Vec2, Vec3};

use super::{exact_voxel_value, RoughCache};
use crate::field::ConstantDensity;
use crate::integrator::context::Context;
use crate::integrator::light_connection::Marched;
use crate::integrator::refracted_path::{refracted_paths, Target};
use crate::integrator::rough_connection::in_scattered;
use crate::integrator::rough_lobe_cache::{LobeQuadrature, QUADRATURE};
use crate::medium::phase::hg;
use crate::medium::rough_dielectric::RoughDielectric;
use crate::medium::rough_transmission::{GRAZING_COS, MAX_CACHED_ROUGHNESS};
use crate::sampling::Pcg32;
use crate::scene::{parse_scene, Scene};
use crate::spectrum::{transmittance, Rgb};
use crate::stats::Stats;

/// A homogeneous unit sphere (`sigma_t` 4, albedo 0.8, `g` 0.3) behind a rough boundary, lit by
/// one point light at `light`.
fn sphere(roughness: f32, eta: f32, light: Vec3) -> Scene {
    let src = format!(
        "[camera]\nposition = [0, 0, 4]\n[render]\nshadow_steps = 8\nview_steps = 8\n\
         [[lights]]\ntype = \"point\"\nposition = [{}, {}, {}]\nintensity = [10, 10, 10]\n\
         [materials.m]\ntype = \"translucent\"\nsigma_a = [0.8, 0.8, 0.8]\nsigma_s = [3.2, 3.2, 3.2]\n\
         g = 0.3\neta = {eta}\nroughness = {roughness}\n\
         [[objects]]\ntype = \"sphere\"\nradius = 1\nmaterial = \"m\"\n",
        light.x, light.y, light.z
    );
    parse_scene("test.toml", &src).unwrap_or_else(|e| panic!("{e}")).scene
}

/// The cache model's in-scattered light at `x` toward `wo` and the rough estimator's mean and
/// standard error over `n` samples (green channel), its generator seeded by `seed` (each point
/// its own, so the points' errors are independent).
fn model_and_estimate(
    s: &Scene,
    x: Vec3,
    wo: Vec3,
    n: u32,
    seed: u64,
    quad: Option<LobeQuadrature>,
) -> (f64, f64, f64) {
    let m = s.objects()[0].medium().unwrap();
    let light = &s.lights[0];
    let ls = light.sample(x, Vec2::ZERO).unwrap();
    let (mut rng, mut stats) = (Pcg32::new(seed, 3), Stats::default());
    let ctx = &mut Context::new(s, &mut rng, &mut stats);
    let density = ConstantDensity { value: 1.0 };
    let model = match (RoughCache::of(RoughDielectric::of(m)), quad) {
        (Some(RoughCache::Lobe(_)), Some(q)) => Some(RoughCache::Lobe(q)),
        (model, _) => model,
    };
    let (v, w) = exact_voxel_value(ctx, 0, m, &density, f32::INFINITY, x, light, &ls, model.as_ref()).unwrap();
    let e = transmittance(m.sigma_t() * v.x) * Rgb::new(v.y, v.z, v.w) * ls.irradiance;
    let model = (e * hg(wo.dot(w.truncate().normalize()), m.g())).y as f64;
    let mut inside = Marched {
        density: &density,
        cut: f32::INFINITY,
        evals: 0,
        offset: None,
    };
    let (mut sum, mut sq) = (0.0f64, 0.0f64);
    for _ in 0..n {
        let l = in_scattered(ctx, 0, m, x, wo, light, &ls, Vec2::ZERO, &mut inside).y as f64;
        sum += l;
        sq += l * l;
    }
    let mean = sum / n as f64;
    let se = ((sq / n as f64 - mean * mean).max(0.0) / n as f64).sqrt();
    (model, mean, se)
}

/// Random points of the sphere (radius below 0.97) that one Snell path reaches, each with a
/// random view direction, whose path leaves above [`GRAZING_COS`] (the cache marks the other
/// voxels for the rough connection): `(outside cosine, model, estimate, its standard error)`
/// per point, `samples` samples of the rough connection each, and how many points were
/// skipped as grazing or inside a caustic's fold.
fn compare_points(
    roughness: f32,
    eta: f32,
    light: Vec3,
    points: usize,
    samples: u32,
    quad: Option<LobeQuadrature>,
) -> (Vec<[f64; 4]>, usize) {
    let s = sphere(roughness, eta, light);
    let shape = s.objects()[0].shape();
    let mut rng = Pcg32::new(5, 5);
    let (mut out, mut skipped) = (Vec::new(), 0);
    while out.len() < points {
        let x = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 2.0 - 1.0;
        let wo = (Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) - 0.5).normalize();
        if x.length() > 0.97 {
            continue;
        }
        let paths = refracted_paths(shape, x, eta, Target::Point(light));
        let Some(path) = paths.iter().next().copied() else {
            continue;
        };
        let cos_l = (1.0 - eta * eta * (1.0 - path.cos_exit * path.cos_exit))
            .max(0.0)
            .sqrt();
        if paths.len() > 1 || cos_l < GRAZING_COS {
            skipped += 1;
            continue;
        }
        let (model, est, se) = model_and_estimate(&s, x, wo, samples, out.len() as u64 + 1, quad);
        out.push([cos_l as f64, model, est, se]);
    }
    (out, skipped)
}

/// The worst relative excess of the model over the estimate beyond 3 standard errors.
fn worst_excess(points: &[[f64; 4]]) -> f64 {
    points
        .iter()
        .map(|&[_, model, est, se]| ((model - est).abs() - 3.0 * se).max(0.0) / est)
        .fold(0.0, f64::max)
}

/// At the roughest boundary cached with the lobe's share ([`MAX_CACHED_ROUGHNESS`], eta 1.3 and
/// 1.5), at random points of the sphere, seen from random directions, the model is within
/// [`MODEL_BOUND`] of the rough connection beyond 3 of its standard errors (about 1.7 % each).
/// (At roughness 0.3 the same points were 5 to 40 % apart below an outside cosine of 0.6 with
/// the share model: the measurement behind [`MAX_CACHED_ROUGHNESS`].)
#[test]
fn the_rough_cache_model_matches_the_rough_connection_point_by_point() {
    let light = Vec3::new(-3.0, 3.0, 4.0);
    for eta in [1.3f32, 1.5] {
        let (points, skipped) = compare_points(MAX_CACHED_ROUGHNESS, eta, light, 12, 20_000, None);
        let worst = worst_excess(&points);
        assert!(
            worst < MODEL_BOUND,
            "eta {eta}: {points:?}: {:.2} % beyond 3 se",
            100.0 * worst
        );
        eprintln!(
            "eta {eta}: worst {:.2} % beyond 3 se ({skipped} grazing or caustic points skipped)",
            100.0 * worst
        );
    }
}

/// The per-voxel lobe integral ([`crate::integrator::rough_lobe_cache`], [`QUADRATURE`]) at
/// rougher boundaries: roughness 0.3 and 0.5, eta 1.3 and 1.5, 24 points each with 40,000
/// samples of the rough connection (standard error about 1 %): every point within
/// [`LOBE_BOUND`] beyond 3 standard errors and the points' mean ratio within 1 %. (Measured:
/// worst 0.9 to 3.6 % beyond, mean ratios 1.0016 to 1.0039; the share model `Q` was 5 to 40 %
/// off at roughness 0.3.)
#[test]
fn the_lobe_integral_matches_the_rough_connection_point_by_point() {
    let light = Vec3::new(-3.0, 3.0, 4.0);
    for roughness in [0.3f32, 0.5] {
        for eta in [1.3f32, 1.5] {
            let (points, _) = compare_points(roughness, eta, light, 24, 40_000, None);
            let mean = points.iter().map(|p| p[1] / p[2]).sum::<f64>() / points.len() as f64;
            let worst = worst_excess(&points);
            eprintln!(
                "roughness {roughness}, eta {eta}: mean ratio {mean:.4}, worst {:.2} % beyond 3 se",
                100.0 * worst
            );
            assert!(worst < LOBE_BOUND, "roughness {roughness}, eta {eta}: {points:?}");
            assert!(
                (mean - 1.0).abs() < 0.01,
                "roughness {roughness}, eta {eta}: mean ratio {mean}"
            );
        }
    }
}

/// The lobe integral's bound per point beyond the estimator's noise, relative: its
/// quadrature's error (64 directions; 1,024 are within the noise everywhere).
const LOBE_BOUND: f64 = 0.05;

/// The lobe integral with quadratures of several sizes, the mean ratio and the worst point
/// beyond 3 standard errors (`cargo test --release --lib lobe_model_table -- --ignored
/// --nocapture`).
#[test]
#[ignore = "a measurement: prints the model against the rough connection per quadrature"]
fn lobe_model_table() {
    let light = Vec3::new(-3.0, 3.0, 4.0);
    let quads = [
        QUADRATURE,
        LobeQuadrature {
            points: 64,
            narrow: 48,
            wide: 2.0,
        },
        LobeQuadrature {
            points: 64,
            narrow: 56,
            wide: 4.0,
        },
        LobeQuadrature {
            points: 32,
            narrow: 24,
            wide: 4.0,
        },
        LobeQuadrature {
            points: 1024,
            narrow: 768,
            wide: 4.0,
        },
    ];
    for roughness in [0.3f32, 0.5] {
        for eta in [1.3f32, 1.5] {
            for q in quads {
                let (points, _) = compare_points(roughness, eta, light, 24, 40_000, Some(q));
                let mean = points.iter().map(|p| p[1] / p[2]).sum::<f64>() / points.len() as f64;
                let low = points.iter().map(|p| p[1] / p[2]).fold(f64::INFINITY, f64::min);
                eprintln!(
                    "roughness {roughness}, eta {eta}, {q:?}: mean ratio {mean:.4}, lowest {low:.4}, worst {:.2} % beyond 3 se",
                    100.0 * worst_excess(&points)
                );
            }
        }
    }
}

/// The model's error bound per point beyond the estimator's noise, relative.
const MODEL_BOUND: f64 = 0.02;
