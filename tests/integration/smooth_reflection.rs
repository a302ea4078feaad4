//! Reflections of area lights in smooth boundaries (issue 22): a roughness-0 sphere of eta 1.5
//! beside a rectangle light that the camera sees only in the sphere's mirror reflection.
//!
//! - The fast path's `surface` layer, along the ray whose mirrored ray hits the rectangle's
//!   centre, is the exact dielectric Fresnel reflectance at that angle (60 degrees, computed
//!   here in f64, independently of the renderer's `fr_dielectric`) times the rectangle's
//!   radiance; the reference's mean over Fresnel choices is the same within 4 standard
//!   errors; the rendered pixel around that ray within 2 % (the pixel's footprint spreads
//!   the incidence angle by about 2 degrees, a second-order bias of about 0.4 %).
//! - Fast path and reference agree on the `surface` layer per 8 x 8 block and channel within
//!   3 combined standard errors, smooth and rough (at roughness 0.3 both see the light only
//!   through the GGX highlight).
//! - The light groups still sum to the beauty in both integrators, and the panel's group holds
//!   its reflection.

use glam::{DVec3, Vec2};
use translucent::integrator::{reference, Context, Layers};
use translucent::prepare::{IntegratorKind, Prepared};
use translucent::render::render;
use translucent::sampling::Pcg32;
use translucent::scene::Scene;
use translucent::spectrum::Rgb;
use translucent::stats::Stats;

use super::scene;

/// The rectangle's radiance.
const RADIANCE: [f32; 3] = [2.0, 3.0, 4.0];
/// The angle of incidence at the sphere's pole `(0, 0, 1)`, degrees.
const INCIDENCE: f64 = 60.0;

/// Unit sphere at the origin (smooth when `roughness` is 0), the camera 5 units from its pole
/// `P = (0, 0, 1)` at `INCIDENCE` from the normal, looking at `P`, so the centre pixel of the
/// odd-sized image is centred on `P`; a one-sided 2 x 2 rectangle 2 units along the mirror
/// direction `r` from `P`, facing `P`, outside the sphere's bounding box and the camera's view.
fn scene_src(roughness: f32, fov: f32, size: u32, spp: u32) -> String {
    let (s, c) = (INCIDENCE.to_radians().sin(), INCIDENCE.to_radians().cos());
    let p = DVec3::Z;
    let camera = p + DVec3::new(s, 0.0, c) * 5.0;
    let r = DVec3::new(-s, 0.0, c);
    let centre = p + r * 2.0;
    // edge_u x edge_v = y x (c, 0, s) = (s, 0, -c) = -r: the emitting side faces P.
    let edge_v = DVec3::new(c, 0.0, s) * 2.0;
    format!(
        "[camera]\nposition = [{}, {}, {}]\nlook_at = [0.0, 0.0, 1.0]\nfov = {fov}\nresolution = [{size}, {size}]\n\n\
         [render]\nspp = {spp}\nseed = 5\nview_step = 0.1\nshadow_step = 0.1\naovs = [\"lights\"]\n\n\
         [[lights]]\ntype = \"rect\"\nname = \"panel\"\nposition = [{}, {}, {}]\nedge_u = [0.0, 2.0, 0.0]\n\
         edge_v = [{}, {}, {}]\nradiance = {RADIANCE:?}\n\n\
         [[lights]]\ntype = \"point\"\nname = \"key\"\nposition = [2.0, 3.0, 3.0]\nintensity = [5.0, 5.0, 5.0]\n\n\
         [materials.jade]\ntype = \"translucent\"\nsigma_s = [1.0, 1.5, 1.0]\nsigma_a = [0.4, 0.2, 0.4]\ng = 0.3\n\
         eta = 1.5\nroughness = {roughness}\n\n\
         [[objects]]\ntype = \"sphere\"\nradius = 1.0\nmaterial = \"jade\"\n",
        camera.x, camera.y, camera.z, centre.x, centre.y, centre.z, edge_v.x, edge_v.y, edge_v.z
    )
}

/// The unpolarised Fresnel reflectance of a dielectric of relative index `eta` at incidence
/// cosine `cos_i` (Hecht, Optics, eq. 4.34 and 4.40), in f64.
fn fresnel(cos_i: f64, eta: f64) -> f64 {
    let cos_t = (1.0 - (1.0 - cos_i * cos_i) / (eta * eta)).sqrt();
    let rs = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    let rp = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    0.5 * (rs * rs + rp * rp)
}

fn expected_surface() -> Rgb {
    let f = fresnel(INCIDENCE.to_radians().cos(), 1.5) as f32;
    Rgb::new(RADIANCE[0], RADIANCE[1], RADIANCE[2]) * f
}

fn reference_layers(scene: &Scene, x: u32, y: u32, rng: &mut Pcg32, u: Option<Vec2>) -> Layers {
    let ray = scene.camera.ray(x, y, u.unwrap_or_else(|| rng.next_vec2()));
    reference::trace(&mut Context::new(scene, rng, &mut Stats::default()), &ray, u32::MAX)
}

