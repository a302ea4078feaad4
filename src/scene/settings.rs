//! `[render]`: the integration settings as written ([`RenderDesc`], every default filled
//! in) and their build into the validated [`RenderSettings`]: march step rules, samples,
//! sampler, exposure, background, the dipole's and the caches' resolutions, AOVs.

use serde::{Deserialize, Serialize};

use super::check::{fail, finite, in_range, length, non_negative3, root, BuildResult};
use super::desc::exact;
use super::error::KeyPath;
use super::{CacheGrid, CacheSpec, MsCacheSettings, RenderSettings, StepRule, MAX_STEPS};
use crate::medium::light_path::LightPath;
use crate::sampling::{SamplerKind, ViewSampling};

/// Largest accepted `view_steps * shadow_steps` (march steps per shaded point and light):
/// 1e8, ten thousand times the default 100 x 100, hours per pixel beyond it.
pub const MAX_STEP_PRODUCT: u64 = 100_000_000;
/// Largest accepted number of dipole irradiance points per object.
pub const MAX_DIPOLE_POINTS: u32 = 10_000_000;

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
    /// Camera samples per pixel (jittered, box filter); with `noise_target`, the most a pixel
    /// takes.
    #[serde(default = "default_spp")]
    pub spp: u32,
    /// Adaptive sampling: the relative standard error of its luminance at which a pixel stops
    /// taking samples (0: every pixel takes `spp`; see `progressive`).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub noise_target: f32,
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
    /// of multiple scattering (Jensen and Buhler 2002); absent: derived per object from its
    /// reduced mean free path and area (`integrator::dipole_density`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dipole_points: Option<u32>,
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
    /// The multiple-scattering cache (`multiple_scattering = "cache"`): voxels across each
    /// such object's largest extent.
    #[serde(default = "default_ms_cache_resolution")]
    pub ms_cache_resolution: u32,
    /// The multiple-scattering cache: paths traced from each voxel.
    #[serde(default = "default_ms_cache_paths")]
    pub ms_cache_paths: u32,
    /// The multiple-scattering cache: highest spherical-harmonics band stored.
    #[serde(default = "default_ms_cache_order")]
    pub ms_cache_order: u32,
    /// Optional outputs beside the beauty (see `scene::aov`): any of `Z`, `P`, `N`, `albedo`,
    /// `id`, `lights`, or `all`. Alpha `A` is always written.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub aovs: Vec<String>,
}

fn default_spp() -> u32 {
    4
}
fn is_zero(x: &f32) -> bool {
    *x == 0.0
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
fn default_light_cache_resolution() -> u32 {
    super::DEFAULT_LIGHT_CACHE_RESOLUTION
}
fn default_light_samples() -> u32 {
    super::DEFAULT_LIGHT_SAMPLES
}
fn default_ms_cache_resolution() -> u32 {
    super::DEFAULT_MS_CACHE.resolution
}
fn default_ms_cache_paths() -> u32 {
    super::DEFAULT_MS_CACHE.paths
}
fn default_ms_cache_order() -> u32 {
    super::DEFAULT_MS_CACHE.order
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
            noise_target: 0.0,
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
            dipole_points: None,
            dipole_epsilon: default_dipole_epsilon(),
            light_cache_resolution: default_light_cache_resolution(),
            light_samples: default_light_samples(),
            ms_cache_resolution: default_ms_cache_resolution(),
            ms_cache_paths: default_ms_cache_paths(),
            ms_cache_order: default_ms_cache_order(),
            aovs: Vec::new(),
        }
    }
}

/// A march's rule from its count and length keys (at most one of them).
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
        (None, None) => Ok(StepRule::Auto),
    }
}

/// Validates `[render]`.
pub(super) fn build_settings(r: &RenderDesc) -> BuildResult<RenderSettings> {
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
    if let Some(n) = r.dipole_points.filter(|&n| n == 0 || n > MAX_DIPOLE_POINTS) {
        return fail(
            p.key("dipole_points"),
            format!("must be in [1, {MAX_DIPOLE_POINTS}], got {n}"),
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
        ms_cache: MsCacheSettings {
            resolution: in_set(
                &p,
                "ms_cache_resolution",
                r.ms_cache_resolution,
                super::MS_CACHE_RESOLUTIONS,
            )?,
            paths: in_set(&p, "ms_cache_paths", r.ms_cache_paths, super::MS_CACHE_PATHS)?,
            order: in_set(&p, "ms_cache_order", r.ms_cache_order, super::MS_CACHE_ORDERS)?,
        },
        view,
        shadow,
        spp: r.spp,
        noise_target: in_range(&p.key("noise_target"), r.noise_target, 0.0, 1.0, "in [0, 1]")?,
        seed: r.seed,
        light_path: r.light_path,
        reference_lights: r.reference_lights,
        sampler: r.sampler,
        view_sampling: r.view_sampling,
        exposure: in_range(&p.key("exposure"), r.exposure, -64.0, 64.0, "in [-64, 64] stops")?,
        background: non_negative3(&p.key("background"), r.background)?,
        max_depth: r.max_depth,
        min_transmittance: min_t,
        aovs: super::aov::AovSet::parse(&r.aovs).or_else(|e| fail(p.key("aovs"), e.to_string()))?,
    })
}

/// `n`, the value of key `name` under `p`, when `range` holds it.
fn in_set(p: &KeyPath, name: &str, n: u32, range: std::ops::RangeInclusive<u32>) -> BuildResult<u32> {
    if range.contains(&n) {
        Ok(n)
    } else {
        fail(
            p.key(name),
            format!("must be in [{}, {}], got {n}", range.start(), range.end()),
        )
    }
}

/// The baked caches' grid and precision.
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
