//! Tests of the ways a translucent material gives its coefficients (`sigma_a` + `sigma_s`,
//! `sigma_t` + `albedo`, `preset` + `preset_scale`, `diffuse_reflectance` + `mean_free_path`)
//! and of the `multiple_scattering` key, through the real scene parser.

use super::parse_scene;
use crate::medium::dipole::Dipole;
use crate::medium::presets;
use crate::medium::{MultipleScattering, Translucent};
use crate::spectrum::Rgb;

fn scene_with(material: &str) -> String {
    format!(
        "[camera]\nposition = [0, 0, 5]\nresolution = [8, 8]\n\n[materials.m]\ntype = \"translucent\"\n{material}\n\n\
         [[objects]]\ntype = \"sphere\"\nradius = 1\nmaterial = \"m\"\n"
    )
}

fn medium(material: &str) -> Translucent {
    let src = scene_with(material);
    let loaded = parse_scene("test.toml", &src).unwrap_or_else(|e| panic!("{e}"));
    *loaded.scene.materials[0].translucent().unwrap()
}

fn error(material: &str) -> String {
    let src = scene_with(material);
    match parse_scene("test.toml", &src) {
        Ok(_) => panic!("expected an error for {material}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn preset_scale_converts_the_table_to_scene_units() {
    let row = presets::find("skin1").unwrap();
    // Scene in centimetres: 10 mm per unit.
    let m = medium("preset = \"skin1\"\npreset_scale = 10");
    assert!((m.sigma_a() - Rgb::from_array(row.sigma_a) * 10.0).abs().max_element() < 1e-5);
    assert!(
        (m.sigma_s() - Rgb::from_array(row.sigma_s_prime) * 10.0)
            .abs()
            .max_element()
            < 1e-4
    );
    assert_eq!(m.eta(), 1.3);
    // Marble keeps its index 1.5 unless the material gives one; g keeps sigma_s' fixed.
    assert_eq!(medium("preset = \"marble\"\npreset_scale = 1").eta(), 1.5);
    assert_eq!(medium("preset = \"Marble\"\npreset_scale = 1\neta = 1.4").eta(), 1.4);
    // The printed scene states the index it used.
    let loaded = parse_scene("t.toml", &scene_with("preset = \"marble\"\npreset_scale = 1")).unwrap();
    let printed = toml::to_string(&loaded.desc).unwrap();
    assert!(printed.contains("eta = 1.5"), "{printed}");
    let m = medium("preset = \"apple\"\npreset_scale = 1000\ng = 0.5");
    let sp = m.sigma_s() * (1.0 - m.g());
    assert!(
        (sp - Rgb::from_array(presets::find("apple").unwrap().sigma_s_prime) * 1000.0)
            .abs()
            .max_element()
            < 0.1
    );
}

#[test]
fn preset_needs_its_scale_and_a_known_name() {
    let e = error("preset = \"skin1\"");
    assert!(e.contains("preset_scale") && e.contains("1000"), "{e}");
    let e = error("preset = \"jade\"\npreset_scale = 1");
    assert!(
        e.contains("jade") && e.contains("skin1") && e.contains("wholemilk"),
        "{e}"
    );
    let e = error("preset = \"skin1\"\npreset_scale = 0");
    assert!(e.contains("preset_scale") && e.contains("> 0"), "{e}");
    let e = error("preset = \"skin1\"\npreset_scale = 10\nsigma_a = [1, 1, 1]\nsigma_s = [1, 1, 1]");
    assert!(e.contains("one way only"), "{e}");
}

#[test]
fn diffuse_reflectance_and_mean_free_path_give_that_look() {
    let m = medium("diffuse_reflectance = [0.8, 0.5, 0.2]\nmean_free_path = 0.1\neta = 1.5\ng = 0.3");
    let d = Dipole::new(m.sigma_a(), m.sigma_s(), m.g(), m.eta());
    assert!((d.total_reflectance() - Rgb::new(0.8, 0.5, 0.2)).abs().max_element() < 1e-4);
    assert!((Rgb::ONE / d.sigma_tr - Rgb::splat(0.1)).abs().max_element() < 1e-5);
    let m = medium("diffuse_reflectance = [0.8, 0.5, 0.2]\nmean_free_path = [0.1, 0.2, 0.3]");
    let d = Dipole::new(m.sigma_a(), m.sigma_s(), m.g(), m.eta());
    assert!((Rgb::ONE / d.sigma_tr - Rgb::new(0.1, 0.2, 0.3)).abs().max_element() < 1e-5);
    let e = error("diffuse_reflectance = [1.0, 0.5, 0.2]\nmean_free_path = 1");
    assert!(e.contains("diffuse_reflectance") && e.contains("[0, 1)"), "{e}");
    let e = error("diffuse_reflectance = [0.5, 0.5, 0.2]\nmean_free_path = -1");
    assert!(e.contains("mean_free_path"), "{e}");
    let e = error("mean_free_path = 1");
    assert!(e.contains("diffuse_reflectance"), "{e}");
}

/// Issue 31: the range is [0, 1), as documented. 0 is a black absorber with that diffuse mean
/// free path (no scattering, `sigma_a = 1 / (sqrt 3 mfp)`, reflectance 0); 1 has no
/// absorption and so no finite diffuse mean free path, and is refused.
#[test]
fn a_diffuse_reflectance_of_zero_is_a_black_absorber() {
    let m = medium("diffuse_reflectance = [0.0, 0.5, 0.2]\nmean_free_path = 0.1");
    // The bisection for alpha' ends within 2^-64 of 0.
    assert!(m.sigma_s()[0].abs() < 1e-6, "{}", m.sigma_s());
    let want = 1.0 / (3f32.sqrt() * 0.1);
    assert!((m.sigma_a()[0] - want).abs() < 1e-4 * want, "{}", m.sigma_a());
    let d = Dipole::new(m.sigma_a(), m.sigma_s(), m.g(), m.eta());
    assert!(d.total_reflectance()[0] < 1e-6, "{}", d.total_reflectance());
    assert!((1.0 / d.sigma_tr[0] - 0.1).abs() < 1e-5);
}

#[test]
fn multiple_scattering_key_selects_the_dipole() {
    assert_eq!(
        medium("sigma_a = [1, 1, 1]\nsigma_s = [1, 1, 1]").multiple(),
        MultipleScattering::None
    );
    let m = medium("sigma_a = [1, 1, 1]\nsigma_s = [1, 1, 1]\nmultiple_scattering = \"dipole\"");
    assert_eq!(m.multiple(), MultipleScattering::Dipole);
    let e = error("sigma_a = [1, 1, 1]\nsigma_s = [1, 1, 1]\nmultiple_scattering = \"photon\"");
    assert!(e.contains("multiple_scattering") || e.contains("photon"), "{e}");
    let e = error("sigma_a = [1, 1, 1]");
    assert!(e.contains("sigma_s"), "{e}");
}

/// Issue 29: `multiple_scattering = "tabulated"`, its eta check, and `diffuse_reflectance`
/// inverted through the table (not the dipole) with it.
#[test]
fn multiple_scattering_key_selects_the_tabulated_profile() {
    let m = medium("sigma_a = [1, 1, 1]\nsigma_s = [1, 1, 1]\neta = 1.5\nmultiple_scattering = \"tabulated\"");
    assert_eq!(m.multiple(), MultipleScattering::Tabulated);
    let e = error("sigma_a = [1, 1, 1]\nsigma_s = [1, 1, 1]\neta = 1.8\nmultiple_scattering = \"tabulated\"");
    assert!(e.contains("eta") && e.contains("1.8"), "{e}");
    // Between the table's indices: interpolated, not refused (wax's 1.45, jade's 1.66).
    for eta in [1.45, 1.66] {
        let m = medium(&format!(
            "sigma_a = [1, 1, 1]\nsigma_s = [1, 1, 1]\neta = {eta}\nmultiple_scattering = \"tabulated\""
        ));
        assert_eq!(m.multiple(), MultipleScattering::Tabulated);
    }
    let look = "diffuse_reflectance = [0.8, 0.5, 0.2]\nmean_free_path = 0.5\neta = 1.3\n";
    let t = medium(&format!("{look}multiple_scattering = \"tabulated\""));
    let p = crate::medium::tabulated_profile::TabulatedProfile::new(t.sigma_a(), t.sigma_s(), t.g(), t.eta()).unwrap();
    assert!(
        (p.total - Rgb::new(0.8, 0.5, 0.2)).abs().max_element() < 2e-4,
        "{}",
        p.total
    );
    let d = medium(&format!("{look}multiple_scattering = \"dipole\""));
    assert!(
        (d.sigma_s() - t.sigma_s()).abs().max_element() > 1e-3,
        "the two inversions differ"
    );
}

#[test]
fn example_scenes_build_and_render_without_nan_or_negative_pixels() {
    let scenes = [
        ("skin", include_str!("../../volumes/skin.toml")),
        ("marble", include_str!("../../volumes/marble.toml")),
        ("milk", include_str!("../../volumes/milk.toml")),
        ("ketchup", include_str!("../../volumes/ketchup.toml")),
    ];
    for (name, src) in scenes {
        let loaded = parse_scene(name, src).unwrap_or_else(|e| panic!("{e}"));
        let mut scene = loaded.scene;
        assert!(
            crate::integrator::dipole_points::build_clouds(&scene)
                .iter()
                .any(|d| d.is_some()),
            "{name} uses the dipole"
        );
        // A thumbnail of the same view is enough to look for bad values.
        let c = &loaded.desc.camera;
        scene.camera = crate::camera::Camera::new(c.position.into(), c.look_at.into(), c.up.into(), c.fov, 24, 24);
        scene.settings.spp = 1;
        let out = crate::render::render(&crate::prepare::Prepared::procedural(scene), None);
        assert_eq!(out.stats.nonfinite_samples, 0, "{name}");
        for (layer, px) in &out.film.layers {
            assert!(
                px.iter().all(|p| p.is_finite() && p.min_element() >= 0.0),
                "{name} {layer}"
            );
        }
        assert!(
            out.film
                .layer("multiple")
                .unwrap()
                .iter()
                .any(|p| p.max_element() > 0.0),
            "{name}"
        );
    }
}
