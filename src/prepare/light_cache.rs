//! The light-cache step of the prepare stage: for every light and every translucent object,
//! the grid of what that light delivers to the object's medium ([`crate::integrator::
//! light_cache`]), loaded from the cache folder when a file with the same key is there, baked
//! otherwise (`--light-cache auto|off|DIR`).
//!
//! **Keys.** A light cache's values depend on the light's placement (not its intensity or
//! colour: those are applied at the lookup), on its own object (shape, placement, index of
//! refraction, extinction through the march cut, the density field), on every other object
//! that can block or attenuate the light (shape, placement, opaque or its medium's index,
//! extinction and density; a mesh's shading normals, which set the Fresnel factor of a shadow
//! ray's crossing), on the shadow-step rule, `light_path`, `min_transmittance` and the
//! grid's voxel size. All of it is in the key; density fields enter by their parameters when
//! procedural and by a hash of their voxels when they are grids (baked caches, imported VDB
//! grids), so a changed seed, a moved occluder or a moved light each give another key and so
//! another file. The colour field does not change extinction and is not in the key. Files are
//! the density cache's format ([`crate::field::grid::file`]): checksum, atomic write, bounded
//! reads. A file is used only when its key matches and its contents are what that key gives
//! (the layout of a bake over the object at the key's voxel size, transmission factors in
//! [0, 1]: `unusable`); otherwise it is re-baked with the reason (auto mode) or refused (a
//! file the scene names).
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
use crate::field::grid::bake::{bake, check_layout, BakeStats};
use crate::field::grid::file::{read_grid, write_grid_for, Provenance, KEY_FORMAT_VERSION};
use crate::field::grid::{CacheKey, SparseGrid, Voxel};
use crate::field::DensityField;
use crate::geometry::Shape;
use crate::integrator::exact_light_cache::exact_voxel_value;
use crate::integrator::exact_light_cache::RoughCache;
use crate::integrator::fast::{CachedLight, LightCaches};
use crate::integrator::light_cache::{voxel_value, LightCache};
use crate::integrator::march::cutoff;
use crate::integrator::sh_light_cache::{self, ShChoice, ShLightCache, ShSettings};
use crate::integrator::Context;
use crate::light::Light;
use crate::sampling::{mix64, Pcg32};
use crate::scene::Scene;
use crate::spectrum::Rgb;
use crate::stats::Stats;
use crate::with_density;

/// What serves one light over one object.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightCacheKind {
    /// A delta light's `(D, B)` grid.
    Delta,
    /// An SH light cache of `grids` files (the report's `path` is the first, the others differ
    /// in the part index `-shK`), chosen by the rule's `choice`.
    Sh {
        /// The settings it was baked with.
        settings: ShSettings,
        /// The rule's figures.
        choice: ShChoice,
    },
    /// No cache: the light is marched with `light_samples` shadow rays, because the SH
    /// truncation error the rule predicts is too large (or it cannot be assessed: `None`).
    Marched {
        /// The rule's figures.
        choice: Option<ShChoice>,
    },
    /// No cache: the light reaches a refractive boundary's medium by the exact connection
    /// (`light_path = "exact"`, `eta != 1`), which this kind of light cache does not store;
    /// marched.
    MarchedExact,
    /// No cache: an area or environment light reaches the medium through a rough refractive
    /// boundary (`roughness > 0`, [`crate::integrator::rough_connection`]), whose spread
    /// transmission lobe the SH cache does not store (a cache of the smooth connection would be
    /// wrong there); marched. (A delta light there has the exact cache with the lobe's share of
    /// each path's transmission, or the lobe integrated per voxel,
    /// [`crate::integrator::exact_light_cache::RoughCache`].)
    MarchedRough,
    /// No cache: the delta or SH cache was baked (and kept on disk), but more than
    /// [`MAX_FLAGGED_FRACTION`] of its cells are above the interpolation error bound
    /// ([`crate::integrator::cell_error`]), so its lookups would mostly compute the connection
    /// anyway; marched.
    MarchedFlagged {
        /// The flagged cells' share of the allocated voxels.
        fraction: f32,
    },
}

/// The share of a delta or SH light cache's cells above the interpolation error bound beyond
/// which the light is marched instead: there a lookup computes the connection in most cells (a
/// march, or the exact paths), so the cache saves less than half of the work it cannot
/// vouch for, and the lookup's own reads are added to it. The share is of the cells a lookup
/// reaches (a corner inside the object, [`LightReport::reached_cells`]), not of every allocated
/// voxel: cells wholly outside are never read (an SH cache of a constant environment flagged
/// 65 % of its voxels, 20 % of those inside the sphere).
pub const MAX_FLAGGED_FRACTION: f32 = 0.5;

