//! The scene file as written: serde structs one to one with the TOML (unknown keys rejected).
//!
//! Every defaulted key has its default filled in by serde, so serialising a parsed
//! [`SceneDesc`] prints the complete scene (`translucent info`). Nothing here is validated:
//! [`super::build`] checks ranges and references and turns a description into a render-ready
//! [`super::Scene`]. The key-by-key reference with units and ranges is `docs/scene-format.md`.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::field::fbm::FbmParams;
use crate::medium::light_path::LightPath;
use crate::medium::material::MultipleScattering;
use crate::sampling::{SamplerKind, ViewSampling};

/// A whole scene file.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneDesc {
    /// The pinhole camera.
    pub camera: CameraDesc,
    /// Integration settings.
    #[serde(default)]
    pub render: RenderDesc,
    /// Light sources.
    #[serde(default)]
    pub lights: Vec<LightDesc>,
    /// Named materials.
    #[serde(default)]
    pub materials: BTreeMap<String, MaterialDesc>,
    /// Shapes, each naming a material.
    #[serde(default)]
    pub objects: Vec<ObjectDesc>,
}

/// Pinhole camera.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraDesc {
    /// Eye position, world space.
    #[serde(deserialize_with = "exact::deserialize")]
    pub position: [f32; 3],
    /// Point the camera looks at.
    #[serde(default, deserialize_with = "exact::deserialize")]
    pub look_at: [f32; 3],
    /// Up vector (need not be orthogonal to the view direction).
    #[serde(default = "default_up", deserialize_with = "exact::deserialize")]
    pub up: [f32; 3],
    /// Vertical field of view, degrees, in (0, 180).
    #[serde(default = "default_fov")]
    pub fov: f32,
    /// Image width and height in pixels.
    #[serde(default = "default_resolution", deserialize_with = "exact::deserialize")]
    pub resolution: [u32; 2],
    /// Camera animation over frames (`render --frame K`); without one the camera is the same
    /// in every frame.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub animation: Option<CameraAnimationDesc>,
}

/// `[camera.animation]`: how the camera moves from frame to frame (see
/// [`super::animation`] for the interpolation).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum CameraAnimationDesc {
    /// Keyframes, interpolated linearly between neighbours and held before the first and
    /// after the last.
    Keyframes {
        /// `[[camera.animation.keys]]`, in increasing `frame` order.
        keys: Vec<CameraKeyDesc>,
    },
    /// An orbit of `[camera] position` about an axis through `centre`, one turn in `frames`
    /// frames, starting at `first_frame`; `look_at`, `up` and `fov` stay as `[camera]` has them.
    Turntable {
        /// Frames per turn (frame `first_frame + frames` is back at the start).
        frames: u32,
        /// The first frame (the camera as `[camera]` places it).
        #[serde(default = "default_first_frame")]
        first_frame: i64,
        /// The rotation axis (right-handed: counter-clockwise seen from its tip).
        #[serde(default = "default_up", deserialize_with = "exact::deserialize")]
        axis: [f32; 3],
        /// A point on the axis; default: `[camera] look_at`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        centre: Option<[f32; 3]>,
    },
}

/// One keyframe of `[[camera.animation.keys]]`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraKeyDesc {
    /// The frame number.
    pub frame: i64,
    /// Eye position, world space.
    #[serde(deserialize_with = "exact::deserialize")]
    pub position: [f32; 3],
    /// Point looked at; default: `[camera] look_at`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub look_at: Option<[f32; 3]>,
    /// Up vector; default: `[camera] up`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub up: Option<[f32; 3]>,
    /// Vertical field of view, degrees; default: `[camera] fov`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fov: Option<f32>,
}

fn default_first_frame() -> i64 {
    1
}

/// Fixed-size arrays of structs that toml deserialises directly (`[camera]`, `[render]`): its
/// array deserialiser stops after N elements and drops the rest without a word, so
/// `resolution = [8, 4, 3, 4]` rendered at 8 x 4. Reading a `Vec` first sees every element.
/// (Keys inside tagged enums, such as `[[lights]]` and `[materials]`, go through serde's
/// buffered content, which already refuses extra elements.)
mod exact {
    use serde::de::Error;
    use serde::{Deserialize, Deserializer};

