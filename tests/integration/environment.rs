//! The environment light (`[[lights]] type = "environment"`): constant and lat-long EXR maps
//! parse, build and render in both integrators; the white furnace; the fast path against the
//! reference in single scattering; rotation; light groups; bad input. The sampling density's
//! own tests (normalisation, chi-square) are beside the code, in `src/light/environment.rs`.

use std::path::Path;

use glam::Vec3;
use translucent::image::exr_io::write_exr;
use translucent::image::film::Film;
use translucent::prepare::{IntegratorKind, Prepared};
use translucent::render::render;
use translucent::sampling::Pcg32;
use translucent::scene::load_scene;
use translucent::spectrum::Rgb;
use translucent::stats::Stats;

/// Writes a lat-long map of `w x h` texels (row 0 the top) as an RGB EXR at `path`.
pub fn write_map(path: &Path, w: u32, h: u32, texel: impl Fn(u32, u32) -> Rgb) {
    let pixels: Vec<Rgb> = (0..h)
        .flat_map(|j| (0..w).map(move |i| (i, j)))
        .map(|(i, j)| texel(i, j))
        .collect();
    let film = Film {
        width: w,
        height: h,
        layers: vec![(String::new(), pixels)],
        channels: Vec::new(),
    };
    write_exr(path, &film).unwrap();
}

/// A sky: a bright sun texel up and to the side, a blue gradient above the horizon, a dark
/// ground below it.
pub fn sky(i: u32, j: u32) -> Rgb {
    let (w, h) = (32, 16);
    if (i, j) == (w * 5 / 8, h / 4) {
        return Rgb::new(300.0, 280.0, 240.0);
    }
    if j >= h / 2 {
        return Rgb::new(0.05, 0.04, 0.03);
    }
    Rgb::new(0.3, 0.5, 0.9) * (0.5 + j as f32 / h as f32) + Rgb::splat(0.01 * i as f32)
}

/// A scene file in `dir` with `light` as its lights and a translucent sphere of `material`.
fn scene_file(dir: &Path, light: &str, material: &str, extra_render: &str) -> std::path::PathBuf {
    let src = format!(
        "[camera]\nposition = [0, 0.3, 4]\nlook_at = [0, 0, 0]\nfov = 40\nresolution = [12, 10]\n\
         [render]\nseed = 5\nspp = 4\nview_step = 0.05\nshadow_step = 0.05\n{extra_render}\n\
         {light}\n[materials.m]\ntype = \"translucent\"\n{material}\n\
         [[objects]]\ntype = \"sphere\"\ncentre = [0, 0, 0]\nradius = 1\nmaterial = \"m\"\n"
    );
    let path = dir.join("scene.toml");
    std::fs::write(&path, src).unwrap();
    path
}

const WAX: &str = "sigma_s = [1.5, 1.0, 0.6]\nsigma_a = [0.3, 0.5, 0.9]\ng = 0.3\neta = 1.3\nroughness = 0.2\n";

fn load(path: &Path) -> translucent::scene::Scene {
    load_scene(path).unwrap_or_else(|e| panic!("{e:#}")).scene
}

fn render_with(scene: translucent::scene::Scene, kind: IntegratorKind) -> Film {
    render(&Prepared::procedural_with(scene, kind), None).film
}

#[test]
fn constant_and_map_environments_render_in_both_integrators() {
    let dir = tempfile::tempdir().unwrap();
    write_map(&dir.path().join("sky.exr"), 32, 16, sky);
    for light in [
        "[[lights]]\ntype = \"environment\"\nradiance = [0.5, 0.6, 0.7]\n",
        "[[lights]]\ntype = \"environment\"\nmap = \"sky.exr\"\nscale = 0.5\nrotation = 30\nname = \"sky\"\n",
    ] {
        let scene = load(&scene_file(dir.path(), light, WAX, ""));
        for kind in [
            IntegratorKind::Fast,
            IntegratorKind::Reference { max_scatter: u32::MAX },
        ] {
            let film = render_with(scene.clone(), kind);
            let img = film.combined();
            assert!(
                img.iter().all(|p| p.is_finite() && p.min_element() >= 0.0),
                "{light} {kind:?}"
            );
            // The corners see the environment; the sphere scatters its light (every channel,
            // summed over the pixels: the reference's paths each carry one hero channel).
            assert!(img[0].min_element() > 0.0, "{light} {kind:?}: {}", img[0]);
            let single: Rgb = film.layer("single").unwrap().iter().sum();
            assert!(
                single.min_element() > 0.0,
                "{light} {kind:?}: single scattering {single}"
            );
        }
    }
}

