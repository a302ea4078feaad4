//! The multiple-scattering cache step of the prepare stage: for every translucent object whose
//! material says `multiple_scattering = "cache"`, the SH grids of the radiance scattered at
//! least once ([`crate::integrator::ms_cache`]), loaded from the light-cache folder when files
//! with the same key are there, baked otherwise. Unlike a light cache, which a render can do
//! without (it marches instead), this cache is the material's multiple scattering: with
//! `--light-cache off` it is baked in memory and not written.
//!
//! **Bake.** Each voxel's paths take their next-event estimates from the object's light
//! caches (the light-cache step runs first, [`super::light_cache`]), so the cache is keyed by
//! what those depend on, which its key holds.
//!
//! **Key.** The light cache's object key (the object's shape, placement, index, extinction and
//! density; every other object that can block or attenuate light; the march settings; the
//! voxel size) and every light's placement and whole description (emission included: the
//! radiance is baked in), plus what a scattered path depends on and a light cache does not:
//! the scattering coefficient, `g`, the colour field (parameters, or a hash of its grid),
//! `max_depth`, and the cache's settings. A camera is not in it: every frame of a turntable
//! shares the cache.
//!
//! **Files.** `HASH-msK.tcache`, `K` from 0, in the SH light cache's format and checks; one
//! set per object, written as a set (part 0 last) like the SH caches.

use std::path::PathBuf;
use std::sync::Arc;

use super::error::{PrepareError, PrepareResult};
use super::field_cache::{BakeProgress, CacheMode, EXTENSION};
use super::light_cache::{bake_parts, grid_hash, load_or_bake_parts, object_key, voxel_size, Contents, Grids};
use crate::field::grid::bake::BakeStats;
use crate::field::grid::CacheKey;
use crate::field::ColourField;
use crate::integrator::fast::{CachedLight, LightCaches, MsCaches};
use crate::integrator::ms_cache::{evaluation_point, grids_per_light, project_paths, MsCache};
use crate::integrator::ms_walk::Walk;
use crate::integrator::sh_light_cache::ShLightCache;
use crate::medium::MultipleScattering;
use crate::sampling::mix64;
use crate::scene::{MsCacheSettings, Scene};
use crate::with_density;

/// Version of the cache's contents (what a path counts, the layout per light).
pub const MS_FORMAT: u32 = 1;

/// What happened to one object's multiple-scattering cache.
#[derive(Clone, Debug)]
pub struct MsReport {
    /// Object index.
    pub object: usize,
    /// The settings it was baked with.
    pub settings: MsCacheSettings,
    /// Its first file (empty when baked in memory).
    pub path: PathBuf,
    /// Baked now (`None`: loaded).
    pub baked: Option<BakeStats>,
    /// Why an existing set was not used, when it was re-baked.
    pub rebake_reason: Option<String>,
    /// Voxels per axis of the brick table.
    pub dims: [u32; 3],
    /// Allocated bricks.
    pub allocated_bricks: usize,
    /// Bytes in memory (every light's grids and their sum).
    pub memory_bytes: usize,
    /// Bytes on disk.
    pub file_bytes: u64,
}

/// The key of part `part` of the multiple-scattering cache of object `object` at voxel size
/// `h` (module docs).
pub fn ms_key(scene: &Scene, object: usize, h: f32, part: usize) -> CacheKey {
    let mut k = object_key(scene, object, h);
    let s = &scene.settings;
    k.set("cache", "ms")
        .set("ms.format", MS_FORMAT)
        .set("ms.resolution", s.ms_cache.resolution)
        .set("ms.paths", s.ms_cache.paths)
        .set("ms.order", s.ms_cache.order)
        .set("ms.part", part)
        .set("render.max_depth", s.max_depth)
        .set("render.light_cache_resolution", s.light_cache_resolution)
        .set("render.light_samples", s.light_samples)
        .set("render.reference_lights", format!("{:?}", s.reference_lights));
    add_lights(&mut k, scene);
    if let Some(m) = scene.objects()[object].medium() {
        k.set("object.sigma_s", m.sigma_s().to_array()).set("object.g", m.g());
        add_colour(&mut k, m.colour());
    }
    k
}

/// Adds every light of `scene` under `lights<i>.`: its placement and whole description (its
/// emission included), for caches that hold light already delivered (this one and the dipole
/// cloud's powers, [`super::dipole_cache`]).
pub(super) fn add_lights(k: &mut CacheKey, scene: &Scene) {
    for (i, light) in scene.lights.iter().enumerate() {
        let mut sub = CacheKey::default();
        light.add_to_key(&mut sub);
        for (name, v) in sub.params {
            k.params.insert(format!("lights{i}.{name}"), v);
        }
        let identity = scene.light_identities.get(i).map_or("", String::as_str);
        k.set(&format!("lights{i}.description"), identity);
    }
}

