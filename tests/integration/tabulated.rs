//! Issue 29, the tabulated diffusion profile against the Monte Carlo reference
//! (`integrator::reference`) on slab-like spheres: the `multiple` layer's image mean per albedo
//! and boundary index, and the scene geometry that makes the comparison a half-space one.
//!
//! Set-up (docs/dipole.md, "Dipole vs Monte Carlo reference"): a unit sphere, `g = 0`, lit
//! head-on by a directional light of irradiance 1, seen from the light's side through a narrow
//! field of view (the central part of the lit face), the reference's scattering events `>= 2`
//! in the `multiple` layer, the fast path's profile sum in the same layer. The sphere's optical
//! radius is `sigma_t` (the sphere has radius 1); `light_path` is the scene key of the light
//! connection (docs/scene-format.md).

use translucent::prepare::Prepared;
use translucent::spectrum::Rgb;
use translucent::stats::Stats;

use crate::reference::{block_stats, reference_sample, sphere_scene};

/// A slab-like sphere's set-up.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Slab {
    /// Extinction, so also the sphere's radius in mean free paths.
    pub sigma_t: f32,
    /// Irradiance points of the fast path.
    pub points: u32,
    /// `[render] light_path`: `"exact"` (the default, refracted paths through the curved
    /// boundary) or `"straight"`.
    pub light_path: &'static str,
    /// Camera field of view, degrees (the camera is 3 units from the lit pole).
    pub fov: f32,
    /// Reference samples per pixel.
    pub spp: u32,
}

/// The docs' sphere: 20 mean free paths, 50 000 points, the exact light connection, 8 degrees.
pub(crate) const DOCS: Slab = Slab {
    sigma_t: 20.0,
    points: 50_000,
    light_path: "exact",
    fov: 8.0,
    spp: 256,
};

/// `(fast, reference, reference standard error)`: the `multiple` layer's image mean, channel 0,
/// with the diffusion profile `model` (`dipole` or `tabulated`).
pub(crate) fn multiple_means(model: &str, albedo: f32, eta: f32, slab: Slab) -> (f32, f32, f32) {
    let sigma_s = slab.sigma_t * albedo;
    let material = format!(
        "sigma_s = [{sigma_s}, {sigma_s}, {sigma_s}]\nsigma_a = [{a}, {a}, {a}]\ng = 0.0\neta = {eta}\nroughness = 0.0\n\
         multiple_scattering = \"{model}\"",
        a = slab.sigma_t - sigma_s
    );
    let (f, r, se) = multiple_means_rgb(&material, slab);
    (f.x, r.x, se.x)
}

/// [`multiple_means`] per channel for the material `material` (TOML body; `slab.sigma_t` is
/// not used).
pub(crate) fn multiple_means_rgb(material: &str, slab: Slab) -> (Rgb, Rgb, Rgb) {
    let light = "[[lights]]\ntype = \"directional\"\ndirection = [0.0, 0.0, -1.0]\nirradiance = [1.0, 1.0, 1.0]";
    let render = format!(
        "spp = 1\ndipole_points = {}\nlight_path = \"{}\"",
        slab.points, slab.light_path
    );
    let scene = sphere_scene(material, &render, light, slab.fov, 16);
    let prepared = Prepared::procedural(scene.clone());
    let fast = block_stats(&scene, 1, |scene, x, y, rng| {
        let ray = scene.camera.ray(x, y, rng.next_vec2());
        prepared.trace(&ray, rng, &mut Stats::default()).multiple
    });
    let reference = block_stats(&scene, slab.spp, reference_sample(u32::MAX, |l| l.multiple));
    let n = reference.len() as f32;
    let f = fast.iter().fold(Rgb::ZERO, |a, b| a + b.0) / n;
    let r = reference.iter().fold(Rgb::ZERO, |a, b| a + b.0) / n;
    let se = reference.iter().fold(Rgb::ZERO, |a, b| a + b.1 * b.1).powf(0.5) / n;
    (f, r, se)
}

