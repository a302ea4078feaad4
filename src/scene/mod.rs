//! Scenes: the file format ([`desc`]), its validation ([`build`]) and the render-ready
//! [`Scene`] the integrators read.
//!
//! Loading is two-stage (Tungsten's editable vs render-ready split): TOML is parsed into the
//! serde mirror [`desc::SceneDesc`] with every default filled in, then [`build::build`]
//! checks every value and reference and derives the render-time constants. All errors name
//! the file, line and key ([`error::SceneError`]).

pub mod build;
#[cfg(test)]
mod coefficient_tests;
pub mod desc;
pub mod error;
mod mesh_object;
pub mod top_level;
mod volume_object;

use std::sync::Arc;

use glam::Vec3;

use crate::camera::Camera;
use crate::geometry::{Ray, Shape, SurfaceHit};
use crate::integrator::dipole_points::DipoleCloud;
use crate::light::Light;
use crate::medium::light_path::LightPath;
use crate::medium::Material;
use crate::spectrum::Rgb;

pub use build::{load_scene, parse_scene, LoadedScene};

/// The default scene, the paper's set-up; also shipped as `volumes/default.toml`.
pub const DEFAULT_SCENE: &str = include_str!("../../volumes/default.toml");

/// How a march chooses its steps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StepRule {
    /// A fixed number of strata over the segment, whatever its length.
    Count(u32),
    /// A fixed step length in scene units; the number of steps follows the segment length.
    Length(f32),
}

impl StepRule {
    /// The number of strata for a segment of `length`; at least one, at most `cap`.
    #[inline]
    pub fn steps(self, length: f32, cap: u32) -> u32 {
        match self {
            StepRule::Count(n) => n,
            StepRule::Length(h) => ((length / h).ceil() as u32).clamp(1, cap),
        }
    }
}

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
    /// Samples per pixel.
    pub spp: u32,
    /// Image seed.
    pub seed: u64,
    /// Inside light distance model.
    pub light_path: LightPath,
    /// PNG exposure, stops.
    pub exposure: f32,
    /// Radiance of escaping rays.
    pub background: Rgb,
    /// Longest chain of boundary events per camera path.
    pub max_depth: u32,
    /// Early-termination threshold of marches.
    pub min_transmittance: f32,
    /// Irradiance sample points per dipole-lit object.
    pub dipole_points: u32,
    /// Clustering threshold of the dipole octree (node area / distance^2).
    pub dipole_epsilon: f32,
}

/// A shape with its material.
#[derive(Clone, Debug)]
pub struct Object {
    /// The shape, world space.
    pub shape: Shape,
    /// Index into [`Scene::materials`].
    pub material: usize,
}

/// A hit on an object.
#[derive(Clone, Copy, Debug)]
pub struct Hit {
    /// The surface hit.
    pub surface: SurfaceHit,
    /// Index into [`Scene::objects`].
    pub object: usize,
}

/// A render-ready scene.
#[derive(Clone, Debug)]
pub struct Scene {
    /// The camera.
    pub camera: Camera,
    /// Lights.
    pub lights: Vec<Light>,
    /// Materials, referenced by index.
    pub materials: Vec<Material>,
    /// Material names, parallel to `materials`.
    pub material_names: Vec<String>,
    /// Objects.
    pub objects: Vec<Object>,
    /// Settings.
    pub settings: RenderSettings,
    /// Per object: the clustered irradiance samples of its dipole multiple scattering, built
    /// once when the scene is built (`None` unless its material asks for the dipole).
    pub dipoles: Vec<Option<Arc<DipoleCloud>>>,
    /// The object hierarchy over `objects` (rebuild it with [`Scene::rebuild_hierarchy`]
    /// after changing shapes).
    pub top: Arc<top_level::TopLevel>,
}

impl Scene {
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

    /// Rebuilds the object hierarchy from the current shapes.
    pub fn rebuild_hierarchy(&mut self) {
        self.top = Arc::new(top_level::TopLevel::build(&self.objects));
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
            .position(|o| o.shape.contains(p) && self.materials[o.material].translucent().is_some())
    }
}
