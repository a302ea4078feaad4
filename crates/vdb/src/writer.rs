//! The `.vdb` writer: file header, grid records with patched offsets, and grid metadata
//! (format notes §9). Files are built in memory, so each descriptor's `grid_pos`, `block_pos`
//! and `end_pos` are known when it is written; the header is format 224 / library 10.0.
//!
//! Grid metadata: the grid's own entries, with `name`, `class`, `is_saved_as_half_float`,
//! `vector_type` (vec3 grids) and the `file_*` statistics (active bounding box, voxel count,
//! memory estimate, compression) set from the grid, since tools such as vdb-rs index them
//! directly. Half grids are rounded to binary16 first, so the background, root tiles and
//! inactive values (stored full width) agree with the half-precision data chunks.

use glam::IVec3;

use super::bytes::{PutLe, VdbError, VdbResult};
use super::grid::{GridTree, ValueType, VdbGrid};
use super::metadata::{self, write_meta_map, MetaValue};
use super::topology::write_tree;
use super::tree::{Tile, Tree};
use super::values::VdbValue;
use super::VdbFile;

/// Encodes the file (format 224, readable by OpenVDB 6 and later). Grid names are made
/// unique in the descriptors the way OpenVDB does (`name\x1eN` for repeats); an instance
/// grid is written with a full copy of its tree. Half grids are rounded to binary16.
pub fn to_bytes(file: &VdbFile) -> VdbResult<Vec<u8>> {
    let mut out = Vec::new();
    metadata::write_header(&mut out, &file.header.uuid, &file.header.metadata, file.grids.len());
    let mut used: Vec<String> = Vec::new();
    for g in &file.grids {
        let mut unique = if g.name.is_empty() {
            "\u{1e}0".to_string()
        } else {
            g.name.clone()
        };
        let mut n = 1;
        while used.contains(&unique) {
            unique = format!("{}\u{1e}{n}", g.name);
            n += 1;
        }
        used.push(unique.clone());
        write_grid(&mut out, g, &unique)?;
    }
    Ok(out)
}

/// Writes one grid record with its offsets, at the end of `out` (which holds the file so far).
/// Metadata: the grid's own entries, with `name`, `class`, `is_saved_as_half_float`,
/// `vector_type` (vec3 grids) and the `file_*` statistics set from the grid.
pub fn write_grid(out: &mut Vec<u8>, grid: &VdbGrid, unique_name: &str) -> VdbResult<()> {
    out.put_str(unique_name);
    out.put_str(&grid.type_name());
    out.put_str("");
    let offsets_at = out.len();
    out.extend_from_slice(&[0u8; 24]);
    let grid_pos = out.len();
    out.put_u32(grid.compression.flags());
    write_meta_map(out, &grid_metadata(grid));
    grid.transform.write(out);
    let block_pos = match &grid.tree {
        GridTree::Float(t) => write_tree_rounded(out, t, grid)?,
        GridTree::Vec3(t) => write_tree_rounded(out, t, grid)?,
    };
    let end_pos = out.len();
    for (i, v) in [grid_pos, block_pos, end_pos].iter().enumerate() {
        out[offsets_at + 8 * i..offsets_at + 8 * i + 8].copy_from_slice(&(*v as i64).to_le_bytes());
    }
    Ok(())
}

fn write_tree_rounded<T: VdbValue>(out: &mut Vec<u8>, t: &Tree<T>, grid: &VdbGrid) -> VdbResult<usize> {
    if !grid.half {
        return write_tree(out, t, grid.compression, false);
    }
    let mut leaves = t.leaves.clone();
    for l in &mut leaves {
        l.values.iter_mut().for_each(|v| *v = v.round_to_half());
    }
    let tiles = t
        .tiles
        .iter()
        .map(|x| Tile {
            value: x.value.round_to_half(),
            ..*x
        })
        .collect();
    let rounded = Tree::new(t.background.round_to_half(), leaves, tiles).map_err(|m| VdbError {
        offset: 0,
        message: m.0,
    })?;
    write_tree(out, &rounded, grid.compression, true)
}

fn grid_metadata(grid: &VdbGrid) -> Vec<(String, MetaValue)> {
    let derived = [
        "name",
        "class",
        "is_saved_as_half_float",
        "vector_type",
        "file_bbox_min",
        "file_bbox_max",
    ];
    let stats = ["file_voxel_count", "file_mem_bytes", "file_compression"];
    let internal = |k: &str, v: &MetaValue| k == "file_delayed_load" || v.type_name().starts_with("__");
    let mut m: Vec<(String, MetaValue)> = grid
        .metadata
        .iter()
        .filter(|(k, v)| !derived.contains(&k.as_str()) && !stats.contains(&k.as_str()) && !internal(k, v))
        .cloned()
        .collect();
    let s = |k: &str, v: MetaValue| (k.to_string(), v);
    m.push(s("name", MetaValue::String(grid.name.clone())));
    m.push(s("class", MetaValue::String(grid.grid_class.as_str().to_string())));
    m.push(s("is_saved_as_half_float", MetaValue::Bool(grid.half)));
    if grid.value_type() == ValueType::Vec3 {
        m.push(s("vector_type", MetaValue::String("invariant".into())));
    }
    let (lo, hi) = grid.index_bounds().unwrap_or((IVec3::ZERO, IVec3::ZERO));
    m.push(s("file_bbox_min", MetaValue::Vec3i(lo)));
    m.push(s("file_bbox_max", MetaValue::Vec3i(hi)));
    m.push(s(
        "file_voxel_count",
        MetaValue::Int64(grid.active_voxel_count().min(i64::MAX as u64) as i64),
    ));
    let (leaves, tiles) = grid.node_counts();
    let per_leaf =
        512 * match grid.value_type() {
            ValueType::Float => 4,
            ValueType::Vec3 => 12,
        } + 64;
    m.push(s(
        "file_mem_bytes",
        MetaValue::Int64((leaves * per_leaf + tiles * 16) as i64),
    ));
    m.push(s("file_compression", MetaValue::String(grid.compression.describe())));
    m
}
