//! The exact light connection through a refractive boundary (`light_path = "exact"`, the
//! default; `integrator::refracted_path`, `integrator::light_connection`), checked against
//! what does not share it:
//! - the reference's hit mode (`reference_lights = "hit"`), which makes no light connection
//!   from a medium (the path refracts out and hits the light, as Mitsuba's volumetric path
//!   tracer does), per 8x8 block within 3 combined standard errors, on area and environment
//!   lights at eta 1.3 and 1.5;
//! - sphere lights of fixed power and shrinking radius, which hit mode checks, converging to
//!   the point light, which it cannot see;
//! - the fast path (marched and light-cached) against the reference, both with the exact
//!   connection.
//!
//! Statistics as in `reference_hit.rs`: per-pixel sample variances, fixed seeds.

use glam::Vec3;
use translucent::prepare::Prepared;
use translucent::sampling::Pcg32;
use translucent::scene::Scene;
use translucent::spectrum::Rgb;
use translucent::stats::Stats;

use crate::reference::sphere_scene;
use crate::reference_hit::{assert_hit_agrees, hit_and_connect, image_ratio};

/// The medium (sigma_t 4, albedo 0.8, g 0.3) behind a smooth boundary of `eta`.
fn material(eta: f32) -> String {
    format!("sigma_s = [3.2, 3.2, 3.2]\nsigma_a = [0.8, 0.8, 0.8]\ng = 0.3\neta = {eta}\nroughness = 0.0")
}

pub(crate) const SPHERE_LIGHT: &str =
    "[[lights]]\ntype = \"sphere\"\nname = \"lamp\"\nposition = [-1.8, 1.7, 1.4]\nradius = 0.9\npower = [60.0, 60.0, 60.0]\n";
/// Behind and below the sphere: its light reaches the camera through the rim.
const BACK_LIGHT: &str =
    "[[lights]]\ntype = \"sphere\"\nname = \"back\"\nposition = [0.8, -1.2, -2.2]\nradius = 0.6\npower = [90.0, 90.0, 90.0]\n";
pub(crate) const RECT_LIGHT: &str = "[[lights]]\ntype = \"rect\"\nname = \"panel\"\nposition = [1.8, 0.3, 0.8]\n\
     edge_u = [0.0, 0.0, 1.4]\nedge_v = [0.0, 1.4, 0.0]\npower = [40.0, 40.0, 40.0]\n";

/// Exact connection (reference, light sampling and phase sampling by MIS) against hit mode,
/// single scattering, per 8x8 block within 3 combined standard errors: a sphere light in
/// front, one behind the sphere and a rectangle, at eta 1.3; the rectangle and a constant
/// environment at eta 1.5. (The straight connection fails the first by 20 % on the image
/// mean: `hit_mode_measures_the_straight_connection_at_eta_1_3`.)
#[test]
fn the_exact_connection_agrees_with_hit_mode() {
    let cases = [
        (1.3, format!("{SPHERE_LIGHT}\n{BACK_LIGHT}\n{RECT_LIGHT}")),
        (
            1.5,
            format!("{RECT_LIGHT}\n[[lights]]\ntype = \"environment\"\nname = \"sky\"\nradiance = [0.3, 0.3, 0.3]\n"),
        ),
    ];
    for (eta, lights) in cases {
        let scene = sphere_scene(&material(eta), "spp = 1", &lights, 30.0, 16);
        let pairs = hit_and_connect(&scene, 1, 1024, 16384, 8, |l| l.single);
        let (ratio, se) = image_ratio(&pairs);
        eprintln!("eta {eta}: hit / exact {ratio:.4} +- {se:.4}");
        assert_hit_agrees(&format!("exact connection, eta {eta}"), &pairs, 3.0, 0.012);
    }
}

/// The single-scattering image of `scene` by the fast path, `spp` samples per pixel, summed.
fn fast_single(prepared: &Prepared, scene: &Scene, spp: u32) -> Rgb {
    let mut sum = Rgb::ZERO;
    for y in 0..scene.camera.height {
        for x in 0..scene.camera.width {
            let mut rng = Pcg32::for_pixel(scene.settings.seed, x, y);
            for _ in 0..spp {
                let ray = scene.camera.ray(x, y, rng.next_vec2());
                sum += prepared.trace(&ray, &mut rng, &mut Stats::default()).single;
            }
        }
    }
    sum / spp as f32
}

