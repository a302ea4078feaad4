//! One grid of a `.vdb` file: its descriptor, metadata, transform and tree (OpenVDB
//! `io/GridDescriptor.cc`, `Archive::readGrid`; format notes §3).
//!
//! A grid record is `str uniqueName, str gridType, str instanceParent, i64 grid_pos,
//! i64 block_pos, i64 end_pos`, then at `grid_pos` the `u32` compression flags, the metadata
//! map, the transform and (unless the grid is an instance of an earlier grid) the tree, whose
//! leaf buffers start at `block_pos`; the next record starts at `end_pos`. When the file has
//! grid offsets the reader checks that each section ends exactly where the descriptor says.
//!
//! The grid's name comes from its `name` metadata (as the reference tools do), else from the
//! descriptor name with any `\x1e` suffix stripped; its class from `class`.

use std::sync::Arc;

use glam::{DVec3, IVec3, Vec3};

use super::bytes::{Cursor, VdbResult};
use super::compression::Compression;
use super::metadata::{meta_get, read_meta_map, MetaValue};
use super::topology::read_tree;
use super::transform::Transform;
use super::tree::Tree;

/// The grid classes OpenVDB knows.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum GridClass {
    /// `"fog volume"`: density-like values, background 0 (what a renderer wants).
    FogVolume,
    /// `"level set"`: signed distance, inactive values ±background (outside/inside).
    LevelSet,
    /// `"staggered"`: face-centred vectors.
    Staggered,
    /// `"unknown"` or absent.
    Unknown,
    /// Any other class string.
    Other(String),
}

impl GridClass {
    /// From the `class` metadata string.
    pub fn parse(s: &str) -> GridClass {
        match s {
            "fog volume" => GridClass::FogVolume,
            "level set" => GridClass::LevelSet,
            "staggered" => GridClass::Staggered,
            "unknown" => GridClass::Unknown,
            other => GridClass::Other(other.to_string()),
        }
    }

    /// The `class` metadata string.
    pub fn as_str(&self) -> &str {
        match self {
            GridClass::FogVolume => "fog volume",
            GridClass::LevelSet => "level set",
            GridClass::Staggered => "staggered",
            GridClass::Unknown => "unknown",
            GridClass::Other(s) => s,
        }
    }
}

/// The value type of a grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ValueType {
    /// `float`.
    Float,
    /// `vec3s` (three `f32`).
    Vec3,
}

/// A value of either type.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Value {
    /// A `float` grid's value.
    Float(f32),
    /// A `vec3s` grid's value.
    Vec3(Vec3),
}

/// A grid's tree, by value type. Trees are shared between a grid and its instances.
#[derive(Clone, Debug)]
pub enum GridTree {
    /// A `Tree_float_5_4_3`.
    Float(Arc<Tree<f32>>),
    /// A `Tree_vec3s_5_4_3`.
    Vec3(Arc<Tree<Vec3>>),
}

/// One grid.
#[derive(Clone, Debug)]
pub struct VdbGrid {
    /// The grid's name (`name` metadata, else the descriptor name).
    pub name: String,
    /// The grid class (`class` metadata).
    pub grid_class: GridClass,
    /// Whether leaf and internal values are stored as binary16 (`_HalfFloat` type suffix).
    pub half: bool,
    /// The grid's compression flags.
    pub compression: Compression,
    /// The index-to-world map.
    pub transform: Transform,
    /// All grid metadata, as stored (including `name`, `class` and the `file_*` statistics).
    pub metadata: Vec<(String, MetaValue)>,
    /// The tree.
    pub tree: GridTree,
    /// The unique name of the grid whose tree this grid shares, if it is an instance.
    pub instance_parent: Option<String>,
}

/// Generates a method that runs `$body` with `$t` bound to the concrete tree.
macro_rules! with_tree {
    ($self:expr, $t:ident => $body:expr) => {
        match &$self.tree {
            GridTree::Float($t) => $body,
            GridTree::Vec3($t) => $body,
        }
    };
}

