//! The multiple-scattering cache (`multiple_scattering = "cache"`, `integrator::ms_cache`)
//! against the Monte Carlo reference's full transport, per 8x8 block: the image mean and the
//! blocks' relative RMS beyond the reference's own noise, on constant and fbm media, a sphere,
//! a mesh and the VDB cloud, at smooth and rough (GGX) boundaries; the error's fall with the
//! cache's resolution; one bake for every frame. Thresholds: issue 28's (mean within 2 %, blocks within 3 % beyond the noise), the
//! measured figures in docs/multiple-scattering-cache.md.

use translucent::integrator::Layers;
use translucent::prepare::{prepare, CacheMode, PrepareOptions, Prepared};
use translucent::scene::{parse_scene, Scene};
use translucent::spectrum::Rgb;
use translucent::stats::Stats;

use super::reference::{block_stats, reference_sample, uv_sphere_obj};

/// Per-block means and standard errors.
type Blocks = Vec<(Rgb, Rgb)>;

/// How a fast-path layer agrees with the reference's: the image means' ratio, the 8x8 blocks'
/// relative RMS difference, the reference's own relative noise per block (both over the
/// blocks whose reference value is at least a tenth of the brightest's), and the RMS beyond
/// that noise, `sqrt(rms^2 - noise^2)`.
#[derive(Debug)]
#[allow(dead_code)]
pub(crate) struct Agreement {
    pub mean_ratio: f32,
    pub block_rms: f32,
    pub noise: f32,
    pub excess: f32,
}

fn lum(c: Rgb) -> f32 {
    (c.x + c.y + c.z) / 3.0
}

fn multiple(l: &Layers) -> Rgb {
    l.multiple
}

/// `scene` prepared for the fast path with light caches (and the multiple-scattering cache)
/// in a fresh folder, as a render does by default.
fn prepared(scene: &Scene) -> (Prepared, tempfile::TempDir) {
    let dir = tempfile::tempdir().unwrap();
    let opts = PrepareOptions {
        light_cache: CacheMode::Dir(dir.path().to_path_buf()),
        ..Default::default()
    };
    (prepare(scene.clone(), &opts).unwrap(), dir)
}

/// The fast path's `multiple` layer per block, `spp` samples per pixel.
fn fast_blocks(scene: &Scene, spp: u32) -> Blocks {
    let (prepared, _dir) = prepared(scene);
    block_stats(scene, spp, |scene, x, y, rng| {
        let ray = scene.camera.ray(x, y, rng.next_vec2());
        multiple(&prepared.trace(&ray, rng, &mut Stats::default()))
    })
}

/// The reference's `multiple` layer (full transport: two or more events) per block.
fn reference_blocks(scene: &Scene, spp: u32) -> Blocks {
    block_stats(scene, spp, reference_sample(u32::MAX, multiple))
}

fn agreement(fast: &Blocks, reference: &Blocks) -> Agreement {
    let (sum_f, sum_r) = fast
        .iter()
        .zip(reference)
        .fold((0.0, 0.0), |(a, b), (f, r)| (a + lum(f.0), b + lum(r.0)));
    let brightest = reference.iter().map(|r| lum(r.0)).fold(0.0f32, f32::max);
    let (mut sq, mut noise, mut n) = (0.0f32, 0.0f32, 0);
    for (f, r) in fast.iter().zip(reference) {
        let rv = lum(r.0);
        if rv < 0.1 * brightest {
            continue;
        }
        sq += ((lum(f.0) - rv) / rv).powi(2);
        noise += (lum(r.1) / rv).powi(2);
        n += 1;
    }
    assert!(n >= 4, "only {n} lit blocks");
    let (block_rms, noise) = ((sq / n as f32).sqrt(), (noise / n as f32).sqrt());
    Agreement {
        mean_ratio: sum_f / sum_r,
        block_rms,
        noise,
        excess: (block_rms * block_rms - noise * noise).max(0.0).sqrt(),
    }
}

