//! The EXR for compositing: alpha of a half-covered pixel, `Z` of a known plane, `N` of a
//! sphere, albedo and ids, light groups summing to the beauty (both integrators), one light's
//! group equal to the image lit by that light alone, the AOV names read back from the file
//! the binary writes, and bad AOV names refused before any work.

use glam::Vec3;
use translucent::image::exr_io::read_exr;
use translucent::image::Film;
use translucent::prepare::{IntegratorKind, Prepared};
use translucent::render::render;
use translucent::spectrum::Rgb;

use super::scene;

fn render_fast(src: &str) -> Film {
    render(&Prepared::procedural(scene(src).scene), None).film
}

fn channel<'a>(film: &'a Film, name: &str) -> &'a [f32] {
    film.channel(name).unwrap_or_else(|| panic!("no channel {name}"))
}

fn vec3_at(film: &Film, name: &str, i: usize) -> Vec3 {
    Vec3::new(
        channel(film, &format!("{name}.X"))[i],
        channel(film, &format!("{name}.Y"))[i],
        channel(film, &format!("{name}.Z"))[i],
    )
}

/// A 3 x 3 image of an opaque quad covering x >= 0 at z = -5, seen from the origin along -z:
/// the edge x = 0 runs through the centre of the middle column, so its pixels are half
/// covered (a sample covers when its jitter `u.x > 1/2`), the left column is empty and the
/// right one covered.
#[test]
fn alpha_is_the_covered_fraction_of_a_pixel() {
    let dir = tempfile::tempdir().unwrap();
    let obj = dir.path().join("quad.obj");
    std::fs::write(
        &obj,
        "v 0 -100 -5\nv 100 -100 -5\nv 100 100 -5\nv 0 100 -5\nf 1 2 3\nf 1 3 4\n",
    )
    .unwrap();
    let spp = 4096;
    let src = format!(
        "[camera]\nposition = [0.0, 0.0, 0.0]\nlook_at = [0.0, 0.0, -1.0]\nfov = 30.0\nresolution = [3, 3]\n\n\
         [render]\nspp = {spp}\n\n[materials.grey]\ntype = \"diffuse\"\nalbedo = [0.5, 0.5, 0.5]\n\n\
         [[objects]]\ntype = \"mesh\"\npath = {:?}\nmaterial = \"grey\"\n",
        obj.display().to_string()
    );
    let film = render_fast(&src);
    let a = channel(&film, "A");
    // Binomial standard error of a half-covered pixel's coverage.
    let se = (0.25 / spp as f32).sqrt();
    for y in 0..3 {
        assert_eq!(a[y * 3], 0.0, "left column");
        assert_eq!(a[y * 3 + 2], 1.0, "right column");
        let half = a[y * 3 + 1];
        assert!((half - 0.5).abs() < 4.0 * se, "middle column: {half}");
    }
}

/// `Z` is the camera-space depth along the view axis: 5 in every pixel for a plane 5 units
/// in front of the camera (the ray length would be up to 5 / cos 37 degrees in the corners);
/// `P` lies on the plane, `N` is its normal, `albedo` its albedo and `id` its object number.
#[test]
fn z_of_a_plane_is_its_distance_along_the_view_axis() {
    let src = "[camera]\nposition = [0.0, 0.0, 0.0]\nlook_at = [0.0, 0.0, -1.0]\nfov = 60.0\nresolution = [8, 8]\n\n\
               [render]\nspp = 4\naovs = [\"Z\", \"P\", \"N\", \"albedo\", \"id\"]\n\n\
               [materials.grey]\ntype = \"diffuse\"\nalbedo = [0.2, 0.4, 0.6]\n\n\
               [[objects]]\ntype = \"plane\"\npoint = [0.0, 0.0, -5.0]\nnormal = [0.0, 0.0, 1.0]\nmaterial = \"grey\"\n";
    let film = render_fast(src);
    for i in 0..64 {
        let z = channel(&film, "Z")[i];
        assert!((z - 5.0).abs() < 1e-5, "pixel {i}: Z {z}");
        let p = vec3_at(&film, "P", i);
        assert!((p.z + 5.0).abs() < 1e-5 && p.x.abs() < 3.0, "pixel {i}: P {p}");
        assert!((vec3_at(&film, "N", i) - Vec3::Z).length() < 1e-6);
        assert_eq!(film.layer("albedo").unwrap()[i], Rgb::new(0.2, 0.4, 0.6));
        assert_eq!(channel(&film, "id.object")[i], 1.0);
        assert_eq!(channel(&film, "A")[i], 1.0);
    }
    // The corner's rays are longer than 5: Z is not the ray length.
    let corner = vec3_at(&film, "P", 0);
    assert!(corner.length() > 5.5, "{corner}");
}

