//! OpenVDB grids as density and colour fields: a `.vdb` tree converted at load into our
//! [`SparseGrid`] (scene keys `density = { type = "vdb", ... }`, `colour = { type = "vdb", ... }`).
//!
//! # Tree to bricks
//! A VDB leaf and one of our bricks are both 8^3 voxels with voxel `(i, j, k)` at index point
//! `(i, j, k)`, and leaf origins are multiples of 8, so the brick table starts at the
//! smallest leaf or tile origin (a multiple of 8) and each leaf becomes one brick. Only the
//! order inside a brick differs: VDB's slot is `x << 6 | y << 3 | z` (z fastest), ours is x
//! fastest. A tile of level 1, 2 or 3 (8^3, 128^3, 4096^3 voxels) fills the table entries of
//! the bricks it covers with one tile value; coarse tiles are written first and leaves last,
//! so the finest node wins, as in [`crate::vdb::Tree::probe`]. The VDB background is
//! `tiles[0]`. Every value, active or not, is kept as stored, so `SparseGrid::value_at`
//! equals `VdbGrid::value_at` everywhere. The table is dense, so its size (the index box of
//! all leaves and tiles, in bricks) is bounded by [`MAX_TABLE_BRICKS`] with an error.
//!
//! # Streaming
//! Scene loads never hold the file's bytes, a tree of values and the grid together
//! ([`stream_to_sparse`], issue 17): the file is mapped, only its topology is parsed
//! ([`VdbTopology`]), the table is built from the leaf origins and tiles, and the leaf
//! buffers are decoded in batches, in parallel on the rayon pool, each leaf straight into its
//! brick, each batch's file pages handed back after it. [`tree_to_sparse`] does the same
//! conversion from a tree already in memory (exports, tests); both give the same grid.
//!
//! # Transforms
//! A VDB file maps index to its world space with one of OpenVDB's linear maps (scale,
//! translation, or any invertible affine or unitary matrix). The field's [`Placement`] puts
//! that world in the object space of its object, `object = translate + R (scale * vdb_world)`
//! with `R = Rz Ry Rx` of `rotate` (degrees, the convention of mesh objects); the object's own
//! position (sphere centre, mesh or volume `translate`) composes on top as for every field.
//! The composed map becomes our [`GridTransform`]: its voxel sizes are the lengths of the
//! linear part's columns and, when the columns are not the object's axes (a rotated, sheared
//! or mirrored grid), their unit directions are kept as the transform's `axes`. A singular map
//! is refused. Axis-aligned results (to 1e-9) keep the lookup's diagonal fast path.

use std::path::Path;

use glam::{DMat3, DMat4, DQuat, DVec3, IVec3, UVec3, Vec3};

use rayon::prelude::*;

use super::grid::sparse::TILE_FLAG;
use super::grid::{GridCheckError, GridTransform, SparseGrid, Voxel, BRICK_VOXELS};
use crate::vdb::{
    GridTopology, MappedFile, Tile, Transform, Tree, TreeTopology, ValueType, VdbError, VdbTopology, VdbValue,
};

/// Largest brick table a VDB grid may need (entries; 4 bytes each): a 2560^3-voxel index box.
pub const MAX_TABLE_BRICKS: u64 = 1 << 25;

/// Where a VDB grid's world space sits in the object space of its object:
/// `object = translate + R (scale * vdb_world)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    /// Uniform scale applied to the file's world coordinates, > 0.
    pub scale: f32,
    /// Rotation about x, then y, then z, degrees (applied after the scale).
    pub rotate_deg: Vec3,
    /// Object-space offset added last, scene units.
    pub translate: Vec3,
}

impl Default for Placement {
    fn default() -> Self {
        Placement {
            scale: 1.0,
            rotate_deg: Vec3::ZERO,
            translate: Vec3::ZERO,
        }
    }
}

impl Placement {
    /// The placement as a 4x4 matrix (f64).
    pub fn matrix(&self) -> DMat4 {
        let r = self.rotate_deg.as_dvec3() * (std::f64::consts::PI / 180.0);
        let rot = DQuat::from_rotation_z(r.z) * DQuat::from_rotation_y(r.y) * DQuat::from_rotation_x(r.x);
        DMat4::from_scale_rotation_translation(DVec3::splat(self.scale as f64), rot, self.translate.as_dvec3())
    }
}

/// Our grid transform for VDB transform `t` under `placement`: any invertible linear map plus
/// translation; axis-aligned when the composed map's columns lie along the object axes.
pub fn grid_transform(t: &Transform, placement: &Placement) -> Result<GridTransform, GridCheckError> {
    let m = placement.matrix() * t.world_from_index();
    let cols = [m.x_axis.truncate(), m.y_axis.truncate(), m.z_axis.truncate()];
    let voxel = DVec3::new(cols[0].length(), cols[1].length(), cols[2].length());
    let det = DMat3::from_cols(cols[0], cols[1], cols[2]).determinant();
    let spans = voxel.min_element() > 0.0 && det.abs() > 1e-9 * voxel.x * voxel.y * voxel.z;
    if !spans {
        return Err(format!(
            "the grid's transform ({}) is singular (it flattens the index space)",
            t.describe()
        )
        .into());
    }
    let axes = cols.map(|c| c / c.length());
    let aligned = axes
        .iter()
        .enumerate()
        .all(|(i, a)| (0..3).all(|j| (a[j] - if i == j { 1.0 } else { 0.0 }).abs() <= 1e-9));
    let g = GridTransform {
        origin: m.w_axis.truncate().as_vec3().to_array(),
        voxel_size: voxel.as_vec3().to_array(),
        axes: (!aligned).then(|| axes.map(|a| a.as_vec3().to_array())),
    };
    if !g.is_valid() {
        return Err(format!(
            "the grid's transform ({}) gives voxel size {} in f32",
            t.describe(),
            voxel.as_vec3()
        )
        .into());
    }
    Ok(g)
}