    /// `[T; N]` from a sequence of exactly N elements.
    pub fn deserialize<'de, D, T, const N: usize>(d: D) -> Result<[T; N], D::Error>
    where
        D: Deserializer<'de>,
        T: Deserialize<'de>,
    {
        let v = Vec::<T>::deserialize(d)?;
        let n = v.len();
        v.try_into()
            .map_err(|_| D::Error::invalid_length(n, &format!("an array of {N} elements").as_str()))
    }
}

fn default_up() -> [f32; 3] {
    [0.0, 1.0, 0.0]
}
fn default_fov() -> f32 {
    30.0
}
fn default_resolution() -> [u32; 2] {
    [512, 512]
}

/// Integration settings.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RenderDesc {
    /// Steps along each refracted view ray (the paper's 100 "sample points"). Exclusive with
    /// `view_step`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub view_steps: Option<u32>,
    /// Step length along view rays, scene units. Exclusive with `view_steps`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub view_step: Option<f32>,
    /// Steps along each shadow ray inside a medium. Exclusive with `shadow_step`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shadow_steps: Option<u32>,
    /// Step length along shadow rays, scene units. Exclusive with `shadow_steps`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shadow_step: Option<f32>,
    /// Camera samples per pixel (jittered, box filter).
    #[serde(default = "default_spp")]
    pub spp: u32,
    /// Seed of every random number of the image.
    #[serde(default)]
    pub seed: u64,
    /// Inside distance the light travels: `straight` (the paper) or `refracted` (Jensen 2001).
    #[serde(default = "default_light_path")]
    pub light_path: LightPath,
    /// How the Monte Carlo reference lights scattering points in media: `connect` (next-event
    /// estimation through the light connection) or `hit` (only lights its paths hit; see
    /// `scene::reference_lights`).
    #[serde(default)]
    pub reference_lights: super::ReferenceLights,
    /// Where camera samples' values come from: `sobol` (Owen-scrambled Sobol points) or
    /// `independent` (the pixel's PCG32 stream).
    #[serde(default = "default_sampler")]
    pub sampler: SamplerKind,
    /// How view segments place their scattering points: `mis` (view-transmittance strata and
    /// equiangular samples toward point lights) or `transmittance` (the strata alone).
    #[serde(default = "default_view_sampling")]
    pub view_sampling: ViewSampling,
    /// Exposure in stops applied when writing PNG (EXR stays linear and unscaled).
    #[serde(default)]
    pub exposure: f32,
    /// Radiance of rays that leave the scene.
    #[serde(default, deserialize_with = "exact::deserialize")]
    pub background: [f32; 3],
    /// Longest chain of specular boundary events (reflection or refraction) per camera path.
    #[serde(default = "default_max_depth")]
    pub max_depth: u32,
    /// View and shadow marches stop once the transmittance falls below this (bias of at most
    /// this fraction of the remaining contribution).
    #[serde(default = "default_min_transmittance")]
    pub min_transmittance: f32,
    /// Baked caches: voxels across the largest extent of each object. Exclusive with
    /// `cache_voxel_size`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cache_resolution: Option<u32>,
    /// Baked caches: voxel edge length, scene units. Exclusive with `cache_resolution`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cache_voxel_size: Option<f32>,
    /// Baked caches: store voxels as f16 (half the memory, about 3 decimal digits).
    #[serde(default)]
    pub cache_half: bool,
    /// Points sampled on each dipole-lit object's surface for the hierarchical integration
    /// of multiple scattering (Jensen and Buhler 2002).
    #[serde(default = "default_dipole_points")]
    pub dipole_points: u32,
    /// Solid-angle threshold (node area / distance^2) below which an octree node of dipole
    /// points is used as one cluster instead of descending.
    #[serde(default = "default_dipole_epsilon")]
    pub dipole_epsilon: f32,
    /// Light caches: voxels across the largest extent of each translucent object (one grid
    /// per light and object, see `integrator::light_cache`).
    #[serde(default = "default_light_cache_resolution")]
    pub light_cache_resolution: u32,
    /// Shadow rays per view step (and per lit surface point) toward each area light that is
    /// marched, stratified by the sampler, each weighted `1 / light_samples`.
    #[serde(default = "default_light_samples")]
    pub light_samples: u32,
    /// Optional outputs beside the beauty (see `scene::aov`): any of `Z`, `P`, `N`, `albedo`,
    /// `id`, `lights`, or `all`. Alpha `A` is always written.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub aovs: Vec<String>,
}

