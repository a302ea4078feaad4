//! The SH light cache of area lights (`integrator::sh_light_cache`): its error against the
//! marched fast path (itself checked against the Monte Carlo reference in `reference.rs`) for
//! a wide and a compact sphere light at g = 0 and g = 0.8, bands 2 and 3; the rule that keeps
//! the inaccurate cases marched; keys, files and the fast path's use of the cache. The SH cache
//! stores the paper's straight connection (and so every index-matched one): the scenes here take
//! `light_path = "straight"`; under the exact connection an area light behind a refractive
//! boundary is marched (`exact_connection.rs`).

use std::path::Path;

use translucent::image::metrics::compare;
use translucent::integrator::sh_light_cache::ShSettings;
use translucent::integrator::{CachedLight, Integrator};
use translucent::medium::sh::cap_truncation_error;
use translucent::prepare::light_cache::{apply_with, LightCacheKind};
use translucent::prepare::{CacheMode, Prepared};
use translucent::render::{render, RenderOutput};
use translucent::scene::{parse_scene, Scene};

/// A wide source: a sphere of radius 3 whose centre is 4.5 above the object's (42 degrees
/// across from the centre, 32 from the far corners of the object's box).
pub(super) const WIDE: &str =
    "[[lights]]\ntype = \"sphere\"\nposition = [0.0, 4.5, 0.0]\nradius = 3.0\nradiance = [0.4, 0.4, 0.4]\n";
/// A compact one: radius 0.2 at 4.3 from the centre (2.7 degrees).
const COMPACT: &str =
    "[[lights]]\ntype = \"sphere\"\nposition = [-2.5, 2.5, 2.5]\nradius = 0.2\npower = [60.0, 60.0, 60.0]\n";

fn scene(light: &str, g: f32, light_samples: u32, spp: u32) -> Scene {
    scene_at(light, g, light_samples, spp, 32)
}

pub(super) fn scene_at(light: &str, g: f32, light_samples: u32, spp: u32, res: u32) -> Scene {
    let src = format!(
        "[camera]\nposition = [0, 0, 4]\nlook_at = [0, 0, 0]\nfov = 32\nresolution = [16, 16]\n\
         [render]\nlight_path = \"straight\"\nseed = 5\nspp = {spp}\nview_step = 0.05\nshadow_step = 0.05\nlight_cache_resolution = {res}\nlight_samples = {light_samples}\n\
         {light}\n[materials.m]\ntype = \"translucent\"\nsigma_s = [1.5, 1.0, 0.6]\nsigma_a = [0.3, 0.5, 0.9]\ng = {g}\neta = 1.3\nroughness = 0.0\n\
         [[objects]]\ntype = \"sphere\"\ncentre = [0, 0, 0]\nradius = 1\nmaterial = \"m\"\n"
    );
    parse_scene("t.toml", &src).unwrap_or_else(|e| panic!("{e}")).scene
}

/// `scene` with the fast integrator reading the light caches `apply_with` makes in `dir`.
pub(super) fn with_sh(scene: Scene, dir: &Path, sh: &ShSettings) -> (Prepared, Vec<LightCacheKind>) {
    let (caches, reports) =
        apply_with(&scene, &CacheMode::Dir(dir.to_path_buf()), false, None, sh).unwrap_or_else(|e| panic!("{e:#}"));
    let mut p = Prepared::procedural(scene);
    if let Integrator::Fast(f) = p.integrator_mut() {
        f.set_light_caches(caches);
    }
    (p, reports.iter().map(|r| r.kind).collect())
}

/// The single layer's error of `test` against `truth`: (|mean difference| / mean, relative
/// RMSE).
pub(super) fn error(test: &RenderOutput, truth: &RenderOutput) -> (f64, f64) {
    let (a, b) = (test.film.layer("single").unwrap(), truth.film.layer("single").unwrap());
    let mean =
        |l: &[translucent::spectrum::Rgb]| l.iter().map(|p| p.element_sum() as f64).sum::<f64>() / l.len() as f64;
    let (ma, mb) = (mean(a), mean(b));
    ((ma - mb).abs() / mb, compare(a, b).relative_rmse)
}

