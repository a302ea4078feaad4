//! One density lookup: procedural fbm (6 octaves) vs the baked sparse grid (trilinear) vs a
//! dense 3D array (trilinear, the speed limit of a lookup), over the same random points inside
//! the default scene's sphere; and one step of a shadow march (`ScalarField::sum_along`):
//! fbm vs the grid's scalar loop vs its 8-lane kernel. Run: `cargo bench --bench field_lookup`.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use glam::Vec3;
use std::hint::black_box;

use translucent::field::grid::bake::{bake, index_range};
use translucent::field::grid::{DenseGrid, GridTransform};
use translucent::field::{DensityField, ScalarField};
use translucent::geometry::sphere::Sphere;
use translucent::geometry::{Aabb, Ray};
use translucent::sampling::Pcg32;
use translucent::scene::{parse_scene, DEFAULT_SCENE};

fn points(n: usize) -> Vec<Vec3> {
    let mut rng = Pcg32::new(7, 0);
    let mut v = Vec::with_capacity(n);
    while v.len() < n {
        let p = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 2.0 - 1.0;
        if p.length() < 1.0 {
            v.push(p);
        }
    }
    v
}

/// Points along 64 random chords of the sphere, 64 steps each: the access pattern of a march.
fn ray_points() -> Vec<Vec3> {
    let mut rng = Pcg32::new(3, 0);
    let mut v = Vec::with_capacity(4096);
    for _ in 0..64 {
        let a = random_unit(&mut rng);
        let b = random_unit(&mut rng);
        for k in 0..64 {
            v.push(a.lerp(b, (k as f32 + 0.5) / 64.0) * 0.999);
        }
    }
    v
}

fn random_unit(rng: &mut Pcg32) -> Vec3 {
    loop {
        let p = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 2.0 - 1.0;
        let l = p.length();
        if l > 1e-3 && l < 1.0 {
            return p / l;
        }
    }
}

fn sum_over<F: ScalarField>(f: &F, pts: &[Vec3]) -> f32 {
    pts.iter().map(|p| f.eval(*p)).sum()
}

fn lookups(c: &mut Criterion) {
    let scene = parse_scene("default", DEFAULT_SCENE).unwrap().scene;
    let m = scene.objects()[0].medium().unwrap();
    let DensityField::Fbm(fbm) = m.density() else {
        panic!("default scene has an fbm density")
    };
    let bounds = Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0));
    let h = 2.0 / translucent::scene::DEFAULT_CACHE_RESOLUTION as f32;
    let ball = |b: &Aabb| Vec3::ZERO.clamp(b.min, b.max).length() <= 1.0;
    let (sparse, _) = bake::<f32>(&bounds, h, 0.0, |p| fbm.eval(p), ball, None).unwrap();
    let (lo, dims) = index_range(&bounds, h);
    let dense = DenseGrid::from_fn(GridTransform::uniform(h), lo, dims, 0.0, |p| fbm.eval(p));
    for (name, pts) in [("random_points", points(4096)), ("along_rays", ray_points())] {
        group(c, name, &pts, fbm, &sparse, &dense);
    }
    march(c, fbm, &sparse);
}

/// Shadow rays as the default scene's march makes them: from points along view chords of the
/// sphere toward its key light, to the sphere's boundary, 100 steps each.
fn shadow_rays() -> Vec<(Vec3, Vec3, f32)> {
    let light = Vec3::new(-3.0, 3.0, 4.0);
    let mut rng = Pcg32::new(5, 0);
    let ball = Sphere {
        centre: Vec3::ZERO,
        radius: 1.0,
    };
    let mut rays = Vec::new();
    for _ in 0..8 {
        let a = random_unit(&mut rng) * 0.99;
        let b = random_unit(&mut rng) * 0.99;
        for k in 0..64 {
            let x = a.lerp(b, (k as f32 + 0.5) / 64.0);
            let dir = (light - x).normalize();
            let exit = ball
                .intersect(&Ray::new(x, dir), 0.0, f32::INFINITY)
                .expect("x is inside");
            rays.push((x, dir, exit));
        }
    }
    rays
}

const MARCH_STEPS: u32 = 100;

fn march(c: &mut Criterion, fbm: &translucent::field::FbmDensity, sparse: &translucent::field::grid::SparseGrid<f32>) {
    let rays = shadow_rays();
    let mut g = c.benchmark_group("density_march_step");
    g.throughput(Throughput::Elements(rays.len() as u64 * MARCH_STEPS as u64));
    let run = |f: &dyn Fn(Vec3, Vec3, f32) -> f32| {
        let mut rng = Pcg32::new(1, 1);
        let mut s = 0.0;
        for &(x, dir, len) in black_box(&rays) {
            s += f(x, dir * (len / MARCH_STEPS as f32), rng.next_f32());
        }
        s
    };
    g.bench_function(BenchmarkId::new("fbm_procedural", "6_octaves"), |b| {
        b.iter(|| run(&|o, step, u| fbm.sum_along(o, step, u, MARCH_STEPS, f32::INFINITY).0))
    });
    g.bench_function(BenchmarkId::new("sparse_grid", "scalar"), |b| {
        b.iter(|| run(&|o, step, u| sparse.march_sum_with(o, step, u, MARCH_STEPS, f32::INFINITY, false).0))
    });
    g.bench_function(BenchmarkId::new("sparse_grid", "8_lanes"), |b| {
        b.iter(|| run(&|o, step, u| sparse.march_sum_with(o, step, u, MARCH_STEPS, f32::INFINITY, true).0))
    });
    g.finish();
}

fn group(
    c: &mut Criterion,
    name: &str,
    pts: &[Vec3],
    fbm: &translucent::field::FbmDensity,
    sparse: &translucent::field::grid::SparseGrid<f32>,
    dense: &DenseGrid,
) {
    let mut g = c.benchmark_group(format!("density_lookup_{name}"));
    g.throughput(Throughput::Elements(pts.len() as u64));
    g.bench_function(BenchmarkId::new("fbm_procedural", "6_octaves"), |b| {
        b.iter(|| sum_over(fbm, black_box(pts)))
    });
    g.bench_function(BenchmarkId::new("sparse_grid", "trilinear"), |b| {
        b.iter(|| sum_over(sparse, black_box(pts)))
    });
    g.bench_function(BenchmarkId::new("dense_array", "trilinear"), |b| {
        b.iter(|| black_box(pts).iter().map(|p| dense.sample(*p)).sum::<f32>())
    });
    g.finish();
}

criterion_group!(benches, lookups);
criterion_main!(benches);