/// The delta light cache over object `o` from its `(D, B)` grid: the medium's extinction and
/// density bound, and whether the shape is convex.
pub(super) fn delta_cache(o: &crate::scene::Object, grid: Arc<SparseGrid<[f32; 4]>>) -> LightCache {
    let m = o.medium();
    LightCache::new(
        grid,
        m.map_or(Rgb::ZERO, |m| m.sigma_t()),
        m.map_or(1.0, |m| m.density_bound()),
        matches!(o.shape(), Shape::Sphere(_) | Shape::Cuboid(_)),
    )
}

/// `cache` (over object `o`) with its flagged cells counted into `report`, or no cache and a
/// marched report where more than [`MAX_FLAGGED_FRACTION`] of the cells lookups reach are
/// flagged.
fn keep_unless_flagged(
    o: &crate::scene::Object,
    cache: LightCache,
    mut report: LightReport,
) -> (Option<CachedLight>, LightReport) {
    (report.flagged_cells, report.reached_cells) = reached(o, cache.flags(), cache.grid());
    report.memory_bytes += cache.flags().memory_bytes();
    if let Some(fraction) = mostly_flagged(&report) {
        report.kind = LightCacheKind::MarchedFlagged { fraction };
        return (None, report);
    }
    (Some(CachedLight::Delta(cache)), report)
}

/// What happened to one light cache (or, for a marched light, why there is none).
#[derive(Clone, Debug)]
pub struct LightReport {
    /// Object index.
    pub object: usize,
    /// Light index.
    pub light: usize,
    /// Delta, SH or marched.
    pub kind: LightCacheKind,
    /// The cache file (empty for a marched light).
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
    /// Cells of a delta or SH cache that lookups reach and whose estimated interpolation error
    /// exceeds the bound, so that their lookups compute the connection
    /// ([`crate::integrator::cell_error`], [`crate::integrator::sh_cell_error`]); 0 for marched
    /// lights.
    pub flagged_cells: u64,
    /// The cells a lookup inside the object reaches (a corner inside), of which
    /// `flagged_cells` are flagged: the share that decides ([`MAX_FLAGGED_FRACTION`]); 0
    /// where none is flagged.
    pub reached_cells: u64,
}

/// The report of a light that has no cache over object `object`.
fn marched_report(object: usize, light: usize, kind: LightCacheKind) -> LightReport {
    LightReport {
        object,
        light,
        kind,
        path: PathBuf::new(),
        baked: None,
        rebake_reason: None,
        dims: [0; 3],
        allocated_bricks: 0,
        memory_bytes: 0,
        file_bytes: 0,
        flagged_cells: 0,
        reached_cells: 0,
    }
}

/// The voxel size of light caches on `shape` at `resolution` voxels across.
pub fn voxel_size(resolution: u32, shape: &Shape) -> f32 {
    shape.origin_bounds().map_or(1.0, |b| b.extent().max_element()) / resolution as f32
}

