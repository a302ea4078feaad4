//! The Monte Carlo reference (`integrator::reference`): phase sampling, energy conservation,
//! agreement with the single-scattering integrator, the dipole against it, and bad values.
//!
//! Statistical thresholds (all with fixed seeds, so the tests are deterministic):
//! - HG sampling: chi-square over 20 x 20 bins in (cos theta, phi), 1e6 samples per `g`,
//!   rejected at p < 1e-3 (critical value from the Wilson-Hilferty approximation).
//! - White furnace and single scattering: agreement within 3 standard errors.
//! - Dipole vs reference: the bound stated in docs/dipole.md.

use glam::{Vec2, Vec3};
use translucent::integrator::reference::{self, walk_medium, PathState};
use translucent::integrator::Context;
use translucent::medium::fresnel::refract;
use translucent::medium::phase::sample_hg;
use translucent::prepare::{IntegratorKind, Prepared};
use translucent::render::render;
use translucent::sampling::Pcg32;
use translucent::scene::{parse_scene, Scene};
use translucent::spectrum::Rgb;
use translucent::stats::Stats;

/// A unit sphere of material `material` (TOML body) seen from +z, with `extra` appended.
pub(crate) fn sphere_scene(material: &str, render: &str, lights: &str, fov: f32, size: u32) -> Scene {
    let src = format!(
        "[camera]\nposition = [0.0, 0.0, 4.0]\nlook_at = [0.0, 0.0, 0.0]\nfov = {fov}\nresolution = [{size}, {size}]\n\n\
         [render]\nseed = 3\n{render}\n\n{lights}\n\n[materials.m]\ntype = \"translucent\"\n{material}\n\n\
         [[objects]]\ntype = \"sphere\"\ncentre = [0.0, 0.0, 0.0]\nradius = 1.0\nmaterial = \"m\"\n"
    );
    parse_scene("test.toml", &src).unwrap_or_else(|e| panic!("{e}")).scene
}

/// HG's CDF in `mu = dot(wo, wi)` (pbrt sign): the integral of `2 pi p(mu')` from -1 to `mu`.
fn hg_cdf(mu: f64, g: f64) -> f64 {
    if g.abs() < 1e-3 {
        return 0.5 * (mu + 1.0);
    }
    (1.0 - g * g) / (2.0 * g) * (1.0 / (1.0 - g) - 1.0 / (1.0 + g * g + 2.0 * g * mu).sqrt())
}

#[test]
fn hg_sampling_passes_chi_square() {
    const BINS: usize = 20;
    const N: usize = 1_000_000;
    let dof = (BINS * BINS - 1) as f64;
    // Wilson-Hilferty: chi2 quantile ~ k (1 - 2/(9k) + z sqrt(2/(9k)))^3, z = 3.090 for p = 1e-3.
    let critical = dof * (1.0 - 2.0 / (9.0 * dof) + 3.090 * (2.0 / (9.0 * dof)).sqrt()).powi(3);
    let wo = Vec3::new(0.3, -0.5, 0.81).normalize();
    // A frame of our own (not sample_hg's) for the azimuth: uniformity does not depend on it.
    let t = wo.cross(Vec3::X).normalize();
    let b = wo.cross(t);
    for (k, g) in [-0.6f32, 0.0, 0.45, 0.9].into_iter().enumerate() {
        let mut rng = Pcg32::new(11, k as u64);
        let mut counts = vec![0u32; BINS * BINS];
        for _ in 0..N {
            let (wi, _) = sample_hg(wo, g, rng.next_vec2());
            let mu = wo.dot(wi).clamp(-1.0, 1.0) as f64;
            let phi = (wi.dot(b) as f64)
                .atan2(wi.dot(t) as f64)
                .rem_euclid(std::f64::consts::TAU);
            let i = (((mu + 1.0) * 0.5 * BINS as f64) as usize).min(BINS - 1);
            let j = ((phi / std::f64::consts::TAU * BINS as f64) as usize).min(BINS - 1);
            counts[i * BINS + j] += 1;
        }
        let mut chi2 = 0.0;
        for i in 0..BINS {
            let lo = -1.0 + 2.0 * i as f64 / BINS as f64;
            let hi = -1.0 + 2.0 * (i + 1) as f64 / BINS as f64;
            let expected = N as f64 * (hg_cdf(hi, g as f64) - hg_cdf(lo, g as f64)) / BINS as f64;
            assert!(expected >= 5.0, "g={g}: bin {i} expects {expected}");
            for j in 0..BINS {
                let o = counts[i * BINS + j] as f64;
                chi2 += (o - expected) * (o - expected) / expected;
            }
        }
        assert!(chi2 < critical, "g={g}: chi2 = {chi2:.1} >= {critical:.1} ({dof} dof)");
    }
}

