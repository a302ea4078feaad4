//! The rough boundary's light cache model (`exact_light_cache`, "A rough boundary": the smooth
//! exact paths with the lobe's share `Q` of their transmission, the phase function at the
//! Snell direction) against the rough connection's unbiased estimator
//! ([`super::super::rough_connection::in_scattered`]) point by point, without interpolation:
//! what the model leaves out (the lobe's width) measured on its own, away from the grid.

use glam::{Vec2, Vec3};

use super::exact_voxel_value;
use crate::field::ConstantDensity;
use crate::integrator::context::Context;
use crate::integrator::light_connection::Marched;
use crate::integrator::refracted_path::{refracted_paths, Target};
use crate::integrator::rough_connection::in_scattered;
use crate::medium::phase::hg;
use crate::medium::rough_dielectric::RoughDielectric;
use crate::medium::rough_transmission::{RoughTransmission, GRAZING_COS, MAX_CACHED_ROUGHNESS};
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
fn model_and_estimate(s: &Scene, x: Vec3, wo: Vec3, n: u32, seed: u64) -> (f64, f64, f64) {
    let m = s.objects()[0].medium().unwrap();
    let light = &s.lights[0];
    let ls = light.sample(x, Vec2::ZERO).unwrap();
    let (mut rng, mut stats) = (Pcg32::new(seed, 3), Stats::default());
    let ctx = &mut Context::new(s, &mut rng, &mut stats);
    let density = ConstantDensity { value: 1.0 };
    let table = RoughTransmission::new(RoughDielectric::of(m));
    let (v, w) = exact_voxel_value(ctx, 0, m, &density, f32::INFINITY, x, light, &ls, Some(&table)).unwrap();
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

/// At the roughest cached boundary ([`MAX_CACHED_ROUGHNESS`], eta 1.3 and 1.5), at random
/// points of the sphere that one Snell path reaches, leaving above [`GRAZING_COS`] (the cache
/// marks the other voxels for the rough connection), seen from random directions, the model is
/// within [`MODEL_BOUND`] of the rough connection beyond 3 of its standard errors (about 1.7 %
/// each). (At roughness 0.3 the same points are 5 to 40 % apart below an outside cosine of
/// 0.6: the measurement behind [`MAX_CACHED_ROUGHNESS`].)
#[test]
fn the_rough_cache_model_matches_the_rough_connection_point_by_point() {
    let light = Vec3::new(-3.0, 3.0, 4.0);
    for eta in [1.3f32, 1.5] {
        let s = sphere(MAX_CACHED_ROUGHNESS, eta, light);
        let shape = s.objects()[0].shape();
        let mut rng = Pcg32::new(5, 5);
        let (mut tested, mut grazing, mut worst) = (0, 0, 0.0f64);
        while tested < 12 {
            let x = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 2.0 - 1.0;
            let wo = (Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) - 0.5).normalize();
            if x.length() > 0.97 {
                continue;
            }
            let paths = refracted_paths(shape, x, eta, Target::Point(light));
            let Some(path) = paths.iter().next().copied() else {
                continue;
            };
            if paths.len() > 1 {
                // Inside a caustic's fold: marked too.
                grazing += 1;
                continue;
            }
            let cos_l = (1.0 - eta * eta * (1.0 - path.cos_exit * path.cos_exit))
                .max(0.0)
                .sqrt();
            if cos_l < GRAZING_COS {
                grazing += 1;
                continue;
            }
            tested += 1;
            let (model, est, se) = model_and_estimate(&s, x, wo, 20_000, tested as u64);
            let excess = ((model - est).abs() - 3.0 * se).max(0.0) / est;
            worst = worst.max(excess);
            assert!(
                excess < MODEL_BOUND,
                "eta {eta}, x {x}, wo {wo}, outside cosine {cos_l}: model {model:.6} vs the rough connection \
                 {est:.6} (se {se:.6}): {:.2} % beyond 3 se",
                100.0 * excess
            );
        }
        eprintln!(
            "eta {eta}: worst {:.2} % beyond 3 se ({grazing} grazing or caustic points skipped)",
            100.0 * worst
        );
    }
}

/// The model's error bound per point beyond the estimator's noise, relative.
const MODEL_BOUND: f64 = 0.02;
