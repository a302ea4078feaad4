//! The reference's hit mode (`[render] reference_lights = "hit"`, `integrator::reference_hit`):
//! no light connection from media; lights count where a path that left the medium hits them.
//! It is checked against the connecting mode where the connection is exact (`eta = 1`), for
//! energy conservation in a white furnace behind a refractive boundary, and measured against
//! the straight connection at `eta = 1.3`. The per-block helpers here ([`hit_and_connect`],
//! [`assert_hit_agrees`], [`image_ratio`]) are for any test that checks a light connection
//! against hit mode.
//!
//! Statistics: every pixel renders `spp` independent samples (its own [`Pcg32`] per mode, so
//! the two modes' estimates are independent); a block's mean is its pixels' mean and its
//! standard error comes from each pixel's sample variance (pixels are strata, so the spread
//! between them is no noise). Seeds are fixed, so the tests are deterministic.

use glam::Vec3;
use rayon::prelude::*;
use translucent::geometry::Ray;
use translucent::integrator::{reference, Context, Layers};
use translucent::medium::fresnel::fr_dielectric;
use translucent::medium::light_path::LightPath;
use translucent::medium::phase::hg;
use translucent::prepare::{IntegratorKind, Prepared};
use translucent::render::render;
use translucent::sampling::Pcg32;
use translucent::scene::{ReferenceLights, Scene};
use translucent::spectrum::Rgb;
use translucent::stats::Stats;

use crate::reference::sphere_scene;

/// Mean and standard error per channel of one block of pixels.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Block {
    /// Mean radiance over the block's samples.
    pub mean: Rgb,
    /// Standard error of `mean`.
    pub se: Rgb,
}

/// The reference's estimate of layer `pick` of `scene` in mode `lights`, at most
/// `max_scatter` scattering events, `spp` samples per pixel, per `block x block` pixels
/// (row-major; the image size must be a multiple of `block`). Every sample must be finite and
/// non-negative.
pub(crate) fn reference_blocks(
    scene: &Scene,
    lights: ReferenceLights,
    max_scatter: u32,
    spp: u32,
    block: u32,
    pick: fn(&Layers) -> Rgb,
) -> Vec<Block> {
    let mut scene = scene.clone();
    scene.settings.reference_lights = lights;
    let (w, h) = (scene.camera.width, scene.camera.height);
    assert!(w % block == 0 && h % block == 0, "{w}x{h} is not a multiple of {block}");
    // Independent streams per mode: the same seed would correlate their camera sides.
    let seed = scene.settings.seed ^ (lights as u64) << 40;
    // Per block of each row: the sum of its pixels' means and of their means' variances
    // (pixels are strata: the block's error is theirs, not the spread between them).
    let rows: Vec<Vec<(Rgb, Rgb)>> = (0..h)
        .into_par_iter()
        .map(|y| {
            let mut sums = vec![(Rgb::ZERO, Rgb::ZERO); (w / block) as usize];
            let mut stats = Stats::default();
            for x in 0..w {
                let mut rng = Pcg32::for_pixel(seed, x, y);
                let (mut s, mut s2) = (Rgb::ZERO, Rgb::ZERO);
                for _ in 0..spp {
                    let ray = scene.camera.ray(x, y, rng.next_vec2());
                    let v = pick(&reference::trace(
                        &mut Context::new(&scene, &mut rng, &mut stats),
                        &ray,
                        max_scatter,
                    ));
                    assert!(v.is_finite() && v.min_element() >= 0.0, "pixel ({x}, {y}): {v}");
                    s += v;
                    s2 += v * v;
                }
                let n = spp as f32;
                let mean = s / n;
                let var = (s2 / n - mean * mean).max(Rgb::ZERO) * (n / (n - 1.0).max(1.0));
                let b = &mut sums[(x / block) as usize];
                b.0 += mean;
                b.1 += var / n;
            }
            sums
        })
        .collect();
    let pixels = (block * block) as f32;
    let mut blocks = Vec::new();
    for by in 0..h / block {
        for bx in 0..(w / block) as usize {
            let (s, v) = rows[(by * block) as usize..((by + 1) * block) as usize]
                .iter()
                .fold((Rgb::ZERO, Rgb::ZERO), |a, r| (a.0 + r[bx].0, a.1 + r[bx].1));
            blocks.push(Block {
                mean: s / pixels,
                se: v.powf(0.5) / pixels,
            });
        }
    }
    blocks
}