/// Measures the SH cache (forced on for every light) against the marched fast path with 16
/// stratified shadow rays per view step at 16 spp, per source, g and band: the table of
/// docs/light-cache.md. Asserts what the rule relies on: where the rule caches (here g = 0,
/// both sources) the image mean is within 2 % at both bands; a compact source at g = 0.8 is
/// far off at both bands (the truncation's clamped ringing), so the rule keeps it marched.
#[test]
fn sh_cache_error_against_the_marched_path_and_the_rule() {
    let dir = tempfile::tempdir().unwrap();
    // The SH interpolation and truncation themselves: no cell is marched (sh_cache_bias.rs
    // measures the cell estimate).
    let forced = |order| ShSettings {
        order,
        max_error: f32::INFINITY,
        max_cell_error: f32::INFINITY,
        ..ShSettings::default()
    };
    let rule = ShSettings::default();
    let mut table = Vec::new();
    for (name, light) in [("wide", WIDE), ("compact", COMPACT)] {
        for g in [0.0f32, 0.3, 0.8] {
            let truth = render(&Prepared::procedural(scene(light, g, 16, 16)), None);
            let (_, kinds) = with_sh(scene(light, g, 1, 4), dir.path(), &rule);
            let cached = matches!(kinds[..], [LightCacheKind::Sh { .. }]);
            for order in [2u32, 3] {
                let (p, kinds) = with_sh(scene(light, g, 1, 4), dir.path(), &forced(order));
                assert!(matches!(kinds[..], [LightCacheKind::Sh { .. }]), "{kinds:?}");
                let out = render(&p, None);
                assert_eq!(out.stats.shadow_marches, 0, "an SH-cached light marches no shadow ray");
                assert!(out.stats.light_cache_lookups > 0);
                let (mean_err, rmse) = error(&out, &truth);
                eprintln!(
                    "SH cache {name} g {g} band {order}: image mean error {:.2} %, relative RMSE {:.2} % (rule: {})",
                    100.0 * mean_err,
                    100.0 * rmse,
                    if cached { "cached" } else { "marched" }
                );
                if cached {
                    assert!(
                        mean_err < 0.02,
                        "{name} g {g} band {order}: cached with {:.2} % error",
                        100.0 * mean_err
                    );
                }
                table.push((name, g, order, mean_err, cached));
            }
        }
    }
    let find = |n: &str, g: f32, o: u32| *table.iter().find(|r| r.0 == n && r.1 == g && r.2 == o).unwrap();
    // The rule caches both sources in an isotropic medium and neither under g = 0.8.
    for n in ["wide", "compact"] {
        assert!(find(n, 0.0, 3).4, "{n} g 0 should be cached");
        assert!(!find(n, 0.8, 3).4, "{n} g 0.8 should be marched");
    }
    for o in [2, 3] {
        let c = find("compact", 0.8, o);
        assert!(c.3 > 0.05, "compact g 0.8 band {o} should be poor: {c:?}");
    }
}

/// The fast path with the rule's choice renders an SH-cached light from its files: a second
/// prepare loads what the first baked, a changed radiance or band is another key, and the
/// marched light of a forward-scattering medium keeps its shadow rays.
#[test]
fn sh_caches_are_keyed_loaded_and_chosen() {
    let dir = tempfile::tempdir().unwrap();
    let sh = ShSettings::default();
    let (caches, first) = apply_with(
        &scene(WIDE, 0.0, 1, 1),
        &CacheMode::Dir(dir.path().to_path_buf()),
        false,
        None,
        &sh,
    )
    .unwrap();
    assert!(matches!(caches[0][0], Some(CachedLight::Sh(_))));
    let (_, again) = apply_with(
        &scene(WIDE, 0.0, 1, 1),
        &CacheMode::Dir(dir.path().to_path_buf()),
        false,
        None,
        &sh,
    )
    .unwrap();
    assert!(
        first[0].baked.is_some() && again[0].baked.is_none(),
        "loaded, not baked"
    );
    assert_eq!(first[0].path, again[0].path);
    let brighter = WIDE.replace("radiance = [0.4, 0.4, 0.4]", "radiance = [0.5, 0.4, 0.4]");
    let (_, other) = apply_with(
        &scene(&brighter, 0.0, 1, 1),
        &CacheMode::Dir(dir.path().to_path_buf()),
        false,
        None,
        &sh,
    )
    .unwrap();
    assert!(
        other[0].baked.is_some() && other[0].path != first[0].path,
        "the radiance is in the key"
    );
    let band2 = ShSettings { order: 2, ..sh };
    let (_, b2) = apply_with(
        &scene(WIDE, 0.0, 1, 1),
        &CacheMode::Dir(dir.path().to_path_buf()),
        false,
        None,
        &band2,
    )
    .unwrap();
    assert!(b2[0].path != first[0].path, "the band is in the key");
    // Forward scattering: marched, with shadow rays, and the report says why.
    let (p, kinds) = with_sh(scene(WIDE, 0.8, 1, 1), dir.path(), &sh);
    assert!(matches!(kinds[..], [LightCacheKind::Marched { choice: Some(c) }] if c.predicted_error > sh.max_error));
    assert!(render(&p, None).stats.shadow_marches > 0);
}