/// Launches `n` paths into the sphere from the side of a light travelling along -z, uniformly
/// over the sphere's disk, and returns the mean and standard error per channel of the
/// throughput they leave with (0 for a path that ends inside), and how many ended inside.
fn furnace(scene: &Scene, n: usize, seed: u64) -> (Rgb, Rgb, usize) {
    let m = scene.objects()[0].medium().unwrap();
    let mut rng = Pcg32::new(seed, 5);
    let mut stats = Stats::default();
    let (mut sum, mut sum2, mut lost) = (Rgb::ZERO, Rgb::ZERO, 0);
    for _ in 0..n {
        // Uniform on the unit disk, lifted to the lit hemisphere.
        let Vec2 { x, y } = loop {
            let v = rng.next_vec2() * 2.0 - 1.0;
            if v.length_squared() < 1.0 {
                break v;
            }
        };
        let p = Vec3::new(x, y, (1.0 - x * x - y * y).max(0.0).sqrt());
        let n_out = p.normalize();
        // Refracted at entry, as a path from the light would be (the weight 1 - F of that
        // choice is the caller's): inside a sphere the chord then never meets total internal
        // reflection.
        let dir = refract(Vec3::NEG_Z, n_out, m.eta()).unwrap();
        let mut st = PathState::new(u32::MAX);
        let beta = match walk_medium(
            &mut Context::new(scene, &mut rng, &mut stats),
            0,
            m,
            p,
            n_out,
            dir,
            &mut st,
        ) {
            // walk_medium carries radiance and multiplies it by eta^2 where the path leaves
            // (radiance compression at the boundary); the energy it carries out is beta / eta^2.
            Some(_) => st.beta / (m.eta() * m.eta()),
            None => {
                lost += 1;
                Rgb::ZERO
            }
        };
        sum += beta;
        sum2 += beta * beta;
    }
    let mean = sum / n as f32;
    let var = (sum2 / n as f32 - mean * mean).max(Rgb::ZERO);
    (mean, (var / n as f32).powf(0.5), lost)
}

#[test]
fn white_furnace_conserves_energy() {
    // Albedo 1 (sigma_a = 0), chromatic sigma_t (the hero-channel path) and fbm density
    // (null collisions against the majorant). Every path must leave with its energy: a
    // wrong collision weight, majorant, phase weight or hero weight moves the mean off 1 by
    // far more than the standard error (about 0.5 % per channel). The density sits at its
    // maximum over much of the sphere, so a majorant below it matters: with `d_max` taken 20 %
    // too low (tried by hand), this test fails.
    let fbm = "density = { type = \"fbm\", octaves = 4, frequency = 2.0, seed = 5, offset = 0.9, scale = 1.0, min = 0.05, max = 1.5 }";
    for (eta, g) in [(1.0, 0.6), (1.3, -0.3)] {
        // A smooth boundary: a rough one's single-scattering microfacet BSDF loses a little
        // energy by itself (the GGX white furnace of `medium::rough_dielectric`'s tests).
        let material = format!(
            "sigma_s = [1.0, 2.5, 5.0]\nsigma_a = [0.0, 0.0, 0.0]\ng = {g}\neta = {eta}\nroughness = 0.0\n{fbm}"
        );
        // max_depth bounds boundary events before the first scattering event (as in the
        // fast path); at its largest, the unscattered paths it ends carry F^64 of the energy.
        let scene = sphere_scene(&material, "spp = 1\nmax_depth = 64", "", 30.0, 4);
        let n = 60_000;
        let (mean, se, lost) = furnace(&scene, n, 1);
        for c in 0..3 {
            assert!(
                (mean[c] - 1.0).abs() <= 3.0 * se[c] && se[c] < 0.01,
                "eta={eta} channel {c}: mean {} +- {}",
                mean[c],
                se[c]
            );
        }
        // Every path leaves: nothing absorbs, and roulette (survival min(1, max beta)) never
        // ends a hero path, whose weight is 3.
        assert_eq!(lost, 0, "eta={eta}: {lost} of {n} paths ended inside");
    }
}

