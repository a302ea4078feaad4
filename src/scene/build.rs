//! Stage two of scene loading: validate a [`SceneDesc`] and build the render-ready [`Scene`].
//!
//! Every value is checked here, once, so the integrators can assume finite, in-range data:
//! NaN and infinities anywhere, negative coefficients, `|g| >= 1`, `eta <= 0`, empty images,
//! missing or misused materials. Each failure is a [`SceneError`] naming file, line and key.

use std::path::Path;

use glam::Vec3;

use super::desc::{
    ColourDesc, DensityDesc, LightDesc, MaterialDesc, ObjectDesc, RenderDesc, SceneDesc, TranslucentDesc, DEFAULT_ETA,
};
use super::error::{KeyPath, SceneError};
use super::load_error::LoadError;
use super::mesh_object::{build_mesh, MeshTransform};
use super::volume_object::build_volume;
use super::{CacheGrid, CacheSpec, Object, RenderSettings, Scene, StepRule, MAX_STEPS};
use crate::camera::Camera;
use crate::field::vdb_import;
use crate::field::{BlendColour, ColourField, ConstantColour, ConstantDensity, DensityField, FbmDensity};
use crate::geometry::plane::Plane;
use crate::geometry::sphere::Sphere;
use crate::geometry::{Shape, MAX_COORD, MAX_FREQUENCY};
use crate::light::Light;
use crate::medium::{
    dipole, presets, profile_table, tabulated_profile, Material, Medium, MultipleScattering, Translucent,
};
use crate::spectrum::Rgb;

/// Largest accepted image side, pixels.
pub const MAX_RESOLUTION: u32 = 32_768;
/// Largest accepted `view_steps * shadow_steps` (march steps per shaded point and light):
/// 1e8, ten thousand times the default 100 x 100, hours per pixel beyond it.
pub const MAX_STEP_PRODUCT: u64 = 100_000_000;
/// Largest accepted number of dipole irradiance points per object.
pub const MAX_DIPOLE_POINTS: u32 = 10_000_000;

/// A parsed and built scene with its description (defaults filled in) and fingerprint.
#[derive(Clone, Debug)]
pub struct LoadedScene {
    /// The description, every default filled in (and every edit of [`super::SceneSource`]).
    pub desc: SceneDesc,
    /// The render-ready scene.
    pub scene: Scene,
    /// The identity of the description and the files it references.
    pub fingerprint: super::fingerprint::Fingerprint,
}

/// Reads, parses and builds a scene file (see [`super::SceneSource`] for one edited first).
pub fn load_scene(path: &Path) -> Result<LoadedScene, LoadError> {
    Ok(super::SceneSource::read(path)?.build(None)?)
}

/// Parses and builds a scene from TOML source; `file` names it in errors, and relative paths
/// (meshes, grids) resolve against its folder ([`scene_dir`]).
pub fn parse_scene(file: &str, src: &str) -> Result<LoadedScene, SceneError> {
    super::SceneSource::parse(file, src)?.build(None)
}

/// The folder that relative paths in scene `file` resolve against.
pub fn scene_dir(file: &str) -> std::path::PathBuf {
    match Path::new(file).parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => std::path::PathBuf::from("."),
    }
}

pub(super) type BuildResult<T> = Result<T, (KeyPath, String)>;

pub(super) fn fail<T>(path: KeyPath, msg: impl Into<String>) -> BuildResult<T> {
    Err((path, msg.into()))
}

fn root(k: &str) -> KeyPath {
    KeyPath::default().key(k)
}

pub(super) fn finite(path: &KeyPath, v: f32) -> BuildResult<f32> {
    if v.is_finite() {
        Ok(v)
    } else {
        fail(path.clone(), format!("must be a finite number, got {v}"))
    }
}

pub(super) fn finite3(path: &KeyPath, v: [f32; 3]) -> BuildResult<Vec3> {
    for (i, x) in v.iter().enumerate() {
        if !x.is_finite() {
            return fail(path.clone(), format!("component {i} must be a finite number, got {x}"));
        }
    }
    Ok(Vec3::from_array(v))
}

/// A position: finite and within `±MAX_COORD` on every axis.
pub(super) fn coord3(path: &KeyPath, v: [f32; 3]) -> BuildResult<Vec3> {
    let c = finite3(path, v)?;
    if c.abs().max_element() > MAX_COORD {
        return fail(
            path.clone(),
            format!(
                "must be within ±{MAX_COORD:e} scene units on every axis (the documented coordinate bound), got {v:?}"
            ),
        );
    }
    Ok(c)
}

