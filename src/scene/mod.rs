//! Scenes: the file format ([`desc`]), its validation ([`build`]) and the render-ready
//! [`Scene`] the integrators read.
//!
//! Loading is two-stage (Tungsten's editable vs render-ready split): TOML is parsed into the
//! serde mirror [`desc::SceneDesc`] with every default filled in, then [`build::build`]
//! checks every value and reference and derives the render-time constants. All errors name
//! the file, line and key ([`error::SceneError`]).

pub mod animation;
mod animation_check;
pub mod aov;
pub mod build;
pub mod camera;
mod check;
#[cfg(test)]
mod coefficient_tests;
pub mod desc;
pub mod environment_map;
pub mod error;
pub mod fbm_desc;
pub mod field;
pub mod field_file;
pub mod fingerprint;
pub mod guard_rails;
pub mod light;
mod light_placement;
mod load;
pub mod load_error;
pub mod material;
mod mesh_object;
pub mod object;
pub mod object_animation;
mod object_animation_check;
#[cfg(test)]
mod painted_tests;
pub mod reference_lights;
pub mod settings;
pub mod texture_field;
#[cfg(test)]
mod texture_tests;
mod toml_error;
pub(crate) mod top_level;
mod volume_object;

use std::sync::Arc;

use glam::Vec3;

use crate::camera::Camera;
use crate::geometry::{Ray, Shape, SurfaceHit};
use crate::light::Light;
use crate::medium::light_path::LightPath;
use crate::medium::{Material, Medium};
use crate::sampling::{SamplerKind, ViewSampling};
use crate::spectrum::Rgb;

pub use fingerprint::Fingerprint;
pub use load::SceneSource;
pub use load::{load_scene, parse_scene, LoadedScene};
pub use load_error::LoadError;
pub use reference_lights::ReferenceLights;

/// The default scene, the paper's set-up; also shipped as `volumes/default.toml`.
pub const DEFAULT_SCENE: &str = include_str!("../../volumes/default.toml");

/// How a march chooses its steps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StepRule {
    /// A fixed number of strata over the segment, whatever its length.
    Count(u32),
    /// A fixed step length in scene units; the number of steps follows the segment length.
    Length(f32),
    /// Derived per ray from the optical depth of the medium along it (neither key given):
    /// [`crate::integrator::step_density`].
    Auto,
}

/// Largest accepted number of march steps per segment: the bound of a `Count` (checked by the
/// build) and the cap of a `Length` rule over a long segment.
pub const MAX_STEPS: u32 = 1_000_000;

/// What an `Auto` rule gives where no medium is at hand: the fixed default of before.
pub const AUTO_STEPS_WITHOUT_MEDIUM: u32 = 100;

impl StepRule {
    /// The number of strata for a segment of `length`; at least one, at most [`MAX_STEPS`].
    /// `Auto` needs the medium ([`crate::integrator::step_density::view_steps`] and
    /// `shadow_steps`); without one it is [`AUTO_STEPS_WITHOUT_MEDIUM`].
    #[inline]
    pub fn steps(self, length: f32) -> u32 {
        match self {
            StepRule::Count(n) => n,
            StepRule::Auto => AUTO_STEPS_WITHOUT_MEDIUM,
            StepRule::Length(h) => ((length / h).ceil() as u32).clamp(1, MAX_STEPS),
        }
    }
}

/// Default cache resolution: voxels across an object's largest extent.
pub const DEFAULT_CACHE_RESOLUTION: u32 = 192;
/// Accepted cache resolutions (scene key `render.cache_resolution` and the CLI's
/// `--cache-resolution`/`--resolution`).
pub const CACHE_RESOLUTIONS: std::ops::RangeInclusive<u32> = 2..=4096;
/// Accepted cache voxel sizes, scene units (`render.cache_voxel_size`, `--cache-voxel-size`,
/// `--voxel-size`): from the cache format's smallest to the coordinate bound.
pub const CACHE_VOXEL_SIZES: std::ops::RangeInclusive<f32> =
    crate::field::grid::file::MIN_VOXEL_SIZE..=crate::geometry::MAX_COORD;