/// Per 8x8 block of the image: mean and standard error of `f` per channel over `spp` samples
/// per pixel.
pub(crate) fn block_stats(
    scene: &Scene,
    spp: u32,
    mut f: impl FnMut(&Scene, u32, u32, &mut Pcg32) -> Rgb,
) -> Vec<(Rgb, Rgb)> {
    let (w, h) = (scene.camera.width, scene.camera.height);
    let (bw, bh) = (w / 8, h / 8);
    let mut acc = vec![(Rgb::ZERO, Rgb::ZERO); (bw * bh) as usize];
    for y in 0..h {
        for x in 0..w {
            let mut rng = Pcg32::for_pixel(scene.settings.seed, x, y);
            let b = &mut acc[((y / 8) * bw + x / 8) as usize];
            for _ in 0..spp {
                let v = f(scene, x, y, &mut rng);
                assert!(v.is_finite() && v.min_element() >= 0.0, "{v}");
                b.0 += v;
                b.1 += v * v;
            }
        }
    }
    let n = (64 * spp) as f32;
    acc.into_iter()
        .map(|(s, s2)| {
            let mean = s / n;
            let var = (s2 / n - mean * mean).max(Rgb::ZERO);
            (mean, (var / n).powf(0.5))
        })
        .collect()
}

pub(crate) fn reference_sample(
    max_scatter: u32,
    pick: fn(&translucent::integrator::Layers) -> Rgb,
) -> impl FnMut(&Scene, u32, u32, &mut Pcg32) -> Rgb {
    move |scene, x, y, rng| {
        let ray = scene.camera.ray(x, y, rng.next_vec2());
        pick(&reference::trace(
            &mut Context::new(scene, rng, &mut Stats::default()),
            &ray,
            max_scatter,
        ))
    }
}

/// The reference limited to one scattering event (1024 spp) against the single-scattering
/// integrator (8 spp), per 8x8 block and channel: within 3 combined standard errors; with
/// `precise`, the reference's error must also be below 2 % of its value.
pub(crate) fn assert_single_scattering_agrees(name: &str, scene: &Scene, precise: bool) {
    let reference = block_stats(scene, 1024, reference_sample(1, |l| l.single));
    let prepared = Prepared::procedural(scene.clone());
    let fast = block_stats(scene, 8, |scene, x, y, rng| {
        let ray = scene.camera.ray(x, y, rng.next_vec2());
        prepared.trace(&ray, rng, &mut Stats::default()).single
    });
    for (k, ((r, r_se), (f, f_se))) in reference.iter().zip(&fast).enumerate() {
        let se = (*r_se * *r_se + *f_se * *f_se).powf(0.5);
        for c in 0..3 {
            assert!(
                (r[c] - f[c]).abs() <= 3.0 * se[c],
                "{name} block {k} channel {c}: reference {} +- {}, single scattering {} +- {}",
                r[c],
                r_se[c],
                f[c],
                f_se[c]
            );
            assert!(
                !precise || r_se[c] <= 0.02 * r[c],
                "{name} block {k}: too noisy to tell"
            );
        }
    }
}