/// A 64-bit hash of a grid's contents (transform, layout and voxels).
pub(super) fn grid_hash<S: Voxel>(g: &SparseGrid<S>) -> String {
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
        DensityField::Fbm(_) | DensityField::Texture(_) => {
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

/// What both light-cache bakes (the `(D, B)` grid and the SH grids) need of one object: its
/// medium, shape, object-space bounds and origin, the march cut, and the seed of the key.
struct BakeSetup<'s> {
    m: &'s crate::medium::Medium,
    shape: &'s Shape,
    bounds: crate::geometry::Aabb,
    origin: Vec3,
    cut: f32,
    seed: u64,
}

impl<'s> BakeSetup<'s> {
    fn new(scene: &'s Scene, object: usize, key: &CacheKey) -> PrepareResult<Self> {
        let obj = &scene.objects()[object];
        let m = obj
            .medium()
            .ok_or(PrepareError::NotBakeable("only translucent objects have light caches"))?;
        let shape = obj.shape();
        let bounds = shape
            .origin_bounds()
            .ok_or(PrepareError::NotBakeable("only closed shapes have light caches"))?;
        Ok(BakeSetup {
            m,
            shape,
            bounds,
            origin: shape.object_origin(),
            cut: cutoff(m.sigma_t().min_element(), scene.settings.min_transmittance),
            seed: u64::from_str_radix(&key.hash_hex()[..16], 16).unwrap_or(0),
        })
    }
}

/// The key of the cache of light `light` over object `object` at voxel size `h`.
pub fn light_key(scene: &Scene, object: usize, light: usize, h: f32) -> CacheKey {
    with_light(object_key(scene, object, h), &scene.lights[light])
}

/// `object_key` with the placement of `light` added.
pub(super) fn with_light(mut k: CacheKey, light: &Light) -> CacheKey {
    light.add_to_key(&mut k);
    k
}

/// The key of delta light `light`'s cache under the exact connection over object `object`
/// (`shared` its [`object_key`]): the light's placement and, at a rough boundary, its
/// roughness, on which the lobe's share of each path's transmission depends, and where the lobe
/// is integrated per voxel its quadrature ([`crate::integrator::exact_light_cache::RoughCache`];
/// smooth boundaries keep the keys they had).
pub(super) fn exact_key(scene: &Scene, object: usize, shared: &CacheKey, light: &Light) -> CacheKey {
    let mut key = with_light(shared.clone(), light);
    if let Some(m) = scene.objects()[object]
        .medium()
        .filter(|m| crate::integrator::rough_connection::rough_for(scene, object, m))
    {
        key.set("object.roughness", m.roughness());
        // The lobe integrated per voxel (rougher boundaries): its quadrature decides the values.
        // (Asked of the predicate, not `RoughCache::of`, which tabulates the share `Q`.)
        if crate::integrator::rough_lobe_cache::integrates_the_lobe(
            crate::medium::rough_dielectric::RoughDielectric::of(m),
        ) {
            let q = crate::integrator::rough_lobe_cache::QUADRATURE;
            key.set("light.rough_lobe", format!("{} {} {}", q.points, q.narrow, q.wide));
        }
    }
    key
}

/// Everything in the key of a light cache over object `object` at voxel size `h` but the
/// light: shared by the caches of all lights, so the density grids are hashed once per object.
pub(super) fn object_key(scene: &Scene, object: usize, h: f32) -> CacheKey {
    let mut k = CacheKey::default();
    k.set("format.version", KEY_FORMAT_VERSION)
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
                // The normals themselves, not only whether there are any: they change the
                // Fresnel factor of every shadow ray that crosses the boundary.
                let normals = m
                    .shading_normals_hash()
                    .map_or_else(|| "none".to_string(), |h| format!("{h:016x}"));
                k.set(&format!("{prefix}.shading_normals"), normals);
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
    let BakeSetup {
        m,
        shape,
        bounds,
        origin,
        cut,
        seed,
    } = BakeSetup::new(scene, object, key)?;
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
    apply_with(scene, mode, force, progress, &ShSettings::default())
}

/// [`apply`] with SH light caches made and chosen by `sh` (measurements and tests).
pub fn apply_with(
    scene: &Scene,
    mode: &CacheMode,
    force: bool,
    progress: BakeProgress,
    sh: &ShSettings,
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
        // The SH caches' grid: coarser where `sh.max_resolution` caps it.
        let mut shared_sh: Option<(f32, CacheKey)> = None;
        let exact = o
            .medium()
            .is_some_and(|m| crate::integrator::light_connection::exact_for(scene, i, m));
        let rough = o
            .medium()
            .is_some_and(|m| crate::integrator::rough_connection::rough_for(scene, i, m));
        // A rough boundary's delta lights: the exact cache with the lobe's share of each
        // path's transmission, or with the lobe integrated per voxel on rougher boundaries
        // (`exact_light_cache::RoughCache`), keyed by the roughness.
        let rough_model = o
            .medium()
            .filter(|_| rough)
            .and_then(|m| RoughCache::of(crate::medium::rough_dielectric::RoughDielectric::of(m)));
        for l in 0..scene.lights.len() {
            if rough && !scene.lights[l].is_delta() {
                per_light.push(None);
                reports.push(marched_report(i, l, LightCacheKind::MarchedRough));
                continue;
            }
            if exact && !scene.lights[l].is_delta() {
                per_light.push(None);
                reports.push(marched_report(i, l, LightCacheKind::MarchedExact));
                continue;
            }
            if exact {
                let key = exact_key(scene, i, &shared, &scene.lights[l]);
                let (cache, report) =
                    exact_delta_cache(scene, i, l, h, &key, dir, force, progress, rough_model.as_ref())?;
                let (cache, report) = keep_unless_flagged(&scene.objects()[i], cache, report);
                per_light.push(cache);
                reports.push(report);
                continue;
            }
            // An area light arrives from many directions: an SH cache where its truncation is
            // accurate (the rule of `sh_light_cache::choose`), else marched.
            if !scene.lights[l].is_delta() {
                let (h_sh, shared_sh) = shared_sh.get_or_insert_with(|| {
                    let res = scene.settings.light_cache_resolution.min(sh.max_resolution);
                    let h_sh = voxel_size(res, o.shape());
                    (h_sh, object_key(scene, i, h_sh))
                });
                let (cache, report) = sh_cache(scene, i, l, *h_sh, shared_sh, dir, sh, force, progress)?;
                per_light.push(cache);
                reports.push(report);
                continue;
            }
            let key = with_light(shared.clone(), &scene.lights[l]);
            let explicit = scene.light_cache_files.get(l).cloned().flatten();
            let (grid, baked, rebake_reason, path) = match explicit {
                // Named in the scene: used as it is (never re-baked by a render); `bake` writes it.
                Some(path) if !force => (
                    load_named(scene, i, h, &path, &key, l, Contents::Delta)?,
                    None,
                    None,
                    path,
                ),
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
                kind: LightCacheKind::Delta,
                file_bytes: std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0),
                path,
                baked,
                rebake_reason,
                dims: grid.voxel_dims().to_array(),
                allocated_bricks: grid.allocated_bricks(),
                memory_bytes: grid.memory_bytes(),
                flagged_cells: 0,
                reached_cells: 0,
            });
            let report = reports.pop().expect("pushed above");
            let (cache, report) = keep_unless_flagged(o, delta_cache(o, Arc::new(grid)), report);
            per_light.push(cache);
            reports.push(report);
        }
        caches.push(per_light);
    }
    Ok((caches, reports))
}