/// On a unit sphere at the origin the normal at a hit is its position, so the box-filtered
/// `N` of every covered pixel equals its box-filtered `P` (to rounding) and faces the camera;
/// inside the silhouette `N` is a unit vector up to the spread of normals over a pixel.
/// Outside it `Z` is infinite and `id` 0; the albedo of the translucent sphere (single
/// scattering only) is its first-order reflectance, `sigma_s / sigma_t` times that of albedo 1.
#[test]
fn n_of_a_sphere_is_its_radial_direction() {
    let src = "[camera]\nposition = [0.0, 0.0, 4.0]\nlook_at = [0.0, 0.0, 0.0]\nfov = 40.0\nresolution = [16, 16]\n\n\
               [render]\nspp = 8\nview_steps = 4\nshadow_steps = 4\naovs = [\"all\"]\n\n\
               [[lights]]\ntype = \"point\"\nposition = [2.0, 3.0, 3.0]\nintensity = [20.0, 20.0, 20.0]\n\n\
               [materials.m]\ntype = \"translucent\"\nsigma_s = [1.5, 1.0, 0.5]\nsigma_a = [0.5, 1.0, 1.5]\n\n\
               [[objects]]\ntype = \"sphere\"\nradius = 1.0\nmaterial = \"m\"\n";
    let film = render_fast(src);
    let (mut inside, mut outside) = (0, 0);
    for i in 0..256 {
        let a = channel(&film, "A")[i];
        if a == 0.0 {
            outside += 1;
            assert_eq!(channel(&film, "Z")[i], f32::INFINITY);
            assert_eq!(channel(&film, "id.object")[i], 0.0);
            assert_eq!(vec3_at(&film, "N", i), Vec3::ZERO);
            continue;
        }
        let (n, p) = (vec3_at(&film, "N", i), vec3_at(&film, "P", i));
        assert!((n - p).length() < 1e-5, "pixel {i}: N {n} P {p}");
        assert!(n.z > 0.0, "pixel {i}: N {n} faces away");
        let albedo = film.layer("albedo").unwrap()[i];
        // Single scattering only: the first-order half-space reflectance of the
        // single-scattering albedo sigma_s / sigma_t (isotropic: (1 - ln 2) / 2 of it).
        let first = translucent::medium::visible_albedo::first_order_reflectance(0.0);
        assert!(
            (albedo - Rgb::new(0.75, 0.5, 0.25) * first).abs().max_element() < 1e-6,
            "{albedo}"
        );
        if a == 1.0 {
            inside += 1;
            assert!((n.length() - 1.0).abs() < 0.02, "pixel {i}: |N| {}", n.length());
            assert_eq!(channel(&film, "id.object")[i], 1.0);
        }
    }
    assert!(inside > 50 && outside > 50, "{inside} {outside}");
}

/// A dipole-lit rough wax sphere on a diffuse floor under a key and a rim light, against a
/// coloured background: every kind of light transport and both light types.
fn lit_scene(key: [f32; 3], rim: [f32; 3]) -> String {
    format!(
        "[camera]\nposition = [0.0, 0.6, 4.0]\nlook_at = [0.0, -0.2, 0.0]\nfov = 45.0\nresolution = [14, 12]\n\n\
         [render]\nspp = 2\nview_steps = 6\nshadow_steps = 6\ndipole_points = 300\ndipole_epsilon = 0.0\n\
         background = [0.05, 0.1, 0.2]\naovs = [\"lights\"]\n\n\
         [[lights]]\ntype = \"point\"\nname = \"key\"\nposition = [2.0, 3.0, 3.0]\nintensity = {key:?}\n\n\
         [[lights]]\ntype = \"directional\"\nname = \"rim\"\ndirection = [-0.4, -0.3, 1.0]\nirradiance = {rim:?}\n\n\
         [materials.wax]\ntype = \"translucent\"\nsigma_a = [0.1, 0.2, 0.4]\nsigma_s = [1.5, 1.5, 1.5]\ng = 0.4\n\
         eta = 1.3\nroughness = 0.3\nmultiple_scattering = \"dipole\"\n\
         density = {{ type = \"fbm\", octaves = 3, frequency = 2.0, offset = 0.7, scale = 0.5, min = 0.05 }}\n\n\
         [materials.floor]\ntype = \"diffuse\"\nalbedo = [0.6, 0.5, 0.4]\n\n\
         [[objects]]\ntype = \"sphere\"\nradius = 1.0\nmaterial = \"wax\"\n\n\
         [[objects]]\ntype = \"plane\"\npoint = [0.0, -1.0, 0.0]\nnormal = [0.0, 1.0, 0.0]\nmaterial = \"floor\"\n"
    )
}

