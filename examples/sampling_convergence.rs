//! Time to 1 % relative RMSE, before and after the sampling work of issue 13, measured in one
//! run: the independent sampler with the view-transmittance strata ("before") against the
//! Sobol sampler with equiangular MIS ("after"), on an index-matched single-scattering
//! sphere lit by three point lights, with a constant density and with a 64^3 grid density.
//!
//!   cargo run --release --example sampling_convergence -- [SIZE] [constant|grid|both] [VIEW] [SHADOW] [light-cache]
//!
//! With `light-cache` it measures issue 24's pair instead: the "after" configuration marched
//! (`--light-cache off`) against light-cached (the default); render times only (the light
//! caches' bake is in the first cached render's prepare step, not in its render time).
//!
//! SIZE (default 256) is the image's side, VIEW and SHADOW the view and shadow step counts
//! (default 8 and 16). The exact image of each scene is computed first by
//! `tests/integration/exact_single_scatter.rs` (Gauss-Legendre along each camera ray, a
//! regular sub-pixel grid, finer on the silhouette; included here by path). The grid is the
//! scene's fbm density baked at `cache_resolution = 64` into a temporary folder; the exact
//! image integrates that same trilinear grid. Then each configuration renders at 1, 2, 4, ...
//! spp until its relative RMSE (`image::metrics`: `sqrt(sum (a - b)^2 / sum b^2)` over all
//! channels) is below 1 %, and the time to 1 % is interpolated log-log between the two
//! renders that bracket it (RMSE falls as a power of the time). Render times are the
//! renderer's own wall time (all cores, light caches off, no I/O). Prints one table row per
//! render and the ratio per scene. With `SAMPLING_REFERENCE_DIR` set, each exact image is
//! also written there as `exact-constant.f32` / `exact-grid.f32` (row-major little-endian
//! f32, one grey value per pixel) for `tools/compare/mitsuba_compare.sh`, and the grid scene's baked
//! density as `grid.vol` (Mitsuba's `gridvolume` format: see `examples/support/mitsuba_vol.rs`);
//! `SAMPLING_EXPORT_ONLY` set as well writes only `grid.vol` and stops there (for
//! `tools/compare/mitsuba_full_transport.sh`).

#[path = "../tests/integration/exact_single_scatter.rs"]
mod exact_single_scatter;
#[path = "support/mitsuba_vol.rs"]
mod mitsuba_vol;

use std::time::Instant;

use exact_single_scatter::{Density, ExactSphere};
use glam::DVec3;
use mitsuba_vol::write_mitsuba_vol;
use rayon::prelude::*;
use translucent::field::DensityField;
use translucent::image::metrics::compare;
use translucent::prepare::{prepare, CacheMode, PrepareOptions};
use translucent::render::render;
use translucent::sampling::{SamplerKind, ViewSampling};
use translucent::scene::{parse_scene, Scene};
use translucent::spectrum::Rgb;

/// The three point lights: a key light, a dim fill light 0.3 units off the surface, a back
/// light behind the sphere.
fn lights() -> Vec<(DVec3, f64)> {
    vec![
        (DVec3::new(-2.0, 2.0, 3.0), 10.0),
        (DVec3::new(1.0, -0.3, 0.9).normalize() * 1.3, 0.6),
        (DVec3::new(1.0, 1.0, -2.5), 20.0),
    ]
}

fn scene_text(size: u32, grid: bool, view: u32, shadow: u32) -> String {
    let density = if grid {
        "density = { type = \"fbm\", octaves = 4, frequency = 1.5, seed = 7, offset = 0.6, scale = 1.0, min = 0.05, max = 1.5 }\n"
    } else {
        ""
    };
    let mut src = format!(
        "[camera]\nposition = [0, 0, 4]\nlook_at = [0, 0, 0]\nfov = 36\nresolution = [{size}, {size}]\n\
         [render]\nview_steps = {view}\nshadow_steps = {shadow}\nspp = 1\nmin_transmittance = 0\ncache_resolution = 64\n\
         [materials.m]\ntype = \"translucent\"\nsigma_s = [1.5, 1.5, 1.5]\nsigma_a = [0.3, 0.3, 0.3]\n\
         g = 0.3\neta = 1.0\nroughness = 0\nmultiple_scattering = \"none\"\n{density}\
         [[objects]]\ntype = \"sphere\"\nradius = 1\nmaterial = \"m\"\n"
    );
    for (p, i) in lights() {
        src += &format!(
            "[[lights]]\ntype = \"point\"\nposition = [{}, {}, {}]\nintensity = [{i}, {i}, {i}]\n",
            p.x, p.y, p.z
        );
    }
    src
}