/// The index box of a tree's nodes in bricks, checked against [`MAX_TABLE_BRICKS`] before
/// anything is allocated ([`plan`]).
#[derive(Clone, Copy)]
struct Plan {
    index_min: IVec3,
    bricks: UVec3,
    n_table: usize,
}

/// The brick table of a tree's nodes ([`layout`]): the table (leaf `i` at brick `i`, tiles as
/// tile entries) and the tile values (`[0]` the background).
struct Layout<S> {
    table: Vec<u32>,
    tiles: Vec<S>,
}

/// The index box of all leaves and tiles, refused when its dense table would pass
/// [`MAX_TABLE_BRICKS`] or leave the i32 index range. Allocates nothing.
fn plan<T: VdbValue>(leaf_origins: impl Iterator<Item = IVec3>, vdb_tiles: &[Tile<T>]) -> Result<Plan, String> {
    // Index box of all nodes, in i64 so root tiles near the i32 limits cannot overflow.
    let mut lo = glam::I64Vec3::splat(i64::MAX);
    let mut hi = glam::I64Vec3::splat(i64::MIN);
    for o in leaf_origins {
        lo = lo.min(o.as_i64vec3());
        hi = hi.max(o.as_i64vec3() + 8);
    }
    for t in vdb_tiles {
        lo = lo.min(t.origin.as_i64vec3());
        hi = hi.max(t.origin.as_i64vec3() + t.edge());
    }
    if lo.x > hi.x {
        // Nothing but the background: one background brick.
        lo = glam::I64Vec3::ZERO;
        hi = glam::I64Vec3::splat(8);
    }
    let nb = (hi - lo) / 8;
    // Saturating: root tiles far apart can span 2^33 bricks per axis.
    let n_table = (nb.x as u64).saturating_mul(nb.y as u64).saturating_mul(nb.z as u64);
    if n_table > MAX_TABLE_BRICKS || lo.min_element() < i32::MIN as i64 || hi.max_element() > i32::MAX as i64 {
        return Err(format!(
            "the grid's nodes span {} x {} x {} voxels ({n_table} bricks of 8^3), more than the {MAX_TABLE_BRICKS} \
             bricks a dense brick table may hold; crop the grid to its active region (large tiles far apart)",
            nb.x * 8,
            nb.y * 8,
            nb.z * 8
        ));
    }
    Ok(Plan {
        index_min: lo.as_ivec3(),
        bricks: nb.as_uvec3(),
        n_table: n_table as usize,
    })
}

/// Allocates and fills the dense brick table of `plan` (its size is the index box's, not the
/// file's: a few leaves far apart need a large table), so a streamed load calls it only once
/// the leaf buffers have decoded (issue 25 fuzzing: a corrupt 78 KB file held a 33 MB table
/// before its first bad buffer was found).
fn layout<T: VdbValue, S: Voxel>(
    plan: &Plan,
    leaf_origins: impl Iterator<Item = IVec3>,
    vdb_tiles: &[Tile<T>],
    background: T,
    conv: &impl Fn(T) -> S::Value,
) -> Result<Layout<S>, String> {
    let Plan {
        index_min,
        bricks,
        n_table,
    } = *plan;
    let mut table = vec![TILE_FLAG; n_table];
    let mut tiles = vec![S::store(conv(background))];
    let at = |b: UVec3| ((b.z * bricks.y + b.y) * bricks.x + b.x) as usize;
    // `vdb_tiles` is sorted by level (fine first); fill coarse levels first so finer ones win.
    for t in vdb_tiles.iter().rev() {
        let id = tiles.len() as u32;
        if id >= TILE_FLAG {
            return Err("the grid has more than 2^31 tiles".into());
        }
        tiles.push(S::store(conv(t.value)));
        let b0 = ((t.origin - index_min) / 8).as_uvec3();
        let n = (t.edge() / 8) as u32;
        for z in b0.z..b0.z + n {
            for y in b0.y..b0.y + n {
                for x in b0.x..b0.x + n {
                    table[at(UVec3::new(x, y, z))] = TILE_FLAG | id;
                }
            }
        }
    }
    for (i, o) in leaf_origins.enumerate() {
        table[at(((o - index_min) / 8).as_uvec3())] = i as u32;
    }
    Ok(Layout { table, tiles })
}

