//! The light cache of delta lights through a rough refractive boundary (issue 22, "the light
//! caches store what it computes"; `integrator::exact_light_cache::RoughCache`): the fast
//! path's single scattering light-cached against the same path marched (the rough
//! connection's unbiased estimator at every lookup), per 8x8 block within 3 combined standard
//! errors and in the image mean (within 3 standard errors and 1 %; the standard error of the
//! marched image's mean is 1 to 3 %, from its rare bright samples; the model itself is checked
//! point by point, without that noise, in `src/integrator/rough_light_cache_tests.rs`), on the dense sphere (sigma_t 4) under three point
//! lights, one behind it: at roughness 0.1 (the lobe's share `Q`) and 0.3 (the lobe integrated
//! per voxel).

use translucent::prepare::{light_cache::LightCacheKind, prepare, CacheMode, PrepareOptions, Prepared};
use translucent::spectrum::Rgb;
use translucent::stats::Stats;

use crate::reference::{block_stats, sphere_scene};

const LIGHTS: &str = "[[lights]]\ntype = \"point\"\nposition = [-3.0, 3.0, 4.0]\nintensity = [14.0, 14.0, 14.0]\n\n\
                      [[lights]]\ntype = \"point\"\nposition = [4.0, 0.5, 2.0]\nintensity = [4.0, 4.0, 4.0]\n\n\
                      [[lights]]\ntype = \"point\"\nposition = [1.2, 1.4, -2.6]\nintensity = [60.0, 60.0, 60.0]";

/// Per 8x8 block, mean and standard error of the single layer of `prepared` at `spp`.
fn blocks(prepared: &Prepared, spp: u32) -> Vec<(Rgb, Rgb)> {
    block_stats(prepared.scene(), spp, |scene, x, y, rng| {
        let ray = scene.camera.ray(x, y, rng.next_vec2());
        prepared.trace(&ray, rng, &mut Stats::default()).single
    })
}

#[test]
fn the_rough_light_cache_agrees_with_the_rough_connection_marched() {
    for roughness in [0.1f32, 0.3] {
        let material = format!(
            "sigma_s = [3.2, 3.2, 3.2]\nsigma_a = [0.8, 0.8, 0.8]\ng = 0.3\neta = 1.3\nroughness = {roughness}"
        );
        let scene = sphere_scene(
            &material,
            "spp = 1\nview_steps = 8\nshadow_steps = 8\nlight_cache_resolution = 32",
            LIGHTS,
            30.0,
            24,
        );
        let dir = tempfile::tempdir().unwrap();
        let with = |light_cache| PrepareOptions {
            cache: CacheMode::Off,
            light_cache,
            ..Default::default()
        };
        let cached = prepare(scene.clone(), &with(CacheMode::Dir(dir.path().to_path_buf()))).unwrap();
        let kinds: Vec<_> = cached.light_reports().iter().map(|r| r.kind).collect();
        assert!(
            kinds.iter().all(|k| *k == LightCacheKind::Delta),
            "roughness {roughness}: every light cached: {kinds:?}"
        );
        let marched = prepare(scene, &with(CacheMode::Off)).unwrap();
        let (c, m) = (blocks(&cached, 32), blocks(&marched, 128));
        let (mut sum_c, mut sum_m, mut var_m) = (0.0f64, 0.0f64, 0.0f64);
        let mut worst = 0.0f32;
        for (k, ((cm, cs), (mm, ms))) in c.iter().zip(&m).enumerate() {
            for ch in 0..3 {
                let se = (cs[ch] * cs[ch] + ms[ch] * ms[ch]).sqrt();
                let d = (cm[ch] - mm[ch]).abs();
                worst = worst.max(d / se.max(1e-12));
                assert!(
                    d <= 3.0 * se + 1e-7,
                    "roughness {roughness}, block {k}, channel {ch}: cached {} +- {}, marched {} +- {}",
                    cm[ch],
                    cs[ch],
                    mm[ch],
                    ms[ch]
                );
            }
            sum_c += cm.y as f64;
            sum_m += mm.y as f64;
            var_m += (ms.y as f64).powi(2) + (cs.y as f64).powi(2);
        }
        let (ratio, se) = (sum_c / sum_m, var_m.sqrt() / sum_m);
        eprintln!(
            "roughness {roughness}: cached / marched {ratio:.4} +- {se:.4}, worst block {worst:.2} standard errors"
        );
        // The rough connection marched has rare bright samples (a phase-sampled direction near
        // a narrow lobe's peak), so its image mean is known to a few per cent at this size.
        assert!(se < 0.04, "roughness {roughness}: too noisy to tell ({se})");
        assert!(
            (ratio - 1.0).abs() <= 3.0 * se + 0.01,
            "roughness {roughness}: image mean cached / marched {ratio} +- {se}"
        );
    }
}