/// `scene`'s layer `pick` per block in the default mode (`connect`, `spp_connect` samples per
/// pixel) and in hit mode (`spp_hit`, usually many more: hitting a light is rarer than
/// connecting to it), as `(connect, hit)` pairs. `max_scatter = 1` with `pick = |l| l.single`
/// is the single-scattering quantity.
pub(crate) fn hit_and_connect(
    scene: &Scene,
    max_scatter: u32,
    spp_connect: u32,
    spp_hit: u32,
    block: u32,
    pick: fn(&Layers) -> Rgb,
) -> Vec<(Block, Block)> {
    let connect = reference_blocks(scene, ReferenceLights::Connect, max_scatter, spp_connect, block, pick);
    let hit = reference_blocks(scene, ReferenceLights::Hit, max_scatter, spp_hit, block, pick);
    connect.into_iter().zip(hit).collect()
}

/// The largest `|hit - connect|` in combined standard errors over the blocks and channels.
pub(crate) fn worst_deviation(pairs: &[(Block, Block)]) -> f32 {
    let mut worst = 0.0f32;
    for (c, h) in pairs {
        for k in 0..3 {
            let se = (c.se[k] * c.se[k] + h.se[k] * h.se[k]).sqrt();
            let d = (h.mean[k] - c.mean[k]).abs();
            if d > 0.0 {
                worst = worst.max(if se > 0.0 { d / se } else { f32::INFINITY });
            }
        }
    }
    worst
}

/// Asserts every block and channel of `pairs` agrees within `k` combined standard errors,
/// that some light reached the layer, and that the image means' ratio is known to within
/// `max_rel_se` (one standard error), so the check can fail.
pub(crate) fn assert_hit_agrees(name: &str, pairs: &[(Block, Block)], k: f32, max_rel_se: f32) {
    let (ratio, ratio_se) = image_ratio(pairs);
    eprintln!(
        "{name}: image hit / connect {ratio:.4} +- {ratio_se:.4}, worst block {:.2} standard errors",
        worst_deviation(pairs)
    );
    assert!(ratio.is_finite() && ratio > 0.0, "{name}: no light in the layer");
    assert!(
        ratio_se <= max_rel_se,
        "{name}: too noisy to tell ({ratio} +- {ratio_se})"
    );
    for (i, (c, h)) in pairs.iter().enumerate() {
        for ch in 0..3 {
            let se = (c.se[ch] * c.se[ch] + h.se[ch] * h.se[ch]).sqrt();
            assert!(
                (h.mean[ch] - c.mean[ch]).abs() <= k * se + 1e-7,
                "{name} block {i} channel {ch}: hit {} +- {}, connect {} +- {} (image hit / connect {ratio:.4})",
                h.mean[ch],
                h.se[ch],
                c.mean[ch],
                c.se[ch]
            );
        }
    }
}

/// The image mean of hit mode over the default mode (all channels) and its standard error
/// (first-order propagation of both images' errors).
pub(crate) fn image_ratio(pairs: &[(Block, Block)]) -> (f32, f32) {
    let n = (3 * pairs.len()) as f32;
    let (mut c, mut h, mut c_var, mut h_var) = (0.0f32, 0.0f32, 0.0f32, 0.0f32);
    for (cb, hb) in pairs {
        for k in 0..3 {
            c += cb.mean[k] / n;
            h += hb.mean[k] / n;
            // Channels are correlated: their errors add linearly, blocks' in quadrature.
            c_var += (cb.se.x + cb.se.y + cb.se.z).powi(2) / (n * n) / 3.0;
            h_var += (hb.se.x + hb.se.y + hb.se.z).powi(2) / (n * n) / 3.0;
        }
    }
    let ratio = h / c;
    (ratio, ratio * (c_var / (c * c) + h_var / (h * h)).sqrt())
}