/// Stores one leaf's values (VDB slot order, z fastest) into `brick` (x fastest) through
/// `conv`, and the brick's per-channel minimum and maximum into `range` (mins, then maxes).
fn fill_brick<T: VdbValue, S: Voxel>(
    values: &[T; 512],
    conv: &impl Fn(T) -> S::Value,
    brick: &mut [S],
    range: &mut [f32],
) {
    let mut k = 0;
    for z in 0..8 {
        for y in 0..8 {
            for x in 0..8 {
                brick[k] = S::store(conv(values[x << 6 | y << 3 | z]));
                k += 1;
            }
        }
    }
    let (mn, mx) = brick_range::<S>(brick);
    range[..S::CHANNELS].copy_from_slice(&mn[..S::CHANNELS]);
    range[S::CHANNELS..].copy_from_slice(&mx[..S::CHANNELS]);
}

/// Per-channel minimum and maximum of a brick's stored values. f32 storage is read as plain
/// f32 lanes, 8 voxels at a time, with comparisons rather than f32::min/max (whose NaN rules
/// and single dependency chain keep a loop scalar), so the loop vectorises; it was a fifth of
/// a 1024^3 load's user time scalar. A NaN brick fails `SparseGrid::validate` whatever its
/// range says. f16 storage takes the plain loop through `Voxel::load`.
fn brick_range<S: Voxel>(brick: &[S]) -> ([f32; 4], [f32; 4]) {
    let (mut mn, mut mx) = ([f32::INFINITY; 4], [f32::NEG_INFINITY; 4]);
    let n = S::CHANNELS;
    if S::CHANNEL_BYTES == 4 && (n == 1 || n == 3) {
        let vals: &[f32] = bytemuck::cast_slice(brick);
        // 8 * n lanes: lane j always holds channel j % n.
        let (mut lo, mut hi) = ([f32::INFINITY; 24], [f32::NEG_INFINITY; 24]);
        let w = 8 * n;
        for c in vals.chunks_exact(w) {
            for j in 0..w {
                lo[j] = if c[j] < lo[j] { c[j] } else { lo[j] };
                hi[j] = if c[j] > hi[j] { c[j] } else { hi[j] };
            }
        }
        for j in 0..w {
            mn[j % n] = mn[j % n].min(lo[j]);
            mx[j % n] = mx[j % n].max(hi[j]);
        }
        return (mn, mx);
    }
    for v in brick {
        let c = S::channels(v.load());
        for k in 0..n {
            mn[k] = mn[k].min(c[k]);
            mx[k] = mx[k].max(c[k]);
        }
    }
    (mn, mx)
}

/// Converts a VDB tree into a sparse grid with `transform`, each value through `conv`. The
/// result is validated (finite values, consistent table).
pub fn tree_to_sparse<T: VdbValue, S: Voxel>(
    tree: &Tree<T>,
    transform: GridTransform,
    conv: impl Fn(T) -> S::Value,
) -> Result<SparseGrid<S>, GridCheckError> {
    let origins = || tree.leaves.iter().map(|l| l.origin);
    let p = plan(origins(), &tree.tiles)?;
    let l = layout::<T, S>(&p, origins(), &tree.tiles, tree.background, &conv)?;
    let mut data = vec![S::zeroed(); tree.leaves.len() * BRICK_VOXELS];
    let mut ranges = vec![0.0f32; tree.leaves.len() * 2 * S::CHANNELS];
    for ((leaf, brick), range) in tree
        .leaves
        .iter()
        .zip(data.chunks_exact_mut(BRICK_VOXELS))
        .zip(ranges.chunks_exact_mut(2 * S::CHANNELS))
    {
        fill_brick::<T, S>(&leaf.values, &conv, brick, range);
    }
    Ok(SparseGrid::new(
        transform,
        p.index_min,
        p.bricks,
        l.table,
        l.tiles,
        data,
        ranges,
    )?)
}

/// Bytes of leaf buffers decoded per parallel batch: enough for every thread to have many
/// leaves, small beside the grid (the batch's file pages are handed back after it).
const BATCH_BYTES: usize = 16 << 20;