/// The measured presets on slab-like spheres (docs/dipole.md, "The presets"): per preset the
/// scale in millimetres per unit that makes the unit sphere `radius` reduced mean free paths
/// across in its least extinct channel.
pub(crate) const PRESETS: [(&str, f32); 4] = [
    // skin1: sigma_t' 0.772 mm^-1 in red: 100 mean free paths.
    ("skin1", 130.0),
    // marble: 2.19 in red, albedo 0.999 (a diffusion length of 19): 300.
    ("marble", 137.0),
    // wholemilk: 2.55 in red, albedo 0.9996 (a diffusion length of 28): 1000.
    ("wholemilk", 392.0),
    // ketchup: 0.241 in red (albedo 0.75; green and blue 0.07 and 0.02): 50.
    ("ketchup", 207.0),
];

/// Per preset and channel, tabulated / reference: `cargo test --release --test integration
/// tabulated::presets_table -- --ignored --nocapture`.
#[test]
#[ignore = "measurement for docs/dipole.md; run with --ignored --nocapture"]
fn presets_table() {
    for (preset, scale) in PRESETS {
        let slab = Slab {
            points: 5_000_000,
            ..DOCS
        };
        for model in ["tabulated", "dipole"] {
            let material = format!(
                "preset = \"{preset}\"\npreset_scale = {scale}\nroughness = 0.0\nmultiple_scattering = \"{model}\""
            );
            let (f, r, se) = multiple_means_rgb(&material, slab);
            println!("{preset} {model}: fast {f}, reference {r} +- {se}, ratio {}", f / r);
        }
    }
}

/// The measurement behind docs/dipole.md's eta 1.3 finding: the same albedos on the docs'
/// sphere with the exact and the straight light connection, and on a sphere of 100 mean free
/// paths: `cargo test --release --test integration tabulated::lensing_table -- --ignored
/// --nocapture`.
#[test]
#[ignore = "measurement for docs/dipole.md; run with --ignored --nocapture"]
fn lensing_table() {
    let setups = [
        ("docs sphere, exact", DOCS),
        (
            "docs sphere, straight",
            Slab {
                light_path: "straight",
                ..DOCS
            },
        ),
        ("100 mfp, exact", SLAB),
    ];
    for eta in [1.0, 1.3] {
        for albedo in [0.3, 0.5, 0.7, 0.9, 0.95, 0.99] {
            for (name, slab) in setups {
                let (t, r, se) = multiple_means("tabulated", albedo, eta, slab);
                println!(
                    "eta {eta} albedo {albedo} {name}: tabulated {t:.5}, reference {r:.5} +- {se:.5}, ratio {:.3}",
                    t / r
                );
            }
        }
    }
}

/// A sphere of 100 mean free paths: slab-like at every tabulated index. On the docs' sphere of
/// 20 the curved refractive boundary focuses the light and the view (a ball lens) by a few
/// per cent at eta 1.3, which no half-space profile holds (docs/dipole.md, "The eta 1.3 gap").
pub(crate) const SLAB: Slab = Slab {
    sigma_t: 100.0,
    points: 1_250_000,
    ..DOCS
};

/// Issue 29's acceptance test: on the slab-like sphere the tabulated `multiple` layer's mean is
/// within 3 % of the reference's at albedos 0.3 to 0.99, eta 1.0 and 1.3 (measured: 0.988 to
/// 1.010, `lensing_table`), with the reference's standard error below 1 %.
#[test]
fn tabulated_multiple_layer_is_within_3_percent_of_the_reference() {
    for eta in [1.0, 1.3] {
        for albedo in [0.3, 0.5, 0.7, 0.9, 0.95, 0.99] {
            let (t, r, se) = multiple_means("tabulated", albedo, eta, SLAB);
            assert!(
                se < 0.01 * r,
                "eta {eta} albedo {albedo}: reference too noisy: {r} +- {se}"
            );
            assert!(
                (t / r - 1.0).abs() < 0.03,
                "eta {eta} albedo {albedo}: tabulated {t} / reference {r} = {}",
                t / r
            );
        }
    }
}