/// Time to relative RMSE `target` of one configuration: renders at doubling spp until below.
/// (`base` is re-prepared per render with `opts`: a baked grid is read back from its folder.)
fn time_to(
    base: &Scene,
    opts: &PrepareOptions,
    exact: &[Rgb],
    sampler: SamplerKind,
    view: ViewSampling,
    label: &str,
    target: f64,
) -> anyhow::Result<f64> {
    let mut prev: Option<(f64, f64)> = None;
    for k in 0..16 {
        let spp = 1u32 << k;
        let mut scene = base.clone();
        scene.settings.sampler = sampler;
        scene.settings.view_sampling = view;
        scene.settings.spp = spp;
        let out = render(&prepare(scene, opts)?, None);
        let err = compare(&out.film.layers[0].1, exact).relative_rmse;
        let t = out.elapsed.as_secs_f64();
        println!("| {label} | {spp} | {t:.3} | {:.3} |", err * 100.0);
        if err <= target {
            return Ok(match prev {
                // log e = a + b log t through both points, solved for e = target.
                Some((t0, e0)) if e0 > err && t > t0 => {
                    let b = (err / e0).ln() / (t / t0).ln();
                    t0 * (target / e0).powf(1.0 / b)
                }
                _ => t,
            });
        }
        prev = Some((t, err));
    }
    Ok(f64::NAN)
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let size: u32 = args.first().map(|s| s.parse()).transpose()?.unwrap_or(256);
    let which = args.get(1).map(String::as_str).unwrap_or("both");
    let view: u32 = args.get(2).map(|s| s.parse()).transpose()?.unwrap_or(8);
    let shadow: u32 = args.get(3).map(|s| s.parse()).transpose()?.unwrap_or(16);
    // `light-cache`: light caches off against on instead of before against after (issue 24).
    let light_caches = args.get(4).is_some_and(|a| a == "light-cache");
    let cache_dir = tempfile::tempdir()?;
    for grid in [false, true] {
        if (grid && which == "constant") || (!grid && which == "grid") {
            continue;
        }
        let name = if grid { "grid 64^3" } else { "constant" };
        let loaded = parse_scene("sampling.toml", &scene_text(size, grid, view, shadow))?;
        let opts = PrepareOptions {
            cache: if grid {
                CacheMode::Dir(cache_dir.path().to_path_buf())
            } else {
                CacheMode::Off
            },
            ..Default::default()
        };
        let base = loaded.scene;
        let prepared = prepare(base.clone(), &opts)?;
        let m = prepared.scene().objects()[0].medium().expect("translucent").clone();
        if let (true, Some(dir)) = (grid, std::env::var_os("SAMPLING_REFERENCE_DIR")) {
            let path = std::path::Path::new(&dir).join("grid.vol");
            match m.density() {
                DensityField::Grid(g) => write_mitsuba_vol(&path, g)?,
                DensityField::GridHalf(g) => write_mitsuba_vol(&path, g)?,
                _ => anyhow::bail!("the grid scene's density is not a baked grid"),
            }
        }
        if std::env::var_os("SAMPLING_EXPORT_ONLY").is_some() {
            // tools/compare/mitsuba_full_transport.sh needs the grid alone, not the exact image.
            continue;
        }
        let field = move |p: DVec3| m.density().eval(p.as_vec3()) as f64;
        let sphere = ExactSphere {
            centre: DVec3::ZERO,
            radius: 1.0,
            sigma_s: 1.5,
            sigma_t: 1.8,
            g: 0.3,
            density: if grid {
                Density::Field(&field)
            } else {
                Density::Constant(1.0)
            },
            lights: lights(),
            panels: if grid { 3 } else { 12 },
            depth_panels: if grid { 2 } else { 4 },
        };
        let start = Instant::now();
        let camera = &prepared.scene().camera;
        let (grid_n, edge_n) = if grid { (3, 12) } else { (8, 32) };
        let exact: Vec<Rgb> = (0..camera.height)
            .into_par_iter()
            .flat_map_iter(|y| {
                let sphere = &sphere;
                (0..camera.width).map(move |x| Rgb::splat(sphere.pixel(camera, x, y, grid_n, edge_n).0 as f32))
            })
            .collect();
        if let Some(dir) = std::env::var_os("SAMPLING_REFERENCE_DIR") {
            let file = if grid { "exact-grid.f32" } else { "exact-constant.f32" };
            let bytes: Vec<u8> = exact.iter().flat_map(|p| p.x.to_le_bytes()).collect();
            std::fs::write(std::path::Path::new(&dir).join(file), bytes)?;
        }
        println!(
            "\n{name} sphere, {size}x{size}: exact image in {:.1} s\n\n| configuration | spp | render s | rel. RMSE % |\n|---|---|---|---|",
            start.elapsed().as_secs_f64()
        );
        if light_caches {
            // Issue 24: the same (Sobol + MIS) renders marched and light-cached, one after the
            // other; render times only (the light caches are baked once, by the first cached
            // render's prepare, and loaded by the others).
            let marched = time_to(
                &base,
                &opts,
                &exact,
                SamplerKind::Sobol,
                ViewSampling::Mis,
                "marched",
                0.01,
            )?;
            let lit_dir = tempfile::tempdir()?;
            let lit = PrepareOptions {
                cache: opts.cache.clone(),
                light_cache: CacheMode::Dir(lit_dir.path().to_path_buf()),
                ..Default::default()
            };
            let bake = Instant::now();
            prepare(base.clone(), &lit)?;
            let bake = bake.elapsed().as_secs_f64();
            let cached = time_to(
                &base,
                &lit,
                &exact,
                SamplerKind::Sobol,
                ViewSampling::Mis,
                "light-cached",
                0.01,
            )?;
            println!(
                "\n{name}: time to 1 % relative RMSE: marched {marched:.3} s, light-cached {cached:.3} s (render only; \
                 the light caches' bake and estimate {bake:.3} s), ratio {:.2}x ({:.2}x with the bake)",
                marched / cached,
                marched / (cached + bake)
            );
            continue;
        }
        let before = time_to(
            &base,
            &opts,
            &exact,
            SamplerKind::Independent,
            ViewSampling::Transmittance,
            "before: independent + strata",
            0.01,
        )?;
        let after = time_to(
            &base,
            &opts,
            &exact,
            SamplerKind::Sobol,
            ViewSampling::Mis,
            "after: sobol + MIS",
            0.01,
        )?;
        println!(
            "\n{name}: time to 1 % relative RMSE: before {before:.3} s, after {after:.3} s, ratio {:.2}x",
            before / after
        );
    }
    Ok(())
}