/// Decodes the leaves of `tree` (the topology of a grid of `file`) straight into a sparse
/// grid with `transform`, each value through `conv`: the brick table from the topology, then
/// the leaf buffers in batches of about 16 MB (`BATCH_BYTES`), each batch's leaves decoded in
/// parallel on the rayon pool (the render's) into their bricks, and the batch's file pages
/// handed back ([`MappedFile::release`]). So the peak is the grid plus the topology plus one
/// batch of the file, never a tree of values or the whole file. Errors are the file's
/// ([`VdbError`], a corrupt leaf buffer) or the grid's (its table or values, as a string).
pub fn stream_to_sparse<T: VdbValue, S: Voxel>(
    file: &MappedFile,
    tree: &TreeTopology<T>,
    transform: GridTransform,
    conv: impl Fn(T) -> S::Value + Sync,
) -> Result<SparseGrid<S>, StreamError> {
    let origins = || tree.leaves.iter().map(|l| l.origin);
    let p = plan(origins(), &tree.tiles).map_err(StreamError::Grid)?;
    let n = tree.leaves.len();
    let bytes = file.bytes();
    // Zeroed, not filled (`zeroed_vec` allocates zeroed memory, so f16 voxels too skip a
    // serial fill): the fresh zero pages are first touched when their brick is decoded, by
    // the thread decoding it. (Advising
    // transparent huge pages for this buffer was measured: 40,000 page faults instead of
    // 450,000, but 2-6x the system time on the shared development VM, where fresh huge
    // pages are slow to clear, so it is not done.)
    let mut data: Vec<S> = bytemuck::zeroed_vec(n * BRICK_VOXELS);
    let mut ranges = vec![0.0f32; n * 2 * S::CHANNELS];
    let mut walk = tree.buffers(bytes);
    let mut batch = Vec::new();
    let (mut done, mut released) = (0usize, walk.pos());
    loop {
        batch.clear();
        let start = walk.pos();
        for b in walk.by_ref() {
            let b = b.map_err(StreamError::File)?;
            let end = b.end;
            batch.push(b);
            if end - start >= BATCH_BYTES {
                break;
            }
        }
        if batch.is_empty() {
            break;
        }
        let k = batch.len();
        let bricks = &mut data[done * BRICK_VOXELS..(done + k) * BRICK_VOXELS];
        let rs = &mut ranges[done * 2 * S::CHANNELS..(done + k) * 2 * S::CHANNELS];
        bricks
            .par_chunks_mut(BRICK_VOXELS)
            .zip(rs.par_chunks_mut(2 * S::CHANNELS))
            .zip(batch.par_iter())
            .try_for_each(|((brick, range), b)| {
                let mut values = [tree.background; 512];
                tree.decode_leaf(bytes, b, &mut values)?;
                fill_brick::<T, S>(&values, &conv, brick, range);
                Ok(())
            })
            .map_err(StreamError::File)?;
        done += k;
        let end = walk.pos();
        file.release(released..end);
        // The page holding `end` also holds the next batch's first bytes: keep it mapped.
        released = end / 4096 * 4096;
    }
    if done != n {
        return Err(StreamError::Grid(format!("{done} of {n} leaves decoded")));
    }
    // The table last: a file whose buffers are corrupt is refused before it is allocated.
    let l = layout::<T, S>(&p, origins(), &tree.tiles, tree.background, &conv).map_err(StreamError::Grid)?;
    SparseGrid::new(transform, p.index_min, p.bricks, l.table, l.tiles, data, ranges)
        .map_err(|e| StreamError::Grid(e.into()))
}

/// Why [`stream_to_sparse`] failed.
#[derive(Debug)]
pub enum StreamError {
    /// A leaf buffer is corrupt.
    File(VdbError),
    /// The grid cannot become a sparse grid (its table, its values).
    Grid(String),
}

/// The smallest and largest channel value anywhere in a grid (bricks and tiles).
fn value_range<S: Voxel>(g: &SparseGrid<S>) -> (f32, f32) {
    let n = S::CHANNELS;
    let mut r = (f32::INFINITY, f32::NEG_INFINITY);
    for b in g.ranges().chunks_exact(2 * n) {
        for k in 0..n {
            r = (r.0.min(b[k]), r.1.max(b[n + k]));
        }
    }
    for t in g.tiles() {
        for c in &S::channels(t.load())[..n] {
            r = (r.0.min(*c), r.1.max(*c));
        }
    }
    r
}

fn find_grid<'a>(file: &'a VdbTopology, path: &Path, name: &str, want: ValueType) -> Result<&'a GridTopology, String> {
    let Some(g) = file.grid(name) else {
        let mut names: Vec<String> = file
            .grids
            .iter()
            .map(|g| format!("{:?} ({})", g.name, type_word(g.value_type())))
            .collect();
        names.extend(
            file.skipped
                .iter()
                .map(|s| format!("{:?} ({}, unsupported)", s.name, s.grid_type)),
        );
        let present = if names.is_empty() {
            "it holds no grids".to_string()
        } else {
            format!("it holds {}", names.join(", "))
        };
        return Err(format!("{} has no grid named {name:?}; {present}", path.display()));
    };
    if g.value_type() != want {
        return Err(format!(
            "grid {name:?} of {} holds {} values; this field needs a {} grid",
            path.display(),
            type_word(g.value_type()),
            type_word(want)
        ));
    }
    Ok(g)
}

fn type_word(t: ValueType) -> &'static str {
    match t {
        ValueType::Float => "float",
        ValueType::Vec3 => "vec3s",
    }
}

/// A field load error: the scene key it belongs to (`"path"` for an unreadable or corrupt
/// file, `"grid"` for a missing or unusable grid) and the message.
pub type LoadError = (&'static str, String);

/// Maps the file and reads its topology (no leaf values).
fn open_file(path: &Path) -> Result<(MappedFile, VdbTopology), LoadError> {
    VdbTopology::open(path).map_err(|e| ("path", crate::error::chain(&e)))
}

fn grid_err<E: std::fmt::Display>(name: &str) -> impl Fn(E) -> LoadError + '_ {
    move |e| ("grid", format!("grid {name:?}: {e}"))
}

/// [`stream_to_sparse`] with its errors on the scene keys: a corrupt leaf buffer is the
/// file's (`path`), an unusable grid the grid's.
fn stream_grid<T: VdbValue, S: Voxel>(
    file: &MappedFile,
    path: &Path,
    name: &str,
    tree: &TreeTopology<T>,
    transform: GridTransform,
    conv: impl Fn(T) -> S::Value + Sync,
) -> Result<SparseGrid<S>, LoadError> {
    stream_to_sparse(file, tree, transform, conv).map_err(|e| match e {
        StreamError::File(source) => {
            let e = crate::vdb::FileError::Format {
                path: path.to_path_buf(),
                source,
            };
            ("path", crate::error::chain(&e))
        }
        StreamError::Grid(m) => grid_err(name)(m),
    })
}

