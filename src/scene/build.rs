//! The one build of a scene: a [`SceneDesc`] checked, section by section, into the
//! render-ready [`Scene`], and the rules that hold across sections (one environment at most,
//! light caches over one translucent object, the camera outside every medium, area lights
//! outside every translucent object).
//!
//! Every value is checked once, so the integrators can assume finite, in-range data: NaN and
//! infinities anywhere, negative coefficients, `|g| >= 1`, `eta <= 0`, empty images, missing
//! or misused materials. Each section's own checks live with its description
//! ([`super::camera`], [`super::settings`], [`super::light`], [`super::material`],
//! [`super::field`], [`super::object`]); each failure is a key path and a message, which
//! [`super::SceneSource::build`] turns into a [`super::error::SceneError`] naming file, line
//! and key.

use std::path::Path;

use super::camera::build_camera;
use super::check::{fail, root, BuildResult};
use super::desc::{ObjectDesc, SceneDesc};
use super::light::{build_light, light_names};
use super::light_placement::{check_rect_lights, check_sphere_lights};
use super::material::build_material;
use super::object::{build_object, material_index, object_names};
use super::settings::build_settings;
use super::volume_object::build_volume;
use super::Scene;

pub use super::camera::MAX_RESOLUTION;
pub use super::light::MAX_RADIANCE;
pub use super::load::{load_scene, parse_scene, scene_dir, LoadedScene};
pub use super::settings::{MAX_DIPOLE_POINTS, MAX_STEP_PRODUCT};

/// Validates `desc` and builds the scene. Errors carry the key path of the offending value.
pub fn build(desc: &SceneDesc, base: &Path) -> BuildResult<Scene> {
    let camera = build_camera(desc)?;
    super::object_animation::check(desc)?;
    let settings = build_settings(&desc.render)?;
    let lights = desc
        .lights
        .iter()
        .enumerate()
        .map(|(i, l)| build_light(&root("lights").index(i), l, base))
        .collect::<BuildResult<Vec<_>>>()?;
    super::environment_map::check_environments(&lights, settings.background)?;
    let mut materials = Vec::new();
    let mut material_names = Vec::new();
    // Per material, the medium each object of it gets (fields built once, cloned per object).
    let mut media = Vec::new();
    for (name, m) in &desc.materials {
        let (material, medium) = build_material(&root("materials").key(name), m, base)?;
        materials.push(material);
        media.push(medium);
        material_names.push(name.clone());
    }
    let mut objects = Vec::new();
    for (i, o) in desc.objects.iter().enumerate() {
        let p = root("objects").index(i);
        if let ObjectDesc::Volume {
            translate, material, ..
        } = o
        {
            let m = material_index(&p, material, &material_names)?;
            objects.push(build_volume(&p, *translate, m, desc, &material_names, &media)?);
            continue;
        }
        objects.push(build_object(&p, o, &media, &material_names, base)?);
    }
    let translucent = objects.iter().filter(|o| o.medium().is_some()).count();
    let mut light_cache_files = Vec::new();
    for (i, l) in desc.lights.iter().enumerate() {
        if l.cache().is_some() && translucent != 1 {
            return fail(
                root("lights").index(i).key("cache"),
                format!(
                    "a light's cache file holds its cache over one translucent object; this scene has {translucent} \
                     (leave `cache` out: render --light-cache auto names the files itself)"
                ),
            );
        }
        light_cache_files.push(l.cache().map(|c| base.join(c)));
    }
    let light_names = light_names(desc)?;
    let object_names = object_names(&desc.objects)?;
    let mut scene = Scene::new(camera, lights, materials, material_names, objects, settings);
    scene.light_cache_files = light_cache_files;
    scene.light_names = light_names;
    scene.object_names = object_names;
    if let Some(i) = scene.medium_at(scene.camera.origin()) {
        return fail(
            root("camera").key("position"),
            format!(
                "the camera is inside translucent object {}; place it outside every medium",
                scene.object_label(i)
            ),
        );
    }
    check_sphere_lights(&scene)?;
    check_rect_lights(&scene)?;
    Ok(scene)
}
