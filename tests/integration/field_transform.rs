//! Fields follow their object's whole transform (issue 16): a rotated mesh's density turns
//! with it, so a scene turned as a whole (object, camera and lights) renders the same image;
//! and a cache baked in object space is used, not re-baked, when only the placement changes
//! (translate, rotate, scale), while light caches, which depend on the placement, are not.

use glam::Vec3;
use translucent::image::metrics::compare;
use translucent::prepare::light_cache::{light_key, voxel_size};
use translucent::prepare::{prepare_fields, CacheMode, PrepareOptions, Prepared};
use translucent::render::render;

/// A unit cube of strongly varying fbm density placed by `placement`, seen by a camera at
/// `eye`, lit by a point light at `light`.
fn cube(placement: &str, eye: Vec3, light: Vec3) -> String {
    let obj = concat!(env!("CARGO_MANIFEST_DIR"), "/volumes/block.obj");
    format!(
        r#"[camera]
position = [{}, {}, {}]
look_at = [0.0, 0.0, 0.0]
fov = 35.0
resolution = [24, 24]

[render]
view_steps = 24
shadow_steps = 16
spp = 1
cache_resolution = 24

[[lights]]
type = "point"
position = [{}, {}, {}]
intensity = [30.0, 30.0, 30.0]

[materials.wax]
type = "translucent"
sigma_a = [0.2, 0.3, 0.5]
sigma_s = [4.0, 4.0, 4.0]
density = {{ type = "fbm", octaves = 3, frequency = 3.0, seed = 4, offset = 0.8, scale = 2.0, min = 0.0, max = 3.0 }}

[[objects]]
type = "mesh"
path = "{obj}"
{placement}
material = "wax"
"#,
        eye.x, eye.y, eye.z, light.x, light.y, light.z
    )
}

const EYE: Vec3 = Vec3::new(0.4, 0.9, 2.6);
const LIGHT: Vec3 = Vec3::new(2.0, 2.5, 1.5);

#[test]
fn a_scene_turned_as_a_whole_renders_the_same_image() {
    let base = render(&Prepared::procedural(crate::scene(&cube("", EYE, LIGHT)).scene), None);
    // The cube turned 90 degrees about y (onto itself), its density with it, and the camera
    // and light turned alike: the same picture.
    let r = glam::Quat::from_rotation_y(std::f32::consts::FRAC_PI_2);
    let turned = cube("rotate = [0.0, 90.0, 0.0]", r * EYE, r * LIGHT);
    let turned = render(&Prepared::procedural(crate::scene(&turned).scene), None);
    let e = compare(turned.film.layer("").unwrap(), base.film.layer("").unwrap());
    assert!(e.relative_rmse < 0.01, "relative RMSE {:.3} %", e.relative_rmse * 100.0);
    // The comparison can tell density patterns apart: the same cube turned with its camera and
    // light but its density left unturned (another pattern where the view sees it) differs.
    let other = cube("", EYE, LIGHT).replace("seed = 4", "seed = 5");
    let other = render(&Prepared::procedural(crate::scene(&other).scene), None);
    let e = compare(other.film.layer("").unwrap(), base.film.layer("").unwrap());
    assert!(e.relative_rmse > 0.05, "relative RMSE {:.3} %", e.relative_rmse * 100.0);
}

#[test]
fn a_cache_baked_in_object_space_is_used_wherever_the_object_is_placed() {
    let dir = tempfile::tempdir().unwrap();
    let opts = PrepareOptions {
        cache: CacheMode::Dir(dir.path().to_path_buf()),
        force_bake: false,
        ..Default::default()
    };
    let mut s = crate::scene(&cube("", EYE, LIGHT)).scene;
    let baked = prepare_fields(&mut s, &opts).unwrap();
    assert!(baked.len() == 1 && baked[0].baked.is_some());
    let placed = [
        "translate = [0.3, -0.2, 0.1]",
        "rotate = [10.0, 35.0, -20.0]",
        "scale = 1.5",
        "translate = [0.3, 0.0, 0.0]\nrotate = [0.0, 0.0, 45.0]\nscale = [0.5, 1.0, 2.0]",
    ];
    let h = voxel_size(s.settings.light_cache_resolution, s.objects()[0].shape());
    let light = light_key(&s, 0, 0, h).hash_hex();
    for placement in placed {
        let mut moved = crate::scene(&cube(placement, EYE, LIGHT)).scene;
        let reports = prepare_fields(&mut moved, &opts).unwrap();
        assert_eq!(reports.len(), 1);
        assert!(reports[0].baked.is_none(), "{placement}: re-baked");
        assert_eq!(reports[0].path, baked[0].path, "{placement}");
        let out = render(&Prepared::procedural(moved.clone()), None);
        let (n, c) = (out.stats.noise_evals, out.stats.cache_lookups);
        assert!(n == 0 && c > 0, "{placement}: {n} noise evaluations, {c} cache lookups");
        // A light cache depends on where the object stands relative to the light.
        let h = voxel_size(moved.settings.light_cache_resolution, moved.objects()[0].shape());
        assert_ne!(light_key(&moved, 0, 0, h).hash_hex(), light, "{placement}");
    }
}
