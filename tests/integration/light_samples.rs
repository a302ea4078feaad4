//! `[render] light_samples`: several stratified shadow rays per view step and surface point
//! toward a marched area light. The estimate stays unbiased (the mean of many independent
//! scrambles agrees across N, and with the reference in `reference.rs`), its variance falls
//! faster than 1 / N where the integrand is smooth and at least as 1 / N across a penumbra,
//! and the range is validated.

use glam::Vec2;
use translucent::integrator::Context;
use translucent::prepare::Prepared;
use translucent::sampling::{CameraSample, Pcg32};
use translucent::scene::parse_scene;
use translucent::stats::Stats;

/// A diffuse floor lit by a big sphere light close above it, with an opaque ball between
/// them when `occluded` (its penumbra crosses the shaded point), seen from above.
fn floor_scene(n: u32, occluded: bool, sampler: &str) -> String {
    let ball = if occluded {
        "[[objects]]\ntype = \"sphere\"\ncentre = [0.55, 0.8, 0.0]\nradius = 0.35\nmaterial = \"floor\"\n"
    } else {
        ""
    };
    format!(
        "[camera]\nposition = [0, 4, 0.01]\nlook_at = [0, 0, 0]\nfov = 10\nresolution = [3, 3]\n\
         [render]\nspp = 1\nlight_samples = {n}\nsampler = \"{sampler}\"\n\
         [[lights]]\ntype = \"sphere\"\nposition = [0.9, 1.6, 0.0]\nradius = 0.7\nradiance = [1.0, 1.0, 1.0]\n\
         [materials.floor]\ntype = \"diffuse\"\nalbedo = [0.5, 0.5, 0.5]\n\
         [[objects]]\ntype = \"plane\"\npoint = [0.0, 0.0, 0.0]\nnormal = [0.0, 1.0, 0.0]\nmaterial = \"floor\"\n{ball}"
    )
}

/// The centre pixel's radiance at a fixed point of the pixel under `runs` independent
/// scrambles (Sobol seeds) or generators: only the light samples vary. Mean and variance of
/// the red channel.
fn pixel_stats(src: &str, runs: u32) -> (f64, f64) {
    let scene = parse_scene("t.toml", src).unwrap().scene;
    let prepared = Prepared::procedural(scene.clone());
    let ray = scene.camera.ray(1, 1, Vec2::splat(0.5));
    let (mut sum, mut sum2) = (0.0f64, 0.0f64);
    for seed in 0..runs as u64 {
        let mut rng = Pcg32::for_pixel(seed, 1, 1);
        let mut stats = Stats::default();
        let sample = CameraSample::new(scene.settings.sampler, seed, 1, 1, 0);
        let mut ctx = Context::for_sample(&scene, &mut rng, &mut stats, sample);
        let v = prepared.integrator().trace(&mut ctx, &ray).combined().x as f64;
        sum += v;
        sum2 += v * v;
    }
    let mean = sum / runs as f64;
    (mean, (sum2 / runs as f64 - mean * mean).max(0.0))
}

#[test]
fn stratified_light_samples_stay_unbiased_and_cut_the_variance() {
    let runs = 4000;
    for (occluded, sampler, min_ratio) in [
        // Smooth (the cosine over the cone): Owen-scrambled nets beat 1 / N by far (measured
        // 13.8 and 31 for 1 -> 4 -> 16: about N^-2 and faster).
        (false, "sobol", 8.0),
        // Across a penumbra the visibility is a discontinuity: still better than 1 / N
        // (measured 6.6 and 11.3).
        (true, "sobol", 4.0),
        // Jittered strata under the independent sampler: at least 1 / N (measured 5.8, 9.3).
        (true, "independent", 4.0),
    ] {
        let (m1, v1) = pixel_stats(&floor_scene(1, occluded, sampler), runs);
        let (m4, v4) = pixel_stats(&floor_scene(4, occluded, sampler), runs);
        let (m16, v16) = pixel_stats(&floor_scene(16, occluded, sampler), runs);
        eprintln!(
            "occluded {occluded} {sampler}: mean {m1:.5} {m4:.5} {m16:.5}, variance {v1:.3e} {v4:.3e} {v16:.3e}, \
             ratios 1/4: {:.1}, 4/16: {:.1}",
            v1 / v4,
            v4 / v16
        );
        assert!(m1 > 0.01, "the point must be lit: {m1}");
        // Unbiased: the means agree within 4 standard errors of N = 1's.
        let se = (v1 / runs as f64).sqrt();
        for m in [m4, m16] {
            assert!(
                (m - m1).abs() < 4.0 * se,
                "occluded {occluded} {sampler}: {m} vs {m1} +- {se}"
            );
        }
        // Occluded: the penumbra really crosses the point (neither fully lit nor dark).
        assert!(v1 > 0.0);
        assert!(
            v1 / v4 > min_ratio && v4 / v16 > min_ratio,
            "occluded {occluded} {sampler}: variance ratios {} and {} (want > {min_ratio})",
            v1 / v4,
            v4 / v16
        );
    }
}

#[test]
fn light_samples_out_of_range_are_refused_naming_the_key() {
    for n in [0u32, 65] {
        let err = parse_scene("t.toml", &floor_scene(n, false, "sobol"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("light_samples") && err.contains("[1, 64]"), "{err}");
    }
    let ok = parse_scene("t.toml", &floor_scene(64, false, "sobol")).unwrap().scene;
    assert_eq!(ok.settings.light_samples, 64);
    let default = parse_scene(
        "t.toml",
        &floor_scene(1, false, "sobol").replace("light_samples = 1\n", ""),
    )
    .unwrap()
    .scene;
    assert_eq!(
        default.settings.light_samples,
        translucent::scene::DEFAULT_LIGHT_SAMPLES
    );
}