/// A length: finite, > 0 and at most `MAX_COORD`.
fn length(path: &KeyPath, v: f32) -> BuildResult<f32> {
    let v = finite(path, v)?;
    if v <= 0.0 || v > MAX_COORD {
        return fail(
            path.clone(),
            format!("must be > 0 and at most {MAX_COORD:e} scene units (the documented length bound), got {v}"),
        );
    }
    Ok(v)
}

fn non_negative3(path: &KeyPath, v: [f32; 3]) -> BuildResult<Rgb> {
    let c = finite3(path, v)?;
    if c.min_element() < 0.0 {
        return fail(path.clone(), format!("must be >= 0 in every channel, got {v:?}"));
    }
    Ok(c)
}

fn unit3(path: &KeyPath, v: [f32; 3]) -> BuildResult<Rgb> {
    let c = non_negative3(path, v)?;
    if c.max_element() > 1.0 {
        return fail(path.clone(), format!("must be in [0, 1] in every channel, got {v:?}"));
    }
    Ok(c)
}

pub(super) fn direction(path: &KeyPath, v: [f32; 3]) -> BuildResult<Vec3> {
    let d = finite3(path, v)?;
    if d.length_squared() < 1e-12 {
        return fail(path.clone(), "must be a non-zero vector");
    }
    Ok(d.normalize())
}

fn in_range(path: &KeyPath, v: f32, lo: f32, hi: f32, what: &str) -> BuildResult<f32> {
    let v = finite(path, v)?;
    if v < lo || v > hi {
        return fail(path.clone(), format!("must be {what}, got {v}"));
    }
    Ok(v)
}