/// The medium (sigma_t 4, albedo 0.8, g 0.3) inside a smooth boundary of `eta`.
fn material(eta: f32) -> String {
    format!("sigma_s = [3.2, 3.2, 3.2]\nsigma_a = [0.8, 0.8, 0.8]\ng = 0.3\neta = {eta}\nroughness = 0.0")
}

/// A sphere light up and to the left, in front.
const SPHERE_LIGHT: &str =
    "[[lights]]\ntype = \"sphere\"\nname = \"lamp\"\nposition = [-1.8, 1.7, 1.4]\nradius = 0.9\npower = [60.0, 60.0, 60.0]\n";
/// A one-sided rectangle light to the right, facing the sphere (normal -x).
const RECT_LIGHT: &str = "[[lights]]\ntype = \"rect\"\nname = \"panel\"\nposition = [1.8, 0.3, 0.8]\n\
     edge_u = [0.0, 0.0, 1.4]\nedge_v = [0.0, 1.4, 0.0]\npower = [40.0, 40.0, 40.0]\n";

#[test]
fn hit_mode_agrees_with_the_connection_where_it_is_exact() {
    // eta = 1: the straight connection is exact, so the two modes estimate the same image.
    // Single scattering (one event, then on through the medium weighted by its
    // transmittance), and every order (single and multiple layers) with a sphere and a
    // rectangle light.
    let lights = format!("{SPHERE_LIGHT}\n{RECT_LIGHT}");
    let scene = sphere_scene(&material(1.0), "spp = 1", &lights, 30.0, 16);
    let single = hit_and_connect(&scene, 1, 1024, 16384, 8, |l| l.single);
    assert_hit_agrees("single, max_scatter 1", &single, 4.0, 0.01);
    let multiple = hit_and_connect(&scene, u32::MAX, 512, 8192, 8, |l| l.multiple);
    assert_hit_agrees("multiple, unlimited", &multiple, 4.0, 0.015);
}

/// The medium at its default eta 1.3 under one sphere light, single scattering
/// (one event): the straight connection (`connect`) against hit mode, per 8x8 block.
/// Measured (this test's print, `cargo test --test integration eta_1_3 -- --nocapture`):
/// hit / connect 0.832 +- 0.010 on the image mean (connect / hit 1.20), per block 0.92 (the
/// quarter facing the light), 0.73, 0.73, 0.55 (the quarter away from it, lit at grazing
/// angles): the straight connection over-estimates, most where the light arrives at grazing
/// angles, as the half-space closed form below says it must (straight / exact 1.11 at
/// `mu_i = 0.8`, 1.75 at `mu_i = 0.3`). Asserted: hit mode is finite, known to 1.5 %, and
/// below the straight connection by more than 4 standard errors.
#[test]
fn hit_mode_measures_the_straight_connection_at_eta_1_3() {
    let scene = sphere_scene(
        &material(1.3),
        "spp = 1\nlight_path = \"straight\"",
        SPHERE_LIGHT,
        30.0,
        16,
    );
    let single = hit_and_connect(&scene, 1, 1024, 16384, 8, |l| l.single);
    let (ratio, se) = image_ratio(&single);
    let blocks: Vec<String> = single
        .iter()
        .map(|(c, h)| {
            format!(
                "{:.3}",
                (h.mean.x + h.mean.y + h.mean.z) / (c.mean.x + c.mean.y + c.mean.z)
            )
        })
        .collect();
    let msg = format!(
        "eta 1.3, single: image hit / connect {ratio:.4} +- {se:.4}, per block {}",
        blocks.join(", ")
    );
    eprintln!("{msg}");
    assert!(ratio.is_finite() && se > 0.0 && se < 0.015, "{msg}");
    assert!(ratio + 4.0 * se < 1.0, "{msg}");
}

