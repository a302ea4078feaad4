//! The SH light cache's interpolation error per cell (issue 24, `integrator::sh_cell_error`):
//! a wide sphere light over a homogeneous sphere at and beyond the rule's optical depth per
//! voxel, where the SH cache erred 1 to 2.7 % of the image mean against the marched path. With
//! the flagged cells marched, the cached image is closer to the marched one; a cache mostly
//! above its bound is not used.

use translucent::integrator::sh_light_cache::ShSettings;
use translucent::prepare::light_cache::LightCacheKind;
use translucent::prepare::Prepared;
use translucent::render::render;
use translucent::scene::Scene;

use super::sh_light_cache::{error, scene_at, with_sh, WIDE};

/// `sh_light_cache::scene_at`'s sphere with its coefficients scaled by `k` (optical depth per voxel of the
/// 32-voxel grid: 0.11 k).
fn scaled(k: f32, light_samples: u32, spp: u32) -> Scene {
    let src = format!(
        "[camera]\nposition = [0, 0, 4]\nlook_at = [0, 0, 0]\nfov = 32\nresolution = [16, 16]\n\
         [render]\nlight_path = \"straight\"\nseed = 5\nspp = {spp}\nview_step = {vs}\nshadow_step = {vs}\nlight_cache_resolution = 32\nlight_samples = {light_samples}\n\
         {WIDE}\n[materials.m]\ntype = \"translucent\"\nsigma_s = [{a}, {b}, {c}]\nsigma_a = [{d}, {e}, {f}]\ng = 0\neta = 1.3\n\
         [[objects]]\ntype = \"sphere\"\ncentre = [0, 0, 0]\nradius = 1\nmaterial = \"m\"\n",
        vs = 0.05 / k,
        a = 1.5 * k,
        b = 1.0 * k,
        c = 0.6 * k,
        d = 0.3 * k,
        e = 0.5 * k,
        f = 0.9 * k
    );
    translucent::scene::parse_scene("t.toml", &src).unwrap().scene
}

/// `settings` with the optical-depth rule lifted (the flags decide) and the cell bound `bound`.
fn forced(bound: f32) -> ShSettings {
    ShSettings {
        max_voxel_optical_depth: f32::INFINITY,
        max_cell_error: bound,
        ..ShSettings::default()
    }
}

/// At the rule's optical depth (0.11 per voxel) the SH cache erred 0.66 % of the image mean
/// against the marched path (same view samples, 16 spp); with the cells above the 5 % bound
/// marched (42.6 % of the allocated voxels, most of them outside the sphere; 12.7 % of the
/// lookups), 0.07 %. Asserts the estimate at least halves the mean error and keeps it within
/// 0.3 %, computes some lookups but under a quarter, and the per-pixel relative RMSE against
/// the long marched image within 0.3 points of the marched render's at equal samples.
#[test]
fn an_sh_cache_marches_its_flagged_cells() {
    let dir = tempfile::tempdir().unwrap();
    let truth = render(&Prepared::procedural(scaled(1.0, 16, 16)), None);
    let marched = render(&Prepared::procedural(scaled(1.0, 1, 16)), None);
    let (_, e_marched) = error(&marched, &truth);
    let mut errors = Vec::new();
    for bound in [f32::INFINITY, ShSettings::default().max_cell_error] {
        let (p, kinds) = with_sh(scaled(1.0, 1, 16), dir.path(), &forced(bound));
        assert!(matches!(kinds[..], [LightCacheKind::Sh { .. }]), "{kinds:?}");
        let out = render(&p, None);
        let (mean, rmse) = error(&out, &truth);
        let (lookups, computed) = (out.stats.light_cache_lookups, out.stats.light_cache_exact);
        eprintln!(
            "SH cache, cell bound {bound}: image mean error {:.2} %, relative RMSE {:.2} % (marched {:.2} %), \
             {computed} of {lookups} lookups marched",
            100.0 * mean,
            100.0 * rmse,
            100.0 * e_marched
        );
        if bound.is_finite() {
            assert!(computed > 0 && computed < lookups / 4, "{computed} of {lookups}");
            assert!(
                rmse <= e_marched + 0.003,
                "relative RMSE {rmse} against marched {e_marched}"
            );
        } else {
            assert_eq!(computed, 0);
        }
        errors.push(mean);
    }
    assert!(
        errors[1] <= 0.003 && errors[1] < 0.5 * errors[0],
        "image mean error with the estimate {} against {} without",
        errors[1],
        errors[0]
    );
}