#[test]
fn a_ray_that_leaves_the_scene_sees_the_environment_in_its_direction() {
    let dir = tempfile::tempdir().unwrap();
    // The map's centre column looks along -Z: a camera at +Z looking at the origin sees it.
    write_map(&dir.path().join("sky.exr"), 32, 16, |i, j| {
        Rgb::new(i as f32, j as f32, 1.0)
    });
    let light = "[[lights]]\ntype = \"environment\"\nmap = \"sky.exr\"\nscale = 2\n";
    let scene = load(&scene_file(dir.path(), light, WAX, ""));
    let prepared = Prepared::procedural(scene.clone());
    let reference = Prepared::procedural_with(scene.clone(), IntegratorKind::Reference { max_scatter: 1 });
    let mut rng = Pcg32::new(1, 1);
    // Texel centres: column 16 (u = 16.5 / 32) is 1/64 turn from -Z toward +X; at the
    // horizon (v = 0.5) the lookup is halfway between rows 7 and 8.
    let d = glam::Mat3::from_rotation_y(-std::f32::consts::PI / 32.0) * Vec3::NEG_Z;
    let ray = translucent::geometry::Ray::new(Vec3::new(5.0, 5.0, 5.0), d);
    for p in [&prepared, &reference] {
        let l = p.trace(&ray, &mut rng, &mut Stats::default());
        assert_eq!(l.combined(), l.other);
        assert!(
            (l.other - Rgb::new(16.0, 7.5, 1.0) * 2.0).abs().max_element() < 1e-3,
            "{}",
            l.other
        );
        // The zenith sees the top row (green 0, blue 1).
        let up = translucent::geometry::Ray::new(Vec3::new(5.0, 5.0, 5.0), Vec3::Y);
        let l = p.trace(&up, &mut rng, &mut Stats::default()).other;
        assert!((l.z - 2.0).abs() < 1e-4 && l.y.abs() < 1e-4, "{l}");
    }
}