#[test]
fn hit_mode_conserves_energy_in_a_white_furnace_behind_a_refractive_boundary() {
    // A constant environment of radiance L around a non-absorbing sphere behind a smooth
    // boundary of eta 1.3, every order of scattering: every path that enters leaves, so every
    // pixel sees L (reflections off the boundary, the medium's light, the environment beside
    // the sphere). Grey and homogeneous, then chromatic (the hero channel) with an fbm density
    // (null collisions). A wrong eta^2, Fresnel weight, layer or light-side step moves the
    // image off L by far more than its noise (about 0.3 % per block).
    let env = "[[lights]]\ntype = \"environment\"\nname = \"sky\"\nradiance = [0.5, 0.5, 0.5]\n";
    let fbm = "density = { type = \"fbm\", octaves = 4, frequency = 2.0, seed = 5, offset = 0.9, scale = 1.0, min = 0.05, max = 1.5 }";
    let cases = [
        ("grey", "sigma_s = [4.0, 4.0, 4.0]".to_string()),
        ("chromatic fbm", format!("sigma_s = [1.0, 2.5, 5.0]\n{fbm}")),
    ];
    for (name, sigma_s) in cases {
        let material = format!("{sigma_s}\nsigma_a = [0.0, 0.0, 0.0]\ng = 0.3\neta = 1.3\nroughness = 0.0");
        let scene = sphere_scene(&material, "spp = 1\nmax_depth = 64", env, 30.0, 16);
        let blocks = reference_blocks(&scene, ReferenceLights::Hit, u32::MAX, 256, 8, |l| l.combined());
        for (i, b) in blocks.iter().enumerate() {
            for c in 0..3 {
                assert!(
                    (b.mean[c] - 0.5).abs() <= 4.0 * b.se[c] && b.se[c] < 0.005,
                    "{name} block {i} channel {c}: {} +- {}, the environment 0.5",
                    b.mean[c],
                    b.se[c]
                );
            }
        }
        // For the record: the straight connection in the same furnace (not asserted).
        let connect = reference_blocks(&scene, ReferenceLights::Connect, u32::MAX, 64, 8, |l| l.combined());
        let mean = |v: &[Block]| v.iter().map(|b| b.mean.x + b.mean.y + b.mean.z).sum::<f32>() / (3 * v.len()) as f32;
        eprintln!(
            "furnace {name}: hit {:.4}, connect {:.4} (environment 0.5)",
            mean(&blocks),
            mean(&connect)
        );
    }
}

/// The half-space's medium: relative index, single-scattering albedo, HG `g`.
#[derive(Clone, Copy)]
struct HalfSpace {
    eta: f32,
    albedo: f32,
    g: f32,
}

/// The half-space of Hanrahan and Krueger (1993), single scattering below a smooth boundary
/// of relative index `eta`, lit by radiance `L` from the outside direction `w` (unit, toward
/// the light, cosine `mu` to the normal +y) and seen from `wo` (cosine `mu_o`): the radiance
/// leaving toward `wo` per unit solid angle of light, exact (`refracted`: the light refracts
/// into `w'`, cosine `mu'`) or by the straight connection (the light's path inside along `w`):
///
/// `exact = albedo p(wo' . w') T(mu) T(mu_o) mu / (eta^2 (mu' + mu_o'))`,
/// `straight = albedo p(wo' . w) T(mu) T(mu_o) mu / (eta^2 (mu + mu_o'))`,
///
/// `T = 1 - F`: the beam refracted into `w'` has `mu / mu'` of the irradiance and attenuates
/// over `depth / mu'`; radiance leaves toward the camera with `1 / eta^2`.
fn half_space_single(w: Vec3, wo: Vec3, m: &HalfSpace, refracted: bool) -> f64 {
    let HalfSpace { eta, albedo, g } = *m;
    let inside = |d: Vec3| {
        let mu = d.y;
        let mu_t = (1.0 - (1.0 - mu * mu) / (eta * eta)).sqrt();
        let t = Vec3::new(d.x, 0.0, d.z) / eta;
        (t + Vec3::Y * mu_t).normalize()
    };
    let (wi, wo_in) = (inside(w), inside(wo));
    let tr = |mu: f32| 1.0 - fr_dielectric(mu, eta);
    let (p, mu_in) = if refracted {
        (hg(wo_in.dot(wi), g), wi.y)
    } else {
        (hg(wo_in.dot(w), g), w.y)
    };
    (albedo * p * tr(w.y) * tr(wo.y) * w.y / (eta * eta * (mu_in + wo_in.y))) as f64
}

