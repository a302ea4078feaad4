//! Cost of the dipole's multiple-scattering sum at one shaded point: the hierarchical octree
//! evaluation (Jensen and Buhler 2002) against the brute-force sum over every irradiance
//! point, for 1k, 10k and 100k points.
//!
//! The points lie on a unit sphere (spherical Fibonacci lattice, as the renderer places them),
//! lit by a distant light along -z with Fresnel transmission; the medium is Jensen 2001's skin1
//! at 10 mm per scene unit. Each iteration evaluates one surface point, cycling through 256
//! fixed points over the sphere; the threshold is the renderer's default `dipole_epsilon`.
//!
//! The `profile_eval` group (issue 29) times one profile evaluation `Rd(r^2)` (all three
//! channels) of the dipole against the tabulated profile of the same skin1 coefficients,
//! cycling through 1024 squared distances spread geometrically over the distances the sum sees;
//! `dipole_sum/*_tabulated` is the hierarchical and brute-force sum with the tabulated profile;
//! `profile_eval/burley` and `dipole_sum/hierarchical_burley` are the same with Burley's
//! normalized diffusion (`medium::burley`, not disc-averaged);
//! `profile_eval/tabulated_sample_radius` draws one distance by the table's CDF
//! (`medium::profile_sampling`, cycling through the channels); `profile_eval/tabulated_shaped`
//! builds the kernel shaped by each radius's exit distribution at one exit cosine
//! (`TabulatedProfile::shaped`, table format 3), which each shaded point pays once before its
//! sum.
//!
//! The `profile_build` group (issue 27) times building one profile from coefficients, what
//! each shaded point of an object whose density or colour varies pays before its sum (the
//! exit point's profile): `Dipole::new` and `TabulatedProfile::new` of skin1's coefficients
//! at a density cycling through 64 values.
//!
//! `cargo bench --bench dipole -- --warm-up-time 1 --measurement-time 3`

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use glam::Vec3;

use translucent::integrator::dipole_points::fibonacci_directions;
use translucent::integrator::octree::{Octree, SamplePoint};
use translucent::medium::burley::Burley;
use translucent::medium::dipole::Dipole;
use translucent::medium::fresnel::fr_dielectric;
use translucent::medium::presets;
use translucent::medium::profile_sampling::RadiusSampler;
use translucent::medium::tabulated_profile::TabulatedProfile;
use translucent::spectrum::Rgb;

fn cloud(n: u32) -> Octree {
    let area = 4.0 * std::f32::consts::PI / n as f32;
    let points = fibonacci_directions(n)
        .map(|d| {
            let cos = d.z.max(0.0);
            let e = Rgb::ONE * cos * (1.0 - fr_dielectric(cos, 1.3));
            SamplePoint {
                p: d,
                area,
                power: e * area,
            }
        })
        .collect();
    Octree::new(points)
}

fn bench(c: &mut Criterion) {
    let skin = presets::find("skin1").expect("skin1 preset");
    let (sigma_a, sigma_s) = skin.coefficients(10.0, 0.0);
    let rd = Dipole::new(sigma_a, sigma_s, 0.0, skin.eta);
    let tab = TabulatedProfile::new(sigma_a, sigma_s, 0.0, skin.eta).expect("skin's eta 1.3 is tabulated");
    let burley = Burley::new(sigma_a, sigma_s, 0.0, skin.eta).expect("skin's eta 1.3 is tabulated");
    let epsilon = 0.05;
    let r2s: Vec<f32> = (0..1024).map(|k| 1e-6 * 1e7f32.powf(k as f32 / 1023.0)).collect();
    let mut eval = c.benchmark_group("profile_eval");
    eval.bench_function("dipole", |b| {
        let mut i = 0;
        b.iter(|| {
            i = (i + 1) % r2s.len();
            black_box(rd.rd_squared(black_box(r2s[i])))
        })
    });
    eval.bench_function("tabulated", |b| {
        let mut i = 0;
        b.iter(|| {
            i = (i + 1) % r2s.len();
            black_box(tab.rd_squared(black_box(r2s[i])))
        })
    });
    // The kernel shaped by the exit distribution of each radius at one exit cosine (table
    // format 3): once per shaded point, before the sum.
    eval.bench_function("tabulated_shaped", |b| {
        let mut i = 0u32;
        b.iter(|| {
            i = (i + 1) % 64;
            black_box(tab.shaped(black_box(i as f32 / 63.0)))
        })
    });
    eval.bench_function("burley", |b| {
        let mut i = 0;
        b.iter(|| {
            i = (i + 1) % r2s.len();
            black_box(burley.rd_squared(black_box(r2s[i])))
        })
    });
    // Drawing one distance by the table's CDF (issue 29, the probe estimator's step).
    let sampler = RadiusSampler::new(&tab);
    eval.bench_function("tabulated_sample_radius", |b| {
        let mut i = 0u32;
        b.iter(|| {
            i = i.wrapping_add(1);
            let u = (i.wrapping_mul(2654435761) >> 8) as f32 / (1u32 << 24) as f32;
            black_box(sampler.sample(black_box((i % 3) as usize), black_box(u)))
        })
    });
    eval.finish();
    let densities: Vec<f32> = (0..64).map(|k| 0.5 + k as f32 / 32.0).collect();
    let mut build = c.benchmark_group("profile_build");
    build.bench_function("dipole", |b| {
        let mut i = 0;
        b.iter(|| {
            i = (i + 1) % densities.len();
            let d = black_box(densities[i]);
            black_box(Dipole::new(sigma_a * d, sigma_s * d, 0.0, skin.eta))
        })
    });
    build.bench_function("tabulated", |b| {
        let mut i = 0;
        b.iter(|| {
            i = (i + 1) % densities.len();
            let d = black_box(densities[i]);
            black_box(TabulatedProfile::new(sigma_a * d, sigma_s * d, 0.0, skin.eta).unwrap())
        })
    });
    build.finish();
    let queries: Vec<Vec3> = fibonacci_directions(256).collect();
    let mut group = c.benchmark_group("dipole_sum");
    for n in [1_000u32, 10_000, 100_000] {
        let tree = cloud(n);
        group.bench_with_input(BenchmarkId::new("hierarchical", n), &tree, |b, tree| {
            let mut i = 0;
            b.iter(|| {
                i = (i + 1) % queries.len();
                black_box(tree.radiant_exitance(black_box(queries[i]), &rd, epsilon))
            })
        });
        group.bench_with_input(BenchmarkId::new("brute_force", n), &tree, |b, tree| {
            let mut i = 0;
            b.iter(|| {
                i = (i + 1) % queries.len();
                black_box(tree.radiant_exitance_exact(black_box(queries[i]), &rd))
            })
        });
        group.bench_with_input(BenchmarkId::new("hierarchical_tabulated", n), &tree, |b, tree| {
            let mut i = 0;
            b.iter(|| {
                i = (i + 1) % queries.len();
                black_box(tree.radiant_exitance(black_box(queries[i]), &tab, epsilon))
            })
        });
        group.bench_with_input(BenchmarkId::new("hierarchical_burley", n), &tree, |b, tree| {
            let mut i = 0;
            b.iter(|| {
                i = (i + 1) % queries.len();
                black_box(tree.radiant_exitance(black_box(queries[i]), &burley, epsilon))
            })
        });
        if n <= 10_000 {
            group.bench_with_input(BenchmarkId::new("brute_force_tabulated", n), &tree, |b, tree| {
                let mut i = 0;
                b.iter(|| {
                    i = (i + 1) % queries.len();
                    black_box(tree.radiant_exitance_exact(black_box(queries[i]), &tab))
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
