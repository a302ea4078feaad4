//! No NaN, no infinity, no negative radiance: on every example scene in `volumes/` and on
//! adversarial set-ups (grazing rays, rays through the centre, lights inside the bounding box
//! and inside the medium, eta < 1, eta = 1, g near +-1, coarse meshes with smooth normals far
//! from their facets').
//!
//! `render_pixel` drops non-finite samples and counts them, so the renders check that count;
//! the adversarial rays go through `trace` directly so that nothing is hidden.

use glam::{Vec2, Vec3};
use translucent::camera::Camera;
use translucent::geometry::Ray;
use translucent::integrator::Layers;
use translucent::prepare::Prepared;
use translucent::render::render;
use translucent::sampling::Pcg32;
use translucent::scene::{load_scene, Scene, StepRule};
use translucent::stats::Stats;

use super::scene;

fn assert_sane(l: &Layers, what: &str) {
    for (name, v) in ["surface", "single", "other"].iter().zip(l.to_array()) {
        assert!(v.is_finite() && v.min_element() >= 0.0, "{what}: layer {name} = {v}");
    }
}

/// Renders `scene` and checks every layer of every pixel.
fn render_is_sane(scene: &Scene, what: &str) {
    let out = render(&Prepared::procedural(scene.clone()), None);
    assert_eq!(out.stats.nonfinite_samples, 0, "{what}: non-finite samples");
    for (name, px) in &out.film.layers {
        for p in px {
            assert!(
                p.is_finite() && p.min_element() >= 0.0,
                "{what}: layer {name:?} has {p}"
            );
        }
    }
}

#[test]
fn every_example_scene_renders_finite() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("volumes");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        let mut loaded = load_scene(&path).unwrap_or_else(|e| panic!("{e:#}"));
        let c = &loaded.desc.camera;
        loaded.scene.camera = Camera::new(c.position.into(), c.look_at.into(), c.up.into(), c.fov, 24, 24);
        loaded.scene.settings.view = StepRule::Count(8);
        loaded.scene.settings.shadow = StepRule::Count(8);
        loaded.scene.settings.spp = 1;
        render_is_sane(&loaded.scene, &path.display().to_string());
        n += 1;
    }
    assert!(n >= 1, "no scenes in {}", dir.display());
}

/// A unit sphere at the origin with the given medium and lights, plus a floor touching it.
fn adversarial(eta: f32, g: f32, lights: &str, roughness: f32) -> Scene {
    scene(&adversarial_source(eta, g, lights, roughness)).scene
}

/// The TOML of [`adversarial`].
fn adversarial_source(eta: f32, g: f32, lights: &str, roughness: f32) -> String {
    format!(
        r#"
[camera]
position = [0.0, 0.3, 4.0]
fov = 40.0
resolution = [24, 24]

[render]
view_steps = 8
shadow_steps = 8
spp = 1
light_path = "refracted"

{lights}

[materials.m]
type = "translucent"
sigma_a = [0.1, 0.3, 0.6]
sigma_s = [2.0, 2.0, 2.0]
g = {g:?}
eta = {eta:?}
roughness = {roughness:?}
density = {{ type = "fbm", octaves = 3, min = 0.0, max = 2.0 }}

[materials.floor]
type = "diffuse"
albedo = [0.8, 0.8, 0.8]

[[objects]]
type = "sphere"
radius = 1.0
material = "m"

[[objects]]
type = "plane"
point = [0.0, -1.0, 0.0]
normal = [0.0, 1.0, 0.0]
material = "floor"
"#
    )
}

fn point(p: [f32; 3]) -> String {
    format!("[[lights]]\ntype = \"point\"\nposition = {p:?}\nintensity = [5.0, 5.0, 5.0]\n")
}

/// Rays at the silhouette (impact parameter 1 - 10^-k, exactly 1, just outside), through the
/// centre, and from grazing angles along the floor.
fn special_rays() -> Vec<Ray> {
    let mut rays = Vec::new();
    let eye = Vec3::new(0.0, 0.0, 4.0);
    for b in [0.0f32, 0.5, 0.9, 0.99, 0.999, 0.9999, 0.99999, 0.999999, 1.0, 1.000001] {
        for dir in [Vec3::X, Vec3::Y, Vec3::new(-0.6, 0.8, 0.0)] {
            let o = eye + dir * b;
            rays.push(Ray::new(o, Vec3::NEG_Z));
        }
    }
    // Through the centre from several directions, and tangent to the floor under the sphere.
    for d in [
        Vec3::NEG_Z,
        Vec3::new(0.3, -0.2, -1.0).normalize(),
        Vec3::new(0.0, -1.0, -1e-4).normalize(),
    ] {
        rays.push(Ray::new(-d * 4.0, d));
    }
    rays.push(Ray::new(Vec3::new(-4.0, -0.999, 0.0), Vec3::X));
    rays.push(Ray::new(Vec3::new(0.0, -0.99999, 3.0), Vec3::NEG_Z));
    rays
}