/// Validates `desc` and builds the scene. Errors carry the key path of the offending value.
pub fn build(desc: &SceneDesc, base: &Path) -> BuildResult<Scene> {
    let camera = build_camera(desc)?;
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
        if let ObjectDesc::Volume { translate, material } = o {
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
    let mut scene = Scene::new(camera, lights, materials, material_names, objects, settings);
    scene.light_cache_files = light_cache_files;
    scene.light_names = light_names;
    if let Some(i) = scene.medium_at(scene.camera.origin()) {
        return fail(
            root("camera").key("position"),
            format!("the camera is inside translucent object {i}; place it outside every medium"),
        );
    }
    check_sphere_lights(&scene)?;
    check_rect_lights(&scene)?;
    Ok(scene)
}

fn build_camera(desc: &SceneDesc) -> BuildResult<Camera> {
    let c = &desc.camera;
    let p = root("camera");
    let pose = super::animation::CameraPose {
        position: coord3(&p.key("position"), c.position)?,
        look_at: coord3(&p.key("look_at"), c.look_at)?,
        up: direction(&p.key("up"), c.up)?,
        fov: finite(&p.key("fov"), c.fov)?,
    };
    let camera = super::animation::camera_from_pose(&p, pose, c.resolution)?;
    super::animation::validate(&p.key("animation"), c)?;
    Ok(camera)
}

fn step_rule(
    p: &KeyPath,
    steps: Option<u32>,
    step: Option<f32>,
    count_key: &str,
    len_key: &str,
) -> BuildResult<StepRule> {
    match (steps, step) {
        (Some(_), Some(_)) => fail(
            p.key(len_key),
            format!("give either {count_key} or {len_key}, not both"),
        ),
        (Some(n), None) if n == 0 || n > MAX_STEPS => {
            fail(p.key(count_key), format!("must be in [1, {MAX_STEPS}], got {n}"))
        }
        (Some(n), None) => Ok(StepRule::Count(n)),
        (None, Some(h)) => Ok(StepRule::Length(length(&p.key(len_key), h)?)),
        (None, None) => Ok(StepRule::Count(100)),
    }
}

fn build_settings(r: &RenderDesc) -> BuildResult<RenderSettings> {
    let p = root("render");
    let view = step_rule(&p, r.view_steps, r.view_step, "view_steps", "view_step")?;
    let shadow = step_rule(&p, r.shadow_steps, r.shadow_step, "shadow_steps", "shadow_step")?;
    // Each view step marches a shadow ray per light: the product is the work per shaded point.
    if let (StepRule::Count(v), StepRule::Count(s)) = (view, shadow) {
        let product = v as u64 * s as u64;
        if product > MAX_STEP_PRODUCT {
            return fail(
                p.key("shadow_steps"),
                format!(
                    "view_steps * shadow_steps = {v} * {s} = {product} steps per shaded point and light, more than {MAX_STEP_PRODUCT}; lower one of them"
                ),
            );
        }
    }
    if r.spp == 0 || r.spp > 1 << 20 {
        return fail(p.key("spp"), format!("must be in [1, {}], got {}", 1 << 20, r.spp));
    }
    if r.max_depth > 64 {
        return fail(p.key("max_depth"), format!("must be at most 64, got {}", r.max_depth));
    }
    let min_t = finite(&p.key("min_transmittance"), r.min_transmittance)?;
    if !(0.0..1.0).contains(&min_t) {
        return fail(p.key("min_transmittance"), format!("must be in [0, 1), got {min_t}"));
    }
    if r.dipole_points == 0 || r.dipole_points > MAX_DIPOLE_POINTS {
        return fail(
            p.key("dipole_points"),
            format!("must be in [1, {MAX_DIPOLE_POINTS}], got {}", r.dipole_points),
        );
    }
    let dipole_epsilon = in_range(&p.key("dipole_epsilon"), r.dipole_epsilon, 0.0, 100.0, "in [0, 100]")?;
    let cache = cache_spec(&p, r)?;
    Ok(RenderSettings {
        cache,
        dipole_points: r.dipole_points,
        dipole_epsilon,
        light_cache_resolution: {
            let n = r.light_cache_resolution;
            let range = super::LIGHT_CACHE_RESOLUTIONS;
            if !range.contains(&n) {
                return fail(
                    p.key("light_cache_resolution"),
                    format!("must be in [{}, {}], got {n}", range.start(), range.end()),
                );
            }
            n
        },
        light_samples: {
            let n = r.light_samples;
            let range = super::LIGHT_SAMPLES;
            if !range.contains(&n) {
                return fail(
                    p.key("light_samples"),
                    format!("must be in [{}, {}], got {n}", range.start(), range.end()),
                );
            }
            n
        },
        view,
        shadow,
        spp: r.spp,
        seed: r.seed,
        light_path: r.light_path,
        reference_lights: r.reference_lights,
        sampler: r.sampler,
        view_sampling: r.view_sampling,
        exposure: in_range(&p.key("exposure"), r.exposure, -64.0, 64.0, "in [-64, 64] stops")?,
        background: non_negative3(&p.key("background"), r.background)?,
        max_depth: r.max_depth,
        min_transmittance: min_t,
        aovs: super::aov::AovSet::parse(&r.aovs).or_else(|e| fail(p.key("aovs"), e))?,
    })
}

fn cache_spec(p: &KeyPath, r: &RenderDesc) -> BuildResult<CacheSpec> {
    let grid = match (r.cache_resolution, r.cache_voxel_size) {
        (Some(_), Some(_)) => {
            return fail(
                p.key("cache_voxel_size"),
                "give either cache_resolution or cache_voxel_size, not both",
            )
        }
        (Some(n), None) if !super::CACHE_RESOLUTIONS.contains(&n) => {
            let r = super::CACHE_RESOLUTIONS;
            return fail(
                p.key("cache_resolution"),
                format!("must be in [{}, {}], got {n}", r.start(), r.end()),
            );
        }
        (Some(n), None) => CacheGrid::Resolution(n),
        (None, Some(h)) => {
            let key = p.key("cache_voxel_size");
            let h = length(&key, h)?;
            if h < *super::CACHE_VOXEL_SIZES.start() {
                let min = super::CACHE_VOXEL_SIZES.start();
                return fail(key, format!("must be at least {min:e} scene units, got {h}"));
            }
            CacheGrid::VoxelSize(h)
        }
        (None, None) => CacheGrid::Resolution(super::DEFAULT_CACHE_RESOLUTION),
    };
    Ok(CacheSpec {
        grid,
        half: r.cache_half,
    })
}

/// Every light's name (its own or `light<i>`): non-empty, letters, digits, `_` and `-` only
/// (an EXR layer name, where `.` separates layer and channel), unique in the scene.
fn light_names(desc: &SceneDesc) -> BuildResult<Vec<String>> {
    let mut names: Vec<String> = Vec::new();
    for (i, l) in desc.lights.iter().enumerate() {
        let p = root("lights").index(i).key("name");
        let name = match l.name() {
            Some(n) => {
                if n.is_empty() || !n.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-') {
                    return fail(
                        p,
                        format!("must be letters, digits, '_' or '-' (it names an EXR layer), got {n:?}"),
                    );
                }
                n.to_string()
            }
            None => super::default_light_name(i),
        };
        if let Some(j) = names.iter().position(|m| *m == name) {
            return fail(
                p,
                format!("{name:?} is also the name of light {j}; light names must be unique"),
            );
        }
        names.push(name);
    }
    Ok(names)
}