type Loaded = (SparseGrid<[f32; 4]>, Option<BakeStats>, Option<String>);

/// Why light-cache grid `g`, read from a file whose stored key is `found`, cannot serve `key`
/// over object `object` at voxel size `h`; `None` when it can. A checksum proves the bytes are
/// the ones written, not that they are the ones this key needs, so besides the key every
/// header field the key determines is checked (the layout of a bake over the object's bounds
/// at `h`, [`check_layout`]) and the values' bounds per channel role: a `(D, B)` grid's
/// transmission factors `B` in [0, 1] (`D`, a signed density integral, only finite), an SH
/// grid's coefficients finite (every grid's values are, [`SparseGrid::new`]).
pub(super) fn unusable(
    scene: &Scene,
    object: usize,
    h: f32,
    key: &CacheKey,
    found: &CacheKey,
    g: &SparseGrid<[f32; 4]>,
    contents: Contents,
) -> Option<String> {
    let what = if contents == Contents::Sh {
        "SH light cache"
    } else {
        "light cache"
    };
    if let Some(why) = key.mismatch(found) {
        return Some(format!("stale {what} ({why})"));
    }
    let bounds = scene.objects()[object].shape().origin_bounds()?;
    let checked = check_layout(g, &bounds, h, Vec4::ZERO).and_then(|()| match contents {
        Contents::Delta => g.check_channels(&[f32::MIN, 0.0, 0.0, 0.0], &[f32::MAX, 1.0, 1.0, 1.0]),
        // The exact connection's `B` holds the ray tube's gain `eta^2 / J`, unbounded above.
        Contents::Exact => g.check_channels(&[f32::MIN, 0.0, 0.0, 0.0], &[f32::MAX; 4]),
        Contents::Directions => g.check_channels(&[-1.0 - 1e-3; 4], &[1.0 + 1e-3; 4]),
        Contents::Sh => Ok(()),
    });
    checked
        .err()
        .map(|e| format!("{what} contents do not match its key ({e})"))
}

/// What a light-cache grid holds, for the value bounds checked on load.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Contents {
    /// The straight connection's `(D, B)`: `B` (Fresnel times visibility) in [0, 1].
    Delta,
    /// The exact connection's `(D, B)` (part 0; part 1 is [`Contents::Directions`]).
    Exact,
    /// The exact connection's weighted unit directions.
    Directions,
    /// SH coefficients: any finite value.
    Sh,
}

impl Contents {
    /// What part `k` of a cache of this kind holds.
    fn part(self, k: usize) -> Contents {
        match (self, k) {
            (Contents::Exact, 1) => Contents::Directions,
            _ => self,
        }
    }
}

/// Loads the light cache the scene names for light `light`; an unreadable file, or one baked
/// from other parameters, is an error naming the key and the first parameter that differs.
fn load_named(
    scene: &Scene,
    object: usize,
    h: f32,
    path: &Path,
    key: &CacheKey,
    light: usize,
    contents: Contents,
) -> PrepareResult<SparseGrid<[f32; 4]>> {
    let (g, found) = read_grid::<[f32; 4]>(path).map_err(|source| PrepareError::NamedCache {
        key: format!("lights[{light}].cache"),
        advice: "bake it with `translucent bake`",
        source,
    })?;
    if let Some(why) = unusable(scene, object, h, key, &found, &g, contents) {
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
            Ok((g, found)) => match unusable(scene, object, h, key, &found, &g, Contents::Delta) {
                None => {
                    super::cache_folder::touch(path);
                    return Ok((g, None, None));
                }
                Some(why) => reason = Some(why),
            },
            Err(e) => reason = Some(crate::error::chain(&e)),
        }
    }
    let (g, stats) = bake_one(scene, object, light, h, key, progress)?;
    write_grid_for(
        path,
        &g,
        key,
        &super::cache_folder::provenance(scene, object, Some(light)),
    )?;
    Ok((g, Some(stats), reason))
}