fn check(scene: &Scene, what: &str) {
    let prepared = Prepared::procedural(scene.clone());
    let mut stats = Stats::default();
    for (i, ray) in special_rays().iter().enumerate() {
        for s in 0..4 {
            let mut rng = Pcg32::new(s, i as u64);
            assert_sane(&prepared.trace(ray, &mut rng, &mut stats), &format!("{what}, ray {i}"));
        }
    }
    let mut rng = Pcg32::new(9, 9);
    for y in 0..scene.camera.height {
        for x in 0..scene.camera.width {
            let ray = scene.camera.ray(x, y, Vec2::splat(0.5));
            assert_sane(
                &prepared.trace(&ray, &mut rng, &mut stats),
                &format!("{what}, pixel {x},{y}"),
            );
        }
    }
    render_is_sane(scene, what);
}

#[test]
fn lights_outside_inside_the_box_inside_the_medium_and_on_its_surface() {
    let lights = [
        point([0.0, 3.0, 3.0]),
        point([0.9, 0.9, 0.9]),
        point([0.2, 0.1, -0.3]),
        point([0.0, 0.0, 0.0]),
        point([1.0, 0.0, 0.0]),
        "[[lights]]\ntype = \"directional\"\ndirection = [0.0, -1.0, 0.0]\nirradiance = [1.0, 1.0, 1.0]\n".into(),
        "[[lights]]\ntype = \"directional\"\ndirection = [1.0, 0.0, 0.0]\nirradiance = [1.0, 1.0, 1.0]\n".into(),
    ];
    for (i, l) in lights.iter().enumerate() {
        check(&adversarial(1.3, 0.3, l, 0.3), &format!("light {i}"));
    }
    check(&adversarial(1.3, 0.3, &lights.concat(), 0.3), "all lights");
}

#[test]
fn index_matched_and_inverted_index_media() {
    let lights = point([0.0, 3.0, 3.0]) + &point([0.3, 0.2, 0.1]);
    for eta in [1.0, 0.7, 0.3, 1.0001, 2.5] {
        for roughness in [0.0, 0.05, 1.0] {
            check(
                &adversarial(eta, 0.3, &lights, roughness),
                &format!("eta {eta}, roughness {roughness}"),
            );
        }
    }
}

#[test]
fn phase_asymmetry_near_its_limits() {
    let lights = point([0.0, 3.0, 3.0]) + &point([0.5, 1.0, -4.0]) + &point([0.0, 0.0, -0.5]);
    for g in [-0.999, -0.99, 0.99, 0.999] {
        for eta in [1.0, 1.3] {
            check(&adversarial(eta, g, &lights, 0.3), &format!("g {g}, eta {eta}"));
        }
    }
}

#[test]
fn a_large_sphere_far_from_the_origin() {
    // Radius 1e4: points within f32 rounding (~5e-4) of the surface are common, so shadow rays
    // from them may find no exit ahead.
    for light in [
        "[[lights]]\ntype = \"directional\"\ndirection = [0.3, -1.0, 0.2]\nirradiance = [1.0, 1.0, 1.0]\n".to_string(),
        point([0.5, 3.0, 0.5]),
    ] {
        let s = scene(&format!(
            r#"
[camera]
position = [0.0, 2.0, 3.0]
look_at = [0.0, 0.0, 0.0]
fov = 50.0
resolution = [24, 24]

[render]
view_steps = 8
shadow_steps = 8
spp = 1

{light}

[materials.m]
type = "translucent"
sigma_a = [0.1, 0.3, 0.6]
sigma_s = [2.0, 2.0, 2.0]
g = 0.3
density = {{ type = "fbm", octaves = 3, min = 0.0, max = 2.0 }}

[[objects]]
type = "sphere"
centre = [0.0, -10000.0, 0.0]
radius = 10000.0
material = "m"
"#
        ))
        .scene;
        check(&s, "large sphere");
    }
}

/// A coarse icosphere (80 facets) with smooth vertex normals up to about 20 degrees off its
/// facets, so the shading-normal guards fire at every silhouette: translucent at several
/// indices, and diffuse, with lights on all sides and the same special rays as the sphere.
#[test]
fn coarse_smooth_meshes_at_silhouettes() {
    let dir = tempfile::tempdir().unwrap();
    let obj = dir.path().join("ico.obj");
    let data = translucent::geometry::tessellate::icosphere(1.0, 1);
    std::fs::write(
        &obj,
        translucent::geometry::tessellate::to_obj(&data, "coarse icosphere"),
    )
    .unwrap();
    let lights = point([0.0, 3.0, 3.0]) + &point([0.5, 0.2, -3.0]) + &point([0.1, 0.0, 0.2]);
    for (eta, material) in [(1.3, "m"), (0.7, "m"), (2.5, "m"), (1.3, "floor")] {
        for roughness in [0.0, 0.3] {
            let mut src = adversarial_source(eta, 0.3, &lights, roughness);
            src = src.replacen(
                "type = \"sphere\"\nradius = 1.0\nmaterial = \"m\"",
                &format!(
                    "type = \"mesh\"\npath = {:?}\nsmooth = true\nmaterial = \"{material}\"",
                    obj.display().to_string()
                ),
                1,
            );
            assert!(src.contains("smooth = true"));
            check(
                &scene(&src).scene,
                &format!("smooth mesh, eta {eta}, {material}, roughness {roughness}"),
            );
        }
    }
}