fn default_spp() -> u32 {
    4
}
fn default_light_path() -> LightPath {
    LightPath::Exact
}
fn default_sampler() -> SamplerKind {
    SamplerKind::Sobol
}
fn default_view_sampling() -> ViewSampling {
    ViewSampling::Mis
}
fn default_max_depth() -> u32 {
    4
}
fn default_min_transmittance() -> f32 {
    1e-4
}
fn default_dipole_points() -> u32 {
    50_000
}
fn default_light_cache_resolution() -> u32 {
    super::DEFAULT_LIGHT_CACHE_RESOLUTION
}
fn default_light_samples() -> u32 {
    super::DEFAULT_LIGHT_SAMPLES
}
fn default_dipole_epsilon() -> f32 {
    0.05
}

impl Default for RenderDesc {
    fn default() -> Self {
        RenderDesc {
            view_steps: None,
            view_step: None,
            shadow_steps: None,
            shadow_step: None,
            spp: default_spp(),
            seed: 0,
            light_path: default_light_path(),
            reference_lights: Default::default(),
            sampler: default_sampler(),
            view_sampling: default_view_sampling(),
            exposure: 0.0,
            background: [0.0; 3],
            max_depth: default_max_depth(),
            min_transmittance: default_min_transmittance(),
            cache_resolution: None,
            cache_voxel_size: None,
            cache_half: false,
            dipole_points: default_dipole_points(),
            dipole_epsilon: default_dipole_epsilon(),
            light_cache_resolution: default_light_cache_resolution(),
            light_samples: default_light_samples(),
            aovs: Vec::new(),
        }
    }
}

/// A light source.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum LightDesc {
    /// Isotropic point light.
    Point {
        /// Position, world space.
        position: [f32; 3],
        /// Radiant intensity, W/sr per channel.
        intensity: [f32; 3],
        /// The light's name: its light-group layer in the EXR (`light_<name>`); unique in the
        /// scene. Default `light<i>` (its index in `[[lights]]`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        name: Option<String>,
        /// A light-cache file for this light over the scene's translucent object (relative to
        /// the scene file's folder): `render` reads it, checking its key, and `bake` writes it.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        cache: Option<String>,
    },
    /// Distant light.
    Directional {
        /// Direction the light travels (from the light toward the scene).
        direction: [f32; 3],
        /// Irradiance on a surface facing the light, W/m^2 per channel.
        irradiance: [f32; 3],
        /// The light's name (see `Point`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        name: Option<String>,
        /// A light-cache file for this light over the scene's translucent object (see `Point`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        cache: Option<String>,
    },
    /// A sphere emitting uniform radiance outward from its surface (no `cache` key: SH-cached
    /// or marched, by the rule of `integrator::sh_light_cache`). Exactly one of `radiance` and `power`.
    Sphere {
        /// Centre, world space.
        position: [f32; 3],
        /// Radius, scene units (> 0).
        radius: f32,
        /// Emitted radiance, W/(sr scene unit^2) per channel.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        radiance: Option<[f32; 3]>,
        /// Emitted power, W per channel: radiance `power / (4 pi^2 radius^2)`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        power: Option<[f32; 3]>,
        /// The light's name (see `Point`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        name: Option<String>,
    },
    /// A rectangle emitting uniform radiance from one side (the side its normal
    /// `edge_u x edge_v` points to) or both (no `cache` key: SH-cached or marched). Exactly one of
    /// `radiance` and `power`. `type = "rectangle"` is accepted too.
    #[serde(alias = "rectangle")]
    Rect {
        /// Centre, world space: the rectangle spans `position + s edge_u + t edge_v`,
        /// `s, t` in [-1/2, 1/2].
        position: [f32; 3],
        /// First edge vector, scene units (non-zero; its length is the edge's).
        edge_u: [f32; 3],
        /// Second edge vector, scene units (non-zero, perpendicular to `edge_u`).
        edge_v: [f32; 3],
        /// Whether both sides emit (default: only the side `edge_u x edge_v` points to).
        #[serde(default)]
        two_sided: bool,
        /// Emitted radiance, W/(sr scene unit^2) per channel.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        radiance: Option<[f32; 3]>,
        /// Emitted power, W per channel: radiance `power / (pi A)` one-sided,
        /// `power / (2 pi A)` two-sided (`A = |edge_u| |edge_v|`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        power: Option<[f32; 3]>,
        /// The light's name (see `Point`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        name: Option<String>,
    },
    /// Radiance from infinitely far away (at most one per scene; no `cache` key: SH-cached or
    /// marched). Exactly one of `radiance` and `map`. See [`crate::light::environment`] for
    /// the lat-long convention.
    Environment {
        /// Constant radiance, W/(sr scene unit^2) per channel.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        radiance: Option<[f32; 3]>,
        /// A latitude-longitude EXR map of linear radiance (its `R`, `G`, `B`), relative to the
        /// scene file's folder.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        map: Option<String>,
        /// Intensity multiplier, >= 0.
        #[serde(default = "default_scale")]
        scale: f32,
        /// Degrees about the world +Y axis, counter-clockwise seen from above; or `[x, y, z]`,
        /// degrees about world X, then Y, then Z.
        #[serde(default)]
        rotation: RotationDesc,
        /// The light's name (see `Point`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        name: Option<String>,
    },
}

