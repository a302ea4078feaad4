//! Sphere lights (`[[lights]] type = "sphere"`): the point-light limit, the closed-form
//! irradiance of cone sampling, camera rays that see the emitter, and bad input. Fast path
//! against the reference: `reference.rs`.

use glam::{Vec2, Vec3};
use translucent::integrator::reference;
use translucent::integrator::Context;
use translucent::light::Light;
use translucent::prepare::Prepared;
use translucent::sampling::Pcg32;
use translucent::scene::parse_scene;
use translucent::spectrum::Rgb;
use translucent::stats::Stats;

/// Mean of `irradiance * cos` toward `normal` over `n x n` stratified light samples at `p`.
fn irradiance(light: &Light, p: Vec3, normal: Vec3, n: u32) -> Rgb {
    let mut sum = Rgb::ZERO;
    for i in 0..n {
        for j in 0..n {
            let u = Vec2::new((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
            if let Some(ls) = light.sample(p, u) {
                sum += ls.irradiance * ls.wi.dot(normal).max(0.0);
            }
        }
    }
    sum / (n * n) as f32
}

#[test]
fn sampled_irradiance_matches_the_closed_form() {
    // E = pi L (r / d)^2 on a surface facing the centre.
    for (r, d) in [(0.9f32, 1.0f32), (0.3, 2.0), (0.02, 3.0)] {
        let l = Light::Sphere {
            centre: Vec3::new(0.0, d, 0.0),
            radius: r,
            radiance: Rgb::new(1.0, 2.0, 3.0),
        };
        let e = irradiance(&l, Vec3::ZERO, Vec3::Y, 48);
        for c in 0..3 {
            let want = std::f32::consts::PI * (c + 1) as f32 * (r / d).powi(2);
            assert!(
                (e[c] - want).abs() < 2e-3 * want,
                "r {r} d {d} channel {c}: {} vs {want}",
                e[c]
            );
        }
    }
}

/// An 8 x 8 image of a unit translucent sphere at the origin under `light`, from `camera`.
/// (A smooth boundary: these tests check sphere lights and their caches, which a rough
/// boundary's transmission and its marched connection would only make noisier.)
pub(crate) fn scene_src(light: &str, camera: &str) -> String {
    format!(
        "[camera]\n{camera}\nfov = 30\nresolution = [8, 8]\n[render]\nseed = 3\nspp = 4\nview_step = 0.05\nshadow_step = 0.05\n\
         {light}\n[materials.m]\ntype = \"translucent\"\nsigma_s = [1.5, 1.0, 0.6]\nsigma_a = [0.3, 0.5, 0.9]\ng = 0.2\neta = 1.3\nroughness = 0.0\n\
         [[objects]]\ntype = \"sphere\"\ncentre = [0, 0, 0]\nradius = 1\nmaterial = \"m\"\n"
    )
}

/// The fast path's single-scattering image, summed over the pixels and samples.
fn single_image(src: &str) -> Rgb {
    let scene = parse_scene("t.toml", src).unwrap_or_else(|e| panic!("{e}")).scene;
    let prepared = Prepared::procedural(scene.clone());
    let mut sum = Rgb::ZERO;
    for y in 0..8 {
        for x in 0..8 {
            let mut rng = Pcg32::for_pixel(3, x, y);
            for _ in 0..16 {
                let ray = scene.camera.ray(x, y, rng.next_vec2());
                sum += prepared.trace(&ray, &mut rng, &mut Stats::default()).single;
            }
        }
    }
    sum
}

#[test]
fn a_shrinking_sphere_of_fixed_power_becomes_the_point_light() {
    let power = 40.0f32;
    let centre = Vec3::new(-1.5, 2.0, 2.0);
    let point = Light::Point {
        position: centre,
        intensity: Rgb::splat(power / (4.0 * std::f32::consts::PI)),
    };
    let p = Vec3::new(0.2, 0.1, 0.0);
    let normal = (centre - p).normalize();
    let e_point = irradiance(&point, p, normal, 1)[0];
    let camera = "position = [0, 0, 4]\nlook_at = [0, 0, 0]";
    let point_src = format!(
        "[[lights]]\ntype = \"point\"\nposition = {:?}\nintensity = [{i}, {i}, {i}]\n",
        centre.to_array(),
        i = power / (4.0 * std::f32::consts::PI)
    );
    let img_point = single_image(&scene_src(&point_src, camera));
    let mut errs = Vec::new();
    let mut img_errs = Vec::new();
    for r in [0.8f32, 0.4, 0.1] {
        let sphere = Light::Sphere {
            centre,
            radius: r,
            radiance: Rgb::splat(power / (4.0 * std::f32::consts::PI.powi(2) * r * r)),
        };
        // A surface whose normal is 85 degrees from the centre: while the sphere lies wholly
        // above its horizon the irradiance is exactly the point light's (a uniform sphere's
        // known property); a larger sphere straddles the horizon and differs.
        let perp = normal.cross(Vec3::X).normalize();
        let a = 85f32.to_radians();
        let tilted = normal * a.cos() + perp * a.sin();
        let e = irradiance(&sphere, p, tilted, 64)[0];
        let e_p = e_point * tilted.dot(normal);
        errs.push((e - e_p).abs() / e_p);
        let src = format!(
            "[[lights]]\ntype = \"sphere\"\nposition = {:?}\nradius = {r}\npower = [{power}, {power}, {power}]\n",
            centre.to_array()
        );
        let img = single_image(&scene_src(&src, camera));
        img_errs.push(((img - img_point).abs() / img_point).max_element());
    }
    assert!(
        errs[0] > errs[1] && errs[1] > errs[2] && errs[2] < 1e-3,
        "irradiance errors {errs:?}"
    );
    assert!(
        img_errs[0] > img_errs[2] && img_errs[2] < 0.01,
        "image errors {img_errs:?}"
    );
}

#[test]
fn a_camera_ray_that_hits_the_light_sees_its_radiance() {
    // The camera looks past the translucent sphere at the light behind it, off to the side.
    let light =
        "[[lights]]\ntype = \"sphere\"\nname = \"lamp\"\nposition = [3, 0, -3]\nradius = 1\nradiance = [2, 3, 4]\n";
    let src = scene_src(light, "position = [0, 0, 4]\nlook_at = [3, 0, -3]");
    let scene = parse_scene("t.toml", &src).unwrap_or_else(|e| panic!("{e}")).scene;
    let prepared = Prepared::procedural(scene.clone());
    let ray = scene.camera.ray(4, 4, Vec2::splat(0.5));
    let mut rng = Pcg32::new(1, 1);
    let fast = prepared.trace(&ray, &mut rng, &mut Stats::default());
    assert_eq!(fast.other, Rgb::new(2.0, 3.0, 4.0));
    assert_eq!(fast.combined(), Rgb::new(2.0, 3.0, 4.0));
    let r = reference::trace(&mut Context::new(&scene, &mut rng, &mut Stats::default()), &ray, 4);
    assert_eq!(r.other, Rgb::new(2.0, 3.0, 4.0));
    // A ray that misses it sees the background.
    let away = scene.camera.ray(0, 0, Vec2::splat(0.5));
    let far = translucent::geometry::Ray::new(away.o, -away.d);
    assert_eq!(
        prepared.trace(&far, &mut rng, &mut Stats::default()).other,
        scene.settings.background
    );
}

#[test]
fn bad_sphere_lights_are_refused_with_the_key() {
    let camera = "position = [0, 0, 4]\nlook_at = [0, 0, 0]";
    let cases = [
        ("radius = 0\nradiance = [1, 1, 1]", "lights[0].radius"),
        ("radius = -1\nradiance = [1, 1, 1]", "lights[0].radius"),
        ("radius = 0.5\nradiance = [1, 1, 1]\npower = [1, 1, 1]", "not both"),
        ("radius = 0.5", "needs `radiance`"),
        ("radius = 0.5\npower = [-1, 1, 1]", "lights[0].power"),
        ("radius = 1e30\nradiance = [1, 1, 1]", "lights[0].radius"),
    ];
    for (body, want) in cases {
        let light = format!("[[lights]]\ntype = \"sphere\"\nposition = [0, 3, 0]\n{body}\n");
        let e = parse_scene("t.toml", &scene_src(&light, camera))
            .err()
            .unwrap_or_else(|| panic!("{body} accepted"));
        let msg = e.to_string();
        assert!(msg.contains(want) && msg.contains("t.toml"), "{body}: {msg}");
    }
    // Touching the translucent object, or holding the camera.
    for (pos, r) in [("[0, 1.5, 0]", 0.6), ("[0, 0, 4]", 0.5)] {
        let light = format!("[[lights]]\ntype = \"sphere\"\nposition = {pos}\nradius = {r}\nradiance = [1, 1, 1]\n");
        let e = parse_scene("t.toml", &scene_src(&light, camera))
            .err()
            .unwrap_or_else(|| panic!("{pos} accepted"));
        assert!(e.to_string().contains("lights[0].radius"), "{e}");
    }
    // A light cache cannot be named for a sphere light.
    let light = "[[lights]]\ntype = \"sphere\"\nposition = [0, 3, 0]\nradius = 0.5\nradiance = [1, 1, 1]\ncache = \"x.lcache\"\n";
    assert!(parse_scene("t.toml", &scene_src(light, camera)).is_err());
}