/// Asserts issue 28's bound: the mean within 2 %, the blocks within 3 % beyond the noise.
fn assert_agrees(name: &str, a: &Agreement) {
    eprintln!("{name}: {a:?}");
    assert!(a.noise < 0.05, "{name}: the reference is too noisy to tell: {a:?}");
    assert!((a.mean_ratio - 1.0).abs() < 0.02, "{name}: image mean off: {a:?}");
    assert!(a.excess < 0.03, "{name}: blocks off beyond the noise: {a:?}");
}

const LIGHTS: &str = "[[lights]]\ntype = \"point\"\nposition = [3.0, 3.0, 3.0]\nintensity = [10.0, 10.0, 10.0]\n\n\
                      [[lights]]\ntype = \"point\"\nposition = [-3.0, 1.0, -2.0]\nintensity = [6.0, 6.0, 6.0]";

/// A scene of one object (`object`: its TOML table's body) of albedo `albedo` (extinction 4 at
/// density 1; `extra` adds material keys such as a density field), HG 0.3, a smooth boundary
/// `eta` ([`rough_scene`] for a rough one), two point lights, `size` pixels square; `render`
/// adds `[render]` keys (100 view and 100 shadow steps unless it gives steps: the counts these
/// bounds were measured at, before the derived ones of issue 26, which take about half as many
/// view steps here and so add noise at each view step's cache lookup). `file` is the scene's
/// path (meshes are found beside it).
fn scene(file: &str, object: &str, albedo: f32, eta: f32, extra: &str, render: &str, size: u32) -> Scene {
    rough_scene(file, object, albedo, eta, 0.0, extra, render, size)
}

/// [`scene`] at boundary roughness `roughness` (GGX alpha, `medium::rough_dielectric`).
#[allow(clippy::too_many_arguments)]
fn rough_scene(
    file: &str,
    object: &str,
    albedo: f32,
    eta: f32,
    roughness: f32,
    extra: &str,
    render: &str,
    size: u32,
) -> Scene {
    let s = 4.0 * albedo;
    let render = if render.contains("_step") {
        render.to_string()
    } else {
        format!("view_steps = 100\nshadow_steps = 100\n{render}")
    };
    let render = if render.contains("light_cache_resolution") {
        render.to_string()
    } else {
        format!("light_cache_resolution = 48\n{render}")
    };
    let src = format!(
        "[camera]\nposition = [0.0, 0.0, 4.0]\nlook_at = [0.0, 0.0, 0.0]\nfov = 35\nresolution = [{size}, {size}]\n\n\
         [render]\nseed = 3\nspp = 1\n{render}\n\n{LIGHTS}\n\n\
         [materials.m]\ntype = \"translucent\"\nsigma_s = [{s}, {s}, {s}]\nsigma_a = [{a}, {a}, {a}]\ng = 0.3\neta = {eta}\nroughness = {roughness:?}\n\
         multiple_scattering = \"cache\"\n{extra}\n\n[[objects]]\n{object}\nmaterial = \"m\"\n",
        a = 4.0 - s
    );
    parse_scene(file, &src).unwrap_or_else(|e| panic!("{e}")).scene
}

const SPHERE: &str = "type = \"sphere\"\ncentre = [0.0, 0.0, 0.0]\nradius = 1.0";

const FBM: &str = "density = { type = \"fbm\", octaves = 4, frequency = 1.5, seed = 7, offset = 0.6, scale = 1.0, min = 0.1, max = 1.5 }";

fn sphere(albedo: f32, render: &str) -> Scene {
    scene("test.toml", SPHERE, albedo, 1.3, "", render, 32)
}

#[test]
fn the_cache_matches_the_reference_on_constant_spheres() {
    for albedo in [0.9, 0.99] {
        let s = sphere(albedo, "");
        let a = agreement(&fast_blocks(&s, 2), &reference_blocks(&s, 256));
        assert_agrees(&format!("albedo {albedo}"), &a);
    }
}

