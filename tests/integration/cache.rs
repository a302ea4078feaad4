//! Density cache: cached vs procedural equivalence (fields and renders), counters, stale and
//! corrupt caches, the CLI round trip bake -> render -> compare.
//!
//! Stated bounds (also in docs/density-cache.md):
//! - fbm density of the default scene at the default voxel size (2/192 for the unit sphere),
//!   100,000 random points inside: mean absolute error < 3e-3, max < 2e-2 (density 0.05..1.5);
//!   halving the voxel size divides the mean error by >= 3.
//! - colour: mean absolute error < 2e-3, max < 1e-2 per channel.
//! - default scene, cached vs `--cache off`: relative RMSE < 0.5 %, max relative error < 5 %.

use std::path::Path;

use glam::Vec3;
use translucent::field::grid::bake::bake;
use translucent::geometry::Aabb;
use translucent::image::metrics::compare;
use translucent::prepare::{default_dir, prepare_fields, CacheMode, PrepareOptions, Prepared};
use translucent::render::render;
use translucent::sampling::Pcg32;
use translucent::scene::DEFAULT_CACHE_RESOLUTION as DEFAULT_RESOLUTION;
use translucent::scene::{parse_scene, LoadedScene, StepRule, DEFAULT_SCENE};

fn inside_points(n: usize, seed: u64) -> Vec<Vec3> {
    let mut rng = Pcg32::new(seed, 0);
    let mut v = Vec::with_capacity(n);
    while v.len() < n {
        let p = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 2.0 - 1.0;
        if p.length() < 1.0 {
            v.push(p);
        }
    }
    v
}

fn ball(b: &Aabb) -> bool {
    Vec3::ZERO.clamp(b.min, b.max).length() <= 1.0
}

fn default_scene() -> LoadedScene {
    parse_scene("default.toml", DEFAULT_SCENE).unwrap()
}

/// Mean and max absolute error of a density baked at voxel size `h` (unit sphere).
fn density_errors(h: f32) -> (f64, f32) {
    let s = default_scene().scene;
    let m = s.objects()[0].medium().unwrap();
    let bounds = Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0));
    let (g, _) = bake::<f32>(&bounds, h, 0.0, |p| m.density().eval(p), ball, None).unwrap();
    let (mut sum, mut max) = (0.0f64, 0.0f32);
    let pts = inside_points(100_000, 9);
    for p in &pts {
        let e = (g.sample(*p) - m.density().eval(*p)).abs();
        sum += e as f64;
        max = max.max(e);
    }
    (sum / pts.len() as f64, max)
}

#[test]
fn fbm_density_error_is_bounded_and_second_order() {
    let h = 2.0 / DEFAULT_RESOLUTION as f32;
    let (mean, max) = density_errors(h);
    assert!(
        mean < 3e-3 && max < 2e-2,
        "default voxel size: mean {mean:.3e}, max {max:.3e}"
    );
    let (mean_half, _) = density_errors(h / 2.0);
    assert!(
        mean / mean_half >= 3.0,
        "halving the voxel size: {mean:.3e} -> {mean_half:.3e}"
    );
}

#[test]
fn colour_cache_matches_the_procedural_colour() {
    let s = default_scene().scene;
    let m = s.objects()[0].medium().unwrap();
    let bounds = Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0));
    let h = 2.0 / DEFAULT_RESOLUTION as f32;
    let (g, _) = bake::<[f32; 3]>(&bounds, h, Vec3::ONE, |p| m.colour().eval(p), ball, None).unwrap();
    let (mut sum, mut max) = (0.0f64, 0.0f32);
    let pts = inside_points(100_000, 4);
    for p in &pts {
        let e = (g.sample(*p) - m.colour().eval(*p)).abs();
        sum += e.element_sum() as f64 / 3.0;
        max = max.max(e.max_element());
    }
    let mean = sum / pts.len() as f64;
    assert!(mean < 2e-3 && max < 1e-2, "colour: mean {mean:.3e}, max {max:.3e}");
}

/// The default scene at a small size with fewer steps (the equivalence is about the fields).
fn small_default() -> LoadedScene {
    let mut l = default_scene();
    l.scene.camera = translucent::camera::Camera::new(Vec3::new(0.0, 0.4, 5.0), Vec3::ZERO, Vec3::Y, 30.0, 48, 48);
    l.scene.settings.view = StepRule::Count(24);
    l.scene.settings.shadow = StepRule::Count(24);
    l
}

