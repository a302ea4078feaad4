//! The light-cache step of the prepare stage: for every light and every translucent object,
//! the grid of what that light delivers to the object's medium ([`crate::integrator::
//! light_cache`]), loaded from the cache folder when a file with the same key is there, baked
//! otherwise (`--light-cache auto|off|DIR`).
//!
//! **Keys.** A light cache's values depend on the light's placement (not its intensity or
//! colour: those are applied at the lookup), on its own object (shape, placement, index of
//! refraction, extinction through the march cut, the density field), on every other object
//! that can block or attenuate the light (shape, placement, opaque or its medium's index,
//! extinction and density), on the shadow-step rule, `light_path`, `min_transmittance` and the
//! grid's voxel size. All of it is in the key; density fields enter by their parameters when
//! procedural and by a hash of their voxels when they are grids (baked caches, imported VDB
//! grids), so a changed seed, a moved occluder or a moved light each give another key and so
//! another file. The colour field does not change extinction and is not in the key. Files are
//! the density cache's format ([`crate::field::grid::file`]): checksum, atomic write, bounded
//! reads; a file that cannot be used is re-baked with the reason.
//!
//! **Baking.** Every voxel of every brick that a lookup inside the object can read marches its
//! own shadow ray (the connection of the fast path, through the baked density grid and the
//! 8-lane kernel) and follows it through the rest of the scene: the baseline method, exactly
//! the renderer's work for one point, so its cost per voxel is one marched light connection.
//! Each voxel's random numbers come from a generator seeded by the key and the voxel, so a
//! bake is the same for any thread count.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{Vec2, Vec3, Vec4};
use xxhash_rust::xxh3::Xxh3;

use super::error::{PrepareError, PrepareResult};
use super::field_cache::{BakeProgress, CacheMode, EXTENSION};
use crate::field::grid::bake::{bake, BakeStats};
use crate::field::grid::file::{read_grid, write_grid, FORMAT_VERSION};
use crate::field::grid::{CacheKey, SparseGrid, Voxel};
use crate::field::DensityField;
use crate::geometry::Shape;
use crate::integrator::fast::LightCaches;
use crate::integrator::light_cache::{voxel_value, LightCache};
use crate::integrator::march::cutoff;
use crate::integrator::Context;
use crate::light::Light;
use crate::sampling::{mix64, Pcg32};
use crate::scene::Scene;
use crate::stats::Stats;
use crate::with_density;

/// What happened to one light cache.
#[derive(Clone, Debug)]
pub struct LightReport {
    /// Object index.
    pub object: usize,
    /// Light index.
    pub light: usize,
    /// The cache file.
    pub path: PathBuf,
    /// Baked now (`None`: loaded from disk).
    pub baked: Option<BakeStats>,
    /// Why an existing file was not used, when it was re-baked.
    pub rebake_reason: Option<String>,
    /// Voxels per axis of the brick table.
    pub dims: [u32; 3],
    /// Allocated bricks.
    pub allocated_bricks: usize,
    /// Bytes in memory.
    pub memory_bytes: usize,
    /// Bytes on disk.
    pub file_bytes: u64,
}

/// The voxel size of light caches on `shape` at `resolution` voxels across.
pub fn voxel_size(resolution: u32, shape: &Shape) -> f32 {
    shape.origin_bounds().map_or(1.0, |b| b.extent().max_element()) / resolution as f32
}

/// A 64-bit hash of a grid's contents (transform, layout and voxels).
fn grid_hash<S: Voxel>(g: &SparseGrid<S>) -> String {
    let mut h = Xxh3::new();
    h.update(format!("{:?}{:?}{:?}", g.transform(), g.index_min(), g.bricks()).as_bytes());
    h.update(bytemuck::cast_slice(g.table()));
    h.update(bytemuck::cast_slice(g.tiles()));
    h.update(bytemuck::cast_slice(g.data()));
    format!("{:016x}", h.digest())
}

/// Adds the parameters of density field `d` under `prefix`.
fn add_density(k: &mut CacheKey, prefix: &str, d: &DensityField) {
    let mut sub = CacheKey::default();
    match d {
        DensityField::Constant(c) => {
            sub.set("density.constant", c.value);
        }
        DensityField::Fbm(_) => {
            d.add_to_key(&mut sub);
        }
        DensityField::Grid(g) => {
            sub.set("density.grid", grid_hash(g.as_ref()));
        }
        DensityField::GridHalf(g) => {
            sub.set("density.grid_f16", grid_hash(g.as_ref()));
        }
    }
    for (name, v) in sub.params {
        k.params.insert(format!("{prefix}.{name}"), v);
    }
}