/// A unit vector at cosine `mu` to +y, azimuth `phi_deg`.
fn direction(mu: f32, phi_deg: f32) -> Vec3 {
    let sin = (1.0 - mu * mu).sqrt();
    let phi = phi_deg.to_radians();
    Vec3::new(sin * phi.cos(), mu, sin * phi.sin())
}

/// The half-space's single scattering toward `wo` from a sphere light of radiance `l` seen
/// at angular radius `alpha` about `axis`: [`half_space_single`] integrated over the light's
/// cone (midpoint rule, 64 x 64 in `cos theta` and azimuth).
fn half_space_cone(axis: Vec3, alpha: f32, wo: Vec3, l: f32, m: &HalfSpace, refracted: bool) -> f64 {
    let t = axis.cross(Vec3::X).normalize();
    let b = axis.cross(t);
    let n = 64;
    let cos_a = alpha.cos() as f64;
    let (d_cos, d_phi) = ((1.0 - cos_a) / n as f64, std::f64::consts::TAU / n as f64);
    let mut sum = 0.0;
    for i in 0..n {
        let c = cos_a + (i as f64 + 0.5) * d_cos;
        let s = (1.0 - c * c).sqrt();
        for j in 0..n {
            let phi = (j as f64 + 0.5) * d_phi;
            let w = (axis * c as f32 + t * (s * phi.cos()) as f32 + b * (s * phi.sin()) as f32).normalize();
            sum += half_space_single(w, wo, m, refracted) * d_cos * d_phi;
        }
    }
    l as f64 * sum
}

#[test]
fn hit_mode_matches_the_half_space_closed_form_behind_a_refractive_boundary() {
    // Hanrahan and Krueger's single scattering below a smooth boundary of eta 1.3 (a sphere
    // of radius 1000 touching the origin from below: the half-space of closed_form.rs, mean
    // free path 0.1), lit by a sphere light 14 units away of angular radius 0.22 rad. Hit
    // mode and the exact connection against the exact closed form, the straight connection
    // against its own: each within 4 standard errors plus 0.5 % (the finite light distance
    // and the curvature).
    // The straight connection over-estimates grazing light the most (measured
    // straight / exact, also in the closed forms: the panics' messages print them).
    let (eta, albedo, g, sigma_t) = (1.3f32, 0.8f32, 0.3f32, 10.0f32);
    let (dist, radius, radiance) = (14.0f32, 3.0f32, 100.0f32);
    for (mu_i, mu_o, phi) in [(0.8f32, 1.0f32, 0.0f32), (0.3, 0.9, 180.0)] {
        let wi = direction(mu_i, phi);
        let wo = direction(mu_o, 0.0);
        let c = wi * dist;
        let src = format!(
            "[camera]\nposition = [0.0, 10.0, 0.0]\nlook_at = [0.0, 0.0, 0.0]\nup = [1.0, 0.0, 0.0]\nresolution = [1, 1]\n\
             [render]\nmin_transmittance = 1e-6\n\
             [[lights]]\ntype = \"sphere\"\nposition = [{:?}, {:?}, {:?}]\nradius = {radius:?}\nradiance = [{radiance:?}, {radiance:?}, {radiance:?}]\n\
             [materials.m]\ntype = \"translucent\"\nsigma_t = [{sigma_t:?}, {sigma_t:?}, {sigma_t:?}]\nalbedo = [{albedo:?}, {albedo:?}, {albedo:?}]\n\
             g = {g:?}\neta = {eta:?}\nroughness = 0.0\n\
             [[objects]]\ntype = \"sphere\"\ncentre = [0.0, -1000.0, 0.0]\nradius = 1000.0\nmaterial = \"m\"\n",
            c.x, c.y, c.z
        );
        let mut scene = crate::scene(&src).scene;
        let ray = Ray::new(wo * 0.2, -wo);
        let alpha = (radius / dist).asin();
        let mut results = Vec::new();
        for (mode, samples, refracted, path) in [
            (ReferenceLights::Hit, 8_000_000u64, true, LightPath::Exact),
            (ReferenceLights::Connect, 100_000, false, LightPath::Straight),
            (ReferenceLights::Connect, 100_000, true, LightPath::Exact),
        ] {
            scene.settings.reference_lights = mode;
            scene.settings.light_path = path;
            let chunks = 64u64;
            let (sum, sum2) = (0..chunks)
                .into_par_iter()
                .map(|k| {
                    let mut rng = Pcg32::new(29, k);
                    let mut stats = Stats::default();
                    let (mut s, mut s2) = (0.0f64, 0.0f64);
                    for _ in 0..samples / chunks {
                        let v = reference::trace(&mut Context::new(&scene, &mut rng, &mut stats), &ray, 1)
                            .single
                            .x as f64;
                        s += v;
                        s2 += v * v;
                    }
                    (s, s2)
                })
                .reduce(|| (0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1));
            let n = samples as f64;
            let mean = sum / n;
            let se = ((sum2 / n - mean * mean).max(0.0) / n).sqrt();
            let want = half_space_cone(wi, alpha, wo, radiance, &HalfSpace { eta, albedo, g }, refracted);
            results.push((mode, mean, se, want));
        }
        let exact = results[0].3;
        let straight = results[1].3;
        for (mode, mean, se, want) in &results {
            let msg = format!(
                "mu_i {mu_i} mu_o {mu_o} phi {phi}: {} {mean:.5} +- {se:.5}, closed form {want:.5} \
                 (closed forms straight / exact {:.4}; measured connect / hit {:.4})",
                mode.name(),
                straight / exact,
                results[1].1 / results[0].1
            );
            eprintln!("{msg}");
            assert!(se / mean < 0.015, "too noisy: {msg}");
            assert!((mean - want).abs() <= 4.0 * se + 0.005 * want, "{msg}");
        }
    }
}