/// Issue 25, item 12: a bake whose writes fail part-way (a full disk; here a folder in the
/// way of part 5) left the parts written before, a partial set that every later render read,
/// re-baked and failed on. The failed bake leaves no part, and once the obstacle is gone the
/// next render bakes the whole set and the one after loads it.
#[test]
fn a_failed_sh_bake_leaves_no_partial_set_of_parts() {
    let dir = tempfile::tempdir().unwrap();
    let sh = ShSettings::default();
    let mode = CacheMode::Dir(dir.path().to_path_buf());
    let (_, first) = apply_with(&scene(WIDE, 0.0, 1, 1), &mode, false, None, &sh).unwrap();
    let part0 = first[0].path.clone();
    let name = part0.file_name().unwrap().to_string_lossy().into_owned();
    let part = |k: usize| dir.path().join(name.replace("-sh0.", &format!("-sh{k}.")));
    assert!((0..sh.grids()).all(|k| part(k).is_file()));
    for k in 0..sh.grids() {
        std::fs::remove_file(part(k)).unwrap();
    }
    std::fs::create_dir(part(5)).unwrap();
    let parts = || (0..sh.grids()).filter(|&k| part(k).is_file()).count();
    assert!(apply_with(&scene(WIDE, 0.0, 1, 1), &mode, false, None, &sh).is_err());
    assert_eq!(parts(), 0, "a failed bake leaves no part");
    std::fs::remove_dir(part(5)).unwrap();
    let (_, baked) = apply_with(&scene(WIDE, 0.0, 1, 1), &mode, false, None, &sh).unwrap();
    assert!(baked[0].baked.is_some() && parts() == sh.grids());
    let (_, loaded) = apply_with(&scene(WIDE, 0.0, 1, 1), &mode, false, None, &sh).unwrap();
    assert!(loaded[0].baked.is_none());
}

/// `translucent info` says per light and object whether the SH cache serves it or it is
/// marched, with the rule's figures, and shows `light_samples`.
#[test]
fn info_says_what_is_cached_and_what_is_marched() {
    let dir = tempfile::tempdir().unwrap();
    let src = |g: f32| {
        format!(
            "[camera]\nposition = [0, 0, 4]\nlook_at = [0, 0, 0]\nresolution = [8, 8]\n[render]\nlight_path = \"straight\"\nlight_samples = 4\n\
             {WIDE}\n[materials.m]\ntype = \"translucent\"\nsigma_s = [1, 1, 1]\nsigma_a = [0.1, 0.1, 0.1]\ng = {g}\n\
             [[objects]]\ntype = \"sphere\"\nradius = 1\nmaterial = \"m\"\n"
        )
    };
    for (g, want) in [
        (0.0f32, "SH light cache"),
        (0.8, "marched (4 shadow ray(s) per view step)"),
    ] {
        std::fs::write(dir.path().join("s.toml"), src(g)).unwrap();
        let out = crate::util::command(dir.path())
            .args(["info", "s.toml"])
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        assert!(text.contains("light samples        4"), "{text}");
        assert!(text.contains(&format!("object 0, light 0: {want}")), "g {g}: {text}");
        assert!(text.contains("predicted"), "{text}");
    }
}