/// The key of part `part` of the SH cache of `light` over the object of `shared`: the light
/// cache's key with the light's placement, plus everything the baked radiance depends on (the
/// light's whole description, emission and map included: `identity`, its
/// [`crate::scene::Fingerprint::light`], since `L` is baked in), the SH settings and the part.
pub fn sh_key(shared: &CacheKey, light: &Light, identity: &str, settings: &ShSettings, part: usize) -> CacheKey {
    let mut k = with_light(shared.clone(), light);
    k.set("cache", "sh_light")
        .set("sh.format", SH_FORMAT)
        .set("sh.order", settings.order)
        .set("sh.samples", settings.samples)
        .set("sh.part", part)
        .set("light.description", identity);
    k
}

/// Version of the SH cache's layout (coefficient order, channel-major values, grid split).
pub const SH_FORMAT: u32 = 2;

/// The file of part `part` of the SH cache with part-0 key `key0`.
pub(super) fn sh_path(dir: &Path, key0: &CacheKey, part: usize) -> PathBuf {
    dir.join(format!("{}-sh{part}.{EXTENSION}", key0.hash_hex()))
}

/// Loads or bakes the SH cache of light `light` over object `object`, where the rule chooses
/// one; otherwise reports the light as marched.
#[allow(clippy::too_many_arguments)]
fn sh_cache(
    scene: &Scene,
    object: usize,
    light: usize,
    h: f32,
    shared: &CacheKey,
    dir: &Path,
    sh: &ShSettings,
    force: bool,
    progress: BakeProgress,
) -> PrepareResult<(Option<CachedLight>, LightReport)> {
    let choice = sh_light_cache::choose(scene, object, light, sh);
    let empty = |kind| marched_report(object, light, kind);
    let Some(choice) = choice.filter(|c| c.cached) else {
        return Ok((None, empty(LightCacheKind::Marched { choice })));
    };
    let l = &scene.lights[light];
    let identity = scene.light_identities.get(light).ok_or(PrepareError::NotBakeable(
        "an SH light cache is keyed by its light's description, and this scene was not built from one",
    ))?;
    let keys: Vec<CacheKey> = (0..sh.grids()).map(|p| sh_key(shared, l, identity, sh, p)).collect();
    let paths: Vec<PathBuf> = (0..sh.grids()).map(|p| sh_path(dir, &keys[0], p)).collect();
    let (grids, baked, reason) = load_or_bake_parts(
        scene,
        object,
        Some(light),
        h,
        &paths,
        &keys,
        Contents::Sh,
        force,
        None,
        || bake_sh(scene, object, light, h, &keys[0], sh, progress),
    )?;
    let kind = LightCacheKind::Sh { settings: *sh, choice };
    let mut report = parts_report(object, light, kind, &grids, &paths, baked, reason);
    let grids: Vec<_> = grids.into_iter().map(Arc::new).collect();
    let m = scene.objects()[object]
        .medium()
        .ok_or(PrepareError::NotBakeable("only translucent objects have light caches"))?;
    let flags = sh_flags(&grids, sh, m);
    (report.flagged_cells, report.reached_cells) = reached(&scene.objects()[object], &flags, &grids[0]);
    report.memory_bytes += flags.memory_bytes();
    if let Some(fraction) = mostly_flagged(&report) {
        report.kind = LightCacheKind::MarchedFlagged { fraction };
        return Ok((None, report));
    }
    let cache = ShLightCache::new(grids, sh.order).with_flags(flags);
    Ok((Some(CachedLight::Sh(cache)), report))
}

/// The flags of the SH cache `grids` (settings `sh`) over medium `m`: the cells whose
/// estimated interpolation error exceeds `sh.max_cell_error` ([`crate::integrator::sh_cell_error`]).
pub(super) fn sh_flags(
    grids: &[Arc<SparseGrid<[f32; 4]>>],
    sh: &ShSettings,
    m: &crate::medium::Medium,
) -> crate::integrator::cell_error::CellFlags {
    use crate::integrator::sh_cell_error::{sh_cell_flags, ShCellModel};
    if !sh.max_cell_error.is_finite() {
        return Default::default();
    }
    let model = ShCellModel::new(grids, sh.order, m.sigma_t(), m.g());
    sh_cell_flags(grids, &model, sh.max_cell_error)
}

/// The flagged share of `report`'s cache where it is above [`MAX_FLAGGED_FRACTION`].
fn mostly_flagged(report: &LightReport) -> Option<f32> {
    let fraction = report.flagged_cells as f32 / report.reached_cells.max(1) as f32;
    (fraction > MAX_FLAGGED_FRACTION).then_some(fraction)
}