/// Default light-cache resolution: voxels across an object's largest extent.
pub const DEFAULT_LIGHT_CACHE_RESOLUTION: u32 = 96;
/// Accepted light-cache resolutions.
pub const LIGHT_CACHE_RESOLUTIONS: std::ops::RangeInclusive<u32> = 2..=1024;

/// Default shadow rays per view step (and per shading point) toward each marched area light
/// (`render.light_samples`; see `integrator::single_scatter`).
pub const DEFAULT_LIGHT_SAMPLES: u32 = 1;
/// Accepted `render.light_samples`.
pub const LIGHT_SAMPLES: std::ops::RangeInclusive<u32> = 1..=64;

/// The multiple-scattering cache's settings (`render.ms_cache_*`; see
/// `integrator::ms_cache`): how fine its grid is, how many paths each voxel traces, and the
/// highest spherical-harmonics band it stores.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MsCacheSettings {
    /// Voxels across the object's largest extent.
    pub resolution: u32,
    /// Paths traced from each voxel (Sobol directions over the sphere).
    pub paths: u32,
    /// Highest SH band stored (0 to 3).
    pub order: u32,
}

/// Defaults of [`MsCacheSettings`] (docs/multiple-scattering-cache.md gives the measurements).
pub const DEFAULT_MS_CACHE: MsCacheSettings = MsCacheSettings {
    resolution: 16,
    paths: 256,
    order: 2,
};
/// Accepted `render.ms_cache_resolution`.
pub const MS_CACHE_RESOLUTIONS: std::ops::RangeInclusive<u32> = 2..=256;
/// Accepted `render.ms_cache_paths`.
pub const MS_CACHE_PATHS: std::ops::RangeInclusive<u32> = 1..=65536;
/// Accepted `render.ms_cache_order` (the SH basis's bands, [`crate::medium::sh::MAX_COEFFS`]).
pub const MS_CACHE_ORDERS: std::ops::RangeInclusive<u32> = 0..=3;

/// How fine a baked cache is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CacheGrid {
    /// Voxels across the largest extent of the object.
    Resolution(u32),
    /// Voxel edge length, scene units.
    VoxelSize(f32),
}

/// Baked-cache settings, validated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CacheSpec {
    /// Grid resolution.
    pub grid: CacheGrid,
    /// f16 storage.
    pub half: bool,
}

/// Integration settings, validated.
#[derive(Clone, Debug)]
pub struct RenderSettings {
    /// Baked-cache settings.
    pub cache: CacheSpec,
    /// Steps along refracted view rays.
    pub view: StepRule,
    /// Steps along shadow rays inside media.
    pub shadow: StepRule,
    /// Samples per pixel (the most, under adaptive sampling).
    pub spp: u32,
    /// Adaptive sampling's per-pixel relative error target; 0: off.
    pub noise_target: f32,
    /// Image seed.
    pub seed: u64,
    /// Inside light distance model.
    pub light_path: LightPath,
    /// How the Monte Carlo reference lights scattering points in media.
    pub reference_lights: ReferenceLights,
    /// Where camera samples' values come from.
    pub sampler: SamplerKind,
    /// How view segments place their scattering points.
    pub view_sampling: ViewSampling,
    /// PNG exposure, stops.
    pub exposure: f32,
    /// Radiance of escaping rays.
    pub background: Rgb,
    /// Longest chain of boundary events per camera path.
    pub max_depth: u32,
    /// Early-termination threshold of marches.
    pub min_transmittance: f32,
    /// Irradiance sample points per dipole-lit object (`None`: derived per object,
    /// [`crate::integrator::dipole_density::point_count`]).
    pub dipole_points: Option<u32>,
    /// Clustering threshold of the dipole octree (node area / distance^2).
    pub dipole_epsilon: f32,
    /// Light caches: voxels across each translucent object's largest extent.
    pub light_cache_resolution: u32,
    /// Stratified shadow rays per view step and shading point toward each marched area light.
    pub light_samples: u32,
    /// The multiple-scattering cache of `multiple_scattering = "cache"` materials.
    pub ms_cache: MsCacheSettings,
    /// Optional outputs beside the beauty and alpha.
    pub aovs: aov::AovSet,
}