impl VdbGrid {
    /// A new fog-volume grid with default compression, the standard metadata filled in on write.
    pub fn new(name: &str, transform: Transform, tree: GridTree) -> VdbGrid {
        VdbGrid {
            name: name.to_string(),
            grid_class: GridClass::FogVolume,
            half: false,
            compression: Compression::DEFAULT,
            transform,
            metadata: Vec::new(),
            tree,
            instance_parent: None,
        }
    }

    /// The tree of a `float` grid.
    pub fn float_tree(&self) -> Option<&Tree<f32>> {
        match &self.tree {
            GridTree::Float(t) => Some(t),
            GridTree::Vec3(_) => None,
        }
    }

    /// The tree of a `vec3s` grid.
    pub fn vec3_tree(&self) -> Option<&Tree<Vec3>> {
        match &self.tree {
            GridTree::Vec3(t) => Some(t),
            GridTree::Float(_) => None,
        }
    }

    /// The value type.
    pub fn value_type(&self) -> ValueType {
        match self.tree {
            GridTree::Float(_) => ValueType::Float,
            GridTree::Vec3(_) => ValueType::Vec3,
        }
    }

    /// The background value.
    pub fn background(&self) -> Value {
        match &self.tree {
            GridTree::Float(t) => Value::Float(t.background),
            GridTree::Vec3(t) => Value::Vec3(t.background),
        }
    }

    /// The value of voxel `ijk`: its leaf, else the tile covering it, else the background.
    pub fn value_at(&self, ijk: IVec3) -> Value {
        match &self.tree {
            GridTree::Float(t) => Value::Float(t.value_at(ijk)),
            GridTree::Vec3(t) => Value::Vec3(t.value_at(ijk)),
        }
    }

    /// Whether voxel `ijk` is active.
    pub fn is_active(&self, ijk: IVec3) -> bool {
        with_tree!(self, t => t.probe(ijk).1)
    }

    /// Active voxels, tiles counted by their voxels.
    pub fn active_voxel_count(&self) -> u64 {
        with_tree!(self, t => t.active_voxel_count())
    }

    /// Number of leaves and of stored tiles.
    pub fn node_counts(&self) -> (usize, usize) {
        with_tree!(self, t => (t.leaves.len(), t.tiles.len()))
    }

    /// Inclusive index bounds of the active voxels.
    pub fn index_bounds(&self) -> Option<(IVec3, IVec3)> {
        with_tree!(self, t => t.active_bounds())
    }

    /// World-space axis-aligned bounds of the active voxels, each voxel covering
    /// `[i - 1/2, i + 1/2]` in index space (voxel centres on integer index points).
    pub fn world_bounds(&self) -> Option<(DVec3, DVec3)> {
        let (lo, hi) = self.index_bounds()?;
        Some(world_box(&self.transform, lo, hi))
    }

    /// The descriptor's grid type, e.g. `Tree_float_5_4_3_HalfFloat`.
    pub fn type_name(&self) -> String {
        let base = match self.tree {
            GridTree::Float(_) => "Tree_float_5_4_3",
            GridTree::Vec3(_) => "Tree_vec3s_5_4_3",
        };
        if self.half {
            format!("{base}_HalfFloat")
        } else {
            base.to_string()
        }
    }
}

/// A grid the reader skipped because its type is not supported (e.g. `Tree_int32_5_4_3`).
#[derive(Clone, Debug, PartialEq)]
pub struct SkippedGrid {
    /// The descriptor name.
    pub name: String,
    /// The grid type string.
    pub grid_type: String,
}

/// What reading one grid record gives.
pub enum GridRecord {
    /// A grid of a supported type.
    Grid(Box<VdbGrid>, String),
    /// A grid of another type, skipped using its end offset.
    Skipped(SkippedGrid),
}