/// Loads float grid `name` of the `.vdb` file at `path` as a density grid of `S` voxels
/// (f32, or f16 for `half = true`), streamed leaf by leaf ([`stream_to_sparse`]). Densities
/// must be finite and >= 0 (a level set's negative inside is refused: convert it to a fog
/// volume).
pub fn load_density<S: Voxel<Value = f32>>(
    path: &Path,
    name: &str,
    placement: &Placement,
) -> Result<SparseGrid<S>, LoadError> {
    let (mapped, file) = open_file(path)?;
    let g = find_grid(&file, path, name, ValueType::Float).map_err(|e| ("grid", e))?;
    let tree = g.float_tree().ok_or_else(|| ("grid", "not a float grid".to_string()))?;
    let t = grid_transform(&g.transform, placement).map_err(grid_err(name))?;
    let grid = stream_grid::<f32, S>(&mapped, path, name, tree, t, |v| v)?;
    let (lo, _) = value_range(&grid);
    if lo < 0.0 {
        return Err(grid_err(name)(format!(
            "has negative values (down to {lo}; class {}); densities must be >= 0 \
             (a level set must be converted to a fog volume first)",
            g.grid_class.as_str()
        )));
    }
    Ok(grid)
}

/// Loads vec3s grid `name` of the `.vdb` file at `path` as a colour grid of `S` voxels
/// (values in [0, 1]; f32, or f16 for `half = true`), streamed leaf by leaf.
pub fn load_colour<S: Voxel<Value = Vec3>>(
    path: &Path,
    name: &str,
    placement: &Placement,
) -> Result<SparseGrid<S>, LoadError> {
    let (mapped, file) = open_file(path)?;
    let g = find_grid(&file, path, name, ValueType::Vec3).map_err(|e| ("grid", e))?;
    let tree = g.vec3_tree().ok_or_else(|| ("grid", "not a vec3s grid".to_string()))?;
    let t = grid_transform(&g.transform, placement).map_err(grid_err(name))?;
    let grid = stream_grid::<Vec3, S>(&mapped, path, name, tree, t, |v| v)?;
    let (lo, hi) = value_range(&grid);
    if lo < 0.0 || hi > 1.0 {
        return Err(grid_err(name)(format!(
            "has values in [{lo}, {hi}]; colours (albedo tints) must be in [0, 1]"
        )));
    }
    Ok(grid)
}