/// The name of light `i` when the scene gives it none.
pub fn default_light_name(i: usize) -> String {
    format!("light{i}")
}

/// The name of object `i` when the scene gives it none: `objects[<i>]`, its key path in the
/// scene file (stable while the objects before it stay).
pub fn default_object_name(i: usize) -> String {
    format!("objects[{i}]")
}

/// A shape, the material of its boundary, and the medium inside it.
#[derive(Clone, Debug)]
pub struct Object {
    shape: Shape,
    material: usize,
    medium: Option<Medium>,
}

impl Object {
    /// An object of `shape` with material `material` (an index into [`Scene::materials`]) and,
    /// for a translucent material, the `medium` inside it.
    pub fn new(shape: Shape, material: usize, medium: Option<Medium>) -> Self {
        Object {
            shape,
            material,
            medium,
        }
    }

    /// The shape, world space.
    #[inline]
    pub fn shape(&self) -> &Shape {
        &self.shape
    }

    /// Index into [`Scene::materials`].
    #[inline]
    pub fn material(&self) -> usize {
        self.material
    }

    /// The medium inside, for a translucent material.
    #[inline]
    pub fn medium(&self) -> Option<&Medium> {
        self.medium.as_ref()
    }

    /// Replaces the shape (inside [`Scene::edit_objects`], which rebuilds the hierarchy).
    pub fn set_shape(&mut self, shape: Shape) {
        self.shape = shape;
    }

    /// Replaces the medium (inside [`Scene::edit_objects`]).
    pub fn set_medium(&mut self, medium: Option<Medium>) {
        self.medium = medium;
    }

    /// The medium, for the prepare stage to put baked caches in place of procedural fields.
    pub(crate) fn medium_mut(&mut self) -> Option<&mut Medium> {
        self.medium.as_mut()
    }
}

/// A hit on an object.
#[derive(Clone, Copy, Debug)]
pub struct Hit {
    /// The surface hit.
    pub surface: SurfaceHit,
    /// Index into [`Scene::objects`].
    pub object: usize,
}

/// A render-ready scene: validated, its objects and their hierarchy fixed together.
///
/// The object list is private so the hierarchy over it can never go stale: it is built in
/// [`Scene::new`] and rebuilt by [`Scene::edit_objects`], the only way to change shapes.
#[derive(Clone, Debug)]
pub struct Scene {
    /// The camera.
    pub camera: Camera,
    /// Lights.
    pub lights: Vec<Light>,
    /// Materials, referenced by index, one per `[materials.NAME]` of the scene file.
    pub materials: Vec<Material>,
    /// Material names, parallel to `materials`.
    pub material_names: Vec<String>,
    /// Settings.
    pub settings: RenderSettings,
    /// Per light, the light-cache file the scene names for it (`[[lights]] cache`), resolved
    /// against the scene's folder; valid when the scene has one translucent object.
    pub light_cache_files: Vec<Option<std::path::PathBuf>>,
    /// Per light, its name (`[[lights]] name`, unique; empty: see [`Scene::light_name`]).
    pub light_names: Vec<String>,
    /// Per object, its name (`[[objects]] name`, unique; empty: see [`Scene::object_name`]).
    pub object_names: Vec<String>,
    /// Per light, its identity in its description ([`Fingerprint::light`]): what an SH light
    /// cache's key holds of the light's emission. Empty for a scene not built from a file.
    pub light_identities: Vec<String>,
    /// The scene file as it was named (empty for a scene not built from a file): what a
    /// cache baked for it records ([`crate::field::grid::file::Provenance`]).
    pub file: String,
    objects: Vec<Object>,
    top: Arc<top_level::TopLevel>,
}