/// `(flagged, reached)`: the cells of a cache over object `o` (flags `flags`, any of its grids
/// `layout`) that a lookup inside the object reaches, and how many of them are flagged
/// ([`crate::integrator::cell_error::CellFlags::reached`]; no flags: none, without testing
/// the shape).
pub(super) fn reached(
    o: &crate::scene::Object,
    flags: &crate::integrator::cell_error::CellFlags,
    layout: &SparseGrid<[f32; 4]>,
) -> (u64, u64) {
    if flags.count() == 0 {
        return (0, 0);
    }
    let origin = o.shape().object_origin();
    flags.reached(layout, |p| o.shape().contains(p + origin))
}

/// A cache in parts (`paths[k]` under `keys[k]`, holding `contents`): every part's lock taken
/// in part order (so two processes cannot deadlock; `cache clean` locks each file by its own
/// name), the parts loaded unless `force`, else baked by `bake` and written as a set. Files
/// the scene names for light `named` are never re-baked by a render: the first unusable one is
/// the error. Returns the grids, the bake's figures (`None`: loaded) and why an earlier set was
/// not used.
#[allow(clippy::too_many_arguments)]
pub(super) fn load_or_bake_parts(
    scene: &Scene,
    object: usize,
    light: Option<usize>,
    h: f32,
    paths: &[PathBuf],
    keys: &[CacheKey],
    contents: Contents,
    force: bool,
    named: Option<usize>,
    bake: impl FnOnce() -> PrepareResult<(Grids, BakeStats)>,
) -> PrepareResult<(Grids, Option<BakeStats>, Option<String>)> {
    let _locks = paths
        .iter()
        .map(|p| crate::field::grid::lock::lock_key(p))
        .collect::<Result<Vec<_>, _>>()?;
    let (loaded, reason) = if force {
        (None, None)
    } else {
        load_parts(scene, object, h, paths, keys, contents)
    };
    if let Some(grids) = loaded {
        paths.iter().for_each(|p| super::cache_folder::touch(p));
        return Ok((grids, None, reason));
    }
    if let (Some(light), false) = (named, force) {
        for (k, (path, key)) in paths.iter().zip(keys).enumerate() {
            load_named(scene, object, h, path, key, light, contents.part(k))?;
        }
        unreachable!("load_parts and load_named agree on usable files")
    }
    let (grids, stats) = bake()?;
    write_parts(
        &grids,
        paths,
        keys,
        &super::cache_folder::provenance(scene, object, light),
    )?;
    Ok((grids, Some(stats), reason))
}

/// The report of a cache in parts (`grids` in `paths`, the first named), baked now
/// (`baked`) or loaded, with the reason an earlier file was not used.
fn parts_report(
    object: usize,
    light: usize,
    kind: LightCacheKind,
    grids: &[SparseGrid<[f32; 4]>],
    paths: &[PathBuf],
    baked: Option<BakeStats>,
    reason: Option<String>,
) -> LightReport {
    LightReport {
        dims: grids[0].voxel_dims().to_array(),
        allocated_bricks: grids[0].allocated_bricks(),
        memory_bytes: grids.iter().map(|g| g.memory_bytes()).sum(),
        file_bytes: paths
            .iter()
            .map(|p| std::fs::metadata(p).map(|m| m.len()).unwrap_or(0))
            .sum(),
        path: paths[0].clone(),
        baked,
        rebake_reason: if baked.is_some() { reason } else { None },
        ..marched_report(object, light, kind)
    }
}

/// The grids of a cache in parts.
pub(super) type Grids = Vec<SparseGrid<[f32; 4]>>;

/// Reads the grids of a cache in parts (`paths[k]` under `keys[k]`): all of them, or
/// `None` with the reason the first unusable one gives (`None` too when part 0 is missing).
pub(super) fn load_parts(
    scene: &Scene,
    object: usize,
    h: f32,
    paths: &[PathBuf],
    keys: &[CacheKey],
    contents: Contents,
) -> (Option<Grids>, Option<String>) {
    if !paths[0].exists() {
        return (None, None);
    }
    let mut grids = Vec::new();
    for (k, (path, key)) in paths.iter().zip(keys).enumerate() {
        match read_grid::<[f32; 4]>(path) {
            Ok((g, found)) => match unusable(scene, object, h, key, &found, &g, contents.part(k)) {
                None => grids.push(g),
                Some(why) => return (None, Some(why)),
            },
            Err(e) => return (None, Some(crate::error::chain(&e))),
        }
    }
    (Some(grids), None)
}