/// A point light behind a dielectric (which a path tracer that must hit lights renders
/// black) against sphere lights of the same power and radius 0.1, 0.03, 0.01 at its
/// position, both by the exact connection: the sphere lights' images approach the point
/// light's, the smallest within 0.5 %. Hit mode checks the sphere lights' exact connection
/// (above), so this carries that check to point lights.
#[test]
fn sphere_lights_of_shrinking_radius_converge_to_the_point_light() {
    let centre = Vec3::new(-1.5, 1.2, 1.8);
    let power = 40.0f32;
    let intensity = power / (4.0 * std::f32::consts::PI);
    let render = "spp = 1\nview_steps = 32\nshadow_steps = 32";
    let point = format!(
        "[[lights]]\ntype = \"point\"\nposition = {:?}\nintensity = [{intensity}, {intensity}, {intensity}]\n",
        centre.to_array()
    );
    let scene = sphere_scene(&material(1.3), render, &point, 30.0, 12);
    let img_point = fast_single(&Prepared::procedural(scene.clone()), &scene, 4);
    let mut errs = Vec::new();
    for r in [0.1f32, 0.03, 0.01] {
        let src = format!(
            "[[lights]]\ntype = \"sphere\"\nposition = {:?}\nradius = {r}\npower = [{power}, {power}, {power}]\n",
            centre.to_array()
        );
        let scene = sphere_scene(&material(1.3), &format!("{render}\nlight_samples = 4"), &src, 30.0, 12);
        let img = fast_single(&Prepared::procedural(scene.clone()), &scene, 4);
        errs.push(((img - img_point) / img_point).x.abs());
    }
    eprintln!("relative image differences to the point light: {errs:?}");
    assert!(errs[2] < 5e-3 && errs[2] <= errs[0] + 1e-3, "{errs:?}");
}

/// The fast path's single scattering against the reference's (one event, 1024 spp), both
/// with the exact connection, per 8x8 block within 3 combined standard errors: point and
/// directional lights (one connection each) and a sphere light (light samples in the fast
/// path, MIS in the reference).
#[test]
fn the_fast_path_agrees_with_the_reference_under_the_exact_connection() {
    let lights = "[[lights]]\ntype = \"point\"\nposition = [-2.0, 2.0, 3.0]\nintensity = [12.0, 12.0, 12.0]\n\n\
                  [[lights]]\ntype = \"directional\"\ndirection = [0.3, 0.2, 1.0]\nirradiance = [0.8, 0.8, 0.8]\n";
    let lights = format!("{lights}\n{BACK_LIGHT}");
    let scene = sphere_scene(
        &material(1.3),
        "spp = 1\nview_step = 0.02\nshadow_step = 0.02\nlight_samples = 4",
        &lights,
        30.0,
        16,
    );
    crate::reference::assert_single_scattering_agrees("exact connection", &scene, false);
}

/// At an index-matched boundary (eta 1) the exact connection is the straight one: the image
/// is the same to the bit, fast path and reference alike.
#[test]
fn index_matched_scenes_render_as_with_the_straight_connection() {
    let lights = format!(
        "[[lights]]\ntype = \"point\"\nposition = [-2.0, 2.0, 3.0]\nintensity = [12.0, 12.0, 12.0]\n{SPHERE_LIGHT}"
    );
    let render = |path: &str, integrator| {
        let scene = sphere_scene(
            &material(1.0),
            &format!("spp = 2\nlight_path = \"{path}\""),
            &lights,
            30.0,
            8,
        );
        let opts = translucent::prepare::PrepareOptions {
            integrator,
            ..Default::default()
        };
        let prepared = translucent::prepare::prepare(scene, &opts).unwrap();
        translucent::render::render(&prepared, None).film.combined().to_vec()
    };
    use translucent::prepare::IntegratorKind;
    for integrator in [IntegratorKind::Fast, IntegratorKind::Reference { max_scatter: 1 }] {
        assert_eq!(
            render("exact", integrator),
            render("straight", integrator),
            "{integrator:?}"
        );
    }
}