fn default_scale() -> f32 {
    1.0
}

/// An environment's rotation: one angle about +Y, or three about X, then Y, then Z (degrees).
#[derive(Clone, Copy, Debug, Serialize)]
#[serde(untagged)]
pub enum RotationDesc {
    /// Degrees about the world +Y axis (right-handed: counter-clockwise seen from above).
    AboutUp(f32),
    /// Degrees about world X, then Y, then Z (`R = R_z R_y R_x`).
    Euler([f32; 3]),
}

impl Default for RotationDesc {
    fn default() -> Self {
        RotationDesc::AboutUp(0.0)
    }
}

impl<'de> Deserialize<'de> for RotationDesc {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        /// The same shapes, for serde's untagged matching; its error names neither.
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Raw {
            AboutUp(f32),
            Euler([f32; 3]),
        }
        match Raw::deserialize(d) {
            Ok(Raw::AboutUp(y)) => Ok(RotationDesc::AboutUp(y)),
            Ok(Raw::Euler(a)) => Ok(RotationDesc::Euler(a)),
            Err(_) => Err(serde::de::Error::custom(
                "`rotation` must be a number (degrees about +Y) or [x, y, z] (degrees about X, then Y, then Z)",
            )),
        }
    }
}

impl RotationDesc {
    /// The angles about X, Y and Z, degrees.
    pub fn to_array(self) -> [f32; 3] {
        match self {
            RotationDesc::AboutUp(y) => [0.0, y, 0.0],
            RotationDesc::Euler(a) => a,
        }
    }
}

impl LightDesc {
    /// The name the scene gives this light, if any.
    pub fn name(&self) -> Option<&str> {
        match self {
            LightDesc::Point { name, .. }
            | LightDesc::Directional { name, .. }
            | LightDesc::Sphere { name, .. }
            | LightDesc::Rect { name, .. }
            | LightDesc::Environment { name, .. } => name.as_deref(),
        }
    }

    /// The light-cache file the scene names for this light, if any.
    pub fn cache(&self) -> Option<&str> {
        match self {
            LightDesc::Point { cache, .. } | LightDesc::Directional { cache, .. } => cache.as_deref(),
            LightDesc::Sphere { .. } | LightDesc::Rect { .. } | LightDesc::Environment { .. } => None,
        }
    }
}

/// A material.
// Parsed once per scene file; boxing the large variant would only complicate the serde mirror.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum MaterialDesc {
    /// A participating medium behind a dielectric boundary.
    Translucent(TranslucentDesc),
    /// Opaque Lambertian surface.
    Diffuse {
        /// Reflectance per channel, [0, 1].
        albedo: [f32; 3],
    },
}