/// Loads or bakes the cache of delta light `light` over object `object` under the exact
/// connection: two grids (`(D, B)` and the directions,
/// [`crate::integrator::exact_light_cache`]) in two files, the second named `-dir`. A file
/// the scene names is used as it is, as for the straight cache (an unusable one is an
/// error); `force` bakes it.
#[allow(clippy::too_many_arguments)]
fn exact_delta_cache(
    scene: &Scene,
    object: usize,
    light: usize,
    h: f32,
    key: &CacheKey,
    dir: &Path,
    force: bool,
    progress: BakeProgress,
    rough: Option<&RoughCache>,
) -> PrepareResult<(LightCache, LightReport)> {
    let mut dir_key = key.clone();
    dir_key.set("light.cache_part", "directions");
    let explicit = scene.light_cache_files.get(light).cloned().flatten();
    let first = explicit
        .clone()
        .unwrap_or_else(|| dir.join(format!("{}.{EXTENSION}", key.hash_hex())));
    let second = first.with_file_name(format!(
        "{}-dir.{EXTENSION}",
        first.file_stem().map(|s| s.to_string_lossy()).unwrap_or_default()
    ));
    let (paths, keys) = ([first, second], [key.clone(), dir_key]);
    let named = explicit.is_some().then_some(light);
    let (grids, baked, reason) = load_or_bake_parts(
        scene,
        object,
        Some(light),
        h,
        &paths,
        &keys,
        Contents::Exact,
        force,
        named,
        || bake_exact(scene, object, light, h, key, progress, rough),
    )?;
    let report = parts_report(object, light, LightCacheKind::Delta, &grids, &paths, baked, reason);
    let mut grids = grids.into_iter().map(Arc::new);
    let values = grids.next().expect("two parts");
    let dirs = grids.next().expect("two parts");
    Ok((
        delta_cache(&scene.objects()[object], values).with_directions(dirs),
        report,
    ))
}

/// Writes the parts of a cache in parts (SH, the exact connection's) as a set: the last part first and part 0, the one a loader
/// looks for, last, so a set without part 0 is never read; when a write fails (a full disk)
/// every part of the set is removed, so no partial set is left to fill the disk and trip the
/// renders that follow (issue 25, item 12).
fn write_parts(
    grids: &[SparseGrid<[f32; 4]>],
    paths: &[PathBuf],
    keys: &[CacheKey],
    baked_for: &Provenance,
) -> PrepareResult<()> {
    for ((g, path), key) in grids.iter().zip(paths).zip(keys).rev() {
        if let Err(e) = write_grid_for(path, g, key, baked_for) {
            for p in paths {
                // Only regular files: a part's name may hold what made the write fail.
                if std::fs::symlink_metadata(p).is_ok_and(|m| m.is_file()) {
                    let _ = std::fs::remove_file(p);
                }
            }
            return Err(e.into());
        }
    }
    Ok(())
}

/// Bakes the SH cache of light `light` over object `object` at voxel size `h`: one projection
/// per voxel ([`sh_light_cache::project`]), split into the grids of four channels.
fn bake_sh(
    scene: &Scene,
    object: usize,
    light: usize,
    h: f32,
    key0: &CacheKey,
    sh: &ShSettings,
    progress: BakeProgress,
) -> PrepareResult<(Vec<SparseGrid<[f32; 4]>>, BakeStats)> {
    let m = scene.objects()[object]
        .medium()
        .ok_or(PrepareError::NotBakeable("only translucent objects have light caches"))?;
    bake_parts(
        scene,
        object,
        h,
        key0,
        sh.grids(),
        progress,
        |ctx, x, cut, seed, voxel| {
            let sobol_seed = (mix64(seed ^ voxel) >> 32) as u32;
            with_density!(m.density(), |d| sh_light_cache::project(
                ctx,
                object,
                m,
                d,
                cut,
                x,
                &scene.lights[light],
                sh,
                sobol_seed
            ))
        },
    )
}

/// Bakes the two grids of a delta light's cache under the exact connection
/// ([`crate::integrator::exact_light_cache`]): `(D, B)` and the paths' direction; at a rough
/// boundary with its transmission table `rough`.
fn bake_exact(
    scene: &Scene,
    object: usize,
    light: usize,
    h: f32,
    key0: &CacheKey,
    progress: BakeProgress,
    rough: Option<&RoughCache>,
) -> PrepareResult<(Vec<SparseGrid<[f32; 4]>>, BakeStats)> {
    let m = scene.objects()[object]
        .medium()
        .ok_or(PrepareError::NotBakeable("only translucent objects have light caches"))?;
    let l = &scene.lights[light];
    bake_parts(scene, object, h, key0, 2, progress, |ctx, x, cut, _, _| {
        let Some(ls) = l.sample(x, Vec2::ZERO) else {
            return vec![0.0; 8];
        };
        let (v, w) = with_density!(m.density(), |d| {
            exact_voxel_value(ctx, object, m, d, cut, x, l, &ls, rough)
                .unwrap_or_else(|| (voxel_value(ctx, object, m, d, cut, x, &ls), ls.wi.extend(0.0)))
        });
        let mut out = v.to_array().to_vec();
        out.extend_from_slice(&w.to_array());
        out
    })
}