/// Inclusive index bounds of the voxels whose value differs from the background (where the
/// field is not the background), `None` when there are none. Bricks are scanned in parallel,
/// each reduced to three 8-bit occupancy masks (one per axis) rather than a box per voxel:
/// a 1024^3 cloud has 400 million voxels to look at.
pub fn support<S: Voxel>(g: &SparseGrid<S>) -> Option<(IVec3, IVec3)> {
    let bg = g.tiles()[0];
    let n = g.bricks().as_ivec3();
    let merge = |a: Option<(IVec3, IVec3)>, b: Option<(IVec3, IVec3)>| match (a, b) {
        (Some(a), Some(b)) => Some((a.0.min(b.0), a.1.max(b.1))),
        (a, None) => a,
        (None, b) => b,
    };
    g.table()
        .par_iter()
        .enumerate()
        .map(|(i, &e)| {
            let i = i as i32;
            let base = g.index_min() + IVec3::new(i % n.x, (i / n.x) % n.y, i / (n.x * n.y)) * 8;
            if e & TILE_FLAG != 0 {
                return (g.tiles()[(e & !TILE_FLAG) as usize] != bg).then(|| (base, base + IVec3::splat(7)));
            }
            let vox = &g.data()[e as usize * BRICK_VOXELS..(e as usize + 1) * BRICK_VOXELS];
            // Most bricks of a cloud are wholly inside or wholly outside: one branch-free
            // count (an integer sum, which vectorises) decides those before the masks.
            let differ: u32 = vox.iter().map(|v| (*v != bg) as u32).sum();
            if differ == BRICK_VOXELS as u32 {
                return Some((base, base + IVec3::splat(7)));
            }
            if differ == 0 {
                return None;
            }
            // Bricks are x fastest: voxel k is at (k & 7, k >> 3 & 7, k >> 6).
            let (mut mx, mut my, mut mz) = (0u8, 0u8, 0u8);
            for (row, r) in vox.chunks_exact(8).enumerate() {
                let mut bits = 0u8;
                for (x, v) in r.iter().enumerate() {
                    bits |= ((*v != bg) as u8) << x;
                }
                mx |= bits;
                let any = (bits != 0) as u8;
                my |= any << (row & 7);
                mz |= any << (row >> 3);
            }
            if mx == 0 {
                return None;
            }
            let lo = IVec3::new(
                mx.trailing_zeros() as i32,
                my.trailing_zeros() as i32,
                mz.trailing_zeros() as i32,
            );
            let hi = IVec3::new(
                7 - mx.leading_zeros() as i32,
                7 - my.leading_zeros() as i32,
                7 - mz.leading_zeros() as i32,
            );
            Some((base + lo, base + hi))
        })
        .reduce(|| None, merge)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vdb::{Leaf, VdbFile};

    fn leaf(origin: IVec3, f: impl Fn(IVec3) -> f32) -> Leaf<f32> {
        let mut values = Box::new([0.0f32; 512]);
        for (n, v) in values.iter_mut().enumerate() {
            *v = f(origin + IVec3::new((n >> 6) as i32, (n >> 3 & 7) as i32, (n & 7) as i32));
        }
        Leaf {
            origin,
            values,
            value_mask: [u64::MAX; 8],
        }
    }

    #[test]
    fn converted_grid_has_the_trees_value_at_every_voxel() {
        let f = |p: IVec3| (p.x * 3 + p.y * 5 + p.z * 7) as f32 * 0.01 + 1.0;
        let leaves = vec![leaf(IVec3::new(-8, 0, 16), f), leaf(IVec3::new(120, 8, 0), f)];
        let tiles = vec![
            Tile {
                origin: IVec3::new(128, 0, 0),
                level: 2,
                value: 2.0,
                active: true,
            },
            Tile {
                origin: IVec3::new(136, 0, 0),
                level: 1,
                value: 3.0,
                active: true,
            },
            Tile {
                origin: IVec3::new(0, 0, 0),
                level: 1,
                value: 4.0,
                active: false,
            },
        ];
        let tree = Tree::new(0.5f32, leaves, tiles).unwrap();
        let g = tree_to_sparse::<f32, f32>(&tree, GridTransform::uniform(1.0), |v| v).unwrap();
        assert_eq!(g.index_min(), IVec3::new(-8, 0, 0));
        for z in -10..140 {
            for (x, y) in [
                (-9, 3),
                (-8, 0),
                (-1, 7),
                (0, 5),
                (7, 7),
                (121, 9),
                (130, 4),
                (137, 1),
                (300, 0),
            ] {
                let p = IVec3::new(x, y, z);
                assert_eq!(g.value_at(p), tree.value_at(p), "{p}");
            }
        }
        assert_eq!(support(&g).map(|b| b.0), Some(IVec3::new(-8, 0, 0)));
    }

    #[test]
    fn support_is_the_box_of_the_non_background_voxels() {
        // Irregular sparse leaves (a few voxels each, some none) beside background tiles: the
        // per-brick masks give the box a voxel-by-voxel scan of the tree gives.
        let mut x = 0x2545_f491_4f6c_dd1du64;
        let mut next = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        for case in 0..40 {
            let mut leaves = Vec::new();
            for l in 0..(1 + case % 5) {
                let origin = IVec3::new(8 * (l * 3 - 4), 8 * (case % 3), -8 * l);
                let mut values = Box::new([0.5f32; 512]);
                for _ in 0..(next() % 4) {
                    values[(next() % 512) as usize] = 1.0 + (next() % 7) as f32;
                }
                leaves.push(Leaf {
                    origin,
                    values,
                    value_mask: [0; 8],
                });
            }
            let tiles = vec![Tile {
                origin: IVec3::new(-128, -128, -128),
                level: 2,
                value: 0.5,
                active: false,
            }];
            let tree = Tree::new(0.5f32, leaves, tiles).unwrap();
            let g = tree_to_sparse::<f32, f32>(&tree, GridTransform::uniform(1.0), |v| v).unwrap();
            let mut want: Option<(IVec3, IVec3)> = None;
            for l in &tree.leaves {
                for (k, v) in l.values.iter().enumerate() {
                    if *v != 0.5 {
                        let p = l.voxel(k);
                        want = Some(want.map_or((p, p), |(a, b)| (a.min(p), b.max(p))));
                    }
                }
            }
            assert_eq!(support(&g), want, "case {case}");
        }
    }

    fn fixture_dir() -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("crates/vdb/tests/data/vdb")
    }

    /// Every voxel of `a`'s index box (one brick beyond it on each side) equals `b`'s.
    fn same_voxels<A: Voxel, B: Voxel>(a: &SparseGrid<A>, b: &SparseGrid<B>, eq: impl Fn(A::Value, B::Value) -> bool) {
        assert_eq!(a.voxel_dims(), b.voxel_dims());
        assert_eq!(a.allocated_bricks(), b.allocated_bricks());
        let lo = a.index_min() - 8;
        let hi = a.index_min() + a.voxel_dims().as_ivec3() + 8;
        for z in lo.z..hi.z {
            for y in lo.y..hi.y {
                for x in lo.x..hi.x {
                    let p = IVec3::new(x, y, z);
                    assert!(eq(a.value_at(p), b.value_at(p)), "{p}");
                }
            }
        }
    }

    #[test]
    fn streamed_grids_equal_the_converted_trees_of_every_fixture() {
        let (mut grids, mut compared) = (0, 0);
        for e in std::fs::read_dir(fixture_dir()).unwrap() {
            let path = e.unwrap().path();
            if path.extension().is_none_or(|x| x != "vdb") {
                continue;
            }
            let full = VdbFile::read(&path).unwrap();
            let (mapped, topo) = VdbTopology::open(&path).unwrap();
            for (g, t) in full.grids.iter().zip(&topo.grids) {
                grids += 1;
                let tr = GridTransform::uniform(1.0);
                if let (Some(tree), Some(st)) = (g.float_tree(), t.float_tree()) {
                    let want = match tree_to_sparse::<f32, f32>(tree, tr, |v| v) {
                        Ok(w) => w,
                        Err(e) => {
                            // Tiles too far apart for a dense table: refused the same way.
                            let got = stream_to_sparse::<f32, f32>(&mapped, st, tr, |v| v);
                            assert!(matches!(got, Err(StreamError::Grid(m)) if m == e.0));
                            continue;
                        }
                    };
                    let got = stream_to_sparse::<f32, f32>(&mapped, st, tr, |v| v).unwrap();
                    same_voxels(&want, &got, |a, b| a.to_bits() == b.to_bits());
                    // f16 storage: each voxel the f32 value rounded once.
                    let half = stream_to_sparse::<f32, half::f16>(&mapped, st, tr, |v| v).unwrap();
                    same_voxels(&want, &half, |a, b| half::f16::from_f32(a).to_f32() == b);
                    compared += 1;
                } else if let (Some(tree), Some(st)) = (g.vec3_tree(), t.vec3_tree()) {
                    let want = match tree_to_sparse::<Vec3, [f32; 3]>(tree, tr, |v| v) {
                        Ok(w) => w,
                        Err(e) => {
                            let got = stream_to_sparse::<Vec3, [f32; 3]>(&mapped, st, tr, |v| v);
                            assert!(matches!(got, Err(StreamError::Grid(m)) if m == e.0));
                            continue;
                        }
                    };
                    let got = stream_to_sparse::<Vec3, [f32; 3]>(&mapped, st, tr, |v| v).unwrap();
                    same_voxels(&want, &got, |a, b| a == b);
                    compared += 1;
                }
            }
        }
        assert!(
            grids >= 15 && compared >= 7,
            "{grids} fixture grids, {compared} compared"
        );
    }

    /// The density load before streaming: the whole file parsed, its tree converted, the
    /// values checked; the error's scene key only.
    fn todays_load(bytes: &[u8]) -> Result<SparseGrid<f32>, &'static str> {
        let f = VdbFile::parse(bytes).map_err(|_| "path")?;
        let g = f.grid("density").ok_or("grid")?;
        let t = grid_transform(&g.transform, &Placement::default()).map_err(|_| "grid")?;
        let grid = tree_to_sparse::<f32, f32>(g.float_tree().ok_or("grid")?, t, |v| v).map_err(|_| "grid")?;
        if value_range(&grid).0 < 0.0 {
            return Err("grid");
        }
        Ok(grid)
    }

    #[test]
    fn corrupt_leaf_buffers_fail_the_streamed_load_as_the_full_read() {
        // Bytes flipped in the leaf buffers of the first of two grids: the streamed load of
        // that grid fails on the same key as today's load (the file's, naming the byte, or
        // the grid's for values a density may not have), or holds the same values.
        let src = fixture_dir().join("two_grids.vdb");
        let data = std::fs::read(&src).unwrap();
        let (mapped, topo) = VdbTopology::open(&src).unwrap();
        let buffers = topo.grids[0].float_tree().unwrap().buffer_range();
        drop((mapped, topo));
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("c.vdb");
        let (mut errors, mut ok) = (0, 0);
        for k in 0..60u32 {
            let mut bad = data.clone();
            let at = buffers.start + (k as usize * 7919) % buffers.len();
            bad[at] ^= (k % 255 + 1) as u8;
            std::fs::write(&path, &bad).unwrap();
            let streamed = load_density::<f32>(&path, "density", &Placement::default());
            match (todays_load(&bad), streamed) {
                (Err(key), Err((got, msg))) => {
                    assert_eq!(got, key, "byte {at}: {msg}");
                    if key == "path" {
                        assert!(msg.contains("at byte"), "{msg}");
                    }
                    errors += 1;
                }
                (Ok(want), Ok(g)) => {
                    same_voxels(&want, &g, |a, b| a.to_bits() == b.to_bits());
                    ok += 1;
                }
                (want, got) => panic!(
                    "byte {at}: today's load gives {:?}, the streamed load {:?}",
                    want.err(),
                    got.err()
                ),
            }
        }
        assert!(errors > 0, "{errors} errors, {ok} accepted");
    }

    #[test]
    fn half_vdb_fields_store_f16_voxels_at_half_the_memory() {
        use crate::field::{ColourField, DensityField};
        use crate::vdb::{GridTree, VdbGrid};
        let dir = tempfile::tempdir().unwrap();
        let f = |p: IVec3| 0.3 + 0.01 * (p.x * 7 + p.y * 3 - p.z) as f32;
        let density = Tree::from_active_voxels(
            0.0f32,
            (0..4096)
                .map(|i| IVec3::new(i % 16, i / 16 % 16, i / 256))
                .map(|p| (p, f(p))),
        );
        let colour = Tree::from_active_voxels(
            Vec3::ONE,
            (0..4096)
                .map(|i| IVec3::new(i % 16, i / 16 % 16, i / 256))
                .map(|p| (p, Vec3::new(f(p) * 0.5, 0.25, 1.0 - f(p) * 0.5))),
        );
        let t = Transform::uniform(0.1, DVec3::ZERO);
        let grids = vec![
            VdbGrid::new("density", t, GridTree::Float(density.into())),
            VdbGrid::new("color", t, GridTree::Vec3(colour.into())),
        ];
        VdbFile::new(grids).write(&dir.path().join("h.vdb")).unwrap();
        let scene = |half: bool| {
            let src = format!(
                "[camera]\nposition = [0.0, 0.0, 5.0]\nresolution = [4, 4]\n[materials.m]\ntype = \"translucent\"\n\
                 sigma_t = [1.0, 1.0, 1.0]\nalbedo = [0.9, 0.9, 0.9]\n\
                 density = {{ type = \"vdb\", path = \"h.vdb\", half = {half} }}\n\
                 colour = {{ type = \"vdb\", path = \"h.vdb\", half = {half} }}\n\
                 [[objects]]\ntype = \"volume\"\nmaterial = \"m\"\n"
            );
            let file = dir.path().join("s.toml").display().to_string();
            crate::scene::build::parse_scene(&file, &src).unwrap_or_else(|e| panic!("{e}"))
        };
        let (full, half) = (scene(false), scene(true));
        let mf = full.scene.objects()[0].medium().unwrap();
        let mh = half.scene.objects()[0].medium().unwrap();
        let (DensityField::Grid(df), ColourField::Grid(cf)) = (mf.density(), mf.colour()) else {
            panic!("half = false loads f32 grids");
        };
        let (DensityField::GridHalf(dh), ColourField::GridHalf(ch)) = (mh.density(), mh.colour()) else {
            panic!("half = true loads f16 grids");
        };
        // Each voxel is the f32 voxel rounded once to f16 (relative error <= 2^-11).
        same_voxels(df, dh, |a, b| {
            half::f16::from_f32(a).to_f32() == b && (a - b).abs() <= a.abs() / 2048.0
        });
        same_voxels(cf, ch, |a, b| {
            a.to_array().map(|c| half::f16::from_f32(c).to_f32()) == b.to_array()
        });
        assert!(dh.memory_bytes() * 10 < df.memory_bytes() * 6, "about half the memory");
        // The key is written back, its default too (`translucent info` shows every default).
        let text = toml::to_string(&half.desc).unwrap();
        assert_eq!(text.matches("half = true").count(), 2, "{text}");
        let text = toml::to_string(&full.desc).unwrap().replace("cache_half", "");
        assert_eq!(text.matches("half = false").count(), 2, "{text}");
    }

    #[test]
    fn transforms_compose_with_the_placement_rotated_or_not() {
        let p = Placement {
            scale: 2.0,
            rotate_deg: Vec3::ZERO,
            translate: Vec3::new(-1.0, 0.0, 0.5),
        };
        let rotated = Placement {
            rotate_deg: Vec3::new(30.0, -45.0, 10.0),
            ..p
        };
        let shear = glam::DMat4::from_cols(
            glam::DVec4::new(0.1, 0.0, 0.0, 0.0),
            glam::DVec4::new(0.05, 0.1, 0.0, 0.0),
            glam::DVec4::new(0.0, 0.02, -0.1, 0.0),
            glam::DVec4::new(0.3, -0.2, 1.0, 1.0),
        );
        let cases = [
            Transform::ScaleTranslate {
                scale: DVec3::new(0.5, 0.25, 2.0),
                translation: DVec3::new(1.0, 2.0, 3.0),
            },
            Transform::Unitary {
                world_from_index: glam::DMat4::from_rotation_z(0.3),
            },
            Transform::Affine {
                world_from_index: shear,
            },
        ];
        for (n, t) in cases.iter().enumerate() {
            for pl in [p, rotated] {
                let g = grid_transform(t, &pl).unwrap();
                let ijk = DVec3::new(3.0, -2.0, 5.0);
                let expect = pl.matrix().transform_point3(t.index_to_world(ijk));
                assert!((g.world_from_index(ijk.as_vec3()).as_dvec3() - expect).length() < 1e-5);
                // Only the plain scale map placed without rotation stays axis-aligned.
                assert_eq!(g.axes.is_none(), n == 0 && pl.rotate_deg == Vec3::ZERO, "case {n}");
            }
        }
        let diag = Transform::Affine {
            world_from_index: glam::DMat4::from_scale(DVec3::splat(0.1)),
        };
        let g = grid_transform(&diag, &Placement::default()).unwrap();
        assert_eq!((g.voxel_size, g.axes), ([0.1; 3], None));
        let flat = Transform::Affine {
            world_from_index: glam::DMat4::from_scale(DVec3::new(0.1, 0.0, 0.1)),
        };
        assert!(grid_transform(&flat, &p).unwrap_err().0.contains("singular"));
    }

    #[test]
    fn huge_sparse_grids_are_refused() {
        let tiles = vec![
            Tile {
                origin: IVec3::ZERO,
                level: 3,
                value: 1.0f32,
                active: true,
            },
            Tile {
                origin: IVec3::splat(4096 * 4),
                level: 3,
                value: 1.0,
                active: true,
            },
            Tile {
                origin: IVec3::splat(i32::MIN),
                level: 3,
                value: 1.0,
                active: true,
            },
        ];
        let tree = Tree::new(0.0f32, vec![], tiles).unwrap();
        let e = tree_to_sparse::<f32, f32>(&tree, GridTransform::uniform(1.0), |v| v).unwrap_err();
        assert!(e.0.contains("brick table"), "{e}");
    }
}