/// A square plate in the plane `z` with a square hole: outer half-width `outer`, hole
/// half-width `hole`, as OBJ text (8 vertices, 8 triangles, facing up).
fn plate_with_hole_obj(z: f32, outer: f32, hole: f32) -> String {
    let mut s = String::new();
    for h in [outer, hole] {
        for (x, y) in [(-h, -h), (h, -h), (h, h), (-h, h)] {
            s += &format!("v {x} {y} {z}\n");
        }
    }
    for k in 0..4u32 {
        let (o0, o1, i0, i1) = (1 + k, 1 + (k + 1) % 4, 5 + k, 5 + (k + 1) % 4);
        s += &format!("f {o0} {o1} {i1}\nf {o0} {i1} {i0}\n");
    }
    s
}

/// One radial bin of [`radial_bins`].
#[derive(Clone, Copy, Debug)]
pub(crate) struct RadialBin {
    /// The fast path's `multiple` layer, the bin's mean.
    pub fast: f32,
    /// The reference's, and its standard error.
    pub reference: f32,
    pub se: f32,
    /// The tabulated half-space's own value, no points and no sphere: at each pixel's surface
    /// point, the shaped profile at the pixel's exit cosine integrated over the hole's
    /// transmitted irradiance (midpoint rule, 40 x 40), the bin's mean.
    pub half_space: f32,
    /// The share of the reference's sum over the bin carried by its largest 0.1 % of samples
    /// (a rare-event estimator's mark: most samples nothing, a few large).
    pub top_share: f32,
}