/// Bakes `parts` four-channel grids over object `object` at voxel size `h` from one
/// evaluation per voxel: `values(ctx, world point, march cut, seed, voxel hash)` returns
/// `4 parts` floats, part `k`'s four at `4 k`. Each voxel has its own generator, so the bake
/// does not depend on threads.
#[allow(clippy::type_complexity)]
pub(super) fn bake_parts(
    scene: &Scene,
    object: usize,
    h: f32,
    key0: &CacheKey,
    parts: usize,
    progress: BakeProgress,
    values: impl Fn(&mut Context, Vec3, f32, u64, u64) -> Vec<f32> + Sync,
) -> PrepareResult<(Vec<SparseGrid<[f32; 4]>>, BakeStats)> {
    use std::collections::HashMap;
    use std::sync::Mutex;
    let BakeSetup {
        shape,
        bounds,
        origin,
        cut,
        seed,
        ..
    } = BakeSetup::new(scene, object, key0)?;
    let bits = |p: Vec3| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()];
    let values = |p: Vec3| -> Vec<f32> {
        let x = p + origin;
        let [a, b, c] = bits(p);
        let voxel = mix64(mix64(a as u64 | (b as u64) << 32) ^ c as u64);
        let mut rng = Pcg32::new(seed, voxel);
        let mut stats = Stats::default();
        let ctx = &mut Context::new(scene, &mut rng, &mut stats);
        values(ctx, x, cut, seed, voxel)
    };
    // The first pass evaluates every voxel and keeps the values; the others read them.
    let memo: Mutex<HashMap<[u32; 3], Vec<f32>>> = Mutex::new(HashMap::new());
    let needed = |b: &crate::geometry::Aabb| shape.overlaps_box(&b.translated(origin));
    let mut grids = Vec::with_capacity(parts);
    let mut total = BakeStats::default();
    for part in 0..parts {
        let eval = |p: Vec3| {
            let v = if part == 0 {
                let v = values(p);
                memo.lock()
                    .unwrap_or_else(|e| e.into_inner())
                    .insert(bits(p), v.clone());
                v
            } else {
                let found = memo.lock().unwrap_or_else(|e| e.into_inner()).get(&bits(p)).cloned();
                found.unwrap_or_else(|| values(p))
            };
            let mut out = [0.0f32; 4];
            for (o, x) in out.iter_mut().zip(v.iter().skip(4 * part)) {
                *o = *x;
            }
            Vec4::from_array(out)
        };
        let (g, stats) = bake::<[f32; 4]>(
            &bounds,
            h,
            Vec4::ZERO,
            eval,
            needed,
            if part == 0 { progress } else { None },
        )?;
        if part == 0 {
            total = stats;
        } else {
            total.seconds += stats.seconds;
        }
        grids.push(g);
    }
    Ok((grids, total))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::parse_scene;

    fn sphere(roughness: f32) -> Scene {
        let src = format!(
            "[camera]\nposition = [0, 0, 4]\n[[lights]]\ntype = \"point\"\nposition = [0, 3, 3]\n\
             intensity = [5, 5, 5]\n[materials.m]\ntype = \"translucent\"\nsigma_a = [0.5, 0.5, 0.5]\n\
             sigma_s = [1, 1, 1]\neta = 1.3\nroughness = {roughness:?}\n[[objects]]\ntype = \"sphere\"\n\
             radius = 1\nmaterial = \"m\"\n"
        );
        parse_scene("test.toml", &src).unwrap_or_else(|e| panic!("{e}")).scene
    }

    /// A rough boundary's delta-light cache holds the lobe's share `Q`, which depends on the
    /// roughness: its key does (two roughnesses, two keys), while a smooth boundary keeps the key
    /// it had before rough caches existed (the light's placement on the object key alone).
    #[test]
    fn the_exact_key_holds_the_roughness_of_a_rough_boundary_only() {
        let key = |r: f32| {
            let s = sphere(r);
            let h = voxel_size(s.settings.light_cache_resolution, s.objects()[0].shape());
            (
                exact_key(&s, 0, &object_key(&s, 0, h), &s.lights[0]),
                light_key(&s, 0, 0, h),
            )
        };
        let ((smooth, plain), (a, _), (b, _)) = (key(0.0), key(0.05), key(0.08));
        assert_eq!(smooth.hash_hex(), plain.hash_hex());
        assert_ne!(a.hash_hex(), b.hash_hex());
        assert_ne!(a.hash_hex(), smooth.hash_hex());
        assert!(
            a.mismatch(&b).is_some_and(|why| why.contains("roughness")),
            "{:?}",
            a.mismatch(&b)
        );
    }
}