/// A grid record up to its tree: the descriptor, compression flags, metadata and transform.
pub(crate) struct GridHead {
    /// The descriptor's unique name.
    pub unique_name: String,
    /// The value type the descriptor names.
    pub value_type: ValueType,
    /// Whether the values are stored as binary16.
    pub half: bool,
    /// The unique name of the grid this one is an instance of.
    pub instance_parent: Option<String>,
    /// Where the leaf buffers start and the record ends, when the file has grid offsets.
    pub block_pos: i64,
    /// Where the record ends, when the file has grid offsets.
    pub end_pos: i64,
    /// The compression flags.
    pub compression: Compression,
    /// The metadata, delayed-load tables dropped.
    pub metadata: Vec<(String, MetaValue)>,
    /// The index-to-world map.
    pub transform: Transform,
}

/// What the start of a grid record says.
pub(crate) enum Head {
    /// A grid of a supported type; its tree follows at the cursor.
    Grid(Box<GridHead>),
    /// A grid of another type, skipped using its end offset.
    Skipped(SkippedGrid),
}

/// Reads a grid record up to its tree (or skips an unsupported grid). `offsets` says
/// whether the descriptor offsets are valid.
pub(crate) fn read_grid_head(c: &mut Cursor, offsets: bool) -> VdbResult<Head> {
    let unique_name = c.string("grid name")?;
    let grid_type = c.string("grid type")?;
    let parent = c.string("grid instance parent")?;
    let grid_pos = c.i64("grid position")?;
    let block_pos = c.i64("grid block position")?;
    let end_pos = c.i64("grid end position")?;
    let len = c.data().len() as i64;
    let here = c.pos() as i64;
    if offsets {
        if grid_pos != here {
            return Err(c.err(format!("grid {unique_name:?}: data offset {grid_pos}, expected {here}")));
        }
        // Instances have no leaf buffers; the reference writes block_pos 0 for them.
        let blocks_ok = (grid_pos <= block_pos && block_pos <= end_pos) || (block_pos == 0 && !parent.is_empty());
        if !(blocks_ok && grid_pos <= end_pos && end_pos <= len) {
            return Err(c.err(format!(
                "grid {unique_name:?}: offsets {grid_pos}, {block_pos}, {end_pos} are out of order or past the end ({len})"
            )));
        }
    }
    let (base, half) = match grid_type.strip_suffix("_HalfFloat") {
        Some(b) => (b, true),
        None => (grid_type.as_str(), false),
    };
    let value_type = match base {
        "Tree_float_5_4_3" => ValueType::Float,
        "Tree_vec3s_5_4_3" => ValueType::Vec3,
        _ => {
            if !offsets {
                return Err(c.err(format!("grid {unique_name:?} has unsupported type {grid_type:?}")));
            }
            c.seek(end_pos as usize)?;
            return Ok(Head::Skipped(SkippedGrid {
                name: unique_name,
                grid_type,
            }));
        }
    };
    let flags = c.u32("grid compression")?;
    let compression = Compression::from_flags(flags, c)?;
    let mut metadata = read_meta_map(c)?;
    // Delayed-load tables describe this file's byte layout only; the reference library drops
    // them on read too, and writing a stale one back would mislead delayed loading.
    metadata.retain(|(k, v)| k != "file_delayed_load" && !v.type_name().starts_with("__"));
    let transform = Transform::read(c)?;
    let instance_parent = if parent.is_empty() { None } else { Some(parent) };
    Ok(Head::Grid(Box::new(GridHead {
        unique_name,
        value_type,
        half,
        instance_parent,
        block_pos,
        end_pos,
        compression,
        metadata,
        transform,
    })))
}

impl GridHead {
    /// Checks that an instance's parent has this grid's value type.
    pub(crate) fn check_parent_type(&self, c: &Cursor, parent_type: Option<ValueType>) -> VdbResult<()> {
        let p = self.instance_parent.as_deref().unwrap_or("");
        match parent_type {
            None => Err(c.err(format!("instance parent {p:?} is not an earlier grid"))),
            Some(t) if t != self.value_type => Err(c.err(format!("instance parent {p:?} has another value type"))),
            Some(_) => Ok(()),
        }
    }

