//! The default scene at the paper's settings (100 view steps, 100 shadow steps, 3 lights),
//! per shaded point: procedural fbm (`--cache off`), the baked density cache with marched
//! shadow rays (`--light-cache off`), and the density cache with light caches (the default).
//! Run: `cargo bench --bench cache_render`.
//!
//! Group `area_light_sphere`: a translucent fbm sphere (g = 0, its density cache baked) lit by
//! one wide sphere light, 100 view and 100 shadow steps, per shaded point: the light marched
//! with `light_samples` 1 and 4 (`--light-cache off`), and read from its SH light cache (the
//! default, band 3; and band 2 for comparison; the bakes are outside the timing; the straight
//! connection, which the SH cache stores). Run alone:
//! `cargo bench --bench cache_render -- area_light_sphere`.
//!
//! Group `light_path`: the default scene (density cache baked) per shaded point with the
//! straight shadow ray (`light_path = "straight"`) and the exact connection through the
//! boundary (`"exact"`, eta 1.4) at roughness 0 (`exact@0.0`), 0.1 and the scene's 0.25 (the
//! rough connection), each marched (`--light-cache off`) and light-cached (the bakes outside
//! the timing). Run alone: `cargo bench --bench cache_render -- light_path`.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};

use translucent::prepare::{prepare, CacheMode, PrepareOptions, Prepared};
use translucent::scene::{parse_scene, Scene, DEFAULT_SCENE};
use translucent::stats::Stats;

mod common;
use common::{rays, shade_all};

fn bench(c: &mut Criterion) {
    let off = parse_scene("default", DEFAULT_SCENE).unwrap();
    let res =
        std::env::var("BENCH_CACHE_RES").unwrap_or_else(|_| translucent::scene::DEFAULT_CACHE_RESOLUTION.to_string());
    let half = std::env::var("BENCH_CACHE_HALF").is_ok();
    let src = DEFAULT_SCENE.replace(
        "[render]",
        &format!("[render]\ncache_resolution = {res}\ncache_half = {half}"),
    );
    let cached = parse_scene("default", &src).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let opts = PrepareOptions {
        cache: CacheMode::Dir(dir.path().to_path_buf()),
        force_bake: false,
        ..Default::default()
    };
    let lit_scene = cached.scene.clone();
    let cached = prepare(cached.scene, &opts).unwrap();
    let lit_opts = PrepareOptions {
        light_cache: CacheMode::Dir(dir.path().to_path_buf()),
        ..opts
    };
    let lit = prepare(lit_scene, &lit_opts).unwrap();
    let rays = rays(&off.scene, 6);
    let off = Prepared::procedural(off.scene);
    let s_off = shade_all(&off, &rays);
    let s_on = shade_all(&cached, &rays);
    let s_lit = shade_all(&lit, &rays);
    let per = |n: u64, s: &Stats| n as f64 / s.shaded_points as f64;
    eprintln!(
        "shaded points per iteration: {}; field evaluations per shaded point: off {:.0} (noise), cached {:.0} \
         (cache), light-cached {:.0} (cache) + {:.0} light-cache lookups, {} shadow marches",
        s_off.shaded_points,
        per(s_off.noise_evals, &s_off),
        per(s_on.cache_lookups, &s_on),
        per(s_lit.cache_lookups, &s_lit),
        per(s_lit.light_cache_lookups, &s_lit),
        s_lit.shadow_marches
    );
    let mut g = c.benchmark_group("default_scene_paper_settings");
    g.throughput(Throughput::Elements(s_off.shaded_points));
    g.sample_size(10);
    g.bench_function("cache_off_procedural", |b| b.iter(|| shade_all(&off, &rays)));
    g.bench_function("cache_baked", |b| b.iter(|| shade_all(&cached, &rays)));
    g.bench_function("light_cached", |b| b.iter(|| shade_all(&lit, &rays)));
    g.finish();
}

