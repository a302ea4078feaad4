//! The multiple-scattering cache (issue 28) on the VDB cloud of `volumes/cloud_sky.toml`
//! (albedo 0.99, sun and sky): the bake of the cache at the scene's settings (24 voxels
//! across, 128 paths per voxel, band 2; the light caches it reads baked outside the timing),
//! and a shaded point with `multiple_scattering = "cache"` against `"none"` (the same march,
//! light caches on, caches loaded outside the timing): what full transport adds per point.
//! Run: `cargo bench --bench ms_cache`.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};

use translucent::prepare::{ms_cache, prepare, CacheMode, PrepareOptions, Prepared};
use translucent::scene::{parse_scene, Scene};

mod common;
use common::{rays, shade_all};

fn cloud(model: &str) -> Scene {
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/volumes/cloud_sky.toml");
    let src = std::fs::read_to_string(file).unwrap().replace(
        "multiple_scattering = \"cache\"",
        &format!("multiple_scattering = \"{model}\""),
    );
    parse_scene(file, &src).unwrap().scene
}

fn prepared(scene: Scene, dir: &std::path::Path) -> Prepared {
    let opts = PrepareOptions {
        light_cache: CacheMode::Dir(dir.to_path_buf()),
        ..Default::default()
    };
    prepare(scene, &opts).unwrap()
}

fn bench(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    let with = prepared(cloud("cache"), dir.path());
    let without = prepared(cloud("none"), dir.path());
    let r = &with.ms_reports()[0];
    eprintln!(
        "cloud: multiple-scattering cache {} voxels ({} bricks), {:.1} MB in memory, {:.1} MB on disk",
        r.baked.map_or(0, |b| b.evaluations),
        r.allocated_bricks,
        r.memory_bytes as f64 / 1e6,
        r.file_bytes as f64 / 1e6
    );

    let mut g = c.benchmark_group("ms_cache_bake");
    g.sample_size(10);
    let scene = with.scene().clone();
    let (lights, _) =
        translucent::prepare::light_cache::apply(&scene, &CacheMode::Dir(dir.path().to_path_buf()), false, None)
            .unwrap();
    g.bench_function("cloud", |b| {
        b.iter(|| ms_cache::apply(&scene, &lights, &CacheMode::Off, true, None).unwrap())
    });
    g.finish();

    let rays = rays(with.scene(), 12);
    let n = shade_all(&with, &rays).shaded_points;
    let mut g = c.benchmark_group("ms_cache_render");
    g.throughput(Throughput::Elements(n));
    g.bench_function("cloud_single_only", |b| b.iter(|| shade_all(&without, &rays)));
    g.bench_function("cloud_with_cache", |b| b.iter(|| shade_all(&with, &rays)));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