/// Every kind of light beside a smooth (no highlights) sphere of eta 1.3: in hit mode the
/// groups still sum to the beauty, the area and environment lights light the medium, and the
/// point light lights nothing (it cannot be hit); in connect mode it does.
#[test]
fn hit_mode_light_groups_sum_to_the_beauty_and_delta_lights_light_no_medium() {
    let lights = format!(
        "{SPHERE_LIGHT}\n{RECT_LIGHT}\n[[lights]]\ntype = \"environment\"\nname = \"sky\"\nradiance = [0.05, 0.1, 0.2]\n\n\
         [[lights]]\ntype = \"point\"\nname = \"key\"\nposition = [0.0, 3.0, 3.0]\nintensity = [20.0, 20.0, 20.0]\n"
    );
    for mode in [ReferenceLights::Hit, ReferenceLights::Connect] {
        let mut scene = sphere_scene(&material(1.3), "spp = 64\naovs = [\"lights\"]", &lights, 30.0, 12);
        scene.settings.reference_lights = mode;
        let film = render(
            &Prepared::procedural_with(scene, IntegratorKind::Reference { max_scatter: u32::MAX }),
            None,
        )
        .film;
        let names = ["light_lamp", "light_panel", "light_sky", "light_key", "background"];
        let groups: Vec<&[Rgb]> = names.iter().map(|n| film.layer(n).unwrap()).collect();
        for (i, c) in film.combined().iter().enumerate() {
            let sum = groups.iter().fold(Rgb::ZERO, |s, g| s + g[i]);
            assert!(
                (sum - *c).abs().max_element() <= 1e-5 * c.max_element() + 1e-7,
                "{} pixel {i}: groups sum to {sum}, beauty {c}",
                mode.name()
            );
        }
        let lit = |k: usize| groups[k].iter().filter(|p| p.min_element() > 0.0).count();
        for (k, name) in names.iter().enumerate().take(3) {
            assert!(lit(k) > 20, "{}: {name} lights {} pixels", mode.name(), lit(k));
        }
        match mode {
            ReferenceLights::Hit => assert_eq!(lit(3), 0, "hit mode: the point light lit the medium"),
            ReferenceLights::Connect => assert!(lit(3) > 20, "connect: the point light lights nothing"),
        }
    }
}