fn bench_light_path(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    // `path` optionally with the boundary's roughness: `exact@0.1` (the scene's own is 0.25).
    let scene = |spec: &str| {
        let (path, roughness) = spec.split_once('@').unwrap_or((spec, "0.25"));
        let src = DEFAULT_SCENE
            .replace("light_path = \"refracted\"", &format!("light_path = \"{path}\""))
            .replace("roughness = 0.25", &format!("roughness = {roughness}"));
        assert!(src.contains(&format!("light_path = \"{path}\"")));
        assert!(src.contains(&format!("roughness = {roughness}")));
        parse_scene("default", &src).unwrap().scene
    };
    let field = PrepareOptions {
        cache: CacheMode::Dir(dir.path().to_path_buf()),
        force_bake: false,
        ..Default::default()
    };
    let lit = PrepareOptions {
        cache: CacheMode::Dir(dir.path().to_path_buf()),
        light_cache: CacheMode::Dir(dir.path().to_path_buf()),
        ..Default::default()
    };
    let rays = rays(&scene("straight"), 6);
    let mut g = c.benchmark_group("light_path");
    g.sample_size(10);
    // The exact connection at a smooth boundary, at roughness 0.1 (the roughest whose delta
    // lights' caches take the lobe's share `Q`) and at the scene's 0.25 (the lobe integrated
    // per voxel, `integrator::rough_lobe_cache`).
    for path in ["straight", "exact@0.0", "exact@0.1", "exact"] {
        let marched = prepare(scene(path), &field).unwrap();
        let cached = prepare(scene(path), &lit).unwrap();
        let points = shade_all(&marched, &rays).shaded_points;
        g.throughput(Throughput::Elements(points));
        g.bench_function(format!("{path}_marched"), |b| b.iter(|| shade_all(&marched, &rays)));
        g.bench_function(format!("{path}_light_cached"), |b| b.iter(|| shade_all(&cached, &rays)));
    }
    g.finish();
}

/// The area-lit sphere of the `area_light_sphere` group with `light_samples = n`.
fn area_scene(n: u32) -> Scene {
    let src = format!(
        "[camera]\nposition = [0, 0, 4]\nlook_at = [0, 0, 0]\nfov = 32\nresolution = [64, 64]\n\
         [render]\nlight_path = \"straight\"\nview_steps = 100\nshadow_steps = 100\nlight_samples = {n}\n\
         [[lights]]\ntype = \"sphere\"\nposition = [0.0, 4.5, 0.0]\nradius = 3.0\nradiance = [0.4, 0.4, 0.4]\n\
         [materials.m]\ntype = \"translucent\"\nsigma_s = [1.5, 1.0, 0.6]\nsigma_a = [0.3, 0.5, 0.9]\ng = 0.0\neta = 1.3\n\
         density = {{ type = \"fbm\", octaves = 6, frequency = 1.5, seed = 7, offset = 0.5, scale = 1.2, min = 0.05, max = 1.5 }}\n\
         [[objects]]\ntype = \"sphere\"\ncentre = [0, 0, 0]\nradius = 1\nmaterial = \"m\"\n"
    );
    parse_scene("area", &src).unwrap().scene
}

fn bench_area_light(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    // Both from the baked density cache, as a render with `--cache auto`.
    let marched = |n| {
        prepare(
            area_scene(n),
            &PrepareOptions {
                cache: CacheMode::Dir(dir.path().to_path_buf()),
                light_cache: CacheMode::Off,
                ..Default::default()
            },
        )
        .unwrap()
    };
    let (m1, m4) = (marched(1), marched(4));
    let sh = prepare(
        area_scene(1),
        &PrepareOptions {
            cache: CacheMode::Dir(dir.path().to_path_buf()),
            light_cache: CacheMode::Dir(dir.path().to_path_buf()),
            ..Default::default()
        },
    )
    .unwrap();
    assert!(
        matches!(
            sh.light_reports()[0].kind,
            translucent::prepare::light_cache::LightCacheKind::Sh { .. }
        ),
        "the wide light over g = 0 gets an SH cache"
    );
    // Band 2 for comparison: the same scene's SH caches at 9 coefficients per channel.
    let band2 = {
        let scene = sh.scene().clone();
        let settings = translucent::integrator::sh_light_cache::ShSettings {
            order: 2,
            ..Default::default()
        };
        let (caches, _) = translucent::prepare::light_cache::apply_with(
            &scene,
            &CacheMode::Dir(dir.path().to_path_buf()),
            false,
            None,
            &settings,
        )
        .unwrap();
        let mut p = Prepared::procedural(scene);
        if let translucent::integrator::Integrator::Fast(f) = p.integrator_mut() {
            f.set_light_caches(caches);
        }
        p
    };
    let rays = rays(&m1.scene().clone(), 16);
    let mut g = c.benchmark_group("area_light_sphere");
    g.throughput(Throughput::Elements(rays.len() as u64));
    g.bench_function("marched_light_samples_1", |b| b.iter(|| shade_all(&m1, &rays)));
    g.bench_function("marched_light_samples_4", |b| b.iter(|| shade_all(&m4, &rays)));
    g.bench_function("sh_cached", |b| b.iter(|| shade_all(&sh, &rays)));
    g.bench_function("sh_cached_band2", |b| b.iter(|| shade_all(&band2, &rays)));
    g.finish();
}

criterion_group!(benches, bench, bench_area_light, bench_light_path);
criterion_main!(benches);