/// Sphere lights stay clear of the camera (it would see the inside of an emitter, which
/// emits outward only) and of every translucent object's bounding box (the light connection
/// assumes light reaches a medium from outside it, through its boundary).
fn check_sphere_lights(scene: &Scene) -> BuildResult<()> {
    for (i, l) in scene.lights.iter().enumerate() {
        let Light::Sphere { centre, radius, .. } = *l else {
            continue;
        };
        let p = root("lights").index(i);
        if (scene.camera.origin() - centre).length() <= radius {
            return fail(
                p.key("radius"),
                format!("the camera is inside or on sphere light {i}; the sphere must not contain the camera"),
            );
        }
        for (j, b) in translucent_bounds(scene) {
            if (centre.clamp(b.min, b.max) - centre).length() < radius {
                return fail(
                    p.key("radius"),
                    format!(
                        "sphere light {i} (centre {:?}, radius {radius}) reaches the bounding box of translucent object {j}; \
                         sphere lights must lie outside every translucent object",
                        centre.to_array()
                    ),
                );
            }
        }
    }
    Ok(())
}

fn build_light(p: &KeyPath, l: &LightDesc, base: &Path) -> BuildResult<Light> {
    Ok(match l {
        LightDesc::Environment { .. } => super::environment_map::build_environment(p, l, base)?,
        LightDesc::Point {
            position, intensity, ..
        } => Light::Point {
            position: coord3(&p.key("position"), *position)?,
            intensity: non_negative3(&p.key("intensity"), *intensity)?,
        },
        LightDesc::Directional {
            direction: d,
            irradiance,
            ..
        } => Light::Directional {
            to_light: -direction(&p.key("direction"), *d)?,
            irradiance: non_negative3(&p.key("irradiance"), *irradiance)?,
        },
        LightDesc::Sphere {
            position,
            radius,
            radiance,
            power,
            ..
        } => {
            let r = length(&p.key("radius"), *radius)?;
            let radiance = radiance_or_power(
                p,
                "sphere",
                *radiance,
                *power,
                crate::light::sphere::radiance_from_power(1.0, r),
            )?;
            check_radiance(p, power.is_some(), "sphere", "radius", radiance)?;
            Light::Sphere {
                centre: coord3(&p.key("position"), *position)?,
                radius: r,
                radiance,
            }
        }
        LightDesc::Rect {
            position,
            edge_u,
            edge_v,
            two_sided,
            radiance,
            power,
            ..
        } => build_rect_light(p, *position, *edge_u, *edge_v, *two_sided, *radiance, *power)?,
    })
}

/// An area light's radiance from exactly one of `radiance` (W/(sr unit^2)) and `power` (W),
/// each >= 0 per channel; `per_watt` is the radiance of one watt for this light's shape.
fn radiance_or_power(
    p: &KeyPath,
    what: &str,
    radiance: Option<[f32; 3]>,
    power: Option<[f32; 3]>,
    per_watt: f32,
) -> BuildResult<Rgb> {
    match (radiance, power) {
        (Some(l), None) => non_negative3(&p.key("radiance"), l),
        (None, Some(w)) => Ok(non_negative3(&p.key("power"), w)? * per_watt),
        (Some(_), Some(_)) => fail(
            p.key("power"),
            format!("give either `radiance` or `power` of a {what} light, not both"),
        ),
        (None, None) => fail(
            p.key("radiance"),
            format!("a {what} light needs `radiance` (W/(sr unit^2)) or `power` (W)"),
        ),
    }
}

/// A rectangle light: edges non-zero, perpendicular and within the coordinate bound; exactly
/// one of `radiance` and `power`.
fn build_rect_light(
    p: &KeyPath,
    position: [f32; 3],
    edge_u: [f32; 3],
    edge_v: [f32; 3],
    two_sided: bool,
    radiance: Option<[f32; 3]>,
    power: Option<[f32; 3]>,
) -> BuildResult<Light> {
    use crate::light::rect::{self, Rect, RectError};
    let centre = coord3(&p.key("position"), position)?;
    let eu = coord3(&p.key("edge_u"), edge_u)?;
    let ev = coord3(&p.key("edge_v"), edge_v)?;
    let rect = Rect::new(centre, eu, ev, two_sided).or_else(|e| {
        let key = match e {
            RectError::ZeroEdgeU => "edge_u",
            _ => "edge_v",
        };
        fail(
            p.key(key),
            format!("{e} (a rectangle light needs two perpendicular, non-zero edges)"),
        )
    })?;
    let per_watt = rect::radiance_from_power(1.0, rect.area(), two_sided);
    let radiance = radiance_or_power(p, "rectangle", radiance, power, per_watt)?;
    check_radiance(p, power.is_some(), "rectangle", "area", radiance)?;
    Ok(Light::Rect { rect, radiance })
}