/// The key of the cache of light `light` over object `object` at voxel size `h`.
pub fn light_key(scene: &Scene, object: usize, light: usize, h: f32) -> CacheKey {
    with_light(object_key(scene, object, h), &scene.lights[light])
}

/// `object_key` with the placement of `light` added.
fn with_light(mut k: CacheKey, light: &Light) -> CacheKey {
    match light {
        Light::Point { position, .. } => k.set("light.type", "point").set("light.position", position.to_array()),
        Light::Directional { to_light, .. } => k
            .set("light.type", "directional")
            .set("light.to_light", to_light.to_array()),
        Light::Sphere { centre, radius, .. } => k
            .set("light.type", "sphere")
            .set("light.position", centre.to_array())
            .set("light.radius", *radius),
        Light::Rect { rect, .. } => k
            .set("light.type", "rect")
            .set("light.position", rect.centre().to_array())
            .set("light.edge_u", rect.edge_u().to_array())
            .set("light.edge_v", rect.edge_v().to_array())
            .set("light.two_sided", rect.two_sided()),
        // The content hash covers the map's texels (after scale), size and rotation, or the
        // constant radiance: a cache over it would hold direction-dependent light.
        Light::Environment(env) => k
            .set("light.type", "environment")
            .set("light.content", format!("{:016x}", env.content_hash())),
    };
    k
}

/// Everything in the key of a light cache over object `object` at voxel size `h` but the
/// light: shared by the caches of all lights, so the density grids are hashed once per object.
fn object_key(scene: &Scene, object: usize, h: f32) -> CacheKey {
    let mut k = CacheKey::default();
    k.set("format.version", FORMAT_VERSION)
        .set("cache", "light")
        .set("grid.voxel_size", h)
        .set("grid.storage", <[f32; 4] as Voxel>::NAME);
    let s = &scene.settings;
    k.set("render.shadow", s.shadow)
        .set("render.light_path", s.light_path)
        .set("render.min_transmittance", s.min_transmittance);
    for (j, o) in scene.objects().iter().enumerate() {
        let prefix = if j == object {
            "object".to_string()
        } else {
            format!("scene.object{j}")
        };
        for (name, v) in o.shape().key_params() {
            // `object.shape`, `object.radius`, ...: under this object's prefix.
            let name = name.strip_prefix("object.").unwrap_or(name);
            k.params.insert(format!("{prefix}.{name}"), v);
        }
        k.set(&format!("{prefix}.origin"), o.shape().object_origin().to_array());
        // A mesh's shape key is its file's geometry; its rotation and scale place it (and
        // its fields) in the world, which a light cache depends on.
        if let Some(linear) = o.shape().field_frame().linear_key() {
            k.params.insert(format!("{prefix}.linear"), linear);
        }
        match o.shape() {
            Shape::Plane(p) => {
                k.set(&format!("{prefix}.normal"), p.normal.to_array());
            }
            Shape::Mesh(m) => {
                k.set(&format!("{prefix}.shading_normals"), m.has_shading_normals());
            }
            _ => {}
        }
        match o.medium() {
            None => {
                k.set(&format!("{prefix}.opaque"), true);
            }
            Some(m) => {
                k.set(&format!("{prefix}.eta"), m.eta())
                    .set(&format!("{prefix}.sigma_t"), m.sigma_t().to_array());
                add_density(&mut k, &prefix, m.density());
            }
        }
    }
    k
}

/// Bakes the cache of light `light` over object `object` at voxel size `h`.
fn bake_one(
    scene: &Scene,
    object: usize,
    light: usize,
    h: f32,
    key: &CacheKey,
    progress: BakeProgress,
) -> PrepareResult<(SparseGrid<[f32; 4]>, BakeStats)> {
    let obj = &scene.objects()[object];
    let m = obj
        .medium()
        .ok_or(PrepareError::NotBakeable("only translucent objects have light caches"))?;
    let shape = obj.shape();
    let bounds = shape
        .origin_bounds()
        .ok_or(PrepareError::NotBakeable("only closed shapes have light caches"))?;
    let origin = shape.object_origin();
    let cut = cutoff(m.sigma_t().min_element(), scene.settings.min_transmittance);
    let seed = u64::from_str_radix(&key.hash_hex()[..16], 16).unwrap_or(0);
    let eval = |p: Vec3| {
        let x = p + origin;
        let Some(ls) = scene.lights[light].sample(x, Vec2::ZERO) else {
            return Vec4::ZERO;
        };
        let bits = mix64(p.x.to_bits() as u64 | (p.y.to_bits() as u64) << 32) ^ p.z.to_bits() as u64;
        let mut rng = Pcg32::new(seed, mix64(bits));
        let mut stats = Stats::default();
        let ctx = &mut Context::new(scene, &mut rng, &mut stats);
        with_density!(m.density(), |d| voxel_value(ctx, object, m, d, cut, x, &ls))
    };
    let needed = |b: &crate::geometry::Aabb| shape.overlaps_box(&b.translated(origin));
    Ok(bake::<[f32; 4]>(&bounds, h, Vec4::ZERO, eval, needed, progress)?)
}