/// Surfaces and highlights are lit the same way in both modes: with one convex translucent
/// object (no light reaches it after a reflection off another), a rough boundary and a
/// diffuse floor, every sample's `surface` and `other` layers are the same in both, bit for
/// bit (the camera side draws the same random numbers up to the first scattering event).
#[test]
fn hit_mode_leaves_surfaces_and_highlights_as_they_are() {
    let lights = format!(
        "{SPHERE_LIGHT}\n[[lights]]\ntype = \"point\"\nposition = [2.0, 3.0, 3.0]\nintensity = [12.0, 12.0, 12.0]\n\n\
         [materials.floor]\ntype = \"diffuse\"\nalbedo = [0.6, 0.5, 0.4]\n\n\
         [[objects]]\ntype = \"plane\"\npoint = [0.0, -1.0, 0.0]\nnormal = [0.0, 1.0, 0.0]\nmaterial = \"floor\""
    );
    let material = "sigma_s = [1.0, 0.8, 0.6]\nsigma_a = [0.2, 0.3, 0.4]\ng = 0.3\neta = 1.4\nroughness = 0.25";
    let connect = sphere_scene(material, "spp = 1", &lights, 45.0, 12);
    let mut hit = connect.clone();
    hit.settings.reference_lights = ReferenceLights::Hit;
    let (mut surface, mut other) = (0, 0);
    for y in 0..12 {
        for x in 0..12 {
            for k in 0..8 {
                let trace = |scene: &Scene| {
                    let mut rng = Pcg32::new(7, ((y * 12 + x) * 8 + k) as u64);
                    let ray = scene.camera.ray(x, y, rng.next_vec2());
                    reference::trace(
                        &mut Context::new(scene, &mut rng, &mut Stats::default()),
                        &ray,
                        u32::MAX,
                    )
                };
                let (c, h) = (trace(&connect), trace(&hit));
                assert_eq!(
                    (c.surface, c.other),
                    (h.surface, h.other),
                    "pixel ({x}, {y}) sample {k}"
                );
                surface += (c.surface.max_element() > 0.0) as u32;
                other += (c.other.max_element() > 0.0) as u32;
            }
        }
    }
    assert!(
        surface > 50 && other > 50,
        "{surface} samples with surface light, {other} with other"
    );
}

#[test]
fn cli_takes_reference_lights_with_the_reference_only() {
    let dir = tempfile::tempdir().unwrap();
    let run = |scene: Option<&str>, extra: &[&str]| {
        let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_translucent"));
        cmd.current_dir(dir.path());
        cmd.arg("render");
        if let Some(s) = scene {
            std::fs::write(dir.path().join("s.toml"), s).unwrap();
            cmd.arg("s.toml");
        }
        cmd.args([
            "--size", "8x8", "--spp", "1", "-q", "--no-png", "--cache", "off", "-o", "r.exr",
        ])
        .args(extra)
        .output()
        .unwrap()
    };
    let bad = run(None, &["--reference-lights", "hit"]);
    assert!(!bad.status.success());
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(err.contains("--reference-lights needs --integrator reference"), "{err}");
    // The scene's key too: the fast integrator refuses "hit", naming the key and the flag.
    let src = translucent::scene::DEFAULT_SCENE.replace("[render]", "[render]\nreference_lights = \"hit\"");
    let bad = run(Some(&src), &[]);
    assert!(!bad.status.success());
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(
        err.contains("render.reference_lights") && err.contains("--integrator reference"),
        "{err}"
    );
    // The reference renders in either mode and says which in the header.
    for (scene, extra, want) in [
        (
            None,
            &["--integrator", "reference", "--reference-lights", "hit"][..],
            "hit",
        ),
        (Some(src.as_str()), &["--integrator", "reference"][..], "hit"),
        (
            Some(src.as_str()),
            &["--integrator", "reference", "--reference-lights", "connect"][..],
            "connect",
        ),
    ] {
        let ok = run(scene, extra);
        assert!(
            ok.status.success(),
            "{extra:?}: {}",
            String::from_utf8_lossy(&ok.stderr)
        );
        let meta = translucent::image::exr_io::read_exr_meta(&dir.path().join("r.exr")).unwrap();
        assert_eq!(meta.text("referenceLights"), Some(want), "{extra:?}");
    }
}
