//! Issue 24's per-pixel matrix: light-cached against marched at equal samples, each against a
//! long marched image (8x the samples, another seed), on the 64^3-grid sphere of the sampling
//! benchmark (fbm baked at `cache_resolution = 64`, three point lights, one behind), the default
//! scene, the torus (a mesh whose shadow rays leave and re-enter) and the torus under an opaque
//! ball whose shadow edge crosses it (a mesh with a shadow edge). The cached render's relative
//! RMSE must be at most 0.3 percentage points above the marched render's. (The dense
//! homogeneous sphere lit from behind, against the exact image, is `light_cache_bias.rs`.)

use std::path::Path;

use translucent::image::metrics::compare;
use translucent::prepare::{prepare, CacheMode, PrepareOptions};
use translucent::render::{render, RenderOutput};
use translucent::scene::{parse_scene, DEFAULT_SCENE};

/// `src` at `size` x `size` and `spp` with seed `seed`, light-cached (`lit`) or marched, with
/// density caches in `dir`.
fn image(src: &str, size: u32, spp: u32, seed: u64, lit: bool, dir: &Path) -> RenderOutput {
    let loaded = parse_scene("test.toml", src).unwrap_or_else(|e| panic!("{e}"));
    let mut scene = loaded.scene;
    let c = &loaded.desc.camera;
    scene.camera =
        translucent::camera::Camera::new(c.position.into(), c.look_at.into(), c.up.into(), c.fov, size, size);
    scene.settings.spp = spp;
    scene.settings.seed = seed;
    let light_cache = if lit {
        CacheMode::Dir(dir.to_path_buf())
    } else {
        CacheMode::Off
    };
    let opts = PrepareOptions {
        cache: CacheMode::Dir(dir.to_path_buf()),
        light_cache,
        ..Default::default()
    };
    render(&prepare(scene, &opts).unwrap_or_else(|e| panic!("{e:#}")), None)
}

/// Relative RMSE of the single layers of `a` against `b`.
fn rmse(a: &RenderOutput, b: &RenderOutput) -> f64 {
    compare(a.film.layer("single").unwrap(), b.film.layer("single").unwrap()).relative_rmse
}

/// The matrix's check on one scene: returns (cached, marched) relative RMSE against the long
/// marched image.
fn check(name: &str, src: &str, size: u32, spp: u32) -> (f64, f64) {
    let dir = tempfile::tempdir().unwrap();
    let truth = image(src, size, 8 * spp, 99, false, dir.path());
    let marched = image(src, size, spp, 1, false, dir.path());
    let cached = image(src, size, spp, 1, true, dir.path());
    let (c, m) = (rmse(&cached, &truth), rmse(&marched, &truth));
    // The two share their view samples (shadow rays draw from a generator of their own), so
    // their difference is the cache's error plus the marched render's shadow-ray noise: a
    // tighter check than the margin over a noisy truth.
    let d = rmse(&cached, &marched);
    println!(
        "{name}: relative RMSE against {} spp marched: cached {:.3} %, marched {:.3} % at {spp} spp \
         (the 0.3-point margin admits an RMS bias of {:.2} %); cached against marched {:.3} %; {} of {} lookups computed",
        8 * spp,
        100.0 * c,
        100.0 * m,
        100.0 * ((m + 0.003).powi(2) - m * m).sqrt(),
        100.0 * d,
        cached.stats.light_cache_exact,
        cached.stats.light_cache_lookups
    );
    assert!(cached.stats.light_cache_lookups > 0, "{name}: no light cache used");
    assert!(c <= m + 0.003, "{name}: cached {c} against marched {m}");
    assert!(d <= 0.005, "{name}: cached against marched {d}");
    (c, m)
}

/// The sampling benchmark's 64^3-grid sphere (examples/sampling_convergence.rs), 32 view and
/// shadow steps.
fn grid_sphere() -> String {
    let mut src = "[camera]\nposition = [0, 0, 4]\nlook_at = [0, 0, 0]\nfov = 36\nresolution = [32, 32]\n\
         [render]\nview_steps = 32\nshadow_steps = 32\nspp = 1\nmin_transmittance = 0\ncache_resolution = 64\n\
         [materials.m]\ntype = \"translucent\"\nsigma_s = [1.5, 1.5, 1.5]\nsigma_a = [0.3, 0.3, 0.3]\n\
         g = 0.3\neta = 1.0\nroughness = 0\nmultiple_scattering = \"none\"\n\
         density = { type = \"fbm\", octaves = 4, frequency = 1.5, seed = 7, offset = 0.6, scale = 1.0, min = 0.05, max = 1.5 }\n\
         [[objects]]\ntype = \"sphere\"\nradius = 1\nmaterial = \"m\"\n"
        .to_string();
    for (p, i) in [
        ([-2.0, 2.0, 3.0], 10.0),
        ([0.9986, -0.2996, 0.8988], 0.6),
        ([1.0, 1.0, -2.5], 20.0),
    ] {
        src += &format!(
            "[[lights]]\ntype = \"point\"\nposition = [{}, {}, {}]\nintensity = [{i}, {i}, {i}]\n",
            p[0], p[1], p[2]
        );
    }
    src
}

#[test]
fn the_grid_sphere_is_as_close_cached_as_marched() {
    check("64^3-grid sphere", &grid_sphere(), 24, 4);
}

#[test]
fn the_default_scene_is_as_close_cached_as_marched() {
    check("default scene", DEFAULT_SCENE, 16, 1);
}

/// The torus example with its mesh's path made absolute, single scattering only (the single
/// layer is compared; the dipole's points would take most of the test's time).
fn torus() -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("volumes/torus.toml");
    let src = std::fs::read_to_string(&path).unwrap();
    // A smooth boundary: a rough one's lights are marched, never cached (rough_connection).
    for line in ["path = \"torus.obj\"", "roughness = 0.15"] {
        assert!(src.contains(line), "volumes/torus.toml has no {line}");
    }
    // Its multiple scattering (the tabulated profile) off: the single layer is compared.
    let profile = "multiple_scattering = \"tabulated\"";
    assert!(src.contains(profile), "volumes/torus.toml has no {profile}");
    src.replace(
        "path = \"torus.obj\"",
        &format!("path = {:?}", path.with_file_name("torus.obj")),
    )
    .replace(profile, "multiple_scattering = \"none\"")
    .replace("roughness = 0.15", "roughness = 0.0")
}

#[test]
fn the_torus_and_a_shadow_edge_across_it_are_as_close_cached_as_marched() {
    let src = torus();
    check("torus", &src, 16, 1);
    // An opaque ball between the first light and the torus: its shadow edge crosses the mesh.
    let loaded = parse_scene("t.toml", &src).unwrap();
    let light = loaded.scene.lights[0].equiangular_centre().expect("a point light");
    let centre = 0.5 * light;
    let shadowed = format!(
        "{src}\n[materials.black_ball]\ntype = \"diffuse\"\nalbedo = [0, 0, 0]\n\
         [[objects]]\ntype = \"sphere\"\ncentre = [{}, {}, {}]\nradius = 0.3\nmaterial = \"black_ball\"\n",
        centre.x, centre.y, centre.z
    );
    check("torus with a shadow edge", &shadowed, 16, 1);
}
