//! Scene-level management of baked caches: keys, lookup, baking, and swapping procedural
//! fields for grids (`translucent bake`, `translucent render --cache auto|off|DIR`).
//!
//! Each procedural field (fbm density, fbm colour blend) of each translucent object is baked
//! into its own grid over the object's bounds in object space. The grid's [`CacheKey`] holds
//! everything its values depend on: the field's parameters, the noise implementation, the
//! object's shape, the voxel size and storage type, and the file format version. A cache
//! file is named by the key's hash, so `auto` finds the right one without an index; the key
//! inside the file is still compared, and a file that cannot be used (corrupt, stale, other
//! version) is re-baked with a message saying why. A cache named explicitly in the scene
//! (`cache = "..."`) is never re-baked: a mismatch is an error naming the parameter.

use std::collections::HashMap;
use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{bail, Context};
use glam::Vec3;
use half::f16;

use crate::field::fbm::FbmParams;
use crate::field::grid::bake::{bake, BakeStats};
use crate::field::grid::file::{read_grid, read_header, write_grid, FORMAT_VERSION};
use crate::field::grid::{CacheKey, SparseGrid};
use crate::field::{ColourField, DensityField};
use crate::geometry::{Aabb, Shape};
use crate::scene::desc::{ColourDesc, DensityDesc, MaterialDesc, SceneDesc};
use crate::scene::{CacheGrid, CacheSpec, Scene};

/// Default cache resolution: voxels across an object's largest extent.
pub const DEFAULT_RESOLUTION: u32 = 192;
/// File extension of cache files.
pub const EXTENSION: &str = "tcache";
/// Identifies the procedural noise implementation in cache keys (a different noise crate
/// version could change values).
pub const NOISE_IMPL: &str = "noise-0.9 Fbm<Perlin>";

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
    k.set("format.version", FORMAT_VERSION)
        .set("field", role.name())
        .set("grid.voxel_size", h);
    k.params
        .insert("grid.storage".into(), if half { "f16" } else { "f32" }.into());
    for (name, v) in shape.key_params() {
        k.params.insert(name.into(), v);
    }
    k
}

/// Sets the noise parameters of an fbm-driven field under `prefix` (`density` or `colour`).
fn set_noise(k: &mut CacheKey, prefix: &str, kind: &str, n: &FbmParams) {
    k.set(&format!("{prefix}.type"), kind)
        .set(&format!("{prefix}.noise"), NOISE_IMPL);
    k.set(&format!("{prefix}.octaves"), n.octaves)
        .set(&format!("{prefix}.frequency"), n.frequency)
        .set(&format!("{prefix}.lacunarity"), n.lacunarity);
    k.set(&format!("{prefix}.persistence"), n.persistence)
        .set(&format!("{prefix}.seed"), n.seed);
}

/// The key of a procedural density on `shape`; `None` when the density is not procedural.
pub fn density_key(d: &DensityDesc, shape: &Shape, h: f32, half: bool) -> Option<CacheKey> {
    let DensityDesc::Fbm {
        offset,
        scale,
        min,
        max,
        ..
    } = d
    else {
        return None;
    };
    let mut k = common_key(FieldRole::Density, shape, h, half);
    set_noise(&mut k, "density", "fbm", &d.fbm_params()?);
    k.set("density.offset", offset).set("density.scale", scale);
    k.set("density.min", min).set("density.max", max);
    Some(k)
}

/// The key of a procedural colour on `shape`; `None` when the colour is not procedural.
pub fn colour_key(c: &ColourDesc, shape: &Shape, h: f32, half: bool) -> Option<CacheKey> {
    let ColourDesc::FbmBlend {
        a, b, offset, scale, ..
    } = c
    else {
        return None;
    };
    let mut k = common_key(FieldRole::Colour, shape, h, half);
    set_noise(&mut k, "colour", "fbm_blend", &c.fbm_params()?);
    k.set("colour.a", a).set("colour.b", b);
    k.set("colour.offset", offset).set("colour.scale", scale);
    Some(k)
}

/// A grid of either role and storage.
#[derive(Clone, Debug)]
enum AnyGrid {
    Density(DensityField),
    Colour(ColourField),
}

fn voxel_name(path: &Path) -> anyhow::Result<String> {
    let mut f = File::open(path).with_context(|| format!("cannot open cache {}", path.display()))?;
    let len = f.metadata()?.len();
    Ok(read_header(path, &mut f, len)?.0.voxel)
}

/// Loads a density cache file (f32 or f16) as a density field.
pub fn load_density_grid(path: &Path) -> anyhow::Result<DensityField> {
    Ok(load_density_with_key(path)?.0)
}

fn load_density_with_key(path: &Path) -> anyhow::Result<(DensityField, CacheKey)> {
    match voxel_name(path)?.as_str() {
        "f32" => read_grid::<f32>(path).map(|(g, k)| (DensityField::Grid(Arc::new(g)), k)),
        "f16" => read_grid::<f16>(path).map(|(g, k)| (DensityField::GridHalf(Arc::new(g)), k)),
        other => bail!("{}: holds {other} voxels, not a density grid", path.display()),
    }
}

/// Loads a colour cache file (f32 or f16) as a colour field.
pub fn load_colour_grid(path: &Path) -> anyhow::Result<ColourField> {
    Ok(load_colour_with_key(path)?.0)
}

fn load_colour_with_key(path: &Path) -> anyhow::Result<(ColourField, CacheKey)> {
    match voxel_name(path)?.as_str() {
        "rgb_f32" => read_grid::<[f32; 3]>(path).map(|(g, k)| (ColourField::Grid(Arc::new(g)), k)),
        "rgb_f16" => read_grid::<[f16; 3]>(path).map(|(g, k)| (ColourField::GridHalf(Arc::new(g)), k)),
        other => bail!("{}: holds {other} voxels, not a colour grid", path.display()),
    }
}

