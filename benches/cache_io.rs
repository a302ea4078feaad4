//! Loading a large cache file vs reading its bytes (the speed limit), and bake throughput.
//! Run: `cargo bench --bench cache_io`.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use glam::Vec3;
use std::hint::black_box;

use translucent::field::grid::bake::bake;
use translucent::field::grid::file::{read_grid, write_grid};
use translucent::field::grid::CacheKey;
use translucent::geometry::Aabb;

fn bench(c: &mut Criterion) {
    let bounds = Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0));
    let ball = |b: &Aabb| Vec3::ZERO.clamp(b.min, b.max).length() <= 1.0;
    // A smooth but everywhere-varying field: every needed brick is allocated.
    let f = |p: Vec3| 1.0 + 0.5 * (5.0 * p.x).sin() * (3.0 * p.y).cos() + 0.1 * p.z;
    let (grid, _) = bake::<f32>(&bounds, 2.0 / 320.0, 0.0, f, ball, None).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("big.tcache");
    let bytes = write_grid(&path, &grid, &CacheKey::default()).unwrap();
    eprintln!(
        "cache file: {} bytes, {} allocated bricks",
        bytes,
        grid.allocated_bricks()
    );

    let mut g = c.benchmark_group("cache_load");
    g.throughput(Throughput::Bytes(bytes));
    g.sample_size(10);
    g.bench_function("read_grid", |b| b.iter(|| black_box(read_grid::<f32>(&path).unwrap())));
    g.bench_function("fs_read_bytes", |b| b.iter(|| black_box(std::fs::read(&path).unwrap())));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