/// A translucent medium: coefficients, phase function, boundary and fields.
///
/// The coefficients come one of four ways: `sigma_a` + `sigma_s`; `sigma_t` + `albedo`; a
/// measured `preset` with its `preset_scale`; or the look, `diffuse_reflectance` +
/// `mean_free_path`, inverted through the dipole (see [`crate::medium::dipole`]), or through the
/// table with `multiple_scattering = "tabulated"` ([`crate::medium::tabulated_profile`]).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TranslucentDesc {
    /// A row of Jensen et al. 2001 table 1 by name (`skin1`, `marble`, ...; see
    /// [`crate::medium::presets`]), in mm^-1; needs `preset_scale`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub preset: Option<String>,
    /// Millimetres per scene unit for `preset` (1000 for a scene in metres), > 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub preset_scale: Option<f32>,
    /// Total diffuse reflectance per channel, [0, 1) (with `mean_free_path`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diffuse_reflectance: Option<[f32; 3]>,
    /// Diffuse mean free path `1 / sigma_tr`, scene units, one number or one per channel (with
    /// `diffuse_reflectance`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mean_free_path: Option<OneOrThree>,
    /// Absorption coefficient per channel, inverse scene units (with `sigma_s`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sigma_a: Option<[f32; 3]>,
    /// Scattering coefficient per channel, inverse scene units (with `sigma_a`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sigma_s: Option<[f32; 3]>,
    /// Extinction coefficient per channel, inverse scene units (with `albedo`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sigma_t: Option<[f32; 3]>,
    /// Single-scattering albedo sigma_s / sigma_t per channel (with `sigma_t`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub albedo: Option<[f32; 3]>,
    /// Henyey-Greenstein asymmetry, (-1, 1); > 0 scatters forward (pbrt convention).
    #[serde(default)]
    pub g: f32,
    /// Index of refraction inside over outside, > 0. Default 1.3, or the preset's index.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eta: Option<f32>,
    /// Perceptual GGX roughness of the boundary's specular reflection, [0, 1].
    #[serde(default = "default_roughness")]
    pub roughness: f32,
    /// Density multiplier field.
    #[serde(default)]
    pub density: DensityDesc,
    /// Colour (scattering albedo tint) field.
    #[serde(default, alias = "color")]
    pub colour: ColourDesc,
    /// The multiple-scattering term: `none` (single scattering only), `dipole` or `tabulated`
    /// (the Monte Carlo profile of [`crate::medium::profile_table`]; `eta` 1, 1.3 or 1.5).
    #[serde(default)]
    pub multiple_scattering: MultipleScattering,
}

/// Index of refraction of a translucent material that gives none and uses no preset.
pub const DEFAULT_ETA: f32 = 1.3;

/// One number for all channels, or one per channel.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
#[serde(untagged)]
pub enum OneOrThree {
    /// The same value in every channel.
    One(f32),
    /// Red, green, blue.
    Three([f32; 3]),
}

impl OneOrThree {
    /// The per-channel values.
    pub fn to_array(self) -> [f32; 3] {
        match self {
            OneOrThree::One(v) => [v; 3],
            OneOrThree::Three(v) => v,
        }
    }
}

fn default_roughness() -> f32 {
    0.3
}

