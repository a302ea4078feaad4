//! Tests of the dipole cloud's cache: what is loaded is what was computed, bit for bit; the key
//! follows what the powers depend on and nothing else; a damaged or forged file is re-computed
//! with its reason.

use super::*;
use crate::field::grid::file::write_grid;
use crate::integrator::dipole_points::DipoleCloud;
use crate::scene::parse_scene;

/// A dipole sphere beside an opaque occluder (so the powers hold shadows), two lights;
/// `edit` replaces one line of the text.
fn scene_text() -> String {
    "[camera]\nposition = [0, 0, 5]\nfov = 30\nresolution = [8, 8]\n\n\
     [render]\nspp = 1\nview_steps = 4\nshadow_steps = 4\ndipole_points = 2000\nseed = 3\n\n\
     [[lights]]\ntype = \"point\"\nposition = [2, 3, 2]\nintensity = [5, 5, 5]\n\n\
     [[lights]]\ntype = \"sphere\"\nposition = [-3, 1, 1]\nradius = 0.5\npower = [20, 18, 16]\n\n\
     [materials.m]\ntype = \"translucent\"\nroughness = 0\nsigma_a = [0.2, 0.4, 0.8]\n\
     sigma_s = [9, 8, 7]\neta = 1.3\nmultiple_scattering = \"dipole\"\n\n\
     [materials.wall]\ntype = \"diffuse\"\nalbedo = [0.5, 0.5, 0.5]\n\n\
     [[objects]]\ntype = \"sphere\"\nradius = 1\nmaterial = \"m\"\n\n\
     [[objects]]\ntype = \"sphere\"\ncentre = [1.2, 1.8, 1.2]\nradius = 0.3\nmaterial = \"wall\"\n"
        .to_string()
}

fn scene_with(from: &str, to: &str) -> Scene {
    let text = scene_text();
    assert!(from.is_empty() || text.contains(from), "the scene text has no {from:?}");
    let text = if from.is_empty() {
        text
    } else {
        text.replacen(from, to, 1)
    };
    parse_scene("dipole_cache_test.toml", &text)
        .unwrap_or_else(|e| panic!("{e}"))
        .scene
}

fn cloud(clouds: &DipoleClouds) -> &DipoleCloud {
    clouds[0].as_deref().expect("object 0 sums irradiance points")
}

/// The exitance of `c` at points over the sphere (bits).
fn exitances(c: &DipoleCloud) -> Vec<[u32; 3]> {
    crate::integrator::dipole_points::fibonacci_directions(40)
        .map(|d| c.radiant_exitance(d).to_array().map(f32::to_bits))
        .collect()
}

#[test]
fn a_loaded_cloud_is_the_computed_one_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let mode = CacheMode::Dir(dir.path().to_path_buf());
    let scene = scene_with("", "");
    let (first, r1) = apply(&scene, &mode, false).unwrap();
    let (second, r2) = apply(&scene, &mode, false).unwrap();
    let (memory, r3) = apply(&scene, &CacheMode::Off, false).unwrap();
    assert_eq!(r1.len(), 1);
    assert!(r1[0].computed_seconds.is_some() && r1[0].rebake_reason.is_none());
    assert!(r2[0].computed_seconds.is_none(), "{:?}", r2[0]);
    assert_eq!(r2[0].path, r1[0].path);
    assert!(r3[0].path.as_os_str().is_empty() && r3[0].computed_seconds.is_some());
    assert!(r1[0].file_bytes > 2000 * 16, "{}", r1[0].file_bytes);
    assert!(first[1].is_none(), "the opaque occluder has no cloud");
    let e = exitances(cloud(&first));
    assert!(e.iter().any(|v| f32::from_bits(v[0]) > 0.0));
    assert_eq!(e, exitances(cloud(&second)));
    assert_eq!(e, exitances(cloud(&memory)));
    // `force` computes again, to the same bits.
    let (forced, r4) = apply(&scene, &mode, true).unwrap();
    assert!(r4[0].computed_seconds.is_some());
    assert_eq!(e, exitances(cloud(&forced)));
}

#[test]
fn light_groups_are_stored_and_loaded() {
    let dir = tempfile::tempdir().unwrap();
    let mode = CacheMode::Dir(dir.path().to_path_buf());
    let scene = scene_with("seed = 3\n", "seed = 3\naovs = [\"lights\"]\n");
    let samples = cloud_samples(&scene, 0).unwrap();
    let computed = point_powers(&scene, &samples);
    assert_eq!(computed.lights, 2);
    let (_, r1) = apply(&scene, &mode, false).unwrap();
    let grid = read_grid::<[f32; 4]>(&r1[0].path).unwrap().0;
    let loaded = unusable(&dipole_key(&scene, 0), &dipole_key(&scene, 0), &grid, &samples, 2).unwrap();
    assert_eq!(loaded, computed);
    // Each light's part sums to the total, point by point (up to rounding).
    for k in 0..samples.len() {
        let sum = computed.per_light[2 * k] + computed.per_light[2 * k + 1];
        assert!((sum - computed.total[k]).abs().max_element() <= 1e-5 * computed.total[k].max_element().max(1e-6));
    }
    let (clouds, r2) = apply(&scene, &mode, false).unwrap();
    assert!(r2[0].computed_seconds.is_none());
    assert_eq!(cloud(&clouds).per_light.lights(), 2);
}