#[test]
fn one_scattering_event_agrees_with_single_scattering() {
    // Fast path steps of 0.02 (100 strata across the sphere, on view and shadow rays): its
    // bias (the trapezoid view transmittance and Jensen's inequality on exp of the stratified
    // shadow estimate) is below 0.1 % here, well under the reference's 1 % noise per block.
    let lights = "[[lights]]\ntype = \"point\"\nposition = [-2.0, 2.0, 3.0]\nintensity = [12.0, 12.0, 12.0]\n\n\
                  [[lights]]\ntype = \"directional\"\ndirection = [0.3, 0.2, 1.0]\nirradiance = [0.8, 0.8, 0.8]";
    let cases = [
        (
            "homogeneous",
            "sigma_s = [1.6, 1.2, 0.8]\nsigma_a = [0.4, 0.8, 1.2]\ng = 0.3\neta = 1.3",
            "light_path = \"refracted\"",
        ),
        (
            "fbm",
            "sigma_s = [2.2, 1.8, 1.0]\nsigma_a = [0.3, 0.7, 1.5]\ng = -0.2\neta = 1.4\n\
             density = { type = \"fbm\", octaves = 6, frequency = 1.5, seed = 7, offset = 0.5, scale = 1.2, min = 0.05, max = 1.5 }",
            "light_path = \"straight\"",
        ),
    ];
    for (name, material, light_path) in cases {
        let render = format!("view_step = 0.02\nshadow_step = 0.02\nspp = 1\n{light_path}");
        let scene = sphere_scene(material, &render, lights, 30.0, 16);
        assert_single_scattering_agrees(name, &scene, true);
        // Nothing past one event reaches the other layers.
        let multiple = block_stats(&scene, 4, reference_sample(1, |l| l.multiple));
        assert!(multiple.iter().all(|(m, _)| *m == Rgb::ZERO), "{name}");
    }
}

#[test]
fn one_scattering_event_agrees_with_single_scattering_under_a_sphere_light() {
    // Light sampling (cone) and MIS with phase sampling in the reference, cone sampling alone
    // in the fast path: same 3 standard errors per block and channel.
    let lights = "[[lights]]\ntype = \"sphere\"\nposition = [-1.5, 1.5, 1.5]\nradius = 0.6\npower = [60.0, 60.0, 60.0]";
    let material = "sigma_s = [1.6, 1.2, 0.8]\nsigma_a = [0.4, 0.8, 1.2]\ng = 0.3\neta = 1.3";
    let render = "view_step = 0.02\nshadow_step = 0.02\nspp = 1\nlight_path = \"straight\"";
    let scene = sphere_scene(material, render, lights, 30.0, 16);
    assert_single_scattering_agrees("sphere light", &scene, true);
    // A wide source close to the object with four stratified shadow rays per view step.
    let wide = "[[lights]]\ntype = \"sphere\"\nposition = [-1.6, 1.8, 1.6]\nradius = 0.9\npower = [60.0, 60.0, 60.0]";
    let scene = sphere_scene(material, &format!("{render}\nlight_samples = 4"), wide, 30.0, 16);
    assert_single_scattering_agrees("wide sphere light, 4 light samples", &scene, true);
}