#[test]
fn cached_render_agrees_with_procedural_and_makes_no_noise_evaluations() {
    let dir = tempfile::tempdir().unwrap();
    let procedural = small_default();
    let reference = render(&Prepared::procedural(procedural.scene.clone()), None);
    assert!(reference.stats.noise_evals > 0 && reference.stats.cache_lookups == 0);

    let mut cached = small_default();
    let opts = PrepareOptions {
        cache: CacheMode::Dir(dir.path().to_path_buf()),
        force_bake: false,
        ..Default::default()
    };
    let reports = prepare_fields(&mut cached.scene, &opts).unwrap();
    assert_eq!(reports.len(), 2, "density and colour are baked");
    assert!(reports.iter().all(|r| r.baked.is_some()));
    let out = render(&Prepared::procedural(cached.scene.clone()), None);
    assert_eq!(out.stats.noise_evals, 0, "a cached render evaluates no noise");
    assert_eq!(out.stats.cache_lookups, reference.stats.noise_evals);
    for layer in ["", "single"] {
        let e = compare(out.film.layer(layer).unwrap(), reference.film.layer(layer).unwrap());
        assert!(
            e.relative_rmse < 0.005,
            "layer {layer:?}: relative RMSE {:.4} %",
            e.relative_rmse * 100.0
        );
        assert!(
            e.max_rel < 0.05,
            "layer {layer:?}: max relative error {:.3} %",
            e.max_rel * 100.0
        );
    }

    // A second apply reuses the files.
    let mut again = small_default();
    let reports = prepare_fields(&mut again.scene, &opts).unwrap();
    assert!(reports.iter().all(|r| r.baked.is_none()));
}

#[test]
fn auto_rebakes_a_corrupt_cache_and_says_why() {
    let dir = tempfile::tempdir().unwrap();
    let opts = PrepareOptions {
        cache: CacheMode::Dir(dir.path().to_path_buf()),
        force_bake: false,
        ..Default::default()
    };
    let mut s = small_default();
    s.scene.settings.cache.grid = translucent::scene::CacheGrid::Resolution(32);
    let reports = prepare_fields(&mut s.scene, &opts).unwrap();
    let path = reports[0].path.clone();
    let mut bytes = std::fs::read(&path).unwrap();
    let n = bytes.len();
    bytes[n - 100] ^= 1;
    std::fs::write(&path, bytes).unwrap();
    let mut s2 = small_default();
    s2.scene.settings.cache.grid = translucent::scene::CacheGrid::Resolution(32);
    let reports = prepare_fields(&mut s2.scene, &opts).unwrap();
    let r = &reports[0];
    assert!(r.baked.is_some());
    assert!(
        r.rebake_reason.as_deref().unwrap().contains("checksum"),
        "{:?}",
        r.rebake_reason
    );
}

/// Issue 12, item 1: a 2-byte edit of a cache header (the origin) rendered a 17 % wrong image
/// in auto mode without a word. Now auto mode re-bakes it saying why, and a scene naming the
/// file explicitly is refused.
#[test]
fn a_header_edit_is_rebaked_in_auto_mode_and_refused_when_named() {
    let dir = tempfile::tempdir().unwrap();
    let opts = PrepareOptions {
        cache: CacheMode::Dir(dir.path().to_path_buf()),
        force_bake: false,
        ..Default::default()
    };
    let mut s = small_default();
    s.scene.settings.cache.grid = translucent::scene::CacheGrid::Resolution(32);
    let reports = prepare_fields(&mut s.scene, &opts).unwrap();
    let r = reports.iter().find(|r| r.role.name() == "density").unwrap();
    let path = r.path.clone();
    let mut bytes = std::fs::read(&path).unwrap();
    let at = bytes.windows(10).position(|w| w == b"origin = [").unwrap() + 10;
    // Two bytes: a baked grid's origin x "0.0" becomes "1.5", still valid TOML.
    assert_eq!(&bytes[at..at + 3], b"0.0");
    bytes[at] = b'1';
    bytes[at + 2] = b'5';
    std::fs::write(&path, &bytes).unwrap();

    let src = DEFAULT_SCENE
        .replace(
            "octaves = 6,",
            &format!("octaves = 6, cache = {:?},", path.display().to_string()),
        )
        .replace("[render]", "[render]\ncache_resolution = 32");
    let mut named = parse_scene("named.toml", &src).unwrap();
    let err = format!("{:#}", prepare_fields(&mut named.scene, &opts).unwrap_err());
    assert!(
        err.contains("materials.wax.density.cache") && err.contains("header checksum"),
        "{err}"
    );

    let mut s2 = small_default();
    s2.scene.settings.cache.grid = translucent::scene::CacheGrid::Resolution(32);
    let reports = prepare_fields(&mut s2.scene, &opts).unwrap();
    let r = reports.iter().find(|r| r.role.name() == "density").unwrap();
    assert!(r.baked.is_some());
    let why = r.rebake_reason.as_deref().unwrap_or_default();
    assert!(why.contains("header checksum"), "{why}");
}