#[test]
fn the_key_follows_what_the_powers_depend_on_and_not_the_camera() {
    let base = dipole_key(&scene_with("", ""), 0);
    assert_eq!(
        base,
        dipole_key(&scene_with("position = [0, 0, 5]", "position = [1, 2, 6]"), 0)
    );
    // The phase function shapes the profile, computed on load, not the powers. (The object's
    // own extinction is in the key: a non-convex mesh shadows itself.)
    assert_eq!(base, dipole_key(&scene_with("eta = 1.3\n", "eta = 1.3\ng = 0.5\n"), 0));
    for (from, to) in [
        ("position = [2, 3, 2]", "position = [2, 3, 2.5]"),
        ("intensity = [5, 5, 5]", "intensity = [5, 5, 6]"),
        ("power = [20, 18, 16]", "power = [20, 18, 15]"),
        ("centre = [1.2, 1.8, 1.2]", "centre = [1.2, 1.8, 1.3]"),
        ("eta = 1.3", "eta = 1.4"),
        ("sigma_s = [9, 8, 7]", "sigma_s = [9, 8, 6]"),
        ("dipole_points = 2000", "dipole_points = 2001"),
        ("seed = 3", "seed = 4"),
        ("seed = 3\n", "seed = 3\nlight_samples = 3\n"),
        ("seed = 3\n", "seed = 3\naovs = [\"lights\"]\n"),
    ] {
        let k = dipole_key(&scene_with(from, to), 0);
        assert_ne!(base.hash_hex(), k.hash_hex(), "{from} -> {to} must change the key");
        assert!(base.mismatch(&k).is_some());
    }
}

#[test]
fn a_damaged_file_is_recomputed_with_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    let mode = CacheMode::Dir(dir.path().to_path_buf());
    let scene = scene_with("", "");
    let (good, r1) = apply(&scene, &mode, false).unwrap();
    let path = r1[0].path.clone();
    let mut bytes = std::fs::read(&path).unwrap();
    let last = bytes.len() - 100;
    bytes[last] ^= 0x40;
    std::fs::write(&path, &bytes).unwrap();
    let (again, r2) = apply(&scene, &mode, false).unwrap();
    assert!(r2[0].computed_seconds.is_some());
    let why = r2[0].rebake_reason.clone().expect("a reason");
    assert!(why.contains("checksum"), "{why}");
    assert_eq!(exitances(cloud(&good)), exitances(cloud(&again)));
    // The re-computed file is whole again.
    let (_, r3) = apply(&scene, &mode, false).unwrap();
    assert!(r3[0].computed_seconds.is_none());
}

#[test]
fn a_forged_file_with_valid_checksums_is_refused_by_its_contents() {
    let dir = tempfile::tempdir().unwrap();
    let mode = CacheMode::Dir(dir.path().to_path_buf());
    let scene = scene_with("", "");
    let key = dipole_key(&scene, 0);
    let path = dir.path().join(format!("{}-dipole.{EXTENSION}", key.hash_hex()));
    let samples = cloud_samples(&scene, 0).unwrap();
    let powers = point_powers(&scene, &samples);
    // Another sphere's points (radius 1.1: other areas), under this scene's key.
    let other = scene_with("radius = 1\n", "radius = 1.1\n");
    let other_samples = cloud_samples(&other, 0).unwrap();
    write_grid(&path, &to_grid(&other_samples, &powers).unwrap(), &key).unwrap();
    let (_, r) = apply(&scene, &mode, false).unwrap();
    let why = r[0].rebake_reason.clone().expect("refused");
    assert!(why.contains("area"), "{why}");
    // A negative power.
    let mut bad = powers.clone();
    bad.total[7] = Rgb::new(0.1, -0.5, 0.1);
    write_grid(&path, &to_grid(&samples, &bad).unwrap(), &key).unwrap();
    let (_, r) = apply(&scene, &mode, false).unwrap();
    let why = r[0].rebake_reason.clone().expect("refused");
    assert!(why.contains("point 7") && why.contains(">= 0"), "{why}");
    // Fewer points than the key's: the layout differs.
    let fewer = scene_with("dipole_points = 2000", "dipole_points = 1000");
    let few = cloud_samples(&fewer, 0).unwrap();
    write_grid(&path, &to_grid(&few, &point_powers(&fewer, &few)).unwrap(), &key).unwrap();
    let (_, r) = apply(&scene, &mode, false).unwrap();
    let why = r[0].rebake_reason.clone().expect("refused");
    assert!(why.contains("do not match its key"), "{why}");
    // A file under another key.
    write_grid(&path, &to_grid(&samples, &powers).unwrap(), &dipole_key(&fewer, 0)).unwrap();
    let (_, r) = apply(&scene, &mode, false).unwrap();
    let why = r[0].rebake_reason.clone().expect("refused");
    assert!(
        why.starts_with("stale dipole cloud (parameter dipole.points differs"),
        "{why}"
    );
}

#[test]
fn the_list_layout_fills_bricks_in_order() {
    assert_eq!(list_index(0), IVec3::ZERO);
    assert_eq!(list_index(9), IVec3::new(1, 1, 0));
    assert_eq!(list_index(64 * 5 + 8 * 3 + 2), IVec3::new(2, 3, 5));
    let b = list_bounds(65);
    assert_eq!((b.min, b.max), (Vec3::ZERO, Vec3::new(7.0, 7.0, 1.0)));
    assert_eq!(list_bounds(1).max.z, 0.0);
}