/// On a coarse grid (16 voxels across: 0.23 optical depths per voxel, beyond the rule's bound,
/// which is lifted here) most of the cells lookups reach are above the bound (measured 0.53 of them; at
/// 32 voxels across 0.25, and 0.34 at 0.45 optical depths per voxel, where the light floor
/// leaves the deep cells out): the light is marched, the
/// report says so with the share, and the render is the marched one, bit for bit.
#[test]
fn an_sh_cache_mostly_above_its_bound_is_not_used() {
    use translucent::prepare::light_cache::{apply_with, MAX_FLAGGED_FRACTION};
    use translucent::prepare::CacheMode;
    let dir = tempfile::tempdir().unwrap();
    let scene = scene_at(WIDE, 0.0, 1, 4, 16);
    let sh = forced(ShSettings::default().max_cell_error);
    let (_, reports) = apply_with(&scene, &CacheMode::Dir(dir.path().to_path_buf()), false, None, &sh).unwrap();
    eprintln!(
        "{:?}: {} of {} cells flagged",
        reports[0].kind, reports[0].flagged_cells, reports[0].reached_cells
    );
    let LightCacheKind::MarchedFlagged { fraction } = reports[0].kind else {
        panic!("{:?}", reports[0].kind)
    };
    assert!(fraction > MAX_FLAGGED_FRACTION && fraction <= 1.0, "{fraction}");
    assert!(reports[0].flagged_cells > 0 && reports[0].path.exists());
    let (p, _) = with_sh(scene.clone(), dir.path(), &sh);
    let (a, b) = (render(&p, None), render(&Prepared::procedural(scene), None));
    assert_eq!(a.film.layers[0].1, b.film.layers[0].1);
    assert_eq!(a.stats.light_cache_lookups, 0);
}

/// Beyond the rule's optical depth per voxel (four times the extinction: 0.45, where the SH
/// cache erred 5.2 % of the image mean) the estimate marches 16 % of the lookups and the image
/// mean error falls to 0.10 %, the relative RMSE (1.56 %) below the marched render's at equal
/// samples (1.66 %); at twice the extinction (0.23) 2.07 to 0.22 %, RMSE 1.06 % against 1.38 %
/// (measured; this test runs the denser case). Asserts the mean error within 0.5 % and under a
/// quarter of the unestimated one, and the RMSE within 0.3 points of the marched render's: the
/// rule's optical-depth bound (`MAX_VOXEL_OPTICAL_DEPTH`) is kept, but no longer what holds the
/// error.
#[test]
fn beyond_the_optical_depth_bound_the_estimate_holds_the_error() {
    let dir = tempfile::tempdir().unwrap();
    let truth = render(&Prepared::procedural(scaled(4.0, 16, 16)), None);
    let (_, e_marched) = error(&render(&Prepared::procedural(scaled(4.0, 1, 16)), None), &truth);
    let mut results = Vec::new();
    for bound in [f32::INFINITY, ShSettings::default().max_cell_error] {
        let (p, kinds) = with_sh(scaled(4.0, 1, 16), dir.path(), &forced(bound));
        assert!(matches!(kinds[..], [LightCacheKind::Sh { .. }]), "{kinds:?}");
        let out = render(&p, None);
        let (mean, rmse) = error(&out, &truth);
        eprintln!(
            "SH cache at 0.45 optical depths per voxel, cell bound {bound}: image mean error {:.2} %, relative RMSE \
             {:.2} % (marched {:.2} %), {} of {} lookups marched",
            100.0 * mean,
            100.0 * rmse,
            100.0 * e_marched,
            out.stats.light_cache_exact,
            out.stats.light_cache_lookups
        );
        results.push((mean, rmse));
    }
    let ((without, _), (with, rmse)) = (results[0], results[1]);
    assert!(with <= 0.005 && with < 0.25 * without, "{with} against {without}");
    assert!(
        rmse <= e_marched + 0.003,
        "relative RMSE {rmse} against marched {e_marched}"
    );
}
