//! Shadows from other objects: an opaque sphere between a point light and the translucent
//! sphere removes exactly that light's contribution (the paper's shader could not do this).
//!
//! Set-up: translucent sphere of radius 1 at the origin, light A at (0, 10, 0), an opaque
//! diffuse sphere of radius 1 at (0, 5, 0). Seen from A the translucent sphere subtends a cone
//! of half-angle asin(1/10); at the occluder's distance that cone has radius 0.5 < 1, so every
//! shadow ray from the medium (and from its boundary) to A is blocked. Light B at (6, 0, 3) is
//! unobstructed. The occluder is outside the camera's view.

use translucent::image::Film;
use translucent::prepare::Prepared;
use translucent::render::render;
use translucent::spectrum::Rgb;

use super::scene;

const LIGHT_A: &str = "[[lights]]\ntype = \"point\"\nposition = [0.0, 10.0, 0.0]\nintensity = [400.0, 400.0, 400.0]\n";
const LIGHT_A_DARK: &str = "[[lights]]\ntype = \"point\"\nposition = [0.0, 10.0, 0.0]\nintensity = [0.0, 0.0, 0.0]\n";
const LIGHT_B: &str = "[[lights]]\ntype = \"point\"\nposition = [6.0, 0.0, 3.0]\nintensity = [40.0, 30.0, 20.0]\n";
const OCCLUDER: &str = "[[objects]]\ntype = \"sphere\"\ncentre = [0.0, 5.0, 0.0]\nradius = 1.0\nmaterial = \"black\"\n";

fn render_scene(lights: &[&str], occluder: bool, spp: u32) -> Film {
    let src = format!(
        r#"
[camera]
position = [0.0, 0.0, 5.0]
fov = 30.0
resolution = [20, 20]

[render]
view_steps = 16
shadow_steps = 16
spp = {spp}

{}
[materials.wax]
type = "translucent"
sigma_a = [0.1, 0.2, 0.4]
sigma_s = [1.5, 1.5, 1.5]
g = 0.5
eta = 1.3
roughness = 0.0
density = {{ type = "fbm", octaves = 3, frequency = 2.0, offset = 0.7, scale = 0.5, min = 0.05 }}

[materials.black]
type = "diffuse"
albedo = [0.5, 0.5, 0.5]

[[objects]]
type = "sphere"
radius = 1.0
material = "wax"

{}
"#,
        lights.join("\n"),
        if occluder { OCCLUDER } else { "" }
    );
    let loaded = scene(&src);
    let out = render(&Prepared::procedural(loaded.scene.clone()), None);
    assert_eq!(out.stats.nonfinite_samples, 0);
    out.film
}

fn layer<'f>(film: &'f Film, name: &str) -> &'f [Rgb] {
    film.layer(name).unwrap_or_else(|| panic!("no layer {name:?}"))
}

fn total(px: &[Rgb]) -> f64 {
    px.iter().map(|p| (p.x + p.y + p.z) as f64).sum()
}

#[test]
fn an_occluded_light_gives_exactly_zero() {
    let lit = render_scene(&[LIGHT_A], false, 1);
    assert!(
        total(layer(&lit, "single")) > 0.0,
        "light A should light the sphere when unblocked"
    );
    let shadowed = render_scene(&[LIGHT_A], true, 1);
    for name in ["", "surface", "single", "unscattered"] {
        assert!(
            layer(&shadowed, name).iter().all(|p| *p == Rgb::ZERO),
            "layer {name:?} is not black in the shadow"
        );
    }
}

#[test]
fn with_two_lights_the_blocked_one_adds_nothing() {
    // Bit for bit: the same random numbers are drawn whether A is blocked or switched off.
    let blocked = render_scene(&[LIGHT_A, LIGHT_B], true, 1);
    let dark = render_scene(&[LIGHT_A_DARK, LIGHT_B], true, 1);
    assert_eq!(blocked, dark);
    assert!(total(layer(&blocked, "single")) > 0.0);
}

#[test]
fn with_two_lights_the_result_is_the_other_lights_alone() {
    // Against B alone with no occluder: a different random stream, so equal up to noise.
    let both = render_scene(&[LIGHT_A, LIGHT_B], true, 8);
    let alone = render_scene(&[LIGHT_B], false, 8);
    let (a, b) = (total(layer(&both, "single")), total(layer(&alone, "single")));
    assert!((a / b - 1.0).abs() < 0.01, "{a} vs {b}");
    let unblocked = render_scene(&[LIGHT_A, LIGHT_B], false, 8);
    assert!(
        total(layer(&unblocked, "single")) > 1.2 * b,
        "light A should matter when unblocked"
    );
}