/// Per radial bin (mean free paths from the pole, `edges`): the `multiple` layer's mean from
/// the fast path with `model`, the reference's with its standard error, the half-space value
/// and the reference's heavy-tail share ([`RadialBin`]); the flux of the
/// fast path's lit points over the hole's exact flux is printed. The slab-like sphere (with 5
/// million points, 40 of the slab's 1.25 million put 10.6 % too much flux in the hole) is lit head-on by a directional light through a square hole 2 mean free paths wide
/// in an opaque plate 40 mean free paths above the pole (a searchlight at normal incidence, the
/// table's own illumination, convolved with the hole), seen from below the plate 18 degrees off
/// the normal out to 10.5 mean free paths.
pub(crate) fn radial_bins(model: &str, albedo: f32, eta: f32, edges: &[f32], spp: u32) -> Vec<RadialBin> {
    let s = SLAB.sigma_t;
    let sigma_s = s * albedo;
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("plate.obj"),
        plate_with_hole_obj(1.0 + 40.0 / s, 1.5, 1.0 / s),
    )
    .unwrap();
    let size = 48u32;
    let cam = glam::Vec3::new(0.0, -10.0 / s, 1.0 + 30.0 / s);
    let fov = 2.0 * (10.5 / s / cam.distance(glam::Vec3::Z)).atan().to_degrees();
    let src = format!(
        "[camera]\nposition = [{}, {}, {}]\nlook_at = [0.0, 0.0, 1.0]\nfov = {fov}\nresolution = [{size}, {size}]\n\n\
         [render]\nseed = 3\nspp = 1\ndipole_points = 5000000\n\n\
         [[lights]]\ntype = \"directional\"\ndirection = [0.0, 0.0, -1.0]\nirradiance = [1.0, 1.0, 1.0]\n\n\
         [materials.m]\ntype = \"translucent\"\nsigma_s = [{sigma_s}, {sigma_s}, {sigma_s}]\n\
         sigma_a = [{a}, {a}, {a}]\ng = 0.0\neta = {eta}\nroughness = 0.0\nmultiple_scattering = \"{model}\"\n\n\
         [materials.plate]\ntype = \"diffuse\"\nalbedo = [0.0, 0.0, 0.0]\n\n\
         [[objects]]\ntype = \"sphere\"\ncentre = [0.0, 0.0, 0.0]\nradius = 1.0\nmaterial = \"m\"\n\n\
         [[objects]]\ntype = \"mesh\"\npath = \"plate.obj\"\nmaterial = \"plate\"\n",
        cam.x,
        cam.y,
        cam.z,
        a = s - sigma_s
    );
    let file = dir.path().join("s.toml").display().to_string();
    let scene = translucent::scene::parse_scene(&file, &src)
        .unwrap_or_else(|e| panic!("{e}"))
        .scene;
    let prepared = Prepared::procedural(scene.clone());
    {
        let clouds = translucent::integrator::dipole_points::build_clouds(&scene);
        let c = clouds[0].as_ref().unwrap();
        let flux: f64 = c.octree.points().iter().map(|p| p.power.x as f64).sum();
        let ft = 1.0 - translucent::medium::fresnel::fr_dielectric(1.0, eta) as f64;
        println!(
            "spot flux of the points / exact: {}",
            flux / (ft * (2.0 / s as f64).powi(2))
        );
    }
    let bins = edges.len() - 1;
    let mut acc = vec![(0.0f64, 0.0f64, 0.0f64, 0u32); bins];
    let mut half_space = vec![0.0f64; bins];
    let mut samples: Vec<Vec<f32>> = vec![Vec::new(); bins];
    let profile = translucent::medium::tabulated_profile::TabulatedProfile::new(
        Rgb::splat(s - sigma_s),
        Rgb::splat(sigma_s),
        0.0,
        eta,
    )
    .unwrap();
    let ft = 1.0 - translucent::medium::fresnel::fr_dielectric(1.0, eta);
    let mut sample = reference_sample(u32::MAX, |l| l.multiple);
    for y in 0..size {
        for x in 0..size {
            let centre = scene.camera.ray(x, y, glam::Vec2::splat(0.5));
            // Where the pixel's centre ray meets the sphere, in mean free paths from the axis.
            let (o, d) = (centre.o, centre.d);
            let b = o.dot(d);
            let t = -b - (b * b - (o.length_squared() - 1.0)).sqrt();
            let hit = o + d * t;
            let r = hit.truncate().length() * s;
            let Some(k) = (0..bins).find(|&k| r >= edges[k] && r < edges[k + 1]) else {
                continue;
            };
            {
                // The half-space's own value at this exit point and cosine.
                let shaped = profile.shaped((-d).dot(hit.normalize()));
                let (n, h) = (40, 2.0 / s / 40.0);
                let mut m = 0.0f64;
                for i in 0..n {
                    for j in 0..n {
                        let q = glam::Vec2::new(-1.0 / s + (i as f32 + 0.5) * h, -1.0 / s + (j as f32 + 0.5) * h);
                        m += shaped.rd_squared(hit.truncate().distance_squared(q)).x as f64 * (h * h) as f64;
                    }
                }
                half_space[k] += m * ft as f64;
            }
            let mut rng = translucent::sampling::Pcg32::for_pixel(scene.settings.seed, x, y);
            let ray = scene.camera.ray(x, y, rng.next_vec2());
            let f = prepared.trace(&ray, &mut rng, &mut Stats::default()).multiple.x as f64;
            let (mut m, mut m2) = (0.0f64, 0.0f64);
            for _ in 0..spp {
                let v = sample(&scene, x, y, &mut rng).x as f64;
                m += v;
                m2 += v * v;
                samples[k].push(v as f32);
            }
            let (mean, n) = (m / spp as f64, spp as f64);
            let a = &mut acc[k];
            a.0 += f;
            a.1 += mean;
            a.2 += (m2 / n - mean * mean).max(0.0) / (n - 1.0);
            a.3 += 1;
        }
    }
    acc.into_iter()
        .zip(half_space)
        .zip(samples)
        .map(|(((f, r, var, n), h), mut v)| {
            let n = n.max(1) as f64;
            v.sort_by(|a, b| b.total_cmp(a));
            let sum: f64 = v.iter().map(|x| *x as f64).sum();
            let top: f64 = v[..v.len().div_ceil(1000)].iter().map(|x| *x as f64).sum();
            RadialBin {
                fast: (f / n) as f32,
                reference: (r / n) as f32,
                se: (var.sqrt() / n) as f32,
                half_space: (h / n) as f32,
                top_share: (top / sum.max(1e-300)) as f32,
            }
        })
        .collect()
}