#[test]
fn bad_environment_lights_are_refused_naming_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_map(&d.join("ok.exr"), 4, 2, |_, _| Rgb::ONE);
    write_map(&d.join("nan.exr"), 4, 2, |i, j| {
        if (i, j) == (2, 1) {
            Rgb::new(1.0, f32::NAN, 1.0)
        } else {
            Rgb::ONE
        }
    });
    write_map(&d.join("neg.exr"), 4, 2, |i, j| {
        if (i, j) == (3, 0) {
            Rgb::new(1.0, 1.0, -0.5)
        } else {
            Rgb::ONE
        }
    });
    write_map(&d.join("inf.exr"), 4, 2, |i, j| {
        if (i, j) == (0, 1) {
            Rgb::new(f32::INFINITY, 1.0, 1.0)
        } else {
            Rgb::ONE
        }
    });
    std::fs::write(d.join("sky.png"), b"\x89PNG\r\n\x1a\nnot an exr").unwrap();
    // An EXR with a luminance channel only.
    let film = Film {
        width: 2,
        height: 1,
        layers: Vec::new(),
        channels: vec![("Y".to_string(), vec![1.0, 2.0])],
    };
    write_exr(&d.join("grey.exr"), &film).unwrap();
    let env = "[[lights]]\ntype = \"environment\"\n";
    let cases: Vec<(String, &str, &[&str])> = vec![
        (
            format!("{env}map = \"missing.exr\"\n"),
            "",
            &["lights[0].map", "missing.exr", "does not exist"],
        ),
        (
            format!("{env}map = \"sky.png\"\n"),
            "",
            &["lights[0].map", "sky.png", "as an EXR"],
        ),
        (
            format!("{env}map = \"nan.exr\"\n"),
            "",
            &["lights[0].map", "(column 2, row 1)", "NaN"],
        ),
        (
            format!("{env}map = \"neg.exr\"\n"),
            "",
            &["lights[0].map", "(column 3, row 0)", "negative"],
        ),
        (
            format!("{env}map = \"inf.exr\"\n"),
            "",
            &["lights[0].map", "(column 0, row 1)", "infinite"],
        ),
        (
            format!("{env}map = \"grey.exr\"\n"),
            "",
            &["lights[0].map", "no R, G, B"],
        ),
        (
            format!("{env}map = \"ok.exr\"\nscale = -1\n"),
            "",
            &["lights[0].scale", ">= 0"],
        ),
        (
            format!("{env}map = \"ok.exr\"\nrotation = nan\n"),
            "",
            &["lights[0].rotation", "finite"],
        ),
        (
            format!("{env}map = \"ok.exr\"\nrotation = [0, nan, 0]\n"),
            "",
            &["lights[0].rotation", "finite"],
        ),
        (
            format!("{env}map = \"ok.exr\"\nrotation = [0, 1e9, 0]\n"),
            "",
            &["lights[0].rotation", "within"],
        ),
        (
            format!("{env}map = \"ok.exr\"\nrotation = [10, 20]\n"),
            "",
            &["rotation"],
        ),
        (
            format!("{env}radiance = [1, -1, 1]\n"),
            "",
            &["lights[0].radiance", ">= 0"],
        ),
        (
            format!("{env}radiance = [1, 1, 1]\nmap = \"ok.exr\"\n"),
            "",
            &["lights[0].map", "not both"],
        ),
        (env.to_string(), "", &["lights[0].radiance", "needs `radiance`"]),
        (
            format!("{env}radiance = [1, 1, 1]\n{env}map = \"ok.exr\"\n"),
            "",
            &["lights[1].type", "second environment light"],
        ),
        (
            format!("{env}radiance = [1, 1, 1]\n"),
            "background = [0.1, 0.1, 0.1]",
            &["render.background", "environment light"],
        ),
        (
            format!("{env}radiance = [1, 1, 1]\ncache = \"x.lcache\"\n"),
            "",
            &["cache"],
        ),
    ];
    for (light, render, wants) in cases {
        let path = scene_file(d, &light, WAX, render);
        let e = match load_scene(&path) {
            Ok(_) => panic!("accepted:\n{light}"),
            Err(e) => format!("{e:#}"),
        };
        for want in wants {
            assert!(e.contains(want), "{light}: {e}\n(wanted {want:?})");
        }
    }
    // The good map loads, turned by one angle or three.
    load(&scene_file(d, &format!("{env}map = \"ok.exr\"\n"), WAX, ""));
    load(&scene_file(
        d,
        &format!("{env}map = \"ok.exr\"\nrotation = [-90, 0, 30]\n"),
        WAX,
        "",
    ));
}

