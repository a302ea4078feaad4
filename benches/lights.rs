//! Cost of one light sample (`Light::sample`) from a shading point, per light type: a point
//! light, a sphere light (cone sampling) and a rectangle light in both of its regimes
//! (spherical-rectangle sampling in f64 where it subtends at least 1e-3 sr, area sampling
//! below). The fast path takes one such sample per light per view step, before the shadow
//! march that dominates a step's cost.
//!
//! 1,024 fixed points inside a unit sphere, each with its own fixed 2D sample, are cycled
//! through; every light sits 2.5 units from the origin (the rectangle far away for the area
//! regime: 60 units).
//!
//! `cargo bench --bench lights -- --warm-up-time 1 --measurement-time 3`

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use glam::{Vec2, Vec3};

use translucent::light::rect::Rect;
use translucent::light::Light;
use translucent::sampling::Pcg32;
use translucent::spectrum::Rgb;

fn points() -> Vec<(Vec3, Vec2)> {
    let mut rng = Pcg32::new(1, 2);
    (0..1024)
        .map(|_| {
            let p = loop {
                let q = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 2.0 - Vec3::ONE;
                if q.length_squared() <= 1.0 {
                    break q;
                }
            };
            (p, rng.next_vec2())
        })
        .collect()
}

fn rect(distance: f32) -> Light {
    Light::Rect {
        rect: Rect::new(Vec3::new(0.0, distance, 0.0), Vec3::X, Vec3::Z * 0.8, false).unwrap(),
        radiance: Rgb::ONE,
    }
}

fn bench(c: &mut Criterion) {
    let pts = points();
    let lights = [
        (
            "point",
            Light::Point {
                position: Vec3::new(0.0, 2.5, 0.0),
                intensity: Rgb::ONE,
            },
        ),
        (
            "sphere",
            Light::Sphere {
                centre: Vec3::new(0.0, 2.5, 0.0),
                radius: 0.5,
                radiance: Rgb::ONE,
            },
        ),
        ("rect_spherical", rect(2.5)),
        ("rect_area", rect(60.0)),
    ];
    let mut g = c.benchmark_group("light_sample");
    for (name, light) in &lights {
        let mut i = 0usize;
        g.bench_function(*name, |b| {
            b.iter(|| {
                let (p, u) = pts[i & 1023];
                i += 1;
                black_box(light.sample(black_box(p), black_box(u)))
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