/// A closed UV sphere of radius 1 as OBJ text: one vertex at each pole, `seg / 2 - 1` rings
/// of `seg` vertices, outward-facing triangles.
pub(crate) fn uv_sphere_obj(seg: u32) -> String {
    let rings = seg / 2;
    let mut s = String::from("v 0 1 0\n");
    for r in 1..rings {
        let th = std::f32::consts::PI * r as f32 / rings as f32;
        for k in 0..seg {
            let ph = 2.0 * std::f32::consts::PI * k as f32 / seg as f32;
            s += &format!("v {} {} {}\n", th.sin() * ph.cos(), th.cos(), -th.sin() * ph.sin());
        }
    }
    s += "v 0 -1 0\n";
    let bottom = 2 + (rings - 1) * seg;
    // Vertex k of ring r (1-based OBJ index).
    let v = |r: u32, k: u32| 2 + (r - 1) * seg + k % seg;
    for k in 0..seg {
        s += &format!("f 1 {} {}\n", v(1, k), v(1, k + 1));
        s += &format!("f {bottom} {} {}\n", v(rings - 1, k + 1), v(rings - 1, k));
    }
    for r in 1..rings - 1 {
        for k in 0..seg {
            let (a, b, c, d) = (v(r, k), v(r, k + 1), v(r + 1, k + 1), v(r + 1, k));
            s += &format!("f {a} {d} {c}\nf {a} {c} {b}\n");
        }
    }
    s
}

#[test]
fn one_scattering_event_agrees_with_single_scattering_on_a_smooth_mesh() {
    // A coarse UV sphere (8 segments) with smooth normals, whose shading normals differ from
    // the facets' by up to about 25 degrees: both integrators take Fresnel, refraction and the
    // shadow rays' exit cosine from the shading normal where `shading::boundary_normal`
    // allows it. (Measured: this block-averaged comparison does not separate that from the
    // geometric normal, which the reference used before; it checks that the two integrators
    // agree on a smooth mesh, BVH exits and all.)
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("ball.obj"), uv_sphere_obj(8)).unwrap();
    let src = "[camera]\nposition = [0.0, 0.0, 4.0]\nlook_at = [0.0, 0.0, 0.0]\nfov = 30.0\nresolution = [16, 16]\n\n\
               [render]\nseed = 3\nview_step = 0.02\nshadow_step = 0.02\nspp = 1\nlight_path = \"refracted\"\n\n\
               [[lights]]\ntype = \"point\"\nposition = [-2.0, 2.0, 3.0]\nintensity = [12.0, 12.0, 12.0]\n\n\
               [materials.m]\ntype = \"translucent\"\nsigma_s = [1.6, 1.2, 0.8]\nsigma_a = [0.4, 0.8, 1.2]\ng = 0.3\neta = 1.5\n\n\
               [[objects]]\ntype = \"mesh\"\npath = \"ball.obj\"\nsmooth = true\nmaterial = \"m\"\n";
    let file = dir.path().join("s.toml").display().to_string();
    let scene = parse_scene(&file, src).unwrap_or_else(|e| panic!("{e}")).scene;
    assert_single_scattering_agrees("smooth mesh", &scene, false);
}

#[test]
fn reference_renders_example_scenes_without_nan_or_negative_pixels() {
    let scenes = [
        ("skin", include_str!("../../volumes/skin.toml")),
        ("marble", include_str!("../../volumes/marble.toml")),
        ("milk", include_str!("../../volumes/milk.toml")),
        ("ketchup", include_str!("../../volumes/ketchup.toml")),
    ];
    for (name, src) in scenes {
        let loaded = parse_scene(name, src).unwrap_or_else(|e| panic!("{e}"));
        let mut scene = loaded.scene;
        let c = &loaded.desc.camera;
        scene.camera = translucent::camera::Camera::new(c.position.into(), c.look_at.into(), c.up.into(), c.fov, 8, 8);
        scene.settings.spp = 1;
        let reference = IntegratorKind::Reference { max_scatter: u32::MAX };
        let out = render(&Prepared::procedural_with(scene, reference), None);
        assert_eq!(out.stats.nonfinite_samples, 0, "{name}");
        for (layer, px) in &out.film.layers {
            assert!(
                px.iter().all(|p| p.is_finite() && p.min_element() >= 0.0),
                "{name} {layer}"
            );
        }
        let multiple = out.film.layer("multiple").unwrap();
        assert!(multiple.iter().any(|p| p.max_element() > 0.0), "{name}");
    }
}

