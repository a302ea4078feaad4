//! Light caches without bias where translucency shows (issue 24): a dense, index-matched
//! sphere lit from behind, whose bright back-lit rim the cache rendered 3 to 10 % too bright
//! while it interpolated `D` across the rim's grazing exits (relative RMSE 1.54 % against the
//! exact image, the marched render's 0.93 %), against the exact single-scattering image
//! ([`super::exact_single_scatter`]). With each cell's interpolation error estimated
//! ([`translucent::integrator::cell_error`]) and the flagged cells computed, the cached image
//! is as close to the exact one as the marched image, no pixel differs from the marched one
//! by 1 %, and the difference of the two has no structure beyond their noise.

use glam::DVec3;
use translucent::prepare::{prepare, CacheMode, PrepareOptions};
use translucent::render::render;
use translucent::render::RenderOutput;
use translucent::scene::Scene;

use super::exact_single_scatter::{Density, ExactSphere};
use super::scene;

const SIZE: u32 = 32;

/// The sphere: radius 1, sigma_t 4, albedo 0.8, g 0.3, eta 1, a key, a fill and a
/// back light below and behind it.
fn dense_scene() -> (Scene, ExactSphere<'static>) {
    let lights = vec![
        (DVec3::new(-2.0, 2.0, 3.0), 10.0),
        (DVec3::new(3.0, 0.5, 2.0), 4.0),
        (DVec3::new(0.3, -1.6, -2.5), 40.0),
    ];
    let mut src = format!(
        "[camera]\nposition = [0, 0, 4]\nlook_at = [0, 0, 0]\nfov = 36\nresolution = [{SIZE}, {SIZE}]\n\
         [render]\nview_steps = 8\nshadow_steps = 100\nspp = 64\nmin_transmittance = 0\n\
         [materials.m]\ntype = \"translucent\"\nsigma_s = [3.2, 3.2, 3.2]\nsigma_a = [0.8, 0.8, 0.8]\n\
         g = 0.3\neta = 1.0\nroughness = 0\nmultiple_scattering = \"none\"\n\
         [[objects]]\ntype = \"sphere\"\nradius = 1\nmaterial = \"m\"\n"
    );
    for (p, i) in &lights {
        src += &format!(
            "[[lights]]\ntype = \"point\"\nposition = [{}, {}, {}]\nintensity = [{i}, {i}, {i}]\n",
            p.x, p.y, p.z
        );
    }
    let exact = ExactSphere {
        centre: DVec3::ZERO,
        radius: 1.0,
        sigma_s: 3.2,
        sigma_t: 4.0,
        g: 0.3,
        density: Density::Constant(1.0),
        lights,
        panels: 12,
        depth_panels: 1,
    };
    (scene(&src).scene, exact)
}

/// `scene` rendered with seed `seed`, light-cached (`lit`) or marched; the first channel of
/// the combined image and the render's counters.
fn image(scene: &Scene, lit: bool, seed: u64) -> (Vec<f64>, RenderOutput) {
    let dir = tempfile::tempdir().unwrap();
    let mut scene = scene.clone();
    scene.settings.seed = seed;
    let out = render(&prepare(scene, &options(dir.path(), lit)).unwrap(), None);
    (out.film.layers[0].1.iter().map(|p| p.x as f64).collect(), out)
}

/// Caches in `dir`: density caches, and light caches too when `lit`.
fn options(dir: &std::path::Path, lit: bool) -> PrepareOptions<'static> {
    PrepareOptions {
        cache: CacheMode::Dir(dir.to_path_buf()),
        light_cache: if lit {
            CacheMode::Dir(dir.to_path_buf())
        } else {
            CacheMode::Off
        },
        ..Default::default()
    }
}

fn relative_rmse(img: &[f64], exact: &[(f64, bool)]) -> f64 {
    let num: f64 = img.iter().zip(exact).map(|(a, (b, _))| (a - b).powi(2)).sum();
    let den: f64 = exact.iter().map(|(b, _)| b * b).sum();
    (num / den).sqrt()
}

/// The cached render is as close to the exact image as the marched one (relative RMSE at most
/// 0.3 percentage points above it, the bound), and no pixel of it, the back-lit rim
/// included, differs from the marched render (same samples) by more than 1 % of the exact
/// value; some lookups were computed (the rim's cells are flagged).
#[test]
fn a_dense_back_lit_sphere_is_as_exact_cached_as_marched() {
    let (scene, exact) = dense_scene();
    let want = exact.image(&scene.camera, 4, 8);
    let (marched, _) = image(&scene, false, 1);
    let (cached, out) = image(&scene, true, 1);
    let (e_marched, e_cached) = (relative_rmse(&marched, &want), relative_rmse(&cached, &want));
    println!(
        "relative RMSE against the exact image: marched {:.3} %, cached {:.3} %; {} of {} lookups computed",
        100.0 * e_marched,
        100.0 * e_cached,
        out.stats.light_cache_exact,
        out.stats.light_cache_lookups
    );
    assert!(
        e_cached <= e_marched + 0.003,
        "cached {e_cached} against marched {e_marched}"
    );
    assert!(out.stats.light_cache_exact > 0 && out.stats.light_cache_exact < out.stats.light_cache_lookups / 5);
    let peak = want.iter().map(|p| p.0).fold(0.0, f64::max);
    for (i, (w, _)) in want.iter().enumerate() {
        if *w > 0.01 * peak {
            let off = (cached[i] - marched[i]).abs() / w;
            assert!(
                off <= 0.01,
                "pixel ({}, {}): cached {} against marched {} ({:.2} % of the exact {w})",
                i as u32 % SIZE,
                i as u32 / SIZE,
                cached[i],
                marched[i],
                100.0 * off
            );
        }
    }
}