/// The radial profile (issue 29): per bin of the distance from the spot out to 10 mean free
/// paths, the tabulated `multiple` layer against the reference's. Printed by `cargo test
/// --release --test integration tabulated::radial_table -- --ignored --nocapture` (about 2 minutes);
/// docs/dipole.md, "The radial profile", gives the result (a measurement, not an assertion).
/// Beside the ratio, each bin's half-space value (the table itself convolved with the hole, no
/// irradiance points, no sphere) and the share of the reference's sum its largest 0.1 % of
/// samples carry.
#[test]
#[ignore = "measurement for docs/dipole.md; run with --ignored --nocapture"]
fn radial_table() {
    radial_rows(&[1.0, 1.3], &[0.95, 0.99], 256);
}

/// The outer bins' convergence (docs/dipole.md, "The radial profile"): [`radial_table`]'s eta 1,
/// albedo 0.95 row with `RADIAL_SPP` reference samples per pixel (default 1024): `RADIAL_SPP=1024
/// cargo test --release --test integration tabulated::radial_convergence -- --ignored
/// --nocapture`. The first 256 samples of each pixel are [`radial_table`]'s (same generator).
#[test]
#[ignore = "measurement for docs/dipole.md; run with --ignored --nocapture"]
fn radial_convergence() {
    let spp = std::env::var("RADIAL_SPP").map_or(1024, |v| v.parse().expect("RADIAL_SPP: an integer"));
    radial_rows(&[1.0], &[0.95], spp);
}

/// Prints [`radial_bins`] per (eta, albedo).
fn radial_rows(etas: &[f32], albedos: &[f32], spp: u32) {
    let edges = [0.0, 1.0, 2.0, 3.0, 4.5, 6.0, 8.0, 10.0];
    for &eta in etas {
        for &albedo in albedos {
            for (k, b) in radial_bins("tabulated", albedo, eta, &edges, spp)
                .into_iter()
                .enumerate()
            {
                println!(
                    "eta {eta} albedo {albedo} r {}..{} mfp: tabulated {:.4e}, reference {:.4e} +- {:.1e}, ratio {:.3}; \
                     half-space {:.4e} (tabulated / half-space {:.3}, reference / half-space {:.3}); \
                     top 0.1 % of the reference's samples carry {:.0} %",
                    edges[k],
                    edges[k + 1],
                    b.fast,
                    b.reference,
                    b.se,
                    b.fast / b.reference,
                    b.half_space,
                    b.fast / b.half_space,
                    b.reference / b.half_space,
                    100.0 * b.top_share
                );
            }
        }
    }
}

/// The rendered diffuse reflectance of a slab-like sphere under `material` (TOML body): the
/// `single` + `multiple` layers' exitance at the lit pole of a unit sphere lit head-on by a
/// directional light, per unit flux entered (`E (1 - F_r(1))`, the quantity the tabulated
/// `diffuse_reflectance` inverts), by the midpoint rule over `mu_bins` exit cosines (`rays`
/// rays each, the exit azimuth does not matter at normal incidence): `2 pi sum L(mu) mu dmu`.
/// Also the `multiple` layer's part alone.
pub(crate) fn rendered_reflectance(
    material: &str,
    eta: f32,
    points: Option<u32>,
    mu_bins: u32,
    rays: u32,
) -> (Rgb, Rgb) {
    let light = "[[lights]]\ntype = \"directional\"\ndirection = [0.0, 0.0, -1.0]\nirradiance = [1.0, 1.0, 1.0]";
    let render = match points {
        Some(n) => format!("spp = 1\ndipole_points = {n}"),
        None => "spp = 1".to_string(),
    };
    let scene = sphere_scene(material, &render, light, 8.0, 4);
    let prepared = Prepared::procedural(scene);
    let entered = 1.0 - translucent::medium::fresnel::fr_dielectric(1.0, eta);
    let (mut total, mut multiple) = (Rgb::ZERO, Rgb::ZERO);
    let mut rng = translucent::sampling::Pcg32::new(7, 29);
    for k in 0..mu_bins {
        let mu = (k as f32 + 0.5) / mu_bins as f32;
        let wo = glam::Vec3::new((1.0 - mu * mu).max(0.0).sqrt(), 0.0, mu);
        let ray = translucent::geometry::Ray::new(glam::Vec3::Z + 3.0 * wo, -wo);
        let w = 2.0 * std::f32::consts::PI * mu / (mu_bins * rays) as f32 / entered;
        for _ in 0..rays {
            let l = prepared.trace(&ray, &mut rng, &mut Stats::default());
            total += (l.single + l.multiple) * w;
            multiple += l.multiple * w;
        }
    }
    (total, multiple)
}