const KEY: [f32; 3] = [20.0, 18.0, 16.0];
const RIM: [f32; 3] = [0.6, 0.7, 0.9];

/// Float rounding of sums of a few dozen terms of this size, relative.
const ROUNDING: f32 = 1e-5;

fn assert_groups_sum_to_the_beauty(film: &Film, what: &str) {
    let (key, rim, bg) = (
        film.layer("light_key").unwrap(),
        film.layer("light_rim").unwrap(),
        film.layer("background").unwrap(),
    );
    for (i, c) in film.combined().iter().enumerate() {
        let sum = key[i] + rim[i] + bg[i];
        let err = (sum - *c).abs().max_element();
        assert!(
            err <= ROUNDING * c.max_element() + 1e-7,
            "{what} pixel {i}: groups sum to {sum}, beauty {c}"
        );
    }
    for (name, layer) in [("key", key), ("rim", rim), ("background", bg)] {
        assert!(layer.iter().any(|p| p.min_element() > 0.0), "{what}: {name} is black");
    }
    for name in ["surface", "single", "multiple", "unscattered"] {
        assert!(
            film.layer(name).unwrap().iter().any(|p| p.max_element() > 0.0),
            "{what}: the scene has no {name} light"
        );
    }
}

#[test]
fn light_groups_sum_to_the_beauty_in_both_integrators() {
    // The dipole's default clustering: the lights' parts are sums over the same clusters.
    let src = lit_scene(KEY, RIM).replace("dipole_epsilon = 0.0", "dipole_epsilon = 0.05");
    assert_groups_sum_to_the_beauty(&render_fast(&src), "fast");
    let reference = Prepared::procedural_with(scene(&src).scene, IntegratorKind::Reference { max_scatter: u32::MAX });
    assert_groups_sum_to_the_beauty(&render(&reference, None).film, "reference");
}

/// The key's group is the image lit by the key alone (the rim's intensity set to 0, which
/// draws the same random numbers), and the background group the image with both lights off:
/// the groups split the light by where it comes from, not in proportion. With
/// `dipole_epsilon = 0` the dipole sums are exact, so only rounding separates them.
#[test]
fn a_light_group_is_the_image_of_that_light_alone() {
    let both = render_fast(&lit_scene(KEY, RIM));
    let key_alone = render_fast(&lit_scene(KEY, [0.0; 3]));
    let rim_alone = render_fast(&lit_scene([0.0; 3], RIM));
    let unlit = render_fast(&lit_scene([0.0; 3], [0.0; 3]));
    for (group, alone) in [("light_key", &key_alone), ("light_rim", &rim_alone)] {
        let g = both.layer(group).unwrap();
        let bg = alone.layer("background").unwrap();
        for (i, c) in alone.combined().iter().enumerate() {
            // The image of one light minus its own background part.
            let lit = *c - bg[i];
            let err = (g[i] - lit).abs().max_element();
            assert!(
                err <= 1e-4 * c.max_element() + 1e-6,
                "{group} pixel {i}: {} vs {lit}",
                g[i]
            );
        }
    }
    let bg = both.layer("background").unwrap();
    for (i, c) in unlit.combined().iter().enumerate() {
        assert!(
            (bg[i] - *c).abs().max_element() <= ROUNDING * c.max_element(),
            "pixel {i}: {} vs {c}",
            bg[i]
        );
    }
}

