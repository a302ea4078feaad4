//! Cost of one light sample (`Light::sample`) and one density lookup (`Light::pdf`) per light
//! kind: a point light, a sphere light (cone sampling), a rectangle light in both of its
//! regimes (spherical-rectangle sampling in f64 where it subtends at least 1e-3 sr, 2.5 units
//! away; area sampling below, 60 units away), a constant environment (uniform over the sphere)
//! and lat-long environment maps of 64 x 32 and 2048 x 1024 texels (two binary searches in the
//! piecewise-constant 2D distribution, the direction, the bilinear lookup). These are what each
//! view step of the fast path pays per light before its shadow march.
//!
//! Each iteration draws 1024 samples at fixed points in the unit cube around the origin and
//! fixed sample values (a PCG32 stream).
//!
//! `cargo bench --bench lights -- --warm-up-time 1 --measurement-time 3`

use std::hint::black_box;
use std::sync::Arc;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use glam::{Vec2, Vec3};

use translucent::light::rect::Rect;
use translucent::light::{Environment, Light};
use translucent::sampling::Pcg32;
use translucent::spectrum::Rgb;

/// A sky of `w x h` texels: a gradient, a dark lower half and a bright sun.
fn sky(w: usize, h: usize) -> Environment {
    let mut t: Vec<Rgb> = (0..w * h)
        .map(|k| {
            let (i, j) = (k % w, k / w);
            if j >= h / 2 {
                Rgb::splat(0.02)
            } else {
                Rgb::new(0.3, 0.5, 0.9) * (0.5 + j as f32 / h as f32) + Rgb::splat(0.1 * i as f32 / w as f32)
            }
        })
        .collect();
    t[h / 4 * w + w * 5 / 8] = Rgb::splat(1e4);
    Environment::map(w, h, t, 1.0, 30.0)
}

/// A one-sided 1 x 0.8 rectangle `distance` above the origin, its normal `X x Z = -Y` facing
/// the sample points.
fn rect(distance: f32) -> Light {
    Light::Rect {
        rect: Rect::new(Vec3::new(0.0, distance, 0.0), Vec3::X, Vec3::Z * 0.8, false).unwrap(),
        radiance: Rgb::ONE,
    }
}

fn bench_lights(c: &mut Criterion) {
    let lights = [
        (
            "point",
            Light::Point {
                position: Vec3::new(2.0, 3.0, 3.0),
                intensity: Rgb::splat(10.0),
            },
        ),
        (
            "sphere",
            Light::Sphere {
                centre: Vec3::new(2.0, 3.0, 3.0),
                radius: 0.5,
                radiance: Rgb::splat(10.0),
            },
        ),
        ("rect_spherical", rect(2.5)),
        ("rect_area", rect(60.0)),
        (
            "environment_constant",
            Light::Environment(Arc::new(Environment::constant(Rgb::ONE))),
        ),
        ("environment_map_64x32", Light::Environment(Arc::new(sky(64, 32)))),
        (
            "environment_map_2048x1024",
            Light::Environment(Arc::new(sky(2048, 1024))),
        ),
    ];
    let mut rng = Pcg32::new(1, 2);
    let points: Vec<Vec3> = (0..1024)
        .map(|_| rng.next_vec2().extend(rng.next_f32()) - 0.5)
        .collect();
    let us: Vec<Vec2> = (0..1024).map(|_| rng.next_vec2()).collect();
    let mut group = c.benchmark_group("light_sample");
    group.throughput(Throughput::Elements(1024));
    for (name, light) in &lights {
        group.bench_function(*name, |b| {
            b.iter(|| {
                let mut acc = Rgb::ZERO;
                for (p, u) in points.iter().zip(&us) {
                    if let Some(s) = light.sample(black_box(*p), black_box(*u)) {
                        acc += s.irradiance;
                    }
                }
                acc
            })
        });
    }
    group.finish();
    let mut group = c.benchmark_group("light_pdf");
    group.throughput(Throughput::Elements(1024));
    let dirs: Vec<Vec3> = us
        .iter()
        .map(|u| {
            let z = 1.0 - 2.0 * u.x;
            let r = (1.0 - z * z).max(0.0).sqrt();
            let phi = 2.0 * std::f32::consts::PI * u.y;
            Vec3::new(r * phi.cos(), r * phi.sin(), z)
        })
        .collect();
    for (name, light) in &lights[1..] {
        group.bench_function(*name, |b| {
            b.iter(|| {
                let mut acc = 0.0f32;
                for (p, d) in points.iter().zip(&dirs) {
                    acc += light.pdf(black_box(*p), black_box(*d));
                }
                acc
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_lights);
criterion_main!(benches);