#[test]
fn a_smooth_boundary_reflects_a_rect_light_with_its_fresnel_reflectance() {
    let src = scene_src(0.0, 4.0, 9, 64);
    let loaded = scene(&src).scene;
    let want = expected_surface();
    // The ray through the centre pixel's centre meets P; its mirrored ray the panel's centre.
    let prepared = Prepared::procedural(loaded.clone());
    let mut rng = Pcg32::for_pixel(loaded.settings.seed, 4, 4);
    let ray = loaded.camera.ray(4, 4, Vec2::splat(0.5));
    let fast = prepared.trace(&ray, &mut rng, &mut Stats::default()).surface;
    assert!(
        (fast - want).abs().max_element() <= 1e-4 * want.max_element(),
        "fast path: surface {fast}, F L {want}"
    );
    // The reference reflects with probability F and then sees the panel: a Bernoulli mean.
    let n = 40_000;
    let (mut s, mut s2) = (Rgb::ZERO, Rgb::ZERO);
    for _ in 0..n {
        let v = reference_layers(&loaded, 4, 4, &mut rng, Some(Vec2::splat(0.5))).surface;
        s += v;
        s2 += v * v;
    }
    let mean = s / n as f32;
    let se = ((s2 / n as f32 - mean * mean).max(Rgb::ZERO) / n as f32).powf(0.5);
    for c in 0..3 {
        assert!(
            (mean[c] - want[c]).abs() <= 4.0 * se[c] && se[c] < 0.05 * want[c],
            "reference channel {c}: surface {} +- {}, F L {}",
            mean[c],
            se[c],
            want[c]
        );
    }
    // The rendered centre pixel: the same within the footprint's bias.
    let film = render(&prepared, None).film;
    let pixel = film.layer("surface").unwrap()[4 * 9 + 4];
    assert!(
        (pixel - want).abs().max_element() <= 0.02 * want.max_element(),
        "centre pixel: surface {pixel}, F L {want}"
    );
    // The reflection is the panel's, not the point light's (which has no smooth highlight).
    let panel = film.layer("light_panel").unwrap()[4 * 9 + 4];
    assert!(
        panel.min_element() >= 0.9 * pixel.min_element(),
        "panel group {panel}, surface {pixel}"
    );
}

/// Per 8 x 8 block: mean and standard error of `f` per channel over `spp` samples per pixel.
fn block_stats(scene: &Scene, spp: u32, mut f: impl FnMut(u32, u32, &mut Pcg32) -> Rgb) -> Vec<(Rgb, Rgb)> {
    let (w, h) = (scene.camera.width, scene.camera.height);
    let bw = w / 8;
    let mut acc = vec![(Rgb::ZERO, Rgb::ZERO); (bw * (h / 8)) as usize];
    for y in 0..h {
        for x in 0..w {
            let mut rng = Pcg32::for_pixel(scene.settings.seed, x, y);
            let b = &mut acc[((y / 8) * bw + x / 8) as usize];
            for _ in 0..spp {
                let v = f(x, y, &mut rng);
                b.0 += v;
                b.1 += v * v;
            }
        }
    }
    let n = (64 * spp) as f32;
    acc.into_iter()
        .map(|(s, s2)| {
            let mean = s / n;
            (mean, ((s2 / n - mean * mean).max(Rgb::ZERO) / n).powf(0.5))
        })
        .collect()
}

#[test]
fn fast_path_and_reference_agree_on_reflected_area_lights() {
    for roughness in [0.0, 0.3] {
        // 16 x 16 over the sphere's lit side: four blocks, the reflection in some of them.
        let loaded = scene(&scene_src(roughness, 12.0, 16, 1)).scene;
        let prepared = Prepared::procedural(loaded.clone());
        let fast = block_stats(&loaded, 256, |x, y, rng| {
            let ray = loaded.camera.ray(x, y, rng.next_vec2());
            prepared.trace(&ray, rng, &mut Stats::default()).surface
        });
        let reference = block_stats(&loaded, 512, |x, y, rng| {
            reference_layers(&loaded, x, y, rng, None).surface
        });
        let mut lit = 0;
        for (k, ((r, r_se), (f, f_se))) in reference.iter().zip(&fast).enumerate() {
            let se = (*r_se * *r_se + *f_se * *f_se).powf(0.5);
            for c in 0..3 {
                assert!(
                    (r[c] - f[c]).abs() <= 3.0 * se[c] + 1e-6,
                    "roughness {roughness} block {k} channel {c}: reference {} +- {}, fast {} +- {}",
                    r[c],
                    r_se[c],
                    f[c],
                    f_se[c]
                );
            }
            lit += usize::from(r.min_element() > 0.0);
        }
        assert!(lit >= 2, "roughness {roughness}: only {lit} blocks reflect anything");
    }
}

#[test]
fn light_groups_sum_to_the_beauty_with_a_reflected_rect_light() {
    let src = scene_src(0.0, 12.0, 16, 2);
    let fast = render(&Prepared::procedural(scene(&src).scene), None).film;
    let reference = Prepared::procedural_with(scene(&src).scene, IntegratorKind::Reference { max_scatter: u32::MAX });
    let reference = render(&reference, None).film;
    for (film, what) in [(&fast, "fast"), (&reference, "reference")] {
        let groups: Vec<&[Rgb]> = ["light_panel", "light_key", "background"]
            .iter()
            .map(|n| film.layer(n).unwrap())
            .collect();
        for (i, c) in film.combined().iter().enumerate() {
            let sum = groups.iter().fold(Rgb::ZERO, |s, g| s + g[i]);
            let err = (sum - *c).abs().max_element();
            assert!(
                err <= 1e-5 * c.max_element() + 1e-7,
                "{what} pixel {i}: groups sum to {sum}, beauty {c}"
            );
        }
    }
    // The fast path's panel group holds the reflection: some pixel's panel light is at least
    // half of the Fresnel-weighted radiance at 60 degrees (more at grazing pixels).
    let want = expected_surface();
    let panel = fast.layer("light_panel").unwrap();
    let surface = fast.layer("surface").unwrap();
    assert!(
        panel.iter().zip(surface).any(|(p, s)| s.x > 0.5 * want.x && p.x >= s.x),
        "no pixel reflects the panel"
    );
}