/// The sampled direction of the environment, at the scene's light-sample values, for
/// completeness of the public API: `Light::sample` of the environment is at infinity.
/// Issue 25, item 10: radiances that overflow (or come near the f32 range, where what the
/// renderer derives from them does) are refused at load, naming the key, as rectangle lights'
/// were: a sphere light's power over a tiny radius, an environment's scale times its texels
/// or its constant radiance. On main the first two were accepted and rendered black.
#[test]
fn radiances_that_overflow_are_refused_at_load() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_map(&d.join("ok.exr"), 4, 2, |i, _| Rgb::splat(1.0 + i as f32));
    let env = "[[lights]]\ntype = \"environment\"\n";
    let sphere = "[[lights]]\ntype = \"sphere\"\nposition = [0, 3, 0]\n";
    let rect = "[[lights]]\ntype = \"rect\"\nposition = [0, 3, 0]\nedge_u = [1, 0, 0]\nedge_v = [0, 0, 1]\n";
    let cases: Vec<(String, &[&str])> = vec![
        (
            format!("{sphere}radius = 1e-9\npower = [1e30, 1e30, 1e30]\n"),
            &["lights[0].power", "above 1e20"],
        ),
        (
            format!("{sphere}radius = 1e-3\npower = [1e18, 1, 1]\n"),
            &["lights[0].power", "above 1e20"],
        ),
        (
            format!("{sphere}radius = 0.5\nradiance = [1, 3e20, 1]\n"),
            &["lights[0].radiance", "above 1e20"],
        ),
        (
            format!("{rect}power = [1e38, 1e38, 1e38]\n"),
            &["lights[0].power", "above 1e20"],
        ),
        (
            format!("{env}map = \"ok.exr\"\nscale = 1e38\n"),
            &["lights[0].scale", "brightest texel"],
        ),
        (
            format!("{env}map = \"ok.exr\"\nscale = 1e20\n"),
            &["lights[0].scale", "brightest texel"],
        ),
        (
            format!("{env}radiance = [1e30, 1, 1]\nscale = 1e10\n"),
            &["lights[0].radiance", "above 1e20"],
        ),
    ];
    for (light, wants) in cases {
        let path = scene_file(d, &light, WAX, "");
        let e = match load_scene(&path) {
            Ok(_) => panic!("accepted:\n{light}"),
            Err(e) => format!("{e:#}"),
        };
        for want in wants {
            assert!(e.contains(want), "{light}: {e}\n(wanted {want:?})");
        }
    }
    // Bright but bounded lights load.
    load(&scene_file(
        d,
        &format!("{env}map = \"ok.exr\"\nscale = 1e19\n"),
        WAX,
        "",
    ));
    load(&scene_file(
        d,
        &format!("{sphere}radius = 1e-3\npower = [1e10, 1, 1]\n"),
        WAX,
        "",
    ));
}

/// A tiny sphere or rectangle light whose power over its size is an ordinary radiance is
/// accepted with that radiance: the radiance of one watt is computed in f64, where in f32 it
/// overflowed for radii below about 1e-20 and every such light was refused as infinitely
/// bright (found by the fuzz tests' light class, issue 25).
#[test]
fn tiny_lights_of_ordinary_radiance_are_accepted() {
    use translucent::light::Light;
    let scene = |light: &str| {
        let src = format!(
            "[camera]\nposition = [0, 0, 5]\n{light}[materials.m]\ntype = \"diffuse\"\nalbedo = [0.5, 0.5, 0.5]\n\
             [[objects]]\ntype = \"sphere\"\nradius = 1\nmaterial = \"m\"\n"
        );
        translucent::scene::parse_scene("t.toml", &src)
            .unwrap_or_else(|e| panic!("{e}"))
            .scene
    };
    // 1.4e-45 W over r = 4.8e-25: 1.4e-45 / (4 pi^2 2.3e-49) = 154 W/(sr unit^2).
    let (power, r) = (1.4e-45f64, 4.8e-25f64);
    let want = power / (4.0 * std::f64::consts::PI.powi(2) * r * r);
    let s = scene(&format!(
        "[[lights]]\ntype = \"sphere\"\nposition = [0, 3, 0]\nradius = {r:e}\npower = [{power:e}, {power:e}, 0]\n"
    ));
    let Light::Sphere { radiance, .. } = s.lights[0] else {
        panic!()
    };
    assert!(
        ((radiance.x as f64) - want).abs() < 1e-3 * want && radiance.z == 0.0,
        "{radiance} against {want}"
    );
    // Edges of 1e-21 (an area of 1e-42, below f32's normal range), 1e-40 W one-sided.
    let s = scene("[[lights]]\ntype = \"rect\"\nposition = [0, 3, 0]\nedge_u = [1e-21, 0, 0]\nedge_v = [0, 0, 1e-21]\npower = [1e-40, 1e-40, 1e-40]\n");
    let Light::Rect { radiance, .. } = s.lights[0] else {
        panic!()
    };
    let want = 1e-40 / (std::f64::consts::PI * 1e-42);
    assert!(
        ((radiance.x as f64) - want).abs() < 1e-3 * want,
        "{radiance} against {want}"
    );
}

