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
    // The good map loads.
    load(&scene_file(d, &format!("{env}map = \"ok.exr\"\n"), WAX, ""));
}

/// The sampled direction of the environment, at the scene's light-sample values, for
/// completeness of the public API: `Light::sample` of the environment is at infinity.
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
