//! The field-cache step of the prepare stage: keys, lookup, baking, and putting grids in
//! place of procedural fields in each object's medium (`translucent bake`, `translucent render
//! --cache auto|off|DIR`).
//!
//! Each procedural field (fbm density, fbm colour blend) of each translucent object is baked
//! into its own grid over the object's bounds in object space. The grid's [`CacheKey`] holds
//! everything its values depend on: the field's parameters, the noise implementation, the
//! object's shape, the voxel size and storage type, and the file format version. A cache
//! file is named by the key's hash, so `auto` finds the right one without an index; the key
//! inside the file is still compared, and so is every header field the key determines (the
//! layout a bake over the shape at the key's voxel size gives, `unusable`); a file that cannot
//! be used (corrupt, stale, other version, another layout) is re-baked with a message saying
//! why. A cache named explicitly in the scene
//! (`cache = "..."`) is never re-baked by a render: a mismatch is an error naming the
//! parameter, and `translucent bake` (`force`) writes that named file. `--cache off` evaluates
//! every field procedurally, named caches included.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::Vec3;
use half::f16;

use crate::field::cache_file::{load_colour_with_key, load_density_with_key};
use crate::field::grid::bake::{bake, check_layout, BakeStats};
use crate::field::grid::file::{write_grid_for, Provenance, KEY_FORMAT_VERSION};
use crate::field::grid::{CacheKey, SparseGrid};
use crate::field::{ColourField, DensityField};
use crate::geometry::{Aabb, Shape};
use crate::medium::Medium;
use crate::scene::{CacheGrid, CacheSpec, Scene};

use super::error::{PrepareError, PrepareResult};

/// File extension of cache files.
pub const EXTENSION: &str = "tcache";

/// Where caches come from.
#[derive(Clone, Debug, PartialEq)]
pub enum CacheMode {
    /// Evaluate procedural fields directly (the paper's way).
    Off,
    /// Use matching caches in this folder, baking the missing ones.
    Dir(PathBuf),
}

/// The folder `--cache auto` uses: `$TRANSLUCENT_CACHE_DIR`, else `translucent-cache` in the
/// current folder.
pub fn default_dir() -> PathBuf {
    std::env::var_os("TRANSLUCENT_CACHE_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("translucent-cache"))
}

/// Which field of a material.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FieldRole {
    /// The density multiplier.
    Density,
    /// The colour tint.
    Colour,
}

impl FieldRole {
    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            FieldRole::Density => "density",
            FieldRole::Colour => "colour",
        }
    }
}

/// What happened to one field.
#[derive(Clone, Debug)]
pub struct FieldReport {
    /// Object index.
    pub object: usize,
    /// Material name.
    pub material: String,
    /// Density or colour.
    pub role: FieldRole,
    /// The cache file.
    pub path: PathBuf,
    /// True when the scene names the file (`cache = "..."`): `bake` writes it there, whatever
    /// its output folder or format.
    pub named: bool,
    /// Baked now (false: loaded from disk or shared with another object).
    pub baked: Option<BakeStats>,
    /// Why an existing file was not used, when it was re-baked.
    pub rebake_reason: Option<String>,
    /// Voxels per axis of the brick table.
    pub dims: [u32; 3],
    /// Allocated bricks.
    pub allocated_bricks: usize,
    /// Bricks in the table.
    pub table_bricks: usize,
    /// Constant bricks stored as tiles.
    pub tile_bricks: usize,
    /// Bytes in memory.
    pub memory_bytes: usize,
    /// Bytes of allocated voxel payload.
    pub payload_bytes: usize,
    /// Bytes on disk.
    pub file_bytes: u64,
}

/// The voxel size for `shape` under `spec`.
pub fn voxel_size(spec: &CacheSpec, shape: &Shape) -> f32 {
    match spec.grid {
        CacheGrid::VoxelSize(h) => h,
        CacheGrid::Resolution(n) => {
            let extent = shape.object_bounds().map_or(1.0, |b| b.extent().max_element());
            extent / n as f32
        }
    }
}