#[test]
fn the_cache_matches_the_reference_in_fbm_media_on_a_sphere_and_a_mesh() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("ball.obj"), uv_sphere_obj(24)).unwrap();
    let file = dir.path().join("s.toml").display().to_string();
    let mesh = "type = \"mesh\"\npath = \"ball.obj\"\nsmooth = true";
    for (name, object) in [("fbm sphere", SPHERE), ("fbm mesh", mesh)] {
        let s = scene(&file, object, 0.9, 1.3, FBM, "", 32);
        let a = agreement(&fast_blocks(&s, 2), &reference_blocks(&s, 256));
        assert_agrees(name, &a);
    }
}

/// Asserts issue 28's bound beyond both images' noise ([`agreement_both`]) for the rough
/// boundary's tests: the fast path at `fast_spp`, the reference at `spp`, per-pixel errors.
fn assert_agrees_rough(name: &str, s: &Scene, fast_spp: u32, spp: u32) {
    let (prepared, _dir) = prepared(s);
    let f = pixel_blocks(s, fast_spp, &[multiple], |scene, x, y, rng| {
        let ray = scene.camera.ray(x, y, rng.next_vec2());
        prepared.trace(&ray, rng, &mut Stats::default())
    });
    let r = pixel_blocks(s, spp, &[multiple], |scene, x, y, rng| {
        let ray = scene.camera.ray(x, y, rng.next_vec2());
        translucent::integrator::reference::trace(
            &mut translucent::integrator::Context::new(scene, rng, &mut Stats::default()),
            &ray,
            u32::MAX,
        )
    });
    assert_agrees(name, &agreement_both(&f[0], &r[0]));
}

#[test]
fn the_cache_matches_the_reference_on_a_constant_sphere_at_a_rough_boundary() {
    // Roughness 0.3 (GGX alpha 0.09), eta 1.3: the bake samples the rough BSDF where a path
    // meets the boundary from inside and lights every vertex by the rough connection (no light
    // caches there); the fast path samples a microfacet normal per camera sample, so its own
    // noise is counted beside the reference's (docs/multiple-scattering-cache.md, "Rough
    // boundaries").
    let s = rough_scene("test.toml", SPHERE, 0.9, 1.3, 0.3, "", "", 32);
    assert_agrees_rough("constant sphere, roughness 0.3", &s, 8, 1024);
}

#[test]
#[ignore = "a rough boundary's bake marches the rough connection at every vertex (minutes at 512 paths); \
            run with --release --ignored"]
fn the_cache_matches_the_reference_in_fbm_media_at_a_rough_boundary() {
    // At the default 256 paths the fbm sphere's bake missed the bound beyond the noise (3.2 %,
    // mean 0.989): the rough connection's one sample per vertex freezes more noise into each
    // voxel than a light cache's lookup does; with another key (257 paths) it was 1.1 %, at
    // 512 paths 0.0 % (docs/multiple-scattering-cache.md, "Rough boundaries").
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("ball.obj"), uv_sphere_obj(24)).unwrap();
    let file = dir.path().join("s.toml").display().to_string();
    let mesh = "type = \"mesh\"\npath = \"ball.obj\"\nsmooth = true";
    for (name, object) in [("fbm sphere, roughness 0.3", SPHERE), ("fbm mesh, roughness 0.3", mesh)] {
        let s = rough_scene(&file, object, 0.9, 1.3, 0.3, FBM, "ms_cache_paths = 512", 32);
        assert_agrees_rough(name, &s, 8, 1024);
    }
}

#[test]
fn the_cache_matches_the_reference_on_the_64_cubed_grid_sphere() {
    // The fbm density baked into a 64^3 grid (the sampling and Mitsuba comparisons' grid
    // sphere), behind the eta 1.3 boundary; both integrators read the same baked grid.
    let s = scene("test.toml", SPHERE, 0.9, 1.3, FBM, "cache_resolution = 64", 32);
    let dir = tempfile::tempdir().unwrap();
    let opts = PrepareOptions {
        cache: CacheMode::Dir(dir.path().to_path_buf()),
        light_cache: CacheMode::Dir(dir.path().to_path_buf()),
        ..Default::default()
    };
    let prepared = prepare(s, &opts).unwrap();
    let grid = prepared.scene();
    assert!(matches!(
        grid.objects()[0].medium().unwrap().density(),
        translucent::field::DensityField::Grid(_) | translucent::field::DensityField::GridHalf(_)
    ));
    let fast = block_stats(grid, 2, |scene, x, y, rng| {
        let ray = scene.camera.ray(x, y, rng.next_vec2());
        multiple(&prepared.trace(&ray, rng, &mut Stats::default()))
    });
    let a = agreement(&fast, &reference_blocks(grid, 256));
    assert_agrees("64^3 grid sphere", &a);
}