/// Adds colour field `c` under `object.`: its parameters when procedural, a hash of its
/// voxels when a grid.
fn add_colour(k: &mut CacheKey, c: &ColourField) {
    let mut sub = CacheKey::default();
    match c {
        ColourField::Constant(v) => {
            sub.set("colour.constant", v.value.to_array());
        }
        ColourField::Blend(_) | ColourField::Texture(_) => {
            c.add_to_key(&mut sub);
        }
        ColourField::Grid(g) => {
            sub.set("colour.grid", grid_hash(g.as_ref()));
        }
        ColourField::GridHalf(g) => {
            sub.set("colour.grid_f16", grid_hash(g.as_ref()));
        }
    }
    for (name, v) in sub.params {
        k.params.insert(format!("object.{name}"), v);
    }
}

/// Loads or bakes the multiple-scattering cache of every object that asks for one (`force`:
/// bake even when matching files exist). Returns one entry per object and a report per cache.
pub fn apply(
    scene: &Scene,
    lights: &LightCaches,
    mode: &CacheMode,
    force: bool,
    progress: BakeProgress,
) -> PrepareResult<(MsCaches, Vec<MsReport>)> {
    let mut caches = Vec::new();
    let mut reports = Vec::new();
    for (i, o) in scene.objects().iter().enumerate() {
        let wants = o.medium().is_some_and(|m| m.multiple() == MultipleScattering::Cache);
        if !wants || scene.lights.is_empty() || o.shape().origin_bounds().is_none() {
            caches.push(None);
            continue;
        }
        let settings = scene.settings.ms_cache;
        let h = voxel_size(settings.resolution, o.shape());
        let parts = scene.lights.len() * grids_per_light(settings.order);
        let keys: Vec<CacheKey> = (0..parts).map(|p| ms_key(scene, i, h, p)).collect();
        let (grids, baked, reason, paths) = match mode {
            CacheMode::Dir(dir) => {
                let paths: Vec<PathBuf> = (0..parts)
                    .map(|p| dir.join(format!("{}-ms{p}.{EXTENSION}", keys[0].hash_hex())))
                    .collect();
                let (g, b, r) =
                    load_or_bake_parts(scene, i, None, h, &paths, &keys, Contents::Sh, force, None, || {
                        bake(scene, i, light_caches(lights, i), h, &keys[0], progress)
                    })?;
                (g, b, r, paths)
            }
            CacheMode::Off => {
                let (g, b) = bake(scene, i, light_caches(lights, i), h, &keys[0], progress)?;
                (g, Some(b), None, Vec::new())
            }
        };
        let per_light = grids_per_light(settings.order);
        let (dims, allocated_bricks) = (grids[0].voxel_dims().to_array(), grids[0].allocated_bricks());
        let mut it = grids.into_iter().map(Arc::new);
        let lights: Vec<ShLightCache> = (0..scene.lights.len())
            .map(|_| ShLightCache::new(it.by_ref().take(per_light).collect(), settings.order))
            .collect();
        let cache = MsCache::new(lights);
        reports.push(MsReport {
            object: i,
            settings,
            path: paths.first().cloned().unwrap_or_default(),
            baked,
            rebake_reason: if baked.is_some() { reason } else { None },
            dims,
            allocated_bricks,
            memory_bytes: cache.memory_bytes(),
            file_bytes: paths
                .iter()
                .map(|p| std::fs::metadata(p).map(|m| m.len()).unwrap_or(0))
                .sum(),
        });
        caches.push(Some(Arc::new(cache)));
    }
    Ok((caches, reports))
}

/// Bakes the cache of object `object` at voxel size `h`: one [`project_paths`] per voxel, at
/// the voxel's point or its nearest neighbour's inside ([`evaluation_point`]).
fn bake(
    scene: &Scene,
    object: usize,
    caches: &[Option<CachedLight>],
    h: f32,
    key0: &CacheKey,
    progress: BakeProgress,
) -> PrepareResult<(Grids, BakeStats)> {
    let o = &scene.objects()[object];
    let m = o.medium().ok_or(PrepareError::NotBakeable(
        "only translucent objects have multiple-scattering caches",
    ))?;
    let settings = scene.settings.ms_cache;
    let parts = scene.lights.len() * grids_per_light(settings.order);
    let shape = o.shape();
    bake_parts(
        scene,
        object,
        h,
        key0,
        parts,
        progress,
        |ctx, x, cut, seed, voxel| match evaluation_point(x, h, |p| shape.contains(p)) {
            Some(p) => {
                let sobol_seed = (mix64(seed ^ voxel) >> 32) as u32;
                with_density!(m.density(), |density| {
                    let walk = Walk {
                        object,
                        m,
                        density,
                        cut,
                        caches,
                    };
                    project_paths(ctx, &walk, p, &settings, sobol_seed)
                })
            }
            None => vec![0.0; 4 * parts],
        },
    )
}

/// Object `object`'s light caches, one per light (empty without).
fn light_caches(lights: &LightCaches, object: usize) -> &[Option<CachedLight>] {
    lights.get(object).map_or(&[], Vec::as_slice)
}