/// A density field.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum DensityDesc {
    /// Homogeneous.
    Constant {
        /// The density, >= 0.
        #[serde(default = "one")]
        value: f32,
    },
    /// `clamp(offset + scale * fbm(p), min, max)`.
    Fbm {
        /// fbm octaves, 1 to 16.
        #[serde(default = "crate::field::fbm::default_octaves")]
        octaves: u32,
        /// fbm base frequency, cycles per object-space unit (a mesh's: per model-file unit), > 0.
        #[serde(default = "crate::field::fbm::default_frequency")]
        frequency: f32,
        /// fbm frequency multiplier between octaves, > 0.
        #[serde(default = "crate::field::fbm::default_lacunarity")]
        lacunarity: f32,
        /// fbm amplitude multiplier between octaves, (0, 1].
        #[serde(default = "crate::field::fbm::default_persistence")]
        persistence: f32,
        /// Noise seed.
        #[serde(default)]
        seed: u32,
        /// Added after scaling.
        #[serde(default = "half")]
        offset: f32,
        /// Multiplies the raw fbm value (about [-1, 1]).
        #[serde(default = "half")]
        scale: f32,
        /// Lower clamp, >= 0.
        #[serde(default)]
        min: f32,
        /// Upper clamp, >= min.
        #[serde(default = "one")]
        max: f32,
        /// A baked cache file to render from; it must have been baked from exactly these
        /// parameters (its key is checked). Relative to the scene file's folder.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        cache: Option<String>,
    },
    /// A cache file (`translucent bake`) used as the field itself, without a key check.
    Grid {
        /// Path of the `.tcache` file, relative to the scene file's folder.
        path: String,
    },
    /// A float grid of an OpenVDB file, converted at load into a sparse grid.
    Vdb {
        /// Path of the `.vdb` file, relative to the scene file's folder.
        path: String,
        /// Name of the float grid.
        #[serde(default = "density_grid_name")]
        grid: String,
        /// Object-space offset of the file's world origin, scene units (after `rotate`).
        #[serde(default)]
        translate: [f32; 3],
        /// Rotation of the file's world about x, then y, then z, degrees (after `scale`).
        #[serde(default)]
        rotate: [f32; 3],
        /// Uniform scale of the file's world coordinates into object space, > 0.
        #[serde(default = "one")]
        scale: f32,
        /// Store the loaded grid's voxels as f16 instead of f32: half the memory, values
        /// rounded to 11 significant bits (relative error <= 2^-11, as f16 caches).
        #[serde(default)]
        half: bool,
    },
}

/// The noise parameters of an fbm-driven field, gathered from its flat keys.
macro_rules! fbm_params {
    ($octaves:expr, $frequency:expr, $lacunarity:expr, $persistence:expr, $seed:expr) => {
        FbmParams {
            octaves: *$octaves,
            frequency: *$frequency,
            lacunarity: *$lacunarity,
            persistence: *$persistence,
            seed: *$seed,
        }
    };
}

impl DensityDesc {
    /// The fbm parameters, for an fbm density.
    pub fn fbm_params(&self) -> Option<FbmParams> {
        match self {
            DensityDesc::Fbm {
                octaves,
                frequency,
                lacunarity,
                persistence,
                seed,
                ..
            } => Some(fbm_params!(octaves, frequency, lacunarity, persistence, seed)),
            _ => None,
        }
    }
}

impl ColourDesc {
    /// The fbm parameters, for an fbm blend.
    pub fn fbm_params(&self) -> Option<FbmParams> {
        match self {
            ColourDesc::FbmBlend {
                octaves,
                frequency,
                lacunarity,
                persistence,
                seed,
                ..
            } => Some(fbm_params!(octaves, frequency, lacunarity, persistence, seed)),
            _ => None,
        }
    }
}

impl Default for DensityDesc {
    fn default() -> Self {
        DensityDesc::Constant { value: 1.0 }
    }
}

/// A colour field.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum ColourDesc {
    /// One colour.
    Constant {
        /// The colour, [0, 1] per channel.
        #[serde(default = "white")]
        value: [f32; 3],
    },
    /// `lerp(a, b, clamp(offset + scale * fbm(p), 0, 1))`.
    FbmBlend {
        /// Colour at t = 0.
        a: [f32; 3],
        /// Colour at t = 1.
        b: [f32; 3],
        /// fbm octaves, 1 to 16.
        #[serde(default = "crate::field::fbm::default_octaves")]
        octaves: u32,
        /// fbm base frequency, cycles per object-space unit (a mesh's: per model-file unit), > 0.
        #[serde(default = "crate::field::fbm::default_frequency")]
        frequency: f32,
        /// fbm frequency multiplier between octaves, > 0.
        #[serde(default = "crate::field::fbm::default_lacunarity")]
        lacunarity: f32,
        /// fbm amplitude multiplier between octaves, (0, 1].
        #[serde(default = "crate::field::fbm::default_persistence")]
        persistence: f32,
        /// Noise seed.
        #[serde(default)]
        seed: u32,
        /// Added after scaling.
        #[serde(default = "half")]
        offset: f32,
        /// Multiplies the raw fbm value.
        #[serde(default = "half")]
        scale: f32,
        /// A baked cache file to render from (key checked), relative to the scene's folder.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        cache: Option<String>,
    },
    /// A cache file (`translucent bake`) used as the field itself, without a key check.
    Grid {
        /// Path of the `.tcache` file, relative to the scene file's folder.
        path: String,
    },
    /// A vec3s grid of an OpenVDB file, converted at load into a sparse grid.
    Vdb {
        /// Path of the `.vdb` file, relative to the scene file's folder.
        path: String,
        /// Name of the vec3s grid.
        #[serde(default = "colour_grid_name")]
        grid: String,
        /// Object-space offset of the file's world origin, scene units (after `rotate`).
        #[serde(default)]
        translate: [f32; 3],
        /// Rotation of the file's world about x, then y, then z, degrees (after `scale`).
        #[serde(default)]
        rotate: [f32; 3],
        /// Uniform scale of the file's world coordinates into object space, > 0.
        #[serde(default = "one")]
        scale: f32,
        /// Store the loaded grid's voxels as f16 instead of f32: half the memory, values
        /// rounded to 11 significant bits (relative error <= 2^-11, as f16 caches).
        #[serde(default)]
        half: bool,
    },
}