/// A unit sphere with `sigma_t = 20` (radius 20 mean free paths, about 3.5 diffusion lengths
/// at albedo 0.99) and eta 1.3, lit head-on by a directional light, seen through a narrow
/// field of view (the central 0.42 x 0.42 of the lit face: slab-like). Returns the image mean
/// of the `multiple` layer from the dipole, and from the reference with its standard error.
fn dipole_vs_reference(albedo: f32, eta: f32, spp: u32) -> (f32, f32, f32) {
    profile_vs_reference("dipole", albedo, eta, spp)
}

/// The `multiple` layer's image mean with the diffusion profile `model` (`dipole` or
/// `tabulated`) and the reference's, with the reference's standard error.
fn profile_vs_reference(model: &str, albedo: f32, eta: f32, spp: u32) -> (f32, f32, f32) {
    let sigma_s = 20.0 * albedo;
    let material = format!(
        "sigma_s = [{sigma_s}, {sigma_s}, {sigma_s}]\nsigma_a = [{a}, {a}, {a}]\ng = 0.0\neta = {eta}\n\
         multiple_scattering = \"{model}\"",
        a = 20.0 - sigma_s
    );
    let light = "[[lights]]\ntype = \"directional\"\ndirection = [0.0, 0.0, -1.0]\nirradiance = [1.0, 1.0, 1.0]";
    let scene = sphere_scene(&material, "spp = 1\ndipole_points = 50000", light, 8.0, 16);
    let prepared = Prepared::procedural(scene.clone());
    let dipole = block_stats(&scene, 1, |scene, x, y, rng| {
        let ray = scene.camera.ray(x, y, rng.next_vec2());
        prepared.trace(&ray, rng, &mut Stats::default()).multiple
    });
    let reference = block_stats(&scene, spp, reference_sample(u32::MAX, |l| l.multiple));
    let n = reference.len() as f32;
    let d = dipole.iter().map(|b| b.0.x).sum::<f32>() / n;
    let r = reference.iter().map(|b| b.0.x).sum::<f32>() / n;
    let se = reference.iter().map(|b| b.1.x * b.1.x).sum::<f32>().sqrt() / n;
    (d, r, se)
}

#[test]
#[ignore = "measurement for docs/dipole.md; run with --ignored --nocapture"]
fn dipole_vs_reference_table() {
    for eta in [1.0, 1.3] {
        for albedo in [0.3, 0.5, 0.7, 0.9, 0.95, 0.99] {
            let (d, r, se) = dipole_vs_reference(albedo, eta, 256);
            println!(
                "eta {eta} albedo {albedo}: dipole {d:.5}, reference {r:.5} +- {se:.5}, dipole / reference {:.3}",
                d / r
            );
        }
    }
}

/// Issue 29's comparison, with the tabulated profile and Burley's beside the dipole (same scene, same
/// reference): `cargo test --release --test integration reference::tabulated_vs_reference_table
/// -- --ignored --nocapture`.
#[test]
#[ignore = "measurement for docs/dipole.md; run with --ignored --nocapture"]
fn tabulated_vs_reference_table() {
    for eta in [1.0, 1.3] {
        for albedo in [0.3, 0.5, 0.7, 0.9, 0.95, 0.99] {
            let (t, r, se) = profile_vs_reference("tabulated", albedo, eta, 256);
            let (d, _, _) = profile_vs_reference("dipole", albedo, eta, 1);
            let (b, _, _) = profile_vs_reference("burley", albedo, eta, 1);
            println!(
                "eta {eta} albedo {albedo}: tabulated {t:.5}, burley {b:.5}, dipole {d:.5}, reference {r:.5} +- {se:.5}, \
                 tabulated / reference {:.3}, burley / reference {:.3}, dipole / reference {:.3}",
                t / r,
                b / r,
                d / r
            );
        }
    }
}

