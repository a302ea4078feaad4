//! Every example scene in `volumes/` loads, prepares (dipole clouds included) and renders at a
//! small size with finite, non-black images: the scenes a user renders first never break. The
//! scenes' looks at their shipped settings are checked by eye and timed in their headers.

use std::path::PathBuf;

use glam::Vec3;
use translucent::camera::Camera;
use translucent::prepare::Prepared;
use translucent::render::render;
use translucent::scene::{load_scene, StepRule};

fn example_scenes() -> Vec<PathBuf> {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/volumes");
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    v
}

#[test]
fn every_example_scene_renders_small_with_a_finite_visible_image() {
    let scenes = example_scenes();
    for name in ["bunny", "default", "ear", "torus", "two_objects", "wax"] {
        assert!(
            scenes.iter().any(|p| p.file_stem().unwrap() == name),
            "{name}.toml missing"
        );
    }
    for path in scenes {
        let loaded = load_scene(&path).unwrap_or_else(|e| panic!("{}: {e:#}", path.display()));
        let mut scene = loaded.scene;
        let c = &loaded.desc.camera;
        scene.camera = Camera::new(c.position.into(), c.look_at.into(), c.up.into(), c.fov, 16, 16);
        scene.settings.spp = 1;
        scene.settings.view = StepRule::Count(6);
        scene.settings.shadow = StepRule::Count(4);
        scene.settings.dipole_points = Some(scene.settings.dipole_points.unwrap_or(300).min(300));
        let out = render(&Prepared::procedural(scene), None);
        let name = path.file_name().unwrap().to_string_lossy();
        let image = out.film.combined();
        assert!(image.iter().all(|p| p.is_finite()), "{name}: non-finite pixels");
        let mean = image.iter().copied().sum::<Vec3>() / image.len() as f32;
        assert!(mean.max_element() > 1e-3, "{name}: black image (mean {mean})");
        assert_eq!(out.stats.nonfinite_samples, 0, "{name}: non-finite samples dropped");
    }
}

/// No example scene sets off a guard rail (issue 31): their values are the usual ones the
/// rails' thresholds are measured against. The optical size of each translucent object is
/// printed (`--nocapture`) to show the margin to the thresholds.
#[test]
fn no_example_scene_sets_off_a_guard_rail() {
    use translucent::scene::guard_rails::{guard_rails, optical_size};
    for path in example_scenes() {
        let loaded = load_scene(&path).unwrap_or_else(|e| panic!("{}: {e:#}", path.display()));
        for (i, o) in loaded.scene.objects().iter().enumerate() {
            if let Some(tau) = optical_size(o) {
                println!("{} objects[{i}]: optical size {tau:.2}", path.display());
            }
        }
        let rails = guard_rails(&loaded.desc, &loaded.scene);
        assert!(rails.is_empty(), "{}: {rails:?}", path.display());
    }
}