fn common_key(role: FieldRole, shape: &Shape, h: f32, half: bool) -> CacheKey {
    let mut k = CacheKey::default();
    k.set("format.version", KEY_FORMAT_VERSION)
        .set("field", role.name())
        .set("grid.voxel_size", h);
    k.params
        .insert("grid.storage".into(), if half { "f16" } else { "f32" }.into());
    for (name, v) in shape.key_params() {
        k.params.insert(name.into(), v);
    }
    k
}

/// The key of `medium`'s field `role` on `shape` at voxel size `h`; `None` when that field is
/// not procedural (a constant or a grid is used as it is).
pub fn field_key(medium: &Medium, role: FieldRole, shape: &Shape, h: f32, half: bool) -> Option<CacheKey> {
    let mut k = common_key(role, shape, h, half);
    let procedural = match role {
        FieldRole::Density => medium.density().add_to_key(&mut k),
        FieldRole::Colour => medium.colour().add_to_key(&mut k),
    };
    procedural.then_some(k)
}

/// A grid of either role and storage.
#[derive(Clone, Debug)]
enum AnyGrid {
    Density(DensityField),
    Colour(ColourField),
}

fn load_any(role: FieldRole, path: &Path) -> crate::field::grid::CacheResult<(AnyGrid, CacheKey)> {
    match role {
        FieldRole::Density => load_density_with_key(path).map(|(g, k)| (AnyGrid::Density(g), k)),
        FieldRole::Colour => load_colour_with_key(path).map(|(g, k)| (AnyGrid::Colour(g), k)),
    }
}

/// Why `grid`, read from a file whose stored key is `found`, cannot serve `key` on `shape` at
/// voxel size `h`; `None` when it can. Besides the key, every header field the key determines
/// must be what a bake gives ([`check_layout`]: transform, first index, bricks, background):
/// a checksum proves the bytes are the ones written, not the ones this key needs. (The
/// values' bounds per role, density >= 0 and colour in [0, 1], are the loaders'.)
fn unusable(shape: &Shape, h: f32, key: &CacheKey, found: &CacheKey, grid: &AnyGrid) -> Option<String> {
    if let Some(why) = key.mismatch(found) {
        return Some(format!("stale cache ({why})"));
    }
    let bounds = shape.object_bounds()?;
    let layout = match grid {
        AnyGrid::Density(DensityField::Grid(g)) => check_layout(g.as_ref(), &bounds, h, 0.0),
        AnyGrid::Density(DensityField::GridHalf(g)) => check_layout(g.as_ref(), &bounds, h, 0.0),
        AnyGrid::Colour(ColourField::Grid(g)) => check_layout(g.as_ref(), &bounds, h, Vec3::ONE),
        AnyGrid::Colour(ColourField::GridHalf(g)) => check_layout(g.as_ref(), &bounds, h, Vec3::ONE),
        _ => Ok(()),
    };
    layout
        .err()
        .map(|e| format!("cache contents do not match its key ({e})"))
}

/// Progress callback of bakes: (bricks done, bricks in all).
pub type BakeProgress<'a> = Option<&'a (dyn Fn(u64, u64) + Sync)>;

fn stats_of<S: crate::field::grid::Voxel>(g: &SparseGrid<S>) -> ([u32; 3], usize, usize, usize, usize, usize) {
    (
        g.voxel_dims().to_array(),
        g.allocated_bricks(),
        g.table().len(),
        g.tile_bricks(),
        g.memory_bytes(),
        g.payload_bytes(),
    )
}

/// One field of one object to bake.
struct BakeJob<'a> {
    role: FieldRole,
    density: &'a DensityField,
    colour: &'a ColourField,
    shape: &'a Shape,
    h: f32,
    half: bool,
    key: &'a CacheKey,
    path: &'a Path,
    baked_for: &'a Provenance,
}