/// Largest accepted radiance of an area light or environment, W/(sr unit^2) per channel,
/// after `power` is turned into radiance or `scale` applied: far above any physical source
/// (the sun's is about 2e7 W/(sr m^2)), and far enough below the f32 range that what the
/// renderer derives from it (irradiance over a sample's pdf, sums of samples, SH
/// coefficients) stays finite.
pub const MAX_RADIANCE: f32 = 1e20;

/// Refuses a radiance above [`MAX_RADIANCE`] (or not finite): a `what` light's `power` over a
/// tiny `size`, or a huge `radiance`, would otherwise overflow and render black. The error is
/// at `power` when the radiance came from it.
pub(super) fn check_radiance(p: &KeyPath, from_power: bool, what: &str, size: &str, radiance: Rgb) -> BuildResult<()> {
    if radiance.is_finite() && radiance.max_element() <= MAX_RADIANCE {
        return Ok(());
    }
    fail(
        p.key(if from_power { "power" } else { "radiance" }),
        format!(
            "the {what} light's radiance {:?} is above {MAX_RADIANCE:e} W/(sr unit^2) (from `radiance`, or `power` over its {size}); lower it",
            radiance.to_array()
        ),
    )
}

/// The world-space bounding boxes of the translucent objects, with their indices: what an
/// area light must stay out of (unbounded shapes, planes, hold no medium and are skipped).
fn translucent_bounds(scene: &Scene) -> impl Iterator<Item = (usize, crate::geometry::Aabb)> + '_ {
    scene.objects().iter().enumerate().filter_map(|(j, o)| {
        o.medium()?;
        let shape = o.shape();
        let b = shape
            .bounds()
            .or_else(|| shape.origin_bounds().map(|b| b.translated(shape.object_origin())))?;
        Some((j, b))
    })
}

/// Rectangle lights stay clear of every translucent object's bounding box, as sphere lights
/// do: the light connection reaches a medium through its boundary from outside, and a light
/// partly inside would light the medium without the boundary's Fresnel factor and be seen
/// (by a reference path hitting it from inside) as no other integrator sees it.
fn check_rect_lights(scene: &Scene) -> BuildResult<()> {
    for (i, l) in scene.lights.iter().enumerate() {
        let Light::Rect { rect, .. } = l else {
            continue;
        };
        for (j, b) in translucent_bounds(scene) {
            if rect.overlaps_box(b.min, b.max) {
                return fail(
                    root("lights").index(i).key("position"),
                    format!(
                        "rectangle light {i} (centre {:?}) reaches the bounding box of translucent object {j}; \
                         rectangle lights must lie outside every translucent object's bounding box",
                        rect.centre().to_array()
                    ),
                );
            }
        }
    }
    Ok(())
}

/// The material and, for a translucent one, the medium an object of it holds.
fn build_material(p: &KeyPath, m: &MaterialDesc, base: &Path) -> BuildResult<(Material, Option<Medium>)> {
    Ok(match m {
        MaterialDesc::Diffuse { albedo } => (
            Material::Diffuse {
                albedo: unit3(&p.key("albedo"), *albedo)?,
            },
            None,
        ),
        MaterialDesc::Translucent(t) => {
            let medium = build_translucent(p, t, base)?;
            (Material::Translucent(*medium.material()), Some(medium))
        }
    })
}

/// The keys of each way of giving coefficients, in the order the errors name them.
const COEFFICIENT_WAYS: [(&str, &str); 4] = [
    ("sigma_a", "sigma_s"),
    ("sigma_t", "albedo"),
    ("preset", "preset_scale"),
    ("diffuse_reflectance", "mean_free_path"),
];