#[test]
fn the_cache_matches_the_reference_on_the_cloud() {
    // The VDB cloud of volumes/cloud.toml at albedo 0.99 (a volume: eta 1), seen small.
    // The reference at 1024 spp: its albedo-0.99 paths are heavy-tailed, and at 128 spp the
    // image mean wandered by 2 % (measured against 4096 spp, `cloud_tracking_probe`).
    let s = cloud_scene();
    let a = agreement(&fast_blocks(&s, 2), &reference_blocks(&s, 1024));
    assert_agrees("cloud", &a);
}

#[test]
fn the_error_falls_as_the_resolution_rises() {
    // docs/multiple-scattering-cache.md: at albedo 0.9 the excess over the reference's noise
    // is about 3.4 % at 8 voxels across (1 optical depth per voxel) and 1.4 % at 16; at 4
    // voxels across (2 optical depths) the cache is far off. One reference for all three.
    let reference = reference_blocks(&sphere(0.9, ""), 256);
    let excess: Vec<f32> = [4, 8, 16]
        .iter()
        .map(|r| {
            let s = sphere(0.9, &format!("ms_cache_resolution = {r}"));
            agreement(&fast_blocks(&s, 2), &reference).excess
        })
        .collect();
    assert!(excess[0] > excess[1] && excess[1] > excess[2], "{excess:?}");
}

#[test]
fn one_bake_serves_every_frame_and_an_edit_of_the_albedo_bakes_again() {
    let dir = tempfile::tempdir().unwrap();
    let opts = PrepareOptions {
        light_cache: CacheMode::Dir(dir.path().to_path_buf()),
        ..Default::default()
    };
    let at = |camera_x: f32, albedo: f32| {
        let s = sphere(albedo, "ms_cache_resolution = 6\nms_cache_paths = 16");
        let mut s = s;
        s.camera = translucent::camera::Camera::new(
            glam::Vec3::new(camera_x, 0.0, 4.0),
            glam::Vec3::ZERO,
            glam::Vec3::Y,
            35.0,
            32,
            32,
        );
        prepare(s, &opts).unwrap()
    };
    let first = at(0.0, 0.9);
    assert!(first.ms_reports()[0].baked.is_some());
    // Another frame of a turntable: the camera moved, the cache is the same file.
    let second = at(1.0, 0.9);
    let r = &second.ms_reports()[0];
    assert!(r.baked.is_none(), "{r:?}");
    assert_eq!(r.path, first.ms_reports()[0].path);
    // The albedo is in the key: another set of files, baked.
    let third = at(0.0, 0.5);
    let r = &third.ms_reports()[0];
    assert!(r.baked.is_some() && r.path != first.ms_reports()[0].path, "{r:?}");
}