/// The binary writes every AOV under its OpenEXR/Nuke name and `A` by default; a bad name,
/// on the flag or in the scene, is refused before any work.
#[test]
fn aov_channels_are_read_back_from_the_exr_and_bad_names_refused() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("s.toml"),
        lit_scene(KEY, RIM).replace("aovs = [\"lights\"]", ""),
    )
    .unwrap();
    // Light caches (baked once, in a folder of the test's own) serve both renders.
    let run = |args: &[&str]| {
        crate::util::command(dir.path())
            .args(args)
            .env("TRANSLUCENT_CACHE_DIR", dir.path().join("caches"))
            .output()
            .expect("the binary runs")
    };
    let out = run(&[
        "render",
        "s.toml",
        "-o",
        "plain.exr",
        "--no-png",
        "-q",
        "--cache",
        "off",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let plain = read_exr(&dir.path().join("plain.exr")).unwrap();
    let names: Vec<&str> = plain.channels.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["A"]);
    let layers: Vec<&str> = plain.layers.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(layers, ["", "multiple", "single", "surface", "unscattered"]);

    let out = run(&[
        "render", "s.toml", "-o", "all.exr", "--no-png", "-q", "--aov", "all", "--cache", "off",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let all = read_exr(&dir.path().join("all.exr")).unwrap();
    let mut names: Vec<&str> = all.channels.iter().map(|(n, _)| n.as_str()).collect();
    names.sort();
    assert_eq!(
        names,
        [
            "A",
            "CryptoMaterial00.A",
            "CryptoMaterial01.A",
            "CryptoMaterial02.A",
            "CryptoObject00.A",
            "CryptoObject01.A",
            "CryptoObject02.A",
            "N.X",
            "N.Y",
            "N.Z",
            "P.X",
            "P.Y",
            "P.Z",
            "Z",
            "id.object"
        ]
    );
    let mut layers: Vec<&str> = all.layers.iter().map(|(n, _)| n.as_str()).collect();
    layers.sort();
    assert_eq!(
        layers,
        [
            "",
            "CryptoMaterial",
            "CryptoMaterial00",
            "CryptoMaterial01",
            "CryptoMaterial02",
            "CryptoObject",
            "CryptoObject00",
            "CryptoObject01",
            "CryptoObject02",
            "albedo",
            "background",
            "light_key",
            "light_rim",
            "multiple",
            "single",
            "surface",
            "unscattered"
        ]
    );
    // The AOVs change nothing of the beauty and its layers.
    for (name, px) in &plain.layers {
        assert_eq!(all.layer(name), Some(px.as_slice()), "layer {name:?}");
    }
    assert_groups_sum_to_the_beauty(&all, "binary");

    let out = run(&["render", "s.toml", "-o", "bad.exr", "--aov", "Z,depth"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("--aov: no AOV \"depth\""),
        "{err}"
    );
    assert!(!dir.path().join("bad.exr").exists());
    let out = run(&["render", "s.toml", "-o", "bad.png", "--aov", "Z"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("only a PNG"));
    std::fs::write(
        dir.path().join("bad.toml"),
        lit_scene(KEY, RIM).replace("\"lights\"", "\"zz\""),
    )
    .unwrap();
    let out = run(&["render", "bad.toml", "-o", "bad.exr"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("render.aovs") && err.contains("no AOV \"zz\""), "{err}");
    std::fs::write(
        dir.path().join("dup.toml"),
        lit_scene(KEY, RIM).replace("\"rim\"", "\"key\""),
    )
    .unwrap();
    let out = run(&["render", "dup.toml", "-o", "bad.exr"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("lights[1].name") && err.contains("unique"), "{err}");
}

/// A light name must be usable as an EXR layer name: no `.` (the layer separator), not empty.
#[test]
fn light_names_that_are_not_layer_names_are_refused() {
    for bad in ["rim.1", "", "rim light"] {
        let src = lit_scene(KEY, RIM).replace("\"rim\"", &format!("{bad:?}"));
        let Err(e) = translucent::scene::parse_scene("t.toml", &src) else {
            panic!("{bad:?} accepted");
        };
        let e = e.to_string();
        assert!(
            e.contains("lights[1].name") && e.contains("letters, digits"),
            "{bad:?}: {e}"
        );
    }
}

/// A sphere light beside the key and the rim, in view of the camera: its group holds its
/// light on every surface and medium and the camera rays that see it, and the groups still sum
/// to the beauty in both integrators.
#[test]
fn light_groups_sum_to_the_beauty_with_a_sphere_light() {
    let src = lit_scene(KEY, RIM).replace(
        "[materials.wax]",
        "[[lights]]\ntype = \"sphere\"\nname = \"lamp\"\nposition = [-1.2, 1.0, -1.5]\nradius = 0.3\npower = [30.0, 25.0, 20.0]\n\n[materials.wax]",
    );
    let fast = render_fast(&src);
    let reference = Prepared::procedural_with(scene(&src).scene, IntegratorKind::Reference { max_scatter: u32::MAX });
    let reference = render(&reference, None).film;
    for (film, what) in [(&fast, "fast"), (&reference, "reference")] {
        let groups: Vec<&[Rgb]> = ["light_key", "light_rim", "light_lamp", "background"]
            .iter()
            .map(|n| film.layer(n).unwrap())
            .collect();
        for (i, c) in film.combined().iter().enumerate() {
            let sum = groups.iter().fold(Rgb::ZERO, |s, g| s + g[i]);
            let err = (sum - *c).abs().max_element();
            assert!(
                err <= ROUNDING * c.max_element() + 1e-7,
                "{what} pixel {i}: groups sum to {sum}, beauty {c}"
            );
        }
        let lamp = groups[2];
        // Some pixels see the lamp itself: its radiance, power / (4 pi^2 r^2), times coverage.
        let l = 30.0 / (4.0 * std::f32::consts::PI.powi(2) * 0.09);
        assert!(lamp.iter().any(|p| p.x > 0.2 * l), "{what}: the lamp is not in view");
        assert!(
            lamp.iter().filter(|p| p.x > 0.0).count() > 20,
            "{what}: the lamp lights nothing"
        );
    }
}

/// A one-sided rectangle light behind the sphere, facing it and the camera: as for the sphere
/// light, its group holds its light and the camera rays that see it, and the groups still sum
/// to the beauty in both integrators.
#[test]
fn light_groups_sum_to_the_beauty_with_a_rect_light() {
    let src = lit_scene(KEY, RIM).replace(
        "[materials.wax]",
        "[[lights]]\ntype = \"rect\"\nname = \"panel\"\nposition = [-1.6, 0.8, -1.5]\nedge_u = [0.8, 0.0, 0.0]\n\
         edge_v = [0.0, 0.6, 0.0]\npower = [20.0, 18.0, 16.0]\n\n[materials.wax]",
    );
    let fast = render_fast(&src);
    let reference = Prepared::procedural_with(scene(&src).scene, IntegratorKind::Reference { max_scatter: u32::MAX });
    let reference = render(&reference, None).film;
    for (film, what) in [(&fast, "fast"), (&reference, "reference")] {
        let groups: Vec<&[Rgb]> = ["light_key", "light_rim", "light_panel", "background"]
            .iter()
            .map(|n| film.layer(n).unwrap())
            .collect();
        for (i, c) in film.combined().iter().enumerate() {
            let sum = groups.iter().fold(Rgb::ZERO, |s, g| s + g[i]);
            let err = (sum - *c).abs().max_element();
            assert!(
                err <= ROUNDING * c.max_element() + 1e-7,
                "{what} pixel {i}: groups sum to {sum}, beauty {c}"
            );
        }
        let panel = groups[2];
        // Some pixels see the panel itself: its radiance, power / (pi A), times coverage.
        let l = 20.0 / (std::f32::consts::PI * 0.48);
        assert!(panel.iter().any(|p| p.x > 0.2 * l), "{what}: the panel is not in view");
        assert!(
            panel.iter().filter(|p| p.x > 0.0).count() > 20,
            "{what}: the panel lights nothing"
        );
    }
}

/// An environment map beside the key and the rim, in place of the coloured background: its
/// light on the floor, the wax and the dipole's points goes to `light_sky`, what rays leaving
/// the scene see of it (directly, mirrored, through the wax) to `background`, and the groups
/// still sum to the beauty in both integrators.
#[test]
fn light_groups_sum_to_the_beauty_with_an_environment_light() {
    let dir = tempfile::tempdir().unwrap();
    let map = dir.path().join("sky.exr");
    super::environment::write_map(&map, 32, 16, super::environment::sky);
    let src = lit_scene(KEY, RIM)
        .replace("background = [0.05, 0.1, 0.2]\n", "")
        .replace(
            "[materials.wax]",
            &format!(
                "[[lights]]\ntype = \"environment\"\nname = \"sky\"\nmap = {:?}\nscale = 0.5\n\n[materials.wax]",
                map.display().to_string()
            ),
        );
    let fast = render_fast(&src);
    let reference = Prepared::procedural_with(scene(&src).scene, IntegratorKind::Reference { max_scatter: u32::MAX });
    let reference = render(&reference, None).film;
    for (film, what) in [(&fast, "fast"), (&reference, "reference")] {
        let groups: Vec<&[Rgb]> = ["light_key", "light_rim", "light_sky", "background"]
            .iter()
            .map(|n| film.layer(n).unwrap())
            .collect();
        for (i, c) in film.combined().iter().enumerate() {
            let sum = groups.iter().fold(Rgb::ZERO, |s, g| s + g[i]);
            let err = (sum - *c).abs().max_element();
            assert!(
                err <= ROUNDING * c.max_element() + 1e-7,
                "{what} pixel {i}: groups sum to {sum}, beauty {c}"
            );
        }
        for (k, name) in [(2, "light_sky"), (3, "background")] {
            assert!(
                groups[k].iter().filter(|p| p.min_element() > 0.0).count() > 20,
                "{what}: {name} is mostly black"
            );
        }
    }
}
