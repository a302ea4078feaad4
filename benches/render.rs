//! Time per shaded point of the default scene at the paper's settings: 100 view steps, 100
//! shadow steps, 3 point lights, fbm density and fbm colour function. This is the baseline
//! that the density cache must beat.
//!
//! A *shaded point* is one refracted view segment marched through the medium
//! (`integrator::single_scatter`), set up exactly as the camera-path driver does it: a fixed
//! grid of camera rays that hit the sphere, Fresnel-refracted at the entry point, marched to
//! their exact exit. Before timing, the bench counts the density evaluations per shaded point
//! and checks them against the paper's count (30,000 = 100 view steps x 100 shadow steps x 3
//! lights), which is ours plus the 100 view samples and the entry sample: 30,101.
//!
//! `trace/camera_ray` times whole camera samples (Fresnel split, highlights, the march, the
//! exit continuation) for comparison.
//!
//!   cargo bench --bench render -- --warm-up-time 1 --measurement-time 5

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use glam::Vec2;
use translucent::geometry::ray::offset_origin;
use translucent::geometry::Ray;
use translucent::integrator::single_scatter::{single_scatter, ViewSegment};
use translucent::integrator::Context;
use translucent::medium::fresnel::refract;
use translucent::prepare::Prepared;
use translucent::sampling::Pcg32;
use translucent::scene::{parse_scene, Scene, StepRule, DEFAULT_SCENE};
use translucent::spectrum::Rgb;
use translucent::stats::Stats;
use translucent::with_fields;

/// Grid of camera rays per image side; those that hit the sphere are kept.
const GRID: u32 = 6;

fn paper_scene() -> Scene {
    let mut scene = parse_scene("default.toml", DEFAULT_SCENE).unwrap().scene;
    scene.settings.view = StepRule::Count(100);
    scene.settings.shadow = StepRule::Count(100);
    assert_eq!(scene.lights.len(), 3, "the paper's set-up has three lights");
    scene
}

/// Camera rays on a grid and the view segments they start inside the sphere.
fn segments(scene: &Scene) -> (Vec<Ray>, Vec<ViewSegment>) {
    let (mut rays, mut segs) = (Vec::new(), Vec::new());
    let (w, h) = (scene.camera.width, scene.camera.height);
    for j in 0..GRID {
        for i in 0..GRID {
            let x = (2 * i + 1) * w / (2 * GRID);
            let y = (2 * j + 1) * h / (2 * GRID);
            let ray = scene.camera.ray(x, y, Vec2::splat(0.5));
            let Some(hit) = scene.intersect(&ray, 0.0, f32::INFINITY) else {
                continue;
            };
            let Some(m) = scene.objects()[hit.object].medium() else {
                continue;
            };
            let (p, n) = (ray.at(hit.surface.t), hit.surface.n);
            let Some(wt) = refract(ray.d, n, m.eta()) else { continue };
            let start = offset_origin(p, n, wt);
            let inside = Ray::new(start, wt);
            let Some(exit) = scene.objects()[hit.object]
                .shape()
                .intersect(&inside, 0.0, f32::INFINITY)
            else {
                continue;
            };
            rays.push(ray);
            segs.push(ViewSegment {
                object: hit.object,
                start,
                dir: wt,
                length: exit.t,
            });
        }
    }
    (rays, segs)
}

/// Shades every segment with the material's own density and colour fields.
fn shade_all(scene: &Scene, segs: &[ViewSegment], rng: &mut Pcg32, stats: &mut Stats) -> Rgb {
    let mut sum = Rgb::ZERO;
    let ctx = &mut Context::new(scene, rng, stats);
    for seg in segs {
        let m = scene.objects()[seg.object].medium().unwrap();
        sum += with_fields!(m.density(), m.colour(), |d, c| single_scatter(
            ctx,
            m,
            d,
            c,
            seg,
            &[],
            None
        ))
        .radiance;
    }
    sum
}

/// Density evaluations per shaded point, from the render statistics.
fn density_evals_per_point(scene: &Scene, segs: &[ViewSegment]) -> f64 {
    let mut stats = Stats::default();
    shade_all(scene, segs, &mut Pcg32::new(1, 1), &mut stats);
    stats.density_evals as f64 / segs.len() as f64
}

fn bench_render(c: &mut Criterion) {
    let scene = paper_scene();
    let (rays, segs) = segments(&scene);
    assert!(segs.len() >= 16, "too few rays hit the sphere: {}", segs.len());
    let per_point = density_evals_per_point(&scene, &segs);
    eprintln!(
        "default scene, paper's settings: {} shaded points per iteration, {per_point:.0} density evaluations per shaded point",
        segs.len()
    );
    assert_eq!(
        per_point, 30_101.0,
        "100 view steps x (1 + 100 shadow steps x 3 lights) + 1 entry sample"
    );

    let mut group = c.benchmark_group("single_scatter");
    group.sample_size(10);
    group.throughput(Throughput::Elements(segs.len() as u64));
    group.bench_function("default_scene_paper_settings", |b| {
        let mut rng = Pcg32::new(7, 7);
        let mut stats = Stats::default();
        b.iter(|| black_box(shade_all(&scene, black_box(&segs), &mut rng, &mut stats)))
    });
    group.finish();

    let mut group = c.benchmark_group("trace");
    group.sample_size(10);
    group.throughput(Throughput::Elements(rays.len() as u64));
    let prepared = Prepared::procedural(scene.clone());
    group.bench_function("camera_ray", |b| {
        let mut rng = Pcg32::new(9, 9);
        let mut stats = Stats::default();
        b.iter(|| {
            let mut sum = Rgb::ZERO;
            for r in &rays {
                sum += prepared.trace(black_box(r), &mut rng, &mut stats).combined();
            }
            black_box(sum)
        })
    });
    group.finish();
}

criterion_group!(benches, bench_render);
criterion_main!(benches);