#[test]
fn dipole_vs_reference_at_high_albedo_is_within_stated_bound() {
    // docs/dipole.md, "Dipole vs Monte Carlo reference": at albedo 0.99 and eta = 1 (where
    // the renderer's light model is exact) the dipole's multiple layer is 1.20 times the
    // reference's (reference standard error 0.5 %), the classical dipole's known overestimate
    // of the multiply scattered reflectance. Bound stated there: between 1.15 and 1.25.
    let (d, r, se) = dipole_vs_reference(0.99, 1.0, 256);
    assert!(se < 0.01 * r, "reference too noisy: {r} +- {se}");
    let ratio = d / r;
    assert!((1.15..1.25).contains(&ratio), "dipole {d} / reference {r} = {ratio}");
}

#[test]
fn cli_renders_with_the_reference_and_rejects_max_scatter_without_it() {
    let dir = tempfile::tempdir().unwrap();
    let run = |extra: &[&str]| {
        crate::util::command(dir.path())
            .args([
                "render", "--size", "8x8", "--spp", "1", "-q", "--no-png", "--cache", "off", "-o", "r.exr",
            ])
            .args(extra)
            .output()
            .unwrap()
    };
    let ok = run(&["--integrator", "reference", "--max-scatter", "3"]);
    assert!(ok.status.success(), "{}", String::from_utf8_lossy(&ok.stderr));
    assert!(dir.path().join("r.exr").exists());
    let bad = run(&["--max-scatter", "1"]);
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--integrator reference"));
}

/// The layers mean the same in both integrators (docs/layers.md): on a rough translucent
/// sphere above a diffuse floor, the reference's `surface` (highlights, the floor in the
/// sphere's reflection) and `other` (the lit floor, also seen through the sphere) agree with
/// the fast path's per 8x8 block and channel within 4 combined standard errors (reference
/// limited to one scattering event, 256 spp; fast 16 spp).
#[test]
fn layers_mean_the_same_in_both_integrators() {
    let lights = "[[lights]]\ntype = \"point\"\nposition = [2.0, 3.0, 3.0]\nintensity = [12.0, 12.0, 12.0]\n\n\
                  [materials.floor]\ntype = \"diffuse\"\nalbedo = [0.6, 0.5, 0.4]\n\n\
                  [[objects]]\ntype = \"plane\"\npoint = [0.0, -1.0, 0.0]\nnormal = [0.0, 1.0, 0.0]\nmaterial = \"floor\"";
    let material = "sigma_s = [1.0, 0.8, 0.6]\nsigma_a = [0.2, 0.3, 0.4]\ng = 0.3\neta = 1.4\nroughness = 0.25";
    let scene = sphere_scene(material, "view_steps = 8\nshadow_steps = 8\nspp = 1", lights, 45.0, 16);
    let prepared = Prepared::procedural(scene.clone());
    type Pick = fn(&translucent::integrator::Layers) -> Rgb;
    let layers: [(&str, Pick); 2] = [("surface", |l| l.surface), ("other", |l| l.other)];
    for (name, pick) in layers {
        let reference = block_stats(&scene, 256, reference_sample(1, pick));
        let fast = block_stats(&scene, 16, |scene, x, y, rng| {
            let ray = scene.camera.ray(x, y, rng.next_vec2());
            pick(&prepared.trace(&ray, rng, &mut Stats::default()))
        });
        assert!(reference.iter().any(|(m, _)| m.min_element() > 0.0), "no {name} light");
        for (k, ((r, r_se), (f, f_se))) in reference.iter().zip(&fast).enumerate() {
            let se = (*r_se * *r_se + *f_se * *f_se).powf(0.5);
            for c in 0..3 {
                assert!(
                    (r[c] - f[c]).abs() <= 4.0 * se[c] + 1e-6,
                    "{name} block {k} channel {c}: reference {} +- {}, fast {} +- {}",
                    r[c],
                    r_se[c],
                    f[c],
                    f_se[c]
                );
            }
        }
    }
}