/// Resolves the four ways of giving coefficients into `(sigma_a, sigma_s, eta)` in inverse
/// scene units. Exactly one way must be complete; a half-given pair or two ways are errors.
fn coefficients(p: &KeyPath, t: &TranslucentDesc) -> BuildResult<(Rgb, Rgb, f32)> {
    let given = [
        (t.sigma_a.is_some(), t.sigma_s.is_some()),
        (t.sigma_t.is_some(), t.albedo.is_some()),
        (t.preset.is_some(), t.preset_scale.is_some()),
        (t.diffuse_reflectance.is_some(), t.mean_free_path.is_some()),
    ];
    for (i, &(a, b)) in given.iter().enumerate() {
        let (ka, kb) = COEFFICIENT_WAYS[i];
        if a != b {
            let (have, missing) = if a { (ka, kb) } else { (kb, ka) };
            let why = if i == 2 {
                " (millimetres per scene unit: the table is in mm^-1; 1000 for a scene in metres)"
            } else {
                ""
            };
            return fail(
                p.key(have),
                format!("{ka} and {kb} go together: give {missing} too{why}"),
            );
        }
    }
    let used: Vec<usize> = (0..4).filter(|&i| given[i].0).collect();
    let eta = match t.eta {
        Some(e) => finite(&p.key("eta"), e)?,
        None => DEFAULT_ETA,
    };
    match used.as_slice() {
        [] => fail(
            p.clone(),
            "give the coefficients: sigma_a and sigma_s, sigma_t and albedo, preset and preset_scale, \
             or diffuse_reflectance and mean_free_path",
        ),
        [0] => Ok((
            non_negative3(&p.key("sigma_a"), t.sigma_a.unwrap_or_default())?,
            non_negative3(&p.key("sigma_s"), t.sigma_s.unwrap_or_default())?,
            eta,
        )),
        [1] => {
            let st = non_negative3(&p.key("sigma_t"), t.sigma_t.unwrap_or_default())?;
            let al = unit3(&p.key("albedo"), t.albedo.unwrap_or_default())?;
            Ok((st * (Rgb::ONE - al), st * al, eta))
        }
        [2] => {
            let name = t.preset.as_deref().unwrap_or_default();
            let Some(preset) = presets::find(name) else {
                return fail(
                    p.key("preset"),
                    format!("unknown preset \"{name}\" (known: {})", presets::names()),
                );
            };
            let scale = finite(&p.key("preset_scale"), t.preset_scale.unwrap_or_default())?;
            if scale <= 0.0 {
                return fail(
                    p.key("preset_scale"),
                    format!("must be > 0 millimetres per scene unit (1000 for metres), got {scale}"),
                );
            }
            let eta = if t.eta.is_some() { eta } else { preset.eta };
            let g = t.g.clamp(-0.999, 0.999);
            let (a, s) = preset.coefficients(scale, g);
            Ok((a, s, eta))
        }
        [3] => {
            let key = p.key("diffuse_reflectance");
            let rd = non_negative3(&key, t.diffuse_reflectance.unwrap_or_default())?;
            if rd.max_element() >= 1.0 {
                return fail(key, format!("must be in [0, 1) in every channel, got {}", rd));
            }
            let key = p.key("mean_free_path");
            let mfp = finite3(&key, t.mean_free_path.map(|m| m.to_array()).unwrap_or_default())?;
            if mfp.min_element() <= 0.0 {
                return fail(key, format!("must be > 0 scene units in every channel, got {mfp}"));
            }
            if eta <= 0.0 {
                return fail(p.key("eta"), format!("must be > 0 (index of refraction), got {eta}"));
            }
            let g = t.g.clamp(-0.999, 0.999);
            let (a, sp) = if t.multiple_scattering == MultipleScattering::Tabulated {
                // Issue 29: through the table's total reflectance, so the colour asked is the
                // tabulated profile's.
                match tabulated_profile::from_diffuse_reflectance(rd, mfp, eta) {
                    Ok(c) => c,
                    Err(e) => return fail(p.key("eta"), e.to_string()),
                }
            } else {
                dipole::from_diffuse_reflectance(rd, mfp, eta)
            };
            Ok((a, sp / (1.0 - g), eta))
        }
        _ => {
            let names: Vec<String> = used
                .iter()
                .map(|&i| format!("{} + {}", COEFFICIENT_WAYS[i].0, COEFFICIENT_WAYS[i].1))
                .collect();
            fail(
                p.key(COEFFICIENT_WAYS[used[1]].0),
                format!("give the coefficients one way only, not {}", names.join(" and ")),
            )
        }
    }
}

fn build_translucent(p: &KeyPath, t: &TranslucentDesc, base: &Path) -> BuildResult<Medium> {
    let g = finite(&p.key("g"), t.g)?;
    if g.abs() >= 1.0 {
        return fail(
            p.key("g"),
            format!("must be in (-1, 1) (Henyey-Greenstein asymmetry), got {g}"),
        );
    }
    let (sigma_a, sigma_s, eta) = coefficients(p, t)?;
    if eta <= 0.0 {
        return fail(p.key("eta"), format!("must be > 0 (index of refraction), got {eta}"));
    }
    if t.multiple_scattering == MultipleScattering::Tabulated {
        if let Err(e) = profile_table::embedded().eta_index(eta) {
            return fail(
                p.key("eta"),
                format!("{e} (use multiple_scattering = \"dipole\" for others)"),
            );
        }
    }
    let density = build_density(&p.key("density"), &t.density, base)?;
    let roughness = in_range(&p.key("roughness"), t.roughness, 0.0, 1.0, "in [0, 1]")?;
    let colour = build_colour(&p.key("colour"), &t.colour, base)?;
    let material = Translucent::new(sigma_a, sigma_s, g, eta, roughness, t.multiple_scattering);
    // Baked files the scene names explicitly, resolved against its folder.
    let density_cache = match &t.density {
        DensityDesc::Fbm { cache: Some(c), .. } => Some(base.join(c)),
        _ => None,
    };
    let colour_cache = match &t.colour {
        ColourDesc::FbmBlend { cache: Some(c), .. } => Some(base.join(c)),
        _ => None,
    };
    Ok(Medium::new(material, density, colour, density_cache, colour_cache))
}