/// The bake is identical for one and two threads (each voxel's samples are seeded by the key
/// and the voxel), and the projection noise of 64 samples per voxel, measured as the image
/// difference against a 256-sample bake with the same view samples, is small.
#[test]
fn sh_bake_is_thread_independent_and_its_noise_is_small() {
    let bake = |threads: usize, samples: u32| {
        let dir = tempfile::tempdir().unwrap();
        // Resolution 16 keeps the bake quick; its voxels are 0.23 optical depths across, past
        // the rule's bound, which this test does not check: lifted.
        let sh = ShSettings {
            samples,
            max_voxel_optical_depth: f32::INFINITY,
            max_cell_error: f32::INFINITY,
            ..ShSettings::default()
        };
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        let scene = scene_at(WIDE, 0.0, 1, 2, 16);
        let (caches, _) = pool
            .install(|| apply_with(&scene, &CacheMode::Dir(dir.path().to_path_buf()), false, None, &sh))
            .unwrap();
        let Some(CachedLight::Sh(c)) = caches[0][0].clone() else {
            panic!("an SH cache")
        };
        (scene, caches, c)
    };
    let (_, _, one) = bake(1, 64);
    let (scene, caches, two) = bake(2, 64);
    for (a, b) in one.grids().iter().zip(two.grids()) {
        assert!(
            a.data() == b.data() && a.table() == b.table(),
            "bakes differ between thread counts"
        );
    }
    let (_, fine_caches, _) = bake(2, 256);
    let image = |caches| {
        let mut p = Prepared::procedural(scene.clone());
        if let Integrator::Fast(f) = p.integrator_mut() {
            f.set_light_caches(caches);
        }
        render(&p, None)
    };
    let (coarse, fine) = (image(caches), image(fine_caches));
    let (mean_err, rmse) = error(&coarse, &fine);
    eprintln!(
        "SH projection noise, 64 vs 256 samples per voxel: image mean {:.3} %, relative RMSE {:.3} %",
        100.0 * mean_err,
        100.0 * rmse
    );
    assert!(mean_err < 0.005 && rmse < 0.02, "{mean_err} {rmse}");
}

/// An SH-cached light's part goes to its light group: the groups still sum to the beauty.
#[test]
fn light_groups_sum_to_the_beauty_with_an_sh_cached_light() {
    let dir = tempfile::tempdir().unwrap();
    let mut s = scene_at(WIDE, 0.0, 1, 1, 16);
    s.settings.aovs = translucent::scene::aov::AovSet::parse(&["lights".to_string()]).unwrap();
    // As in the bake test: resolution 16, the voxel bound and the cell estimate lifted (the
    // rule is not checked here).
    let sh = ShSettings {
        max_voxel_optical_depth: f32::INFINITY,
        max_cell_error: f32::INFINITY,
        ..ShSettings::default()
    };
    let (p, kinds) = with_sh(s, dir.path(), &sh);
    assert!(matches!(kinds[..], [LightCacheKind::Sh { .. }]));
    let out = render(&p, None);
    let (light, bg) = (
        out.film.layer("light_light0").unwrap(),
        out.film.layer("background").unwrap(),
    );
    let beauty = out.film.combined();
    let peak = beauty.iter().map(|c| c.max_element()).fold(0.0f32, f32::max);
    assert!(peak > 0.0);
    for (i, c) in beauty.iter().enumerate() {
        let sum = light[i] + bg[i];
        assert!((*c - sum).abs().max_element() <= 1e-5 * peak, "pixel {i}: {c} vs {sum}");
    }
}

/// An opaque ball between the wide light and the medium (g = 0): its soft shadow inside the
/// medium is interpolated at the SH grid's resolution (no exact edge path); measured against the
/// marched path.
#[test]
fn an_occluders_shadow_across_an_sh_cached_medium() {
    let ball = "[materials.ball]\ntype = \"diffuse\"\nalbedo = [0.5, 0.5, 0.5]\n\
                [[objects]]\ntype = \"sphere\"\ncentre = [0.5, 1.25, 0.5]\nradius = 0.2\nmaterial = \"ball\"\n";
    let with_ball = |ls: u32, spp: u32| {
        let src = format!(
            "[camera]\nposition = [0, 0, 4]\nlook_at = [0, 0, 0]\nfov = 32\nresolution = [16, 16]\n\
             [render]\nlight_path = \"straight\"\nseed = 5\nspp = {spp}\nview_step = 0.05\nshadow_step = 0.05\nlight_cache_resolution = 32\nlight_samples = {ls}\n\
             {WIDE}\n[materials.m]\ntype = \"translucent\"\nsigma_s = [1.5, 1.0, 0.6]\nsigma_a = [0.3, 0.5, 0.9]\ng = 0.0\neta = 1.3\n\
             [[objects]]\ntype = \"sphere\"\ncentre = [0, 0, 0]\nradius = 1\nmaterial = \"m\"\n{ball}"
        );
        parse_scene("t.toml", &src).unwrap_or_else(|e| panic!("{e}")).scene
    };
    let dir = tempfile::tempdir().unwrap();
    let truth = render(&Prepared::procedural(with_ball(16, 16)), None);
    let (p, kinds) = with_sh(with_ball(1, 4), dir.path(), &ShSettings::default());
    assert!(matches!(kinds[..], [LightCacheKind::Sh { .. }]));
    let (mean_err, rmse) = error(&render(&p, None), &truth);
    // How much the shadow takes: the same truth without the ball.
    let open = render(&Prepared::procedural(scene_at(WIDE, 0.0, 16, 16, 32)), None);
    let (shadow, _) = error(&truth, &open);
    eprintln!(
        "SH cache with an occluder's shadow (the ball changes the image mean by {:.1} %): image mean error {:.2} %, relative RMSE {:.2} %",
        100.0 * shadow,
        100.0 * mean_err,
        100.0 * rmse
    );
    assert!(shadow > 0.02, "the ball must shadow the medium: {shadow}");
    assert!(mean_err < 0.02, "{mean_err}");
}