/// Loads or bakes every light cache of `scene` per `mode` (`force`: bake even when a matching
/// file exists). Returns, per object, one cache per light (none for opaque objects and with
/// `CacheMode::Off`), and a report per cache.
pub fn apply(
    scene: &Scene,
    mode: &CacheMode,
    force: bool,
    progress: BakeProgress,
) -> PrepareResult<(LightCaches, Vec<LightReport>)> {
    let mut caches = Vec::new();
    let mut reports = Vec::new();
    let CacheMode::Dir(dir) = mode else {
        return Ok((caches, reports));
    };
    for (i, o) in scene.objects().iter().enumerate() {
        if o.medium().is_none() || o.shape().origin_bounds().is_none() {
            caches.push(Vec::new());
            continue;
        }
        let h = voxel_size(scene.settings.light_cache_resolution, o.shape());
        let mut per_light = Vec::new();
        let shared = object_key(scene, i, h);
        for l in 0..scene.lights.len() {
            // A cache holds light per direction to a delta light; an area light has no one
            // direction, so sphere and rectangle lights are marched (docs/light-cache.md).
            if !scene.lights[l].is_delta() {
                per_light.push(None);
                continue;
            }
            let key = with_light(shared.clone(), &scene.lights[l]);
            let explicit = scene.light_cache_files.get(l).cloned().flatten();
            let (grid, baked, rebake_reason, path) = match explicit {
                // Named in the scene: used as it is (never re-baked by a render); `bake` writes it.
                Some(path) if !force => (load_named(&path, &key, l)?, None, None, path),
                Some(path) => {
                    let (g, b, r) = load_or_bake(scene, i, l, h, &key, &path, true, progress)?;
                    (g, b, r, path)
                }
                None => {
                    let path = dir.join(format!("{}.{EXTENSION}", key.hash_hex()));
                    let (g, b, r) = load_or_bake(scene, i, l, h, &key, &path, force, progress)?;
                    (g, b, r, path)
                }
            };
            reports.push(LightReport {
                object: i,
                light: l,
                file_bytes: std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0),
                path,
                baked,
                rebake_reason,
                dims: grid.voxel_dims().to_array(),
                allocated_bricks: grid.allocated_bricks(),
                memory_bytes: grid.memory_bytes(),
            });
            let bound = o.medium().map_or(1.0, |m| m.density_bound());
            let convex = matches!(o.shape(), Shape::Sphere(_) | Shape::Cuboid(_));
            per_light.push(Some(LightCache::new(Arc::new(grid), bound, convex)));
        }
        caches.push(per_light);
    }
    Ok((caches, reports))
}

type Loaded = (SparseGrid<[f32; 4]>, Option<BakeStats>, Option<String>);

/// Loads the light cache the scene names for light `light`; an unreadable file, or one baked
/// from other parameters, is an error naming the key and the first parameter that differs.
fn load_named(path: &Path, key: &CacheKey, light: usize) -> PrepareResult<SparseGrid<[f32; 4]>> {
    let (g, found) = read_grid::<[f32; 4]>(path).map_err(|source| PrepareError::NamedCache {
        key: format!("lights[{light}].cache"),
        advice: "bake it with `translucent bake`",
        source,
    })?;
    if let Some(why) = key.mismatch(&found) {
        return Err(PrepareError::StaleNamedCache {
            key: format!("lights[{light}].cache"),
            path: path.to_path_buf(),
            why,
            rebake: "",
        });
    }
    Ok(g)
}

#[allow(clippy::too_many_arguments)]
fn load_or_bake(
    scene: &Scene,
    object: usize,
    light: usize,
    h: f32,
    key: &CacheKey,
    path: &Path,
    force: bool,
    progress: BakeProgress,
) -> PrepareResult<Loaded> {
    // One process bakes a key at a time; a second waits and then finds the file.
    let _lock = crate::field::grid::lock::lock_key(path)?;
    let mut reason = None;
    if !force && path.exists() {
        match read_grid::<[f32; 4]>(path) {
            Ok((g, found)) => match key.mismatch(&found) {
                None => return Ok((g, None, None)),
                Some(why) => reason = Some(format!("stale light cache ({why})")),
            },
            Err(e) => reason = Some(crate::error::chain(&e)),
        }
    }
    let (g, stats) = bake_one(scene, object, light, h, key, progress)?;
    write_grid(path, &g, key)?;
    Ok((g, Some(stats), reason))
}