fn check_noise(p: &KeyPath, octaves: u32, frequency: f32, lacunarity: f32, persistence: f32) -> BuildResult<()> {
    if !(1..=16).contains(&octaves) {
        return fail(p.key("octaves"), format!("must be in [1, 16], got {octaves}"));
    }
    if finite(&p.key("frequency"), frequency)? <= 0.0 {
        return fail(p.key("frequency"), format!("must be > 0, got {frequency}"));
    }
    if finite(&p.key("lacunarity"), lacunarity)? <= 0.0 {
        return fail(p.key("lacunarity"), format!("must be > 0, got {lacunarity}"));
    }
    // The noise crate converts lattice coordinates to isize and panics beyond its range.
    let top = frequency as f64 * (lacunarity as f64).max(1.0).powi(octaves as i32 - 1);
    if frequency > MAX_FREQUENCY || top > MAX_FREQUENCY as f64 {
        let key = if frequency > MAX_FREQUENCY {
            "frequency"
        } else {
            "lacunarity"
        };
        return fail(
            p.key(key),
            format!(
                "the top octave's frequency (frequency * lacunarity^(octaves - 1) = {top:e}) must be at most {MAX_FREQUENCY:e} cycles per scene unit"
            ),
        );
    }
    in_range(&p.key("persistence"), persistence, f32::MIN_POSITIVE, 1.0, "in (0, 1]")?;
    Ok(())
}

fn build_density(p: &KeyPath, d: &DensityDesc, base: &Path) -> BuildResult<DensityField> {
    Ok(match d {
        DensityDesc::Constant { value } => {
            let v = finite(&p.key("value"), *value)?;
            if v < 0.0 {
                return fail(p.key("value"), format!("must be >= 0, got {v}"));
            }
            DensityField::Constant(ConstantDensity { value: v })
        }
        DensityDesc::Grid { path } => crate::field::cache_file::load_density_grid(&base.join(path))
            .map_err(|e| (p.key("path"), format!("{e:#}")))?,
        DensityDesc::Vdb {
            path,
            grid,
            translate,
            rotate,
            scale,
            half,
        } => {
            let placement = placement(p, *translate, *rotate, *scale)?;
            let path = base.join(path);
            if *half {
                let g = vdb_import::load_density::<half::f16>(&path, grid, &placement).map_err(|e| vdb_fail(p, e))?;
                DensityField::GridHalf(std::sync::Arc::new(g))
            } else {
                let g = vdb_import::load_density::<f32>(&path, grid, &placement).map_err(|e| vdb_fail(p, e))?;
                DensityField::Grid(std::sync::Arc::new(g))
            }
        }
        DensityDesc::Fbm {
            octaves,
            frequency,
            lacunarity,
            persistence,
            offset,
            scale,
            min,
            max,
            ..
        } => {
            check_noise(p, *octaves, *frequency, *lacunarity, *persistence)?;
            let offset = finite(&p.key("offset"), *offset)?;
            let scale = finite(&p.key("scale"), *scale)?;
            let lo = finite(&p.key("min"), *min)?;
            let hi = finite(&p.key("max"), *max)?;
            if lo < 0.0 {
                return fail(
                    p.key("min"),
                    format!("must be >= 0 (densities are not negative), got {lo}"),
                );
            }
            if hi < lo {
                return fail(p.key("max"), format!("must be >= min ({lo}), got {hi}"));
            }
            let params = d.fbm_params().expect("fbm density has fbm parameters");
            DensityField::Fbm(FbmDensity::new(&params, offset, scale, lo, hi))
        }
    })
}