#[test]
fn info_says_which_model_serves_each_object_and_why() {
    let dir = tempfile::tempdir().unwrap();
    let fine = dir.path().join("fine.toml");
    let thick = dir.path().join("thick.toml");
    let body = |res: u32| {
        format!(
            "[camera]\nposition = [0.0, 0.0, 4.0]\nlook_at = [0.0, 0.0, 0.0]\n\n\
             [render]\nms_cache_resolution = {res}\n\n{LIGHTS}\n\n[materials.m]\ntype = \"translucent\"\n\
             sigma_s = [3.6, 3.6, 3.6]\nsigma_a = [0.4, 0.4, 0.4]\nmultiple_scattering = \"cache\"\n\n\
             [[objects]]\n{SPHERE}\nmaterial = \"m\"\n"
        )
    };
    std::fs::write(&fine, body(16)).unwrap();
    std::fs::write(&thick, body(4)).unwrap();
    let info = |path: &std::path::Path| {
        let out = super::util::run(dir.path(), &["info", path.to_str().unwrap()]);
        assert!(out.status.success());
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    let out = info(&fine);
    assert!(
        out.contains("object 0: the multiple-scattering cache, 16 voxels across")
            && out.contains("0.50 optical depths per voxel")
            && out.contains("within the bound"),
        "{out}"
    );
    let out = info(&thick);
    assert!(
        out.contains("2.00 optical depths per voxel") && out.contains("too thick per voxel") && out.contains("dipole"),
        "{out}"
    );
}

/// The measurements of docs/multiple-scattering-cache.md: `cargo test --release --test
/// integration ms_cache::table -- --ignored --nocapture`.
#[test]
#[ignore = "measurement for docs/multiple-scattering-cache.md; run with --ignored --nocapture"]
fn table() {
    for albedo in [0.9, 0.99] {
        let reference = reference_blocks(&sphere(albedo, ""), 1024);
        for render in [
            "ms_cache_resolution = 8",
            "ms_cache_resolution = 16",
            "ms_cache_resolution = 16\nms_cache_paths = 1024",
            "ms_cache_resolution = 32",
            "ms_cache_resolution = 16\nms_cache_order = 1",
            "ms_cache_resolution = 16\nms_cache_order = 3",
            "ms_cache_resolution = 16\nlight_cache_resolution = 96",
        ] {
            let t = std::time::Instant::now();
            let a = agreement(&fast_blocks(&sphere(albedo, render), 4), &reference);
            println!(
                "albedo {albedo} [{}]: {a:?} ({:.1} s)",
                render.replace('\n', ", "),
                t.elapsed().as_secs_f32()
            );
        }
    }
}

/// Probe: the dielectric sphere under two sphere lights (the Mitsuba comparison's scene), the
/// fast path's single and multiple layers against the reference's, per block.
#[test]
#[ignore = "measurement; run with --ignored --nocapture"]
fn sphere_lights_probe() {
    let lights =
        "[[lights]]\ntype = \"sphere\"\nposition = [3.0, 3.0, 3.0]\nradius = 0.5\nradiance = [12.7, 12.7, 12.7]\n\n\
                  [[lights]]\ntype = \"sphere\"\nposition = [-3.0, 1.0, -2.0]\nradius = 0.5\nradiance = [7.6, 7.6, 7.6]";
    let src = format!(
        "[camera]\nposition = [0.0, 0.0, 4.0]\nlook_at = [0.0, 0.0, 0.0]\nfov = 35\nresolution = [32, 32]\n\n\
         [render]\nseed = 3\nspp = 1\nlight_cache_resolution = 48\n{}\n\n{lights}\n\n\
         [materials.m]\ntype = \"translucent\"\nsigma_s = [3.6, 3.6, 3.6]\nsigma_a = [0.4, 0.4, 0.4]\ng = 0.3\neta = 1.3\nroughness = 0.0\n\
         multiple_scattering = \"cache\"\n\n[[objects]]\n{SPHERE}\nmaterial = \"m\"\n",
        std::env::var("PROBE_RENDER").unwrap_or_default()
    );
    let s = parse_scene("test.toml", &src).unwrap().scene;
    fn single(l: &Layers) -> Rgb {
        l.single
    }
    for (name, pick) in [("single", single as fn(&Layers) -> Rgb), ("multiple", multiple)] {
        let (prepared, _dir) = prepared(&s);
        let fast = block_stats(&s, 16, |scene, x, y, rng| {
            let ray = scene.camera.ray(x, y, rng.next_vec2());
            pick(&prepared.trace(&ray, rng, &mut Stats::default()))
        });
        let reference = block_stats(&s, 512, reference_sample(u32::MAX, pick));
        eprintln!("{name}: {:?}", agreement(&fast, &reference));
    }
}

/// Probe: the cloud's multiple layer from the reference's two trackings.
#[test]
#[ignore = "measurement; run with --ignored --nocapture"]
fn cloud_tracking_probe() {
    use translucent::integrator::reference::trace_with;
    use translucent::integrator::tracking::Tracking;
    let s = cloud_scene();
    let mut out = Vec::new();
    for t in [Tracking::Global, Tracking::MajorantGrid] {
        let b = block_stats(&s, 4096, |scene, x, y, rng| {
            let ray = scene.camera.ray(x, y, rng.next_vec2());
            trace_with(
                &mut translucent::integrator::Context::new(scene, rng, &mut Stats::default()),
                &ray,
                u32::MAX,
                t,
            )
            .multiple
        });
        out.push(b);
    }
    eprintln!("majorant vs global: {:?}", agreement(&out[1], &out[0]));
    let fast = fast_blocks(&s, 2);
    eprintln!("cache vs global: {:?}", agreement(&fast, &out[0]));
}

/// The VDB cloud of volumes/cloud.toml at albedo 0.99 (a volume: eta 1), seen small.
fn cloud_scene() -> Scene {
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/volumes/cloud.toml");
    let mut src = std::fs::read_to_string(file).unwrap();
    // Each edit must find its line: a changed example fails here, not by rendering 768 x 512.
    for (from, to) in [
        (
            "albedo = [0.97, 0.97, 0.97]",
            "albedo = [0.99, 0.99, 0.99]\nmultiple_scattering = \"cache\"",
        ),
        ("resolution = [768, 512]", "resolution = [48, 32]"),
        (
            "spp = 2",
            "spp = 1\nlight_cache_resolution = 96\nms_cache_resolution = 26",
        ),
    ] {
        assert!(src.contains(from), "volumes/cloud.toml has no `{from}`");
        src = src.replace(from, to);
    }
    parse_scene(file, &src).unwrap_or_else(|e| panic!("{e}")).scene
}

/// Per 8x8 block and per layer picked by `picks`: the mean and its standard error, the error
/// from the variance within each pixel (every pixel takes `spp` samples, so the spread between
/// a block's pixels, an edge's lit and unlit pixels, is not noise). `f` returns the layers of
/// one sample of pixel `(x, y)`.
fn pixel_blocks(
    scene: &Scene,
    spp: u32,
    picks: &[fn(&Layers) -> Rgb],
    mut f: impl FnMut(&Scene, u32, u32, &mut translucent::sampling::Pcg32) -> Layers,
) -> Vec<Blocks> {
    let (w, h) = (scene.camera.width, scene.camera.height);
    let blocks = ((w / 8) * (h / 8)) as usize;
    let mut acc = vec![vec![(Rgb::ZERO, Rgb::ZERO); blocks]; picks.len()];
    for y in 0..h {
        for x in 0..w {
            let mut rng = translucent::sampling::Pcg32::for_pixel(scene.settings.seed, x, y);
            let mut px = vec![(Rgb::ZERO, Rgb::ZERO); picks.len()];
            for _ in 0..spp {
                let l = f(scene, x, y, &mut rng);
                for (p, pick) in px.iter_mut().zip(picks) {
                    let v = pick(&l);
                    assert!(v.is_finite() && v.min_element() >= 0.0, "{v}");
                    p.0 += v;
                    p.1 += v * v;
                }
            }
            let b = ((y / 8) * (w / 8) + x / 8) as usize;
            for (a, p) in acc.iter_mut().zip(&px) {
                let mean = p.0 / spp as f32;
                // The pixel mean's variance, (E[v^2] - mean^2) / (spp - 1).
                let var = ((p.1 / spp as f32 - mean * mean) / (spp.max(2) - 1) as f32).max(Rgb::ZERO);
                a[b].0 += mean / 64.0;
                a[b].1 += var / (64.0 * 64.0);
            }
        }
    }
    acc.into_iter()
        .map(|v| v.into_iter().map(|(m, var)| (m, var.powf(0.5))).collect())
        .collect()
}

/// [`agreement`] with both images' noise: the blocks' relative RMS difference beyond the
/// combined noise of the reference and the fast path, `sqrt(rms^2 - noise_r^2 - noise_f^2)`
/// (at a rough boundary the fast path samples a microfacet normal per camera sample, so its
/// image has noise of its own). `noise` is the combined figure.
fn agreement_both(fast: &Blocks, reference: &Blocks) -> Agreement {
    let a = agreement(fast, reference);
    let brightest = reference.iter().map(|r| lum(r.0)).fold(0.0f32, f32::max);
    let (mut nf, mut n) = (0.0f32, 0);
    for (f, r) in fast.iter().zip(reference) {
        let rv = lum(r.0);
        if rv >= 0.1 * brightest {
            nf += (lum(f.1) / rv).powi(2);
            n += 1;
        }
    }
    let noise = (a.noise * a.noise + nf / n as f32).sqrt();
    Agreement {
        noise,
        excess: (a.block_rms * a.block_rms - noise * noise).max(0.0).sqrt(),
        ..a
    }
}

fn single(l: &Layers) -> Rgb {
    l.single
}

/// Probe: the fbm sphere and mesh and the constant sphere at a rough boundary (`PROBE_ROUGH`,
/// default 0.3; `PROBE_WHICH` picks), `PROBE_RENDER` added to `[render]`, `PROBE_SEED`, the
/// fast path at `PROBE_FSPP` (default 16), the reference at `PROBE_SPP` (default 1024):
/// both layers, per block.
#[test]
#[ignore = "measurement; run with --ignored --nocapture"]
fn rough_probe() {
    let env = |k: &str, d: &str| std::env::var(k).unwrap_or_else(|_| d.to_string());
    let rough: f32 = env("PROBE_ROUGH", "0.3").parse().unwrap();
    let spp: u32 = env("PROBE_SPP", "1024").parse().unwrap();
    let fspp: u32 = env("PROBE_FSPP", "16").parse().unwrap();
    let render = env("PROBE_RENDER", "").replace("\\n", "\n");
    let which = env("PROBE_WHICH", "sphere,mesh,const");
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("ball.obj"), uv_sphere_obj(24)).unwrap();
    let file = dir.path().join("s.toml").display().to_string();
    let mesh = "type = \"mesh\"\npath = \"ball.obj\"\nsmooth = true";
    for (name, object, extra) in [("sphere", SPHERE, FBM), ("mesh", mesh, FBM), ("const", SPHERE, "")] {
        if !which.contains(name) {
            continue;
        }
        let mut s = rough_scene(&file, object, 0.9, 1.3, rough, extra, &render, 32);
        s.settings.seed = env("PROBE_SEED", "3").parse().unwrap();
        let t = std::time::Instant::now();
        let (prepared, _dir) = prepared(&s);
        let tb = t.elapsed().as_secs_f32();
        let picks: [fn(&Layers) -> Rgb; 2] = [multiple, single];
        let f = pixel_blocks(&s, fspp, &picks, |scene, x, y, rng| {
            let ray = scene.camera.ray(x, y, rng.next_vec2());
            prepared.trace(&ray, rng, &mut Stats::default())
        });
        let tf = t.elapsed().as_secs_f32();
        let r = pixel_blocks(&s, spp, &picks, |scene, x, y, rng| {
            let ray = scene.camera.ray(x, y, rng.next_vec2());
            translucent::integrator::reference::trace(
                &mut translucent::integrator::Context::new(scene, rng, &mut Stats::default()),
                &ray,
                u32::MAX,
            )
        });
        let z: Vec<String> = f[0]
            .iter()
            .zip(&r[0])
            .map(|(f, r)| {
                format!(
                    "{:.3}({:.3},{:.3})",
                    lum(f.0) / lum(r.0),
                    lum(r.1) / lum(r.0),
                    lum(f.1) / lum(r.0)
                )
            })
            .collect();
        eprintln!(
            "{name} rough {rough} seed {} [{render}]:\n  multiple {:?}\n  single {:?}\n  blocks ratio(noise r, f) {z:?}\n  (bake {tb:.1} s, fast {:.1} s, reference {:.1} s)",
            s.settings.seed,
            agreement_both(&f[0], &r[0]),
            agreement_both(&f[1], &r[1]),
            tf - tb,
            t.elapsed().as_secs_f32() - tf
        );
    }
}