    /// Checks that the tree's leaf buffers start where the descriptor says.
    pub(crate) fn check_blocks(&self, c: &Cursor, blocks: usize, offsets: bool) -> VdbResult<()> {
        if offsets && blocks as i64 != self.block_pos {
            return Err(c.err(format!(
                "grid {:?}: leaf buffers at {blocks}, descriptor says {}",
                self.unique_name, self.block_pos
            )));
        }
        Ok(())
    }

    /// Checks that the record ends where the descriptor says.
    pub(crate) fn check_end(&self, c: &Cursor, offsets: bool) -> VdbResult<()> {
        if offsets && c.pos() as i64 != self.end_pos {
            return Err(c.err(format!(
                "grid {:?} ends at {}, descriptor says {}",
                self.unique_name,
                c.pos(),
                self.end_pos
            )));
        }
        Ok(())
    }

    /// The grid's name (`name` metadata, else the descriptor name without its `\x1e` suffix)
    /// and class (`class` metadata).
    pub(crate) fn name_and_class(&self) -> (String, GridClass) {
        let name = match meta_get(&self.metadata, "name") {
            Some(MetaValue::String(s)) => s.clone(),
            _ => self.unique_name.split('\u{1e}').next().unwrap_or("").to_string(),
        };
        let grid_class = match meta_get(&self.metadata, "class") {
            Some(MetaValue::String(s)) => GridClass::parse(s),
            _ => GridClass::Unknown,
        };
        (name, grid_class)
    }
}

/// World-space axis-aligned bounds of the inclusive index box `lo..=hi` of voxels, each voxel
/// covering `[i - 1/2, i + 1/2]` in index space, through `transform`.
pub(crate) fn world_box(transform: &Transform, lo: IVec3, hi: IVec3) -> (DVec3, DVec3) {
    let (lo, hi) = (lo.as_dvec3() - 0.5, hi.as_dvec3() + 0.5);
    let mut b = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for corner in 0..8 {
        let p = DVec3::new(
            if corner & 1 == 0 { lo.x } else { hi.x },
            if corner & 2 == 0 { lo.y } else { hi.y },
            if corner & 4 == 0 { lo.z } else { hi.z },
        );
        let w = transform.index_to_world(p);
        b = (b.0.min(w), b.1.max(w));
    }
    b
}

/// Reads one grid record. `earlier` holds the grids read so far with their unique names, for
/// instances; `offsets` says whether the descriptor offsets are valid.
pub fn read_grid(c: &mut Cursor, earlier: &[(String, GridTree)], offsets: bool) -> VdbResult<GridRecord> {
    let head = match read_grid_head(c, offsets)? {
        Head::Skipped(s) => return Ok(GridRecord::Skipped(s)),
        Head::Grid(h) => h,
    };
    let tree = if let Some(p) = &head.instance_parent {
        let found = earlier.iter().find(|(n, _)| n == p).map(|(_, t)| t.clone());
        let parent_type = found.as_ref().map(|t| match t {
            GridTree::Float(_) => ValueType::Float,
            GridTree::Vec3(_) => ValueType::Vec3,
        });
        head.check_parent_type(c, parent_type)?;
        found.ok_or_else(|| c.err("unreachable: parent checked"))?
    } else {
        let (comp, half) = (head.compression, head.half);
        let (tree, blocks) = match head.value_type {
            ValueType::Float => {
                let (t, b) = read_tree::<f32>(c, comp, half)?;
                (GridTree::Float(Arc::new(t)), b)
            }
            ValueType::Vec3 => {
                let (t, b) = read_tree::<Vec3>(c, comp, half)?;
                (GridTree::Vec3(Arc::new(t)), b)
            }
        };
        head.check_blocks(c, blocks, offsets)?;
        tree
    };
    head.check_end(c, offsets)?;
    let (name, grid_class) = head.name_and_class();
    let head = *head;
    let grid = VdbGrid {
        name,
        grid_class,
        half: head.half,
        compression: head.compression,
        transform: head.transform,
        metadata: head.metadata,
        tree,
        instance_parent: head.instance_parent,
    };
    Ok(GridRecord::Grid(Box::new(grid), head.unique_name))
}