#[test]
fn environment_light_samples_are_at_infinity() {
    let dir = tempfile::tempdir().unwrap();
    write_map(&dir.path().join("sky.exr"), 32, 16, sky);
    let scene = load(&scene_file(
        dir.path(),
        "[[lights]]\ntype = \"environment\"\nmap = \"sky.exr\"\n",
        WAX,
        "",
    ));
    let light = &scene.lights[0];
    assert!(!light.is_delta());
    let mut rng = Pcg32::new(3, 3);
    for _ in 0..100 {
        let s = light.sample(Vec3::ZERO, rng.next_vec2()).unwrap();
        assert_eq!(s.dist, f32::INFINITY);
        let pdf = light.pdf(Vec3::ZERO, s.wi);
        let (_, l) = light.hit(Vec3::ZERO, s.wi).unwrap();
        assert!((s.irradiance * pdf - l).abs().max_element() <= 1e-3 * (1.0 + l.max_element()));
    }
}

/// An index-matched (`eta = 1`), non-absorbing sphere of grey scattering `sigma_s` and HG `g`
/// under the constant environment `l`, seen whole from +Z.
fn furnace_scene(dir: &Path, sigma_s: f32, g: f32, l: [f32; 3], spp: u32) -> translucent::scene::Scene {
    let light = format!("[[lights]]\ntype = \"environment\"\nradiance = {l:?}\n");
    let material = format!("sigma_s = [{sigma_s}, {sigma_s}, {sigma_s}]\nsigma_a = [0, 0, 0]\ng = {g}\neta = 1.0\n");
    let path = scene_file(dir, &light, &material, "");
    let src = std::fs::read_to_string(&path)
        .unwrap()
        .replace("position = [0, 0.3, 4]", "position = [0, 0, 4]")
        .replace("fov = 40", "fov = 25")
        .replace("resolution = [12, 10]", "resolution = [8, 8]")
        .replace("spp = 4", &format!("spp = {spp}"));
    std::fs::write(&path, src).unwrap();
    load(&path)
}

/// Mean and standard error over `film`'s pixels of the combined image, per channel.
fn pixel_stats(film: &Film) -> (Rgb, Rgb) {
    let img = film.combined();
    let n = img.len() as f32;
    let mean = img.iter().sum::<Rgb>() / n;
    let var = img.iter().map(|p| (*p - mean) * (*p - mean)).sum::<Rgb>() / (n - 1.0);
    (mean, (var / n).powf(0.5))
}

#[test]
fn white_furnace_the_reference_returns_the_environments_radiance() {
    // A constant environment seen through an index-matched medium that only scatters: every
    // path carries the environment's radiance out, however often it scatters (optical
    // diameter 6, forward and backward HG), so every pixel is L. The reference's paths never
    // end by roulette here (their throughput stays 1), so any error in the environment's
    // light sampling, its MIS with phase sampling or its pdf moves the mean.
    let dir = tempfile::tempdir().unwrap();
    let l = Rgb::new(0.5, 1.0, 2.0);
    for g in [0.6f32, -0.3] {
        let scene = furnace_scene(dir.path(), 3.0, g, l.to_array(), 4096);
        let film = render_with(scene, IntegratorKind::Reference { max_scatter: u32::MAX });
        let (mean, se) = pixel_stats(&film);
        for c in 0..3 {
            // Within 4 standard errors of L over the 64 pixels, the standard error itself
            // below 0.25 % of L (so a bias of 1 % cannot pass).
            let err = (mean[c] - l[c]).abs();
            assert!(
                err <= 4.0 * se[c] && se[c] <= 0.0025 * l[c],
                "g {g} channel {c}: mean {} +- {} vs {}",
                mean[c],
                se[c],
                l[c]
            );
        }
    }
}