fn build_colour(p: &KeyPath, c: &ColourDesc, base: &Path) -> BuildResult<ColourField> {
    Ok(match c {
        ColourDesc::Constant { value } => ColourField::Constant(ConstantColour {
            value: unit3(&p.key("value"), *value)?,
        }),
        ColourDesc::Grid { path } => crate::field::cache_file::load_colour_grid(&base.join(path))
            .map_err(|e| (p.key("path"), format!("{e:#}")))?,
        ColourDesc::Vdb {
            path,
            grid,
            translate,
            rotate,
            scale,
            half,
        } => {
            let placement = placement(p, *translate, *rotate, *scale)?;
            let path = base.join(path);
            if *half {
                let g =
                    vdb_import::load_colour::<[half::f16; 3]>(&path, grid, &placement).map_err(|e| vdb_fail(p, e))?;
                ColourField::GridHalf(std::sync::Arc::new(g))
            } else {
                let g = vdb_import::load_colour::<[f32; 3]>(&path, grid, &placement).map_err(|e| vdb_fail(p, e))?;
                ColourField::Grid(std::sync::Arc::new(g))
            }
        }
        ColourDesc::FbmBlend {
            a,
            b,
            octaves,
            frequency,
            lacunarity,
            persistence,
            offset,
            scale,
            ..
        } => {
            check_noise(p, *octaves, *frequency, *lacunarity, *persistence)?;
            let params = c.fbm_params().expect("fbm blend has fbm parameters");
            ColourField::Blend(BlendColour::new(
                &params,
                unit3(&p.key("a"), *a)?,
                unit3(&p.key("b"), *b)?,
                finite(&p.key("offset"), *offset)?,
                finite(&p.key("scale"), *scale)?,
            ))
        }
    })
}

fn placement(p: &KeyPath, translate: [f32; 3], rotate: [f32; 3], scale: f32) -> BuildResult<vdb_import::Placement> {
    let translate = coord3(&p.key("translate"), translate)?;
    let rotate_deg = finite3(&p.key("rotate"), rotate)?;
    let scale = length(&p.key("scale"), scale)?;
    Ok(vdb_import::Placement {
        scale,
        rotate_deg,
        translate,
    })
}

/// A VDB load error on the key it names (`path` or `grid`).
fn vdb_fail(p: &KeyPath, e: vdb_import::LoadError) -> (KeyPath, String) {
    (p.key(e.0), e.1)
}

fn material_index(p: &KeyPath, name: &str, names: &[String]) -> BuildResult<usize> {
    names.iter().position(|n| n == name).ok_or_else(|| {
        let known = if names.is_empty() {
            "none are defined".to_string()
        } else {
            format!("defined: {}", names.join(", "))
        };
        (
            p.key("material"),
            format!("material \"{name}\" is not defined under [materials] ({known})"),
        )
    })
}

fn build_object(
    p: &KeyPath,
    o: &ObjectDesc,
    media: &[Option<Medium>],
    names: &[String],
    base: &Path,
) -> BuildResult<Object> {
    Ok(match o {
        ObjectDesc::Sphere {
            centre,
            radius,
            material,
        } => {
            let centre = coord3(&p.key("centre"), *centre)?;
            let radius = length(&p.key("radius"), *radius)?;
            if (centre.abs() + Vec3::splat(radius)).max_element() > MAX_COORD {
                return fail(
                    p.key("radius"),
                    format!("the sphere must lie within ±{MAX_COORD:e} scene units on every axis (centre {centre}, radius {radius})"),
                );
            }
            let material = material_index(p, material, names)?;
            Object::new(
                Shape::Sphere(Sphere { centre, radius }),
                material,
                media[material].clone(),
            )
        }
        ObjectDesc::Plane {
            point,
            normal,
            material,
        } => {
            let point = coord3(&p.key("point"), *point)?;
            let normal = direction(&p.key("normal"), *normal)?;
            let material = material_index(p, material, names)?;
            if media[material].is_some() {
                return fail(
                    p.key("material"),
                    "a plane is open and cannot hold a translucent medium; use a diffuse material",
                );
            }
            Object::new(Shape::Plane(Plane { point, normal }), material, None)
        }
        ObjectDesc::Mesh {
            path,
            translate,
            rotate,
            scale,
            smooth,
            material,
        } => {
            let material = material_index(p, material, names)?;
            let translucent = media[material].is_some();
            let transform = MeshTransform {
                translate: *translate,
                rotate: *rotate,
                scale: *scale,
            };
            let mesh = build_mesh(p, path, transform, *smooth, translucent, base)?;
            Object::new(Shape::Mesh(mesh), material, media[material].clone())
        }
        // `build` builds volumes itself (they may add a material).
        ObjectDesc::Volume { .. } => return fail(p.clone(), "a volume object must be built by build_volume"),
    })
}