/// Bakes one field of one object and writes it to its path.
fn bake_and_write(job: &BakeJob, progress: BakeProgress) -> PrepareResult<(AnyGrid, BakeStats, u64)> {
    let BakeJob {
        role,
        density,
        colour,
        shape,
        h,
        half,
        key,
        path,
        baked_for,
    } = *job;
    let bounds = shape
        .object_bounds()
        .ok_or(PrepareError::NotBakeable("only closed shapes can be baked"))?;
    // Bricks are object-space boxes: one is needed when its world image meets the shape.
    let frame = shape.field_frame();
    let needed = |b: &Aabb| shape.overlaps_box(&frame.world_box(b));
    macro_rules! go {
        ($voxel:ty, $eval:expr, $bg:expr, $wrap:expr) => {{
            let (g, s) = bake::<$voxel>(&bounds, h, $bg, $eval, needed, progress)?;
            let bytes = write_grid_for(path, &g, key, baked_for)?;
            ($wrap(Arc::new(g)), s, bytes)
        }};
    }
    Ok(match (role, half) {
        (FieldRole::Density, false) => {
            go!(f32, |p: Vec3| density.eval(p), 0.0, |g| AnyGrid::Density(
                DensityField::Grid(g)
            ))
        }
        (FieldRole::Density, true) => {
            go!(f16, |p: Vec3| density.eval(p), 0.0, |g| AnyGrid::Density(
                DensityField::GridHalf(g)
            ))
        }
        (FieldRole::Colour, false) => {
            go!([f32; 3], |p: Vec3| colour.eval(p), Vec3::ONE, |g| AnyGrid::Colour(
                ColourField::Grid(g)
            ))
        }
        (FieldRole::Colour, true) => {
            go!([f16; 3], |p: Vec3| colour.eval(p), Vec3::ONE, |g| AnyGrid::Colour(
                ColourField::GridHalf(g)
            ))
        }
    })
}

fn grid_stats(g: &AnyGrid) -> ([u32; 3], usize, usize, usize, usize, usize) {
    match g {
        AnyGrid::Density(DensityField::Grid(g)) => stats_of(g.as_ref()),
        AnyGrid::Density(DensityField::GridHalf(g)) => stats_of(g.as_ref()),
        AnyGrid::Colour(ColourField::Grid(g)) => stats_of(g.as_ref()),
        AnyGrid::Colour(ColourField::GridHalf(g)) => stats_of(g.as_ref()),
        _ => ([0; 3], 0, 0, 0, 0, 0),
    }
}

/// Options of [`apply`].
pub struct ApplyOptions<'a> {
    /// Cache mode.
    pub mode: CacheMode,
    /// Re-bake even when a matching cache exists (`translucent bake`).
    pub force: bool,
    /// Bake progress.
    pub progress: BakeProgress<'a>,
    /// Bake nothing: a field whose cache is missing or unusable keeps its procedural field
    /// (what `translucent info` needs to find the light caches a render keys by the baked
    /// grids, `light_cache_survey`).
    pub read_only: bool,
}