#[test]
fn white_furnace_the_fast_path_misses_only_multiple_scattering() {
    // The fast path is unscattered light plus single scattering: in the furnace it returns L
    // less the light scattered twice or more. Along a chord of optical length tau that is at
    // most 1 - e^-tau (1 + tau) <= tau^2 / 2 of L; with tau <= 0.2 (sigma_s 0.1 across the
    // diameter 2) at most 2 % of L, and over the sphere's disk on average at most
    // sigma_s^2 E[l^2] / 2 = 1 % (the mean squared chord over the disk is 2 r^2). So every
    // pixel lies in [0.98 L, L] and the mean over the pixels in [0.99 L, L], each up to the
    // single-scattering estimate's noise (allowed: 1 % per pixel, 0.5 % and 0.3 % on the mean).
    let dir = tempfile::tempdir().unwrap();
    let l = Rgb::new(0.5, 1.0, 2.0);
    let scene = furnace_scene(dir.path(), 0.1, 0.4, l.to_array(), 16);
    let film = render_with(scene, IntegratorKind::Fast);
    let (mean, _) = pixel_stats(&film);
    for (i, p) in film.combined().iter().enumerate() {
        let r = *p / l;
        assert!(
            r.min_element() >= 0.97 && r.max_element() <= 1.01,
            "pixel {i}: {p} ({r})"
        );
    }
    let r = mean / l;
    assert!(
        r.min_element() >= 0.985 && r.max_element() <= 1.003,
        "mean {mean} ({r})"
    );
}

/// Per 4x4 block of `scene`'s image: mean and standard error per channel of `f` over `spp`
/// samples per pixel (each pixel seeded as the renderer seeds it).
fn block_stats(
    scene: &translucent::scene::Scene,
    spp: u32,
    mut f: impl FnMut(&translucent::geometry::Ray, &mut Pcg32) -> Rgb,
) -> Vec<(Rgb, Rgb)> {
    let (w, h) = (scene.camera.width, scene.camera.height);
    let (bw, bh) = (w / 4, h / 4);
    let mut acc = vec![(Rgb::ZERO, Rgb::ZERO); (bw * bh) as usize];
    for y in 0..bh * 4 {
        for x in 0..bw * 4 {
            let mut rng = Pcg32::for_pixel(scene.settings.seed, x, y);
            let b = &mut acc[((y / 4) * bw + x / 4) as usize];
            for _ in 0..spp {
                let ray = scene.camera.ray(x, y, rng.next_vec2());
                let v = f(&ray, &mut rng);
                assert!(v.is_finite() && v.min_element() >= 0.0, "{v}");
                b.0 += v;
                b.1 += v * v;
            }
        }
    }
    let n = (16 * spp) as f32;
    acc.into_iter()
        .map(|(s, s2)| {
            let mean = s / n;
            let var = (s2 / n - mean * mean).max(Rgb::ZERO);
            (mean, (var / n).powf(0.5))
        })
        .collect()
}