impl Scene {
    /// A scene from its parts; builds the object hierarchy.
    pub fn new(
        camera: Camera,
        lights: Vec<Light>,
        materials: Vec<Material>,
        material_names: Vec<String>,
        objects: Vec<Object>,
        settings: RenderSettings,
    ) -> Self {
        let top = Arc::new(top_level::TopLevel::build(&objects));
        Scene {
            camera,
            lights,
            materials,
            material_names,
            settings,
            light_cache_files: Vec::new(),
            light_names: Vec::new(),
            object_names: Vec::new(),
            light_identities: Vec::new(),
            file: String::new(),
            objects,
            top,
        }
    }

    /// The radiance a ray of unit direction `d` that leaves the scene sees: the environment
    /// light's in that direction where the scene has one, else `[render] background`.
    #[inline]
    pub fn background(&self, d: glam::Vec3) -> crate::spectrum::Rgb {
        crate::light::background(&self.lights, self.settings.background, d)
    }

    /// The name of light `i`: the scene's `name`, else `light<i>`.
    pub fn light_name(&self, i: usize) -> String {
        self.light_names
            .get(i)
            .cloned()
            .unwrap_or_else(|| default_light_name(i))
    }

    /// The name of object `i`: the scene's `name`, else `objects[i]` (its key path in the
    /// scene file): what Cryptomatte's object mattes hash and the header's
    /// `translucent/objectIds` lists.
    pub fn object_name(&self, i: usize) -> String {
        self.object_names
            .get(i)
            .cloned()
            .unwrap_or_else(|| default_object_name(i))
    }

    /// Object `i` as messages name it: `objects[i]`, and its name where the scene gives one
    /// (`"bunny" (objects[0])`).
    pub fn object_label(&self, i: usize) -> String {
        let name = self.object_name(i);
        if name == default_object_name(i) {
            name
        } else {
            format!("{name:?} (objects[{i}])")
        }
    }

    /// The objects.
    #[inline]
    pub fn objects(&self) -> &[Object] {
        &self.objects
    }

    /// Changes the objects with `f`, then rebuilds the hierarchy over them.
    pub fn edit_objects(&mut self, f: impl FnOnce(&mut Vec<Object>)) {
        f(&mut self.objects);
        self.top = Arc::new(top_level::TopLevel::build(&self.objects));
    }

    /// The media of the objects, for the prepare stage (shapes stay as they are, so the
    /// hierarchy stays valid).
    pub(crate) fn media_mut(&mut self) -> impl Iterator<Item = (usize, &mut Medium)> {
        self.objects
            .iter_mut()
            .enumerate()
            .filter_map(|(i, o)| o.medium_mut().map(|m| (i, m)))
    }

    /// The closest hit on any object with `t_min < t < t_max`, through the object hierarchy.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<Hit> {
        self.top.intersect(&self.objects, ray, t_min, t_max)
    }

    /// The closest hit found by testing every object in turn: the simple reference that the
    /// hierarchy is checked against.
    pub fn intersect_each(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<Hit> {
        let mut best: Option<Hit> = None;
        let mut t_best = t_max;
        for (i, o) in self.objects.iter().enumerate() {
            if let Some(h) = o.shape.intersect(ray, t_min, t_best) {
                t_best = h.t;
                best = Some(Hit { surface: h, object: i });
            }
        }
        best
    }

    /// The material of object `i`.
    #[inline]
    pub fn material_of(&self, object: usize) -> &Material {
        &self.materials[self.objects[object].material]
    }

    /// The object whose medium contains `p`, if any.
    pub fn medium_at(&self, p: Vec3) -> Option<usize> {
        self.objects
            .iter()
            .position(|o| o.medium.is_some() && o.shape.contains(p))
    }
}