/// Issue 12, item 7: two renders in auto mode on the same new cache folder both baked
/// everything. With the per-key lock the second waits and loads the first one's files.
#[test]
fn concurrent_prepares_bake_each_cache_once() {
    let dir = tempfile::tempdir().unwrap();
    let opts = PrepareOptions {
        cache: CacheMode::Dir(dir.path().to_path_buf()),
        force_bake: false,
        ..Default::default()
    };
    let baked: Vec<usize> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..2)
            .map(|_| {
                scope.spawn(|| {
                    let mut s = small_default();
                    s.scene.settings.cache.grid = translucent::scene::CacheGrid::Resolution(32);
                    let reports = prepare_fields(&mut s.scene, &opts).unwrap();
                    reports.iter().filter(|r| r.baked.is_some()).count()
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    // Two fields (density, colour), each baked by exactly one of the two.
    assert_eq!(baked.iter().sum::<usize>(), 2, "{baked:?}");
    let temporaries = std::fs::read_dir(dir.path())
        .unwrap()
        .filter(|e| e.as_ref().unwrap().file_name().to_string_lossy().contains(".tmp."))
        .count();
    assert_eq!(temporaries, 0);
}

#[test]
fn an_explicit_cache_with_other_parameters_is_an_error_naming_the_parameter() {
    let dir = tempfile::tempdir().unwrap();
    // Bake for the default scene at a coarse resolution.
    let bake_opts = PrepareOptions {
        cache: CacheMode::Dir(dir.path().to_path_buf()),
        force_bake: true,
        ..Default::default()
    };
    let mut s = small_default();
    s.scene.settings.cache.grid = translucent::scene::CacheGrid::Resolution(32);
    let reports = prepare_fields(&mut s.scene, &bake_opts).unwrap();
    let density_file = reports
        .iter()
        .find(|r| r.role.name() == "density")
        .unwrap()
        .path
        .clone();
    // A scene naming that file but with other octaves.
    let src = DEFAULT_SCENE
        .replace(
            "octaves = 6,",
            &format!("octaves = 5, cache = {:?},", density_file.display().to_string()),
        )
        .replace("[render]", "[render]\ncache_resolution = 32");
    let mut l = parse_scene("stale.toml", &src).unwrap();
    let opts = PrepareOptions {
        cache: CacheMode::Dir(dir.path().to_path_buf()),
        force_bake: false,
        ..Default::default()
    };
    let err = format!("{:#}", prepare_fields(&mut l.scene, &opts).unwrap_err());
    assert!(
        err.contains("density.octaves") && err.contains("scene has 5") && err.contains("cache has 6"),
        "{err}"
    );
    assert!(err.contains("materials.wax.density.cache"), "{err}");
}

/// [`crate::util::run`]'s result as (success, standard output, standard error).
fn run(dir: &Path, args: &[&str]) -> (bool, String, String) {
    let out = crate::util::run(dir, args);
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn cli_bake_render_compare_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let scene = DEFAULT_SCENE
        .replace("resolution = [256, 256]", "resolution = [24, 24]")
        .replace("view_steps = 100", "view_steps = 12")
        .replace("shadow_steps = 100", "shadow_steps = 12");
    std::fs::write(dir.path().join("s.toml"), scene).unwrap();
    let (ok, out, err) = run(
        dir.path(),
        &["bake", "s.toml", "-o", "caches", "--resolution", "48", "-q"],
    );
    assert!(ok, "{err}");
    assert!(
        out.contains("bricks") && out.contains("on disk") && out.contains("voxels/s"),
        "{out}"
    );
    let (ok, _, err) = run(
        dir.path(),
        &["render", "s.toml", "-o", "off.exr", "--cache", "off", "-q"],
    );
    assert!(ok, "{err}");
    assert!(err.contains(" 0 cache lookups"), "{err}");
    let (ok, _, err) = run(
        dir.path(),
        &[
            "render",
            "s.toml",
            "-o",
            "on.exr",
            "--cache",
            "caches",
            "--cache-resolution",
            "48",
            "-q",
        ],
    );
    assert!(ok, "{err}");
    assert!(
        err.contains("(0 noise evaluations,") && err.contains("from caches"),
        "{err}"
    );
    let (ok, out, err) = run(dir.path(), &["compare", "on.exr", "off.exr", "--heatmap", "diff.png"]);
    assert!(ok, "{err}");
    assert!(out.contains("relative rmse") && out.contains("psnr"), "{out}");
    assert!(dir.path().join("diff.png").exists());
    // auto with no cache folder bakes into ./translucent-cache (or $TRANSLUCENT_CACHE_DIR).
    let (ok, _, err) = run(
        dir.path(),
        &["render", "s.toml", "-o", "auto.exr", "--cache-resolution", "16", "-q"],
    );
    assert!(ok, "{err}");
    assert!(err.contains("baked density"), "{err}");
    let _ = default_dir();
}

/// Issue 16: the advice of a stale named cache ("re-bake it with `translucent bake`") works:
/// `bake` writes the file the scene names, after which the render reads it; `--cache off` is
/// procedural for named caches too.
#[test]
fn bake_rewrites_a_named_cache_and_off_ignores_it() {
    let dir = tempfile::tempdir().unwrap();
    let small = |octaves: u32| {
        DEFAULT_SCENE
            .replace("resolution = [256, 256]", "resolution = [12, 12]")
            .replace("view_steps = 100", "view_steps = 8")
            .replace("shadow_steps = 100", "shadow_steps = 8")
            .replace("octaves = 6,", &format!("octaves = {octaves}, cache = \"wax.tcache\","))
            .replace("[render]", "[render]\ncache_resolution = 16")
    };
    let named = dir.path().join("wax.tcache");
    std::fs::write(dir.path().join("s.toml"), small(6)).unwrap();
    let bake = ["bake", "s.toml", "-o", "caches", "-q", "--no-light-cache"];
    let (ok, out, err) = run(dir.path(), &bake);
    assert!(ok, "{err}");
    assert!(named.exists() && out.contains("wax.tcache"), "{out}");
    let render = ["render", "s.toml", "-o", "a.exr", "-q", "--light-cache", "off"];
    let (ok, _, err) = run(dir.path(), &render);
    assert!(ok && err.contains("(0 noise evaluations,"), "{err}");
    // Other parameters: the render refuses the file and says what to run; that command works.
    std::fs::write(dir.path().join("s.toml"), small(5)).unwrap();
    let (ok, _, err) = run(dir.path(), &render);
    assert!(
        !ok && err.contains("density.octaves") && err.contains("translucent bake"),
        "{err}"
    );
    let before = std::fs::read(&named).unwrap();
    let (ok, _, err) = run(dir.path(), &bake);
    assert!(ok, "{err}");
    assert_ne!(std::fs::read(&named).unwrap(), before, "bake left the named file stale");
    let (ok, _, err) = run(dir.path(), &render);
    assert!(ok && err.contains("(0 noise evaluations,"), "{err}");
    // `--cache off`: procedural, even with a named file that is not a cache at all.
    std::fs::write(&named, b"not a cache").unwrap();
    let off = [
        "render",
        "s.toml",
        "-o",
        "b.exr",
        "-q",
        "--cache",
        "off",
        "--light-cache",
        "off",
    ];
    let (ok, _, err) = run(dir.path(), &off);
    assert!(ok && err.contains(" 0 cache lookups"), "{err}");
    // The VDB export keeps the named file (it is what renders read).
    let (ok, _, err) = run(dir.path(), &["bake", "s.toml", "-o", "vdb", "-q", "--format", "vdb"]);
    assert!(ok, "{err}");
    assert!(named.exists());
}