impl Default for ColourDesc {
    fn default() -> Self {
        ColourDesc::Constant { value: white() }
    }
}

fn density_grid_name() -> String {
    "density".into()
}
fn colour_grid_name() -> String {
    "color".into()
}
fn one() -> f32 {
    1.0
}
fn half() -> f32 {
    0.5
}
fn white() -> [f32; 3] {
    [1.0; 3]
}

/// A shape with a material.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum ObjectDesc {
    /// Analytic sphere.
    Sphere {
        /// Centre, world space.
        #[serde(default, alias = "center")]
        centre: [f32; 3],
        /// Radius, scene units, > 0.
        #[serde(default = "one")]
        radius: f32,
        /// Name of an entry of `[materials]`.
        material: String,
    },
    /// Infinite plane (opaque materials only).
    Plane {
        /// A point on the plane.
        point: [f32; 3],
        /// Normal (normalised at load).
        normal: [f32; 3],
        /// Name of an entry of `[materials]`.
        material: String,
    },
    /// Triangle mesh from a Wavefront OBJ or Stanford PLY file.
    /// `world = T(translate) Rz Ry Rx S(scale) p`: scale first, then rotate about x, then y,
    /// then z, then translate.
    Mesh {
        /// OBJ file, or PLY file when it ends in `.ply`; a relative path resolves against the
        /// scene file's folder.
        path: String,
        /// Translation, world units; also the origin of the object's field space.
        #[serde(default)]
        translate: [f32; 3],
        /// Rotation about the x, y and z axes, degrees, applied in that order.
        #[serde(default)]
        rotate: [f32; 3],
        /// Scale: one number (uniform) or `[x, y, z]`, applied before the rotation, non-zero.
        #[serde(default)]
        scale: ScaleDesc,
        /// Shading normals: absent, the file's `vn` if it has them, else flat; `true`, the
        /// file's, else area-weighted vertex normals computed at load; `false`, always flat.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        smooth: Option<bool>,
        /// Name of an entry of `[materials]`; a translucent one needs a closed mesh.
        material: String,
    },
    /// A grid medium on its own: an axis-aligned box around the support of the material's
    /// density grid (`type = "vdb"` or `"grid"`), with index of refraction 1 unless the
    /// material gives `eta`.
    Volume {
        /// World position of the grid's object-space origin, scene units.
        #[serde(default)]
        translate: [f32; 3],
        /// Name of a translucent entry of `[materials]` with a grid density.
        material: String,
    },
}

/// A uniform or per-axis scale factor.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum ScaleDesc {
    /// The same factor on every axis.
    Uniform(f32),
    /// One factor per axis.
    PerAxis([f32; 3]),
}

impl Default for ScaleDesc {
    fn default() -> Self {
        ScaleDesc::Uniform(1.0)
    }
}

impl ScaleDesc {
    /// The per-axis factors.
    pub fn per_axis(self) -> [f32; 3] {
        match self {
            ScaleDesc::Uniform(s) => [s; 3],
            ScaleDesc::PerAxis(v) => v,
        }
    }
}