#[test]
fn one_scattering_event_agrees_with_single_scattering_under_an_environment_map() {
    // The sky (a sun texel holding most of the light, a dark ground) on a wax sphere (eta
    // 1.3, smooth): the reference limited to one scattering event (light sampling of the map
    // and phase sampling by MIS, 8192 paths per pixel) against the fast path's single
    // scattering (one map sample per view step, 64 per pixel), per 4x4 block and channel:
    // within 3.5 combined standard errors (the reference's own error below 5 % of its value:
    // the corner blocks hold little of the sphere), and over the image within 2 %. Fast path
    // steps of 0.02: its quadrature bias is far below that.
    let dir = tempfile::tempdir().unwrap();
    write_map(&dir.path().join("sky.exr"), 32, 16, sky);
    let light = "[[lights]]\ntype = \"environment\"\nmap = \"sky.exr\"\nrotation = -40\n";
    // A smooth boundary: through a rough one the connection samples its inside direction, and
    // under a sun texel its reference block errors pass the 5 % asked here (8 % at 8192 spp).
    let wax = WAX.replace("roughness = 0.2", "roughness = 0.0");
    assert_ne!(wax, WAX);
    let path = scene_file(dir.path(), light, &wax, "");
    let src = std::fs::read_to_string(&path)
        .unwrap()
        .replace(
            "view_step = 0.05\nshadow_step = 0.05",
            "view_step = 0.02\nshadow_step = 0.02",
        )
        .replace("resolution = [12, 10]", "resolution = [8, 8]")
        .replace("fov = 40", "fov = 30");
    std::fs::write(&path, src).unwrap();
    let scene = load(&path);
    let mut stats = Stats::default();
    let reference = block_stats(&scene, 8192, |ray, rng| {
        let mut ctx = translucent::integrator::Context::new(&scene, rng, &mut stats);
        translucent::integrator::reference::trace(&mut ctx, ray, 1).single
    });
    let prepared = Prepared::procedural(scene.clone());
    let fast = block_stats(&scene, 64, |ray, rng| {
        prepared.trace(ray, rng, &mut Stats::default()).single
    });
    for (k, ((r, r_se), (f, f_se))) in reference.iter().zip(&fast).enumerate() {
        let se = (*r_se * *r_se + *f_se * *f_se).powf(0.5);
        for c in 0..3 {
            assert!(
                (r[c] - f[c]).abs() <= 3.5 * se[c] && r_se[c] <= 0.05 * r[c],
                "block {k} channel {c}: reference {} +- {}, fast {} +- {}",
                r[c],
                r_se[c],
                f[c],
                f_se[c]
            );
        }
    }
    // Over the whole image: within 2 % and 3.5 standard errors (the reference's below 1 %).
    let nb = reference.len() as f32;
    let total = |b: &[(Rgb, Rgb)]| {
        let mean = b.iter().map(|x| x.0).sum::<Rgb>() / nb;
        let se = b.iter().map(|x| x.1 * x.1).sum::<Rgb>().powf(0.5) / nb;
        (mean, se)
    };
    let ((r, r_se), (f, f_se)) = (total(&reference), total(&fast));
    let se = (r_se * r_se + f_se * f_se).powf(0.5);
    for c in 0..3 {
        let diff = (r[c] - f[c]).abs();
        assert!(
            diff <= 3.5 * se[c] && diff <= 0.02 * r[c] && r_se[c] <= 0.01 * r[c],
            "image channel {c}: reference {} +- {}, fast {} +- {}",
            r[c],
            r_se[c],
            f[c],
            f_se[c]
        );
    }
}

#[test]
fn rotating_the_map_equals_rotating_the_scene() {
    // The sphere sits at the origin, so turning the camera and the environment together by
    // 90 degrees about +Y turns every ray, light sample and shadow ray with them: the image is
    // the same, pixel by pixel, up to float rounding (the fast path; the same random numbers).
    let dir = tempfile::tempdir().unwrap();
    write_map(&dir.path().join("sky.exr"), 32, 16, sky);
    let light = |rot: f32| format!("[[lights]]\ntype = \"environment\"\nmap = \"sky.exr\"\nrotation = {rot}\n");
    // A smooth boundary: a rough one samples its microfacet normals and light directions in
    // frames (`any_orthonormal_pair`) that do not turn with the scene.
    let wax = WAX.replace("roughness = 0.2", "roughness = 0.0");
    assert_ne!(wax, WAX);
    let a = load(&scene_file(dir.path(), &light(0.0), &wax, ""));
    let path = scene_file(dir.path(), &light(90.0), &wax, "");
    let src = std::fs::read_to_string(&path)
        .unwrap()
        .replace("position = [0, 0.3, 4]", "position = [4, 0.3, 0]");
    std::fs::write(&path, src).unwrap();
    let b = load(&path);
    let (fa, fb) = (
        render_with(a, IntegratorKind::Fast),
        render_with(b, IntegratorKind::Fast),
    );
    let (ia, ib) = (fa.combined(), fb.combined());
    let mut worst = 0.0f32;
    for (p, q) in ia.iter().zip(ib) {
        worst = worst.max(((*p - *q).abs() / (p.abs() + 1e-3)).max_element());
    }
    assert!(worst < 2e-3, "largest relative difference {worst}");
    // And it is not the unrotated map seen from the turned camera.
    let turned_camera_only = std::fs::read_to_string(&path)
        .unwrap()
        .replace("rotation = 90", "rotation = 0");
    std::fs::write(&path, turned_camera_only).unwrap();
    let c = load(&path);
    let ic = render_with(c, IntegratorKind::Fast).combined().to_vec();
    let differs = ia
        .iter()
        .zip(&ic)
        .filter(|(p, q)| ((**p - **q).abs() / (p.abs() + 1e-3)).max_element() > 0.05)
        .count();
    assert!(differs > ia.len() / 4, "{differs}");
}