fn load_any(role: FieldRole, path: &Path) -> anyhow::Result<(AnyGrid, CacheKey)> {
    match role {
        FieldRole::Density => load_density_with_key(path).map(|(g, k)| (AnyGrid::Density(g), k)),
        FieldRole::Colour => load_colour_with_key(path).map(|(g, k)| (AnyGrid::Colour(g), k)),
    }
}

/// Progress callback of bakes: (bricks done, bricks in all).
pub type BakeProgress<'a> = Option<&'a (dyn Fn(u64, u64) + Sync)>;

fn stats_of<S: crate::field::grid::Voxel>(g: &SparseGrid<S>) -> ([u32; 3], usize, usize, usize, usize, usize) {
    (
        g.voxel_dims().to_array(),
        g.allocated_bricks(),
        g.table.len(),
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
}

/// Bakes one field of one object and writes it to its path.
fn bake_and_write(job: &BakeJob, progress: BakeProgress) -> anyhow::Result<(AnyGrid, BakeStats, u64)> {
    let BakeJob {
        role,
        density,
        colour,
        shape,
        h,
        half,
        key,
        path,
    } = *job;
    let bounds = shape.object_bounds().context("only closed shapes can be baked")?;
    let origin = shape.object_origin();
    let needed = |b: &Aabb| shape.overlaps_box(&b.translated(origin));
    macro_rules! go {
        ($voxel:ty, $eval:expr, $bg:expr, $wrap:expr) => {{
            let (g, s) = bake::<$voxel>(&bounds, h, $bg, $eval, needed, progress)?;
            let bytes = write_grid(path, &g, key)?;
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
    /// Folder that explicit `cache = "..."` paths resolve against.
    pub base: PathBuf,
    /// Bake progress.
    pub progress: BakeProgress<'a>,
}

/// Replaces every procedural field of every translucent object of `scene` by its cache, per
/// `opts`. `desc` must be the description `scene` was built from. Returns one report per
/// field that is now a grid.
pub fn apply(scene: &mut Scene, desc: &SceneDesc, opts: &ApplyOptions) -> anyhow::Result<Vec<FieldReport>> {
    let mut reports = Vec::new();
    let mut shared: HashMap<String, AnyGrid> = HashMap::new();
    let spec = scene.settings.cache;
    for i in 0..scene.objects.len() {
        let mat_index = scene.objects[i].material;
        let name = scene.material_names[mat_index].clone();
        let Some(MaterialDesc::Translucent(td)) = desc.materials.get(&name) else {
            continue;
        };
        let Some(m) = scene.materials[mat_index].translucent() else {
            continue;
        };
        let shape = scene.objects[i].shape.clone();
        let h = voxel_size(&spec, &shape);
        let jobs = [
            (
                FieldRole::Density,
                density_key(&td.density, &shape, h, spec.half),
                explicit_density(&td.density),
            ),
            (
                FieldRole::Colour,
                colour_key(&td.colour, &shape, h, spec.half),
                explicit_colour(&td.colour),
            ),
        ];
        let mut new_m = m.clone();
        let mut changed = false;
        for (role, key, explicit) in jobs {
            let Some(key) = key else { continue };
            let hash = key.hash_hex();
            let (path, is_explicit) = match (&explicit, &opts.mode) {
                (Some(p), _) if !opts.force => (opts.base.join(p), true),
                (_, CacheMode::Off) => continue,
                (_, CacheMode::Dir(dir)) => (dir.join(format!("{hash}.{EXTENSION}")), false),
            };
            let mut report_baked = None;
            let mut rebake_reason = None;
            let grid = if let Some(g) = shared.get(&hash).filter(|_| !is_explicit) {
                g.clone()
            } else if is_explicit {
                let (g, found) =
                    load_any(role, &path).with_context(|| format!("materials.{name}.{}.cache", role.name()))?;
                if let Some(why) = key.mismatch(&found) {
                    bail!(
                        "materials.{name}.{}.cache: {} was baked from other parameters than the scene's: {why}; re-bake it with `translucent bake`",
                        role.name(),
                        path.display()
                    );
                }
                g
            } else {
                let existing = if opts.force || !path.exists() {
                    None
                } else {
                    match load_any(role, &path) {
                        Ok((g, found)) => match key.mismatch(&found) {
                            None => Some(g),
                            Some(why) => {
                                rebake_reason = Some(format!("stale cache ({why})"));
                                None
                            }
                        },
                        Err(e) => {
                            rebake_reason = Some(format!("{e:#}"));
                            None
                        }
                    }
                };
                match existing {
                    Some(g) => g,
                    None => {
                        let job = BakeJob {
                            role,
                            density: &m.density,
                            colour: &m.colour,
                            shape: &shape,
                            h,
                            half: spec.half,
                            key: &key,
                            path: &path,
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
                AnyGrid::Density(d) => new_m.density = d,
                AnyGrid::Colour(c) => new_m.colour = c,
            }
            changed = true;
        }
        if changed {
            scene
                .materials
                .push(crate::medium::Material::Translucent(Box::new(new_m)));
            scene.material_names.push(name);
            scene.objects[i].material = scene.materials.len() - 1;
        }
    }
    Ok(reports)
}

fn explicit_density(d: &DensityDesc) -> Option<String> {
    match d {
        DensityDesc::Fbm { cache, .. } => cache.clone(),
        _ => None,
    }
}

fn explicit_colour(c: &ColourDesc) -> Option<String> {
    match c {
        ColourDesc::FbmBlend { cache, .. } => cache.clone(),
        _ => None,
    }
}