/// Puts its cache in place of every procedural field of every object's medium of `scene`,
/// per `opts`. Returns one report per field that is now a grid.
pub fn apply(scene: &mut Scene, opts: &ApplyOptions) -> PrepareResult<Vec<FieldReport>> {
    let mut reports = Vec::new();
    let mut shared: HashMap<String, AnyGrid> = HashMap::new();
    let spec = scene.settings.cache;
    let names = scene.material_names.clone();
    let materials: Vec<usize> = scene.objects().iter().map(|o| o.material()).collect();
    let shapes: Vec<Shape> = scene.objects().iter().map(|o| o.shape().clone()).collect();
    let scene_file = scene.file.clone();
    let object_names: Vec<String> = (0..shapes.len()).map(|i| scene.object_name(i)).collect();
    for (i, m) in scene.media_mut() {
        let name = &names[materials[i]];
        let shape = &shapes[i];
        let h = voxel_size(&spec, shape);
        // A texture baked at voxel size h is filtered over h (its mip level); procedural
        // evaluation (`off`) keeps the bilinear lookup.
        if opts.mode != CacheMode::Off {
            m.set_texture_footprint(h);
        }
        let jobs = [
            (
                FieldRole::Density,
                field_key(m, FieldRole::Density, shape, h, spec.half),
                m.density_cache().map(Path::to_path_buf),
            ),
            (
                FieldRole::Colour,
                field_key(m, FieldRole::Colour, shape, h, spec.half),
                m.colour_cache().map(Path::to_path_buf),
            ),
        ];
        for (role, key, explicit) in jobs {
            let Some(key) = key else { continue };
            let hash = key.hash_hex();
            // `off` is procedural for every field, named caches included; a named cache is
            // read (never re-baked) by a render and written by `bake` (`force`).
            let (path, is_explicit) = match (explicit, &opts.mode) {
                (_, CacheMode::Off) => continue,
                (Some(p), _) => (p, true),
                (None, CacheMode::Dir(dir)) => (dir.join(format!("{hash}.{EXTENSION}")), false),
            };
            let mut report_baked = None;
            let mut rebake_reason = None;
            let grid = if let Some(g) = shared.get(&hash).filter(|_| !is_explicit) {
                g.clone()
            } else if is_explicit && !opts.force {
                let key_path = format!("materials.{name}.{}.cache", role.name());
                let (g, found) = load_any(role, &path).map_err(|source| PrepareError::NamedCache {
                    key: key_path.clone(),
                    advice: "",
                    source,
                })?;
                if let Some(why) = unusable(shape, h, &key, &found, &g) {
                    return Err(PrepareError::StaleNamedCache {
                        key: key_path,
                        path,
                        why,
                        rebake: "on this scene (it writes the named file)",
                    });
                }
                g
            } else {
                // Held until the file is written: a concurrent render of the same key waits,
                // then loads this one's file (issue 12, item 7); stale temporaries go.
                if opts.read_only && !path.exists() {
                    continue;
                }
                let _lock = crate::field::grid::lock::lock_key(&path)?;
                let existing = if opts.force || is_explicit || !path.exists() {
                    None
                } else {
                    match load_any(role, &path) {
                        Ok((g, found)) => match unusable(shape, h, &key, &found, &g) {
                            None => Some(g),
                            Some(why) => {
                                rebake_reason = Some(why);
                                None
                            }
                        },
                        Err(e) => {
                            rebake_reason = Some(crate::error::chain(&e));
                            None
                        }
                    }
                };
                match existing {
                    None if opts.read_only => continue,
                    Some(g) => {
                        // Used now: last in line for least-recently-used eviction.
                        super::cache_folder::touch(&path);
                        g
                    }
                    None => {
                        let baked_for = Provenance {
                            scene: scene_file.clone(),
                            object: format!("{} ({name})", object_names[i]),
                            light: String::new(),
                        };
                        let job = BakeJob {
                            role,
                            density: m.density(),
                            colour: m.colour(),
                            shape,
                            h,
                            half: spec.half,
                            key: &key,
                            path: &path,
                            baked_for: &baked_for,
                        };
                        let (g, s, _) = bake_and_write(&job, opts.progress)?;
                        report_baked = Some(s);
                        g
                    }
                }
            };
            shared.insert(hash, grid.clone());
            let (dims, allocated_bricks, table_bricks, tile_bricks, memory_bytes, payload_bytes) = grid_stats(&grid);
            reports.push(FieldReport {
                named: is_explicit,
                object: i,
                material: name.clone(),
                role,
                file_bytes: std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0),
                path,
                baked: report_baked,
                rebake_reason,
                dims,
                allocated_bricks,
                table_bricks,
                tile_bricks,
                memory_bytes,
                payload_bytes,
            });
            match grid {
                AnyGrid::Density(d) => m.set_density(d),
                AnyGrid::Colour(c) => m.set_colour(c),
            }
        }
    }
    Ok(reports)
}