/// A dense medium (10x the extinction of `scene`'s: 0.94 optical depths across a voxel of the
/// 32-voxel grid) is marched by the rule, although its truncation error is nil at g = 0: the
/// SH coefficients hold the attenuated radiance, which falls by `exp(-sigma_t s)` along each
/// direction, and trilinear interpolation over a voxel of that many optical depths bands
/// (seen as rings on `volumes/marble_studio.toml`). Forced on, the SH cache errs well beyond
/// the thin medium's error, which the same comparison measures.
#[test]
fn a_dense_medium_is_marched_because_its_voxels_are_optically_thick() {
    let dir = tempfile::tempdir().unwrap();
    let dense = |light_samples: u32, spp: u32| {
        let src = format!(
            "[camera]\nposition = [0, 0, 4]\nlook_at = [0, 0, 0]\nfov = 32\nresolution = [16, 16]\n\
             [render]\nlight_path = \"straight\"\nseed = 5\nspp = {spp}\nview_step = 0.005\nshadow_step = 0.005\nlight_cache_resolution = 32\n\
             light_samples = {light_samples}\n{WIDE}\n[materials.m]\ntype = \"translucent\"\nsigma_s = [15.0, 10.0, 6.0]\n\
             sigma_a = [3.0, 5.0, 9.0]\ng = 0\neta = 1.3\nroughness = 0.0\n[[objects]]\ntype = \"sphere\"\ncentre = [0, 0, 0]\nradius = 1\n\
             material = \"m\"\n"
        );
        parse_scene("t.toml", &src).unwrap_or_else(|e| panic!("{e}")).scene
    };
    let rule = ShSettings::default();
    let forced = ShSettings {
        max_error: f32::INFINITY,
        max_voxel_optical_depth: f32::INFINITY,
        max_cell_error: f32::INFINITY,
        ..rule
    };
    let (_, kinds) = with_sh(dense(1, 4), dir.path(), &rule);
    match kinds[..] {
        [LightCacheKind::Marched { choice: Some(c) }] => {
            assert!(c.voxel_optical_depth > 0.9 && c.predicted_error < 0.01, "{c:?}")
        }
        _ => panic!("the dense medium should be marched: {kinds:?}"),
    }
    let (_, kinds) = with_sh(scene(WIDE, 0.0, 1, 4), dir.path(), &rule);
    assert!(
        matches!(kinds[..], [LightCacheKind::Sh { .. }]),
        "the thin medium is cached: {kinds:?}"
    );
    let mut rmse = Vec::new();
    for (what, make) in [
        ("thin", &(|l, s| scene(WIDE, 0.0, l, s)) as &dyn Fn(u32, u32) -> Scene),
        ("dense", &dense),
    ] {
        let truth = render(&Prepared::procedural(make(16, 16)), None);
        let (p, _) = with_sh(make(1, 4), dir.path(), &forced);
        let (mean_err, e) = error(&render(&p, None), &truth);
        eprintln!(
            "SH cache forced on, {what} medium: image mean error {:.2} %, relative RMSE {:.2} %",
            100.0 * mean_err,
            100.0 * e
        );
        rmse.push(e);
    }
    assert!(
        rmse[1] > 2.0 * rmse[0],
        "the dense medium's SH error should stand out: {rmse:?}"
    );
}