#[test]
fn info_reports_the_environment_light() {
    let dir = tempfile::tempdir().unwrap();
    write_map(&dir.path().join("sky.exr"), 32, 16, sky);
    let light = "[[lights]]\ntype = \"environment\"\nname = \"sky\"\nmap = \"sky.exr\"\nrotation = 30\n";
    let path = scene_file(dir.path(), light, WAX, "");
    let out = crate::util::command(dir.path())
        .args(["info", path.to_str().unwrap()])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    for want in [
        "type = \"environment\"",
        "map = \"sky.exr\"",
        "scale = 1.0",
        "# environment light 0 (\"sky\", light group light_sky",
        "a 32 x 16 lat-long map, rotated 30 degrees about +Y",
        "importance sampled by luminance x sin(theta)",
        "object 0, light 0: ",
    ] {
        assert!(text.contains(want), "no {want:?} in\n{text}");
    }
}

#[test]
fn a_diffuse_plane_under_a_constant_environment_reflects_albedo_times_its_radiance() {
    // Lambert: the irradiance of a constant environment over the upper hemisphere is pi L, so
    // a plane of albedo a has radiance a L, whatever the direction it is seen from. Half the
    // uniform light samples fall below the horizon: the estimate is unbiased, not noiseless.
    let src = "[camera]\nposition = [0, 2, 3]\nlook_at = [0, 0, 0]\nfov = 30\nresolution = [8, 8]\n\
               [render]\nspp = 256\nseed = 2\n\
               [[lights]]\ntype = \"environment\"\nradiance = [0.5, 1.0, 2.0]\n\
               [materials.floor]\ntype = \"diffuse\"\nalbedo = [0.8, 0.5, 0.2]\n\
               [[objects]]\ntype = \"plane\"\npoint = [0, 0, 0]\nnormal = [0, 1, 0]\nmaterial = \"floor\"\n";
    let scene = super::scene(src).scene;
    let want = Rgb::new(0.4, 0.5, 0.4);
    for kind in [
        IntegratorKind::Fast,
        IntegratorKind::Reference { max_scatter: u32::MAX },
    ] {
        let film = render_with(scene.clone(), kind);
        let (mean, se) = pixel_stats(&film);
        for c in 0..3 {
            let err = (mean[c] - want[c]).abs();
            assert!(
                err <= 4.0 * se[c] && se[c] <= 0.005 * want[c],
                "{kind:?} channel {c}: {} +- {} vs {}",
                mean[c],
                se[c],
                want[c]
            );
        }
    }
}

#[test]
fn the_light_cache_key_and_the_scene_hash_cover_the_map() {
    // Environments are marched today; the key still names what a cache of one would hold.
    let dir = tempfile::tempdir().unwrap();
    write_map(&dir.path().join("sky.exr"), 32, 16, sky);
    write_map(&dir.path().join("sky2.exr"), 32, 16, |i, j| sky(i, j) * 1.01);
    // The render header's scene hash is the fingerprint's: the map enters by its bytes.
    let key = |light: &str| {
        let loaded = load_scene(&scene_file(dir.path(), light, WAX, "")).unwrap_or_else(|e| panic!("{e:#}"));
        (
            translucent::prepare::light_cache::light_key(&loaded.scene, 0, 0, 0.05).hash_hex(),
            loaded.fingerprint.hash(),
        )
    };
    let env = "[[lights]]\ntype = \"environment\"\n";
    let base = key(&format!("{env}map = \"sky.exr\"\n"));
    assert_eq!(base.0, key(&format!("{env}map = \"sky.exr\"\nname = \"other\"\n")).0);
    for other in [
        format!("{env}map = \"sky2.exr\"\n"),
        format!("{env}map = \"sky.exr\"\nscale = 2\n"),
        format!("{env}map = \"sky.exr\"\nrotation = 10\n"),
        format!("{env}radiance = [1, 1, 1]\n"),
    ] {
        let (k, fingerprint) = key(&other);
        assert!(k != base.0 && fingerprint != base.1, "{other}");
    }
}
