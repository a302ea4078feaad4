//! The light connection through a rough refractive boundary (issue 22, "Rough boundaries";
//! `integrator::rough_connection`, `integrator::rough_crossing`, `medium::rough_dielectric`),
//! checked against what does not share it:
//! - the reference's hit mode (`reference_lights = "hit"`), which makes no light connection
//!   from a medium and crosses the rough boundary by sampling its BSDF, so it is exact for
//!   rough boundaries: per 8x8 block within 3 combined standard errors, sphere and rectangle
//!   lights, eta 1.3, roughness 0.1 and 0.3;
//! - the fast path against the reference (one scattering event), both with the rough
//!   connection, per block within 3 standard errors, at roughness 0.1 and 0.3;
//! - index-matched rough scenes, which take no rough model, render as the straight
//!   connection does, to the bit.

use crate::exact_connection::{RECT_LIGHT, SPHERE_LIGHT};
use crate::reference::sphere_scene;
use crate::reference_hit::{assert_hit_agrees, hit_and_connect, image_ratio};

/// The medium (sigma_t 4, albedo 0.8, g 0.3) behind a boundary of `eta` and GGX
/// `roughness`.
fn material(eta: f32, roughness: f32) -> String {
    format!("sigma_s = [3.2, 3.2, 3.2]\nsigma_a = [0.8, 0.8, 0.8]\ng = 0.3\neta = {eta}\nroughness = {roughness}")
}

/// The rough connection (reference) against hit mode, single scattering, per 8x8 block
/// within 3 combined standard errors: a sphere light and a rectangle, eta 1.3, roughness
/// 0.1 and 0.3.
#[test]
fn the_rough_connection_agrees_with_hit_mode() {
    for roughness in [0.1_f32, 0.3] {
        for (name, lights) in [("sphere light", SPHERE_LIGHT), ("rectangle", RECT_LIGHT)] {
            let scene = sphere_scene(&material(1.3, roughness), "spp = 1", lights, 30.0, 16);
            let pairs = hit_and_connect(&scene, 1, 1024, 16384, 8, |l| l.single);
            let (ratio, se) = image_ratio(&pairs);
            eprintln!("roughness {roughness}, {name}: hit / rough connection {ratio:.4} +- {se:.4}");
            assert_hit_agrees(
                &format!("rough connection, roughness {roughness}, {name}"),
                &pairs,
                3.0,
                0.015,
            );
        }
    }
}

/// The fast path's single scattering against the reference's, both through the rough
/// boundary (camera side by a sampled microfacet normal, light side by the rough connection),
/// per 8x8 block within 3 combined standard errors: a point light and a sphere light.
#[test]
fn the_fast_path_agrees_with_the_reference_through_a_rough_boundary() {
    let lights = format!(
        "[[lights]]\ntype = \"point\"\nposition = [-2.0, 2.0, 3.0]\nintensity = [12.0, 12.0, 12.0]\n\n{SPHERE_LIGHT}"
    );
    for roughness in [0.1_f32, 0.3] {
        let scene = sphere_scene(
            &material(1.3, roughness),
            "spp = 1\nview_step = 0.02\nshadow_step = 0.02\nlight_samples = 4",
            &lights,
            30.0,
            16,
        );
        crate::reference::assert_single_scattering_agrees(&format!("rough, roughness {roughness}"), &scene, false);
    }
}

/// A rough index-matched boundary (eta 1) takes no rough model: exact and straight connection
/// render the same image to the bit, fast path and reference alike.
#[test]
fn rough_index_matched_scenes_render_as_with_the_straight_connection() {
    let lights = format!(
        "[[lights]]\ntype = \"point\"\nposition = [-2.0, 2.0, 3.0]\nintensity = [12.0, 12.0, 12.0]\n{SPHERE_LIGHT}"
    );
    let render = |path: &str, integrator| {
        let scene = sphere_scene(
            &material(1.0, 0.3),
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
