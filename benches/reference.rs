//! The Monte Carlo reference's speed at equal noise (issue 28), full transport: the majorant
//! grid with residual ratio tracking (`Tracking::MajorantGrid`, the default) against the
//! seed's global majorant with plain ratio tracking (`Tracking::Global`), on the 64^3-grid
//! sphere and a constant sphere at albedo 0.9 and the VDB cloud, as is and 8x thicker (`tests/integration/tracking_scenes.rs`).
//!
//! Before timing, each estimator renders every pixel of a `SIDE` x `SIDE` image `NOISE_SPP`
//! times and prints its per-sample variance (of each pixel's grey value, the mean of the
//! three channels, averaged over pixels), the image mean with its standard error (the two
//! estimators must agree), the density lookups per path and the seconds taken; then the
//! time ratio at equal noise, `(t_old V_old) / (t_new V_new)`, from those seconds. Criterion
//! then times one sample of every pixel (`SIDE^2` paths per iteration) for each estimator.
//!
//!   nice -n 10 cargo bench --bench reference -- --warm-up-time 2 --measurement-time 10

#[path = "../tests/integration/tracking_scenes.rs"]
mod tracking_scenes;

use std::hint::black_box;
use std::time::Instant;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use translucent::integrator::reference::{trace_with, Tracking};
use translucent::integrator::Context;
use translucent::sampling::Pcg32;
use translucent::scene::Scene;
use translucent::spectrum::Rgb;
use translucent::stats::Stats;

/// Image side in pixels.
const SIDE: u32 = 32;
/// Samples per pixel of the variance pass (the clouds' paths are longer: they take less).
const NOISE_SPP: u32 = 256;

/// One sample of pixel `(x, y)`: the sum of the layers.
#[inline]
fn sample(scene: &Scene, x: u32, y: u32, rng: &mut Pcg32, stats: &mut Stats, tracking: Tracking) -> Rgb {
    let ray = scene.camera.ray(x, y, rng.next_vec2());
    trace_with(&mut Context::new(scene, rng, stats), &ray, u32::MAX, tracking).combined()
}

/// What the variance pass measures of one estimator.
struct Noise {
    /// Per-sample variance of a pixel's grey value, averaged over pixels.
    variance: f64,
    /// The image's mean grey value and its standard error.
    mean: f64,
    se: f64,
    /// Density lookups per path.
    lookups: f64,
    /// Seconds per path.
    secs: f64,
}

fn noise(scene: &Scene, tracking: Tracking, spp: u32) -> Noise {
    let mut stats = Stats::default();
    let (mut var_sum, mut mean_sum, mut m2_sum) = (0.0f64, 0.0f64, 0.0f64);
    let start = Instant::now();
    for y in 0..SIDE {
        for x in 0..SIDE {
            let mut rng = Pcg32::for_pixel(scene.settings.seed, x, y);
            let (mut s, mut s2) = (0.0f64, 0.0f64);
            for _ in 0..spp {
                let v = sample(scene, x, y, &mut rng, &mut stats, tracking);
                let g = ((v.x + v.y + v.z) / 3.0) as f64;
                s += g;
                s2 += g * g;
            }
            let n = spp as f64;
            let m = s / n;
            var_sum += (s2 / n - m * m).max(0.0) * n / (n - 1.0);
            mean_sum += m;
            m2_sum += s2;
        }
    }
    let secs = start.elapsed().as_secs_f64();
    let (pixels, paths) = ((SIDE * SIDE) as f64, (SIDE * SIDE * spp) as f64);
    let mean = mean_sum / pixels;
    let se = ((m2_sum / paths - mean * mean).max(0.0) / paths).sqrt();
    Noise {
        variance: var_sum / pixels,
        mean,
        se,
        lookups: stats.density_evals as f64 / paths,
        secs: secs / paths,
    }
}

fn bench_reference(c: &mut Criterion) {
    let scenes = [
        ("grid_sphere", tracking_scenes::grid_sphere(SIDE, 1.0), NOISE_SPP),
        (
            "grid_sphere_8x_thicker",
            tracking_scenes::grid_sphere(SIDE, 8.0),
            NOISE_SPP / 4,
        ),
        (
            "constant_sphere_albedo_0.9",
            tracking_scenes::constant_sphere(
                SIDE,
                "sigma_s = [1.8, 1.8, 1.8]\nsigma_a = [0.2, 0.2, 0.2]\ng = 0.3\neta = 1.3",
            ),
            NOISE_SPP,
        ),
        ("vdb_cloud", tracking_scenes::cloud(SIDE, 1.0, 0.97), NOISE_SPP / 4),
        (
            "vdb_cloud_8x_thicker_albedo_0.99",
            tracking_scenes::cloud(SIDE, 8.0, 0.99),
            NOISE_SPP / 16,
        ),
    ];
    // `REFERENCE_BENCH_SCENE=NAME` keeps the scenes whose name contains NAME (for profiling).
    let only = std::env::var("REFERENCE_BENCH_SCENE").unwrap_or_default();
    for (name, scene, spp) in scenes.iter().filter(|s| s.0.contains(&only)) {
        if let Some(m) = scene.objects().iter().find_map(|o| o.medium()) {
            let g = m.density().majorants();
            eprintln!(
                "{name}: majorant grid {} cells, fill {:.3}, {:.2} tentative collisions per cell edge",
                g.resolution(),
                g.fill(),
                m.sigma_t().max_element() * g.global().max * g.cell_length()
            );
        }
        let old = noise(scene, Tracking::Global, *spp);
        let new = noise(scene, Tracking::MajorantGrid, *spp);
        for (label, n) in [("global", &old), ("majorant_grid", &new)] {
            eprintln!(
                "{name} {label}: mean {:.5} +- {:.5}, variance per sample {:.4e}, {:.1} lookups and {:.2} us per path",
                n.mean,
                n.se,
                n.variance,
                n.lookups,
                n.secs * 1e6
            );
        }
        eprintln!(
            "{name}: at equal noise the majorant grid takes 1/{:.2} of the time (variance ratio {:.3}, time ratio {:.3}); means differ by {:.1} standard errors",
            (old.secs * old.variance) / (new.secs * new.variance),
            new.variance / old.variance,
            new.secs / old.secs,
            (new.mean - old.mean).abs() / (old.se * old.se + new.se * new.se).sqrt()
        );
        let mut group = c.benchmark_group(format!("reference_full_transport/{name}"));
        group.sample_size(10);
        group.throughput(Throughput::Elements((SIDE * SIDE) as u64));
        for (label, tracking) in [("global", Tracking::Global), ("majorant_grid", Tracking::MajorantGrid)] {
            group.bench_function(label, |b| {
                let mut stats = Stats::default();
                let mut rng = Pcg32::new(7, 7);
                b.iter(|| {
                    let mut sum = Rgb::ZERO;
                    for y in 0..SIDE {
                        for x in 0..SIDE {
                            sum += sample(scene, x, y, &mut rng, &mut stats, tracking);
                        }
                    }
                    black_box(sum)
                })
            });
        }
        group.finish();
    }
}

criterion_group!(benches, bench_reference);
criterion_main!(benches);