/// A rectangle key above the object: 2 x 2 at 3 above its centre, facing down.
const RECT: &str = "[[lights]]\ntype = \"rectangle\"\nposition = [0.5, 3.0, 0.5]\nedge_u = [2.0, 0.0, 0.0]\n\
                    edge_v = [0.0, 0.0, 2.0]\nradiance = [1.5, 1.5, 1.5]\n";
/// A constant environment.
const CONSTANT_ENV: &str = "[[lights]]\ntype = \"environment\"\nradiance = [0.3, 0.35, 0.4]\n";
/// The sky of `environment.rs` (a sun texel holding most of its light, a dark ground) turned by
/// `rotation` degrees: -40 puts the sun to the camera's right (side scattering, 90 degrees), 50
/// behind the object (forward scattering).
fn sky_env(rotation: i32) -> String {
    format!("[[lights]]\ntype = \"environment\"\nmap = \"sky.exr\"\nrotation = {rotation}\n")
}

/// `scene_at`'s scene at resolution 32, written into `dir` (beside the sky's map) and loaded.
fn scene_in(dir: &Path, light: &str, g: f32, light_samples: u32, spp: u32) -> Scene {
    let probe = format!(
        "[camera]\nposition = [0, 0, 4]\nlook_at = [0, 0, 0]\nfov = 32\nresolution = [16, 16]\n\
         [render]\nlight_path = \"straight\"\nseed = 5\nspp = {spp}\nview_step = 0.05\nshadow_step = 0.05\nlight_cache_resolution = 32\nlight_samples = {light_samples}\n\
         {light}\n[materials.m]\ntype = \"translucent\"\nsigma_s = [1.5, 1.0, 0.6]\nsigma_a = [0.3, 0.5, 0.9]\ng = {g}\neta = 1.3\n\
         [[objects]]\ntype = \"sphere\"\ncentre = [0, 0, 0]\nradius = 1\nmaterial = \"m\"\n"
    );
    let path = dir.join("scene.toml");
    std::fs::write(&path, probe).unwrap();
    translucent::scene::load_scene(&path)
        .unwrap_or_else(|e| panic!("{e:#}"))
        .scene
}

/// The largest relative error of a 4 x 4 block's single-layer sum among the blocks that hold at
/// least 5 % of the image's mean per block (the corners see little of the sphere).
fn block_error(test: &RenderOutput, truth: &RenderOutput) -> f64 {
    let (a, b) = (test.film.layer("single").unwrap(), truth.film.layer("single").unwrap());
    let w = truth.film.width as usize;
    let h = truth.film.height as usize;
    let sum = |l: &[translucent::spectrum::Rgb], bx: usize, by: usize| {
        let mut s = 0.0f64;
        for y in by * 4..(by * 4 + 4).min(h) {
            for x in bx * 4..(bx * 4 + 4).min(w) {
                s += l[y * w + x].element_sum() as f64;
            }
        }
        s
    };
    let blocks: Vec<(f64, f64)> = (0..h.div_ceil(4))
        .flat_map(|by| (0..w.div_ceil(4)).map(move |bx| (bx, by)))
        .map(|(bx, by)| (sum(a, bx, by), sum(b, bx, by)))
        .collect();
    let mean = blocks.iter().map(|x| x.1).sum::<f64>() / blocks.len() as f64;
    blocks
        .iter()
        .filter(|x| x.1 >= 0.05 * mean)
        .map(|(t, r)| (t - r).abs() / r)
        .fold(0.0, f64::max)
}

