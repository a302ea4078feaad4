//! The reference's estimators against each other (issue 28): the majorant grid with residual
//! ratio tracking ([`Tracking::MajorantGrid`], the default) against the seed's global
//! majorant with plain ratio tracking ([`Tracking::Global`]), full transport, on the same
//! scenes and pixels: a sphere with the 64^3-grid density (the sampling benchmark's fbm baked
//! at `cache_resolution = 64`, index-matched, three point lights; as is and 8x thicker, where
//! the majorant grid collapses to its global bound), the VDB cloud 8x thicker at albedo 0.99
//! (where the DDA walks the grid) and constant spheres at
//! albedo 0.9 (grey, and chromatic for the hero-channel path), behind a refractive boundary.
//!
//! Each estimator's image mean per channel and layer (all, single, multiple) must agree within
//! 3 combined standard errors (fixed seeds: deterministic). The two share the pixels' first
//! values and diverge after, so their errors correlate positively and the combined error is
//! conservative. Time per path and variance are printed, not asserted (the figures are
//! `benches/reference.rs`'s, in BENCHMARKS.md).

use std::time::Instant;

use super::tracking_scenes::{cloud, constant_sphere, grid_sphere};

use translucent::integrator::reference::{trace_with, Tracking};
use translucent::integrator::{Context, Layers};
use translucent::sampling::Pcg32;
use translucent::scene::Scene;
use translucent::spectrum::Rgb;
use translucent::stats::Stats;

/// Mean and standard error per channel of each layer sum (all, single, multiple) over every
/// pixel's `spp` samples of `tracking`, and the seconds taken.
fn image_stats(scene: &Scene, spp: u32, tracking: Tracking) -> ([(Rgb, Rgb); 3], f64) {
    let (w, h) = (scene.camera.width, scene.camera.height);
    let mut acc = [(Rgb::ZERO, Rgb::ZERO); 3];
    let mut stats = Stats::default();
    let start = Instant::now();
    for y in 0..h {
        for x in 0..w {
            let mut rng = Pcg32::for_pixel(scene.settings.seed, x, y);
            for _ in 0..spp {
                let ray = scene.camera.ray(x, y, rng.next_vec2());
                let l: Layers = trace_with(&mut Context::new(scene, &mut rng, &mut stats), &ray, u32::MAX, tracking);
                let v = [l.surface + l.single + l.multiple + l.other, l.single, l.multiple];
                for (a, v) in acc.iter_mut().zip(v) {
                    assert!(v.is_finite() && v.min_element() >= 0.0, "{v}");
                    a.0 += v;
                    a.1 += v * v;
                }
            }
        }
    }
    let secs = start.elapsed().as_secs_f64();
    let n = (w * h * spp) as f32;
    let out = acc.map(|(s, s2)| {
        let mean = s / n;
        (mean, ((s2 / n - mean * mean).max(Rgb::ZERO) / n).powf(0.5))
    });
    (out, secs)
}

/// Both estimators' image means agree within 3 combined standard errors, per layer and channel.
fn assert_agree(name: &str, scene: &Scene, spp: u32) {
    let (old, t_old) = image_stats(scene, spp, Tracking::Global);
    let (new, t_new) = image_stats(scene, spp, Tracking::MajorantGrid);
    for (layer, ((o, o_se), (n, n_se))) in ["all", "single", "multiple"].iter().zip(old.iter().zip(&new)) {
        eprintln!("{name} {layer}: global {o} +- {o_se} ({t_old:.2} s), majorant grid {n} +- {n_se} ({t_new:.2} s)");
        for c in 0..3 {
            let se = (o_se[c] * o_se[c] + n_se[c] * n_se[c]).sqrt();
            assert!(o[c] > 0.0 && n[c] > 0.0, "{name} {layer}: nothing rendered");
            assert!(
                (o[c] - n[c]).abs() <= 3.0 * se,
                "{name} {layer} channel {c}: global {} +- {}, majorant grid {} +- {}",
                o[c],
                o_se[c],
                n[c],
                n_se[c]
            );
        }
    }
}

#[test]
fn majorant_grid_agrees_with_the_global_majorant_on_the_grid_sphere() {
    // As thin as the sampling benchmark's, the grid collapses to its global bound (below
    // `MIN_COLLISIONS_PER_CELL`): residual ratio tracking against the grid's mean.
    assert_agree("grid sphere", &grid_sphere(16, 1.0), 512);
    // Eight times thicker: the same (its cells' bounds save too few lookups).
    assert_agree("grid sphere, 8x thicker", &grid_sphere(16, 8.0), 64);
}

#[test]
fn majorant_grid_agrees_with_the_global_majorant_in_a_thick_cloud() {
    // The VDB cloud 8x thicker at albedo 0.99, mostly empty cells: the DDA walks the grid.
    assert_agree("thick cloud", &cloud(16, 8.0, 0.99), 128);
}

#[test]
fn majorant_grid_agrees_with_the_global_majorant_on_constant_spheres() {
    // Albedo 0.9, behind a refractive boundary (Fresnel, internal reflection).
    let cases = [
        (
            "grey",
            "sigma_s = [1.8, 1.8, 1.8]\nsigma_a = [0.2, 0.2, 0.2]\ng = 0.3\neta = 1.3",
        ),
        (
            "chromatic",
            "sigma_s = [0.9, 2.7, 5.4]\nsigma_a = [0.1, 0.3, 0.6]\ng = 0.3\neta = 1.3",
        ),
    ];
    for (name, material) in cases {
        assert_agree(name, &constant_sphere(16, material), 64);
    }
}