/// The material of the colour round trip: `diffuse_reflectance` + `mean_free_path`, `g = 0`, a
/// smooth boundary of index `eta`, profile `model`.
pub(crate) fn look(colour: [f32; 3], mfp: [f32; 3], eta: f32, model: &str) -> String {
    format!(
        "diffuse_reflectance = {colour:?}\nmean_free_path = {mfp:?}\ng = 0.0\neta = {eta}\nroughness = 0.0\n\
         multiple_scattering = \"{model}\""
    )
}

/// Issue 29's colour inversion round trip: the rendered diffuse reflectance (single and
/// multiple layers, per unit entered flux) of a slab-like sphere (radius 25 diffuse mean free
/// paths of the longest channel, its irradiance points derived) equals the asked
/// `diffuse_reflectance` within 2 % per channel with the tabulated profile, for a mid, a bright
/// (reduced albedo 0.999 in red, where the derived count hits its cap) and a blue colour at eta
/// 1.3 (measured 0.988 to 1.006; the dipole gives 1.04 to 1.52: `colour_round_trip_table`).
/// Without the sum's disc-averaged kernel (`TabulatedProfile::disc_averaged`) the bright red
/// is 10 % too bright and the blue 2.1 %.
#[test]
fn tabulated_colour_round_trips_through_a_rendered_slab() {
    assert_colours_round_trip("tabulated", &[[0.7, 0.4, 0.15], [0.9, 0.6, 0.3], [0.05, 0.2, 0.5]]);
}

/// The round trip of `colours` under profile `model` (`"tabulated"` or `"burley"`) at eta 1.3:
/// the rendered diffuse reflectance within 2 % of each asked colour per channel.
pub(crate) fn assert_colours_round_trip(model: &str, colours: &[[f32; 3]]) {
    for &colour in colours {
        let (total, _) = rendered_reflectance(&look(colour, [0.04, 0.03, 0.02], 1.3, model), 1.3, None, 16, 2);
        let asked = Rgb::from_array(colour);
        assert!(
            ((total - asked) / asked).abs().max_element() < 0.02,
            "{model}: rendered {total}, asked {asked}, ratio {}",
            total / asked
        );
    }
}

/// The round trip's measurement for docs/dipole.md, tabulated, Burley and dipole: `cargo test --release
/// --test integration tabulated::colour_round_trip_table -- --ignored --nocapture`.
#[test]
#[ignore = "measurement for docs/dipole.md; run with --ignored --nocapture"]
fn colour_round_trip_table() {
    for eta in [1.0, 1.3, 1.5] {
        for colour in [[0.7, 0.4, 0.15], [0.9, 0.6, 0.3], [0.05, 0.2, 0.5]] {
            for model in ["tabulated", "burley", "dipole"] {
                let (total, multiple) =
                    rendered_reflectance(&look(colour, [0.04, 0.03, 0.02], eta, model), eta, None, 32, 4);
                let asked = Rgb::from_array(colour);
                println!(
                    "eta {eta} {model} asked {asked}: rendered {total} (multiple {multiple}), ratio {}",
                    total / asked
                );
            }
        }
    }
}