/// Rectangle and environment lights reach the SH cache through the generic `Light::sample`:
/// per light (a rectangle key, a constant environment, the sky map with its sun turned two
/// ways, the studio scenes' map) and g (0, 0.3, 0.5), the SH cache forced on at band 3 against
/// the marched fast path (16 stratified shadow rays per view step, 16 spp, the SH image at 16
/// spp too), as in `sh_cache_error_against_the_marched_path_and_the_rule`: the table of
/// docs/light-cache.md. Where the rule caches, the image mean is within the 5 % it promises
/// and every 4 x 4 block that holds light within 8 %; every light is cached at g = 0; a
/// constant environment is cached at any g (its predicted error is 0 up to rounding). The
/// sky's sun is modelled apart from the sky (`sh_light_cache::spread`): at g = 0.5 the one-cap
/// model predicted 3 % and would cache it, where the image is 12 to 15 % off; the rule marches
/// it.
#[test]
fn sh_cache_with_rectangle_and_environment_lights() {
    // Every 4 x 4 block that holds light (measured at most 4.4 % where cached).
    const BLOCK: f64 = 0.08;
    let dir = tempfile::tempdir().unwrap();
    crate::environment::write_map(&dir.path().join("sky.exr"), 32, 16, crate::environment::sky);
    let studio = Path::new(env!("CARGO_MANIFEST_DIR")).join("volumes/studio_env.exr");
    std::fs::copy(studio, dir.path().join("studio_env.exr")).unwrap();
    let caches = tempfile::tempdir().unwrap();
    // The SH interpolation and truncation themselves: no cell is marched.
    let forced = ShSettings {
        max_error: f32::INFINITY,
        max_cell_error: f32::INFINITY,
        ..ShSettings::default()
    };
    // The truncation rule's verdict, without the cell estimate (which marches the sky maps: its
    // sun's bake noise in band 0 flags every cell; sh_cache_bias.rs tests the estimate).
    let rule = ShSettings {
        max_cell_error: f32::INFINITY,
        ..ShSettings::default()
    };
    let lights = [
        ("rectangle".to_string(), RECT.to_string()),
        ("constant environment".to_string(), CONSTANT_ENV.to_string()),
    ]
    .into_iter()
    .chain([-40, 50].map(|r| (format!("sky map, rotation {r}"), sky_env(r))))
    .chain(std::iter::once((
        "studio map".to_string(),
        "[[lights]]\ntype = \"environment\"\nmap = \"studio_env.exr\"\n".to_string(),
    )));
    for (name, light) in lights {
        let light = light.as_str();
        for g in [0.0f32, 0.3, 0.5] {
            let truth = render(&Prepared::procedural(scene_in(dir.path(), light, g, 16, 16)), None);
            let (_, kinds) = with_sh(scene_in(dir.path(), light, g, 1, 4), caches.path(), &rule);
            let choice = match kinds[..] {
                [LightCacheKind::Sh { choice, .. }] => Some((true, choice)),
                [LightCacheKind::Marched { choice: Some(c) }] => Some((false, c)),
                _ => None,
            };
            let (cached, c) = choice.unwrap_or_else(|| panic!("{name}: {kinds:?}"));
            let (p, kinds) = with_sh(scene_in(dir.path(), light, g, 1, 16), caches.path(), &forced);
            assert!(matches!(kinds[..], [LightCacheKind::Sh { .. }]), "{kinds:?}");
            let out = render(&p, None);
            assert_eq!(out.stats.shadow_marches, 0, "an SH-cached light marches no shadow ray");
            let (mean_err, rmse) = error(&out, &truth);
            let block = block_error(&out, &truth);
            // What the one-cap model alone (the rule before the compact part) predicts.
            let one_cap = cap_truncation_error(c.theta.cos(), g, 3);
            eprintln!(
                "SH cache {name} g {g} band 3: image mean error {:.2} %, worst block {:.2} %, relative RMSE {:.2} % \
                 (rule: {}, spread {:.1} deg, compact part {:.0} %, predicted {:.2} %, one cap alone {:.2} %)",
                100.0 * mean_err,
                100.0 * block,
                100.0 * rmse,
                if cached { "cached" } else { "marched" },
                c.theta.to_degrees(),
                100.0 * c.compact_fraction,
                100.0 * c.predicted_error,
                100.0 * one_cap
            );
            if name.starts_with("sky map") {
                // The sun holds most of the sky's light: modelled apart, so the rule does not
                // take the sky for one wide cap.
                assert!(c.compact_fraction > 0.5, "{name}: {c:?}");
                if g == 0.5 {
                    // The one-cap model would cache it (about 3 %), and the image is far off.
                    assert!(
                        one_cap <= rule.max_error && mean_err > 0.05,
                        "{name}: {one_cap} {mean_err}"
                    );
                }
            }
            if cached {
                assert!(
                    mean_err <= rule.max_error as f64 && block <= BLOCK,
                    "{name} g {g}: cached with image mean error {:.2} %, worst block {:.2} %",
                    100.0 * mean_err,
                    100.0 * block
                );
            }
            if name == "constant environment" {
                assert!(cached && c.predicted_error < 1e-3 && c.compact_fraction == 0.0, "{c:?}");
            }
            if g == 0.0 {
                assert!(cached, "{name}: isotropic media cache every light (band 0 is exact)");
            }
        }
    }
}