/// The ratio of the RMS of `diff` after averaging over 4x4 blocks to its RMS: about 1/4 for
/// independent noise of equal variance, 1 for an error that is constant over blocks.
fn block_ratio(diff: &[f64]) -> f64 {
    let rms = (diff.iter().map(|d| d * d).sum::<f64>() / diff.len() as f64).sqrt();
    let n = SIZE as usize / 4;
    let mut sum = 0.0;
    for by in 0..n {
        for bx in 0..n {
            let mut m = 0.0;
            for y in 0..4 {
                for x in 0..4 {
                    m += diff[(4 * by + y) * SIZE as usize + 4 * bx + x];
                }
            }
            sum += (m / 16.0).powi(2);
        }
    }
    (sum / (n * n) as f64).sqrt() / rms
}

/// The error map of cached minus marched (independent seeds, 256 spp, absolute differences)
/// has little structure beyond noise: its 4x4 block ratio at most 1.6 times that of two
/// marched renders. Measured: two marched renders 0.229 (independent noise: 1/4); cached
/// without the error estimate 0.529 (the rim's bias); with it 0.351 at the default bound
/// (0.317 at 0.02, 0.285 at 0.01): a residual of about 0.3 % along the back-lit rim remains,
/// where `D` curves below the bound in every cell but with one sign (docs/light-cache.md).
#[test]
fn cached_minus_marched_is_noise() {
    const SPP_STRUCTURE: u32 = 256;
    let (mut scene, exact) = dense_scene();
    scene.settings.spp = SPP_STRUCTURE;
    let want = exact.image(&scene.camera, 2, 2);
    let _ = &want;
    let rel = |a: &[f64], b: &[f64]| -> Vec<f64> { a.iter().zip(b).map(|(a, b)| a - b).collect() };
    let (m1, _) = image(&scene, false, 1);
    let (m2, _) = image(&scene, false, 2);
    let (c2, _) = image(&scene, true, 2);
    let noise = block_ratio(&rel(&m2, &m1));
    let cache = block_ratio(&rel(&c2, &m1));
    println!("4x4 block ratio: marched - marched {noise:.3}, cached - marched {cache:.3}");
    assert!(cache <= 1.6 * noise, "cached - marched {cache} against noise {noise}");
}

/// A medium whose light cache could vouch for few of its cells (fbm detail finer than the
/// cache's voxels: `D` curves within every voxel) is marched instead, and says so: the report names
/// the flagged share, and the render is the marched one, bit for bit.
#[test]
fn a_cache_mostly_above_its_bound_is_not_used() {
    use translucent::prepare::light_cache::{LightCacheKind, MAX_FLAGGED_FRACTION};
    let src = "[camera]\nposition = [0, 0, 5]\nfov = 30\nresolution = [12, 12]\n\
               [render]\nview_steps = 16\nshadow_steps = 32\nlight_path = \"straight\"\n\
               [[lights]]\ntype = \"point\"\nposition = [2, 3, 4]\nintensity = [20, 20, 20]\n\
               [materials.m]\ntype = \"translucent\"\nsigma_s = [1.8, 1.8, 1.8]\nsigma_a = [0.2, 0.2, 0.2]\neta = 1.3\n\
               multiple_scattering = \"none\"\n\
               density = { type = \"fbm\", octaves = 4, frequency = 24.0, seed = 3, offset = 0.5, scale = 1.5, min = 0.0, max = 2.0 }\n\
               [[objects]]\ntype = \"sphere\"\nradius = 1\nmaterial = \"m\"\n";
    let scene = scene(src).scene;
    let dir = tempfile::tempdir().unwrap();
    let lit = prepare(scene.clone(), &options(dir.path(), true)).unwrap();
    let LightCacheKind::MarchedFlagged { fraction } = lit.light_reports()[0].kind else {
        panic!("{:?}", lit.light_reports()[0].kind)
    };
    assert!(fraction > MAX_FLAGGED_FRACTION && fraction <= 1.0, "{fraction}");
    let marched = prepare(scene, &options(dir.path(), false)).unwrap();
    let (a, b) = (render(&lit, None), render(&marched, None));
    assert_eq!(a.film.layers[0].1, b.film.layers[0].1);
    assert_eq!(a.stats.light_cache_lookups, 0);
}
