//! Reading and writing a grid's tree: the topology section (root, upper internal nodes of 32³
//! slots, lower internal nodes of 16³ slots, leaf masks) and the leaf buffers after it
//! (OpenVDB `tree/{RootNode,InternalNode,LeafNode}.h` `readTopology`/`readBuffers`; format
//! notes §5-§6).
//!
//! Internal slot `n` of a node with `2^L` slots per axis sits at
//! `((n >> 2L), (n >> L) & (2^L - 1), n & (2^L - 1)) << log2(child edge)` from the node
//! origin. Leaf buffers follow the root's children in sorted `(x, y, z)` order (the reference
//! reads them from a sorted map), then ascending slots. Counts read from the file are checked
//! against the bytes they need before anything is allocated, a leaf's buffer mask must repeat
//! its topology mask, and a slot may not be both a child and an active tile.

use std::collections::BTreeMap;

use glam::IVec3;

use super::bytes::{Cursor, PutLe, VdbResult};
use super::compression::Compression;
use super::tree::{Leaf, Mask, Tile, Tree, LEAF_VOXELS};
use super::values::{read_value, read_value_block, skip_value_block, write_value_block, VdbValue};

/// log2 slots per axis and log2 child edge, for the upper (level 2) and lower (level 1) nodes.
const UPPER: (u32, u32) = (5, 7);
const LOWER: (u32, u32) = (4, 3);

/// The offset of slot `n` in a node with `2^log2` slots per axis of children `2^child` wide.
fn slot_offset(n: usize, (log2, child): (u32, u32)) -> IVec3 {
    let m = (1usize << log2) - 1;
    IVec3::new((n >> (2 * log2)) as i32, (n >> log2 & m) as i32, (n & m) as i32) << child as i32
}

/// The slot holding `ijk` in a node with `2^log2` slots of children `2^child` wide.
fn slot_of(ijk: IVec3, (log2, child): (u32, u32)) -> usize {
    let m = (1i32 << (log2 + child)) - 1;
    let p = (ijk & m) >> child as i32;
    ((p.x as usize) << (2 * log2)) | ((p.y as usize) << log2) | p.z as usize
}

/// What the topology pass leaves for the buffer pass: where one root child's leaves are in
/// the list of all leaves.
struct UpperTopo {
    origin: IVec3,
    leaves: std::ops::Range<usize>,
}

/// One leaf as the topology section describes it: where it is and which voxels are active.
/// Its values are in the leaf buffers, read later ([`read_leaf_buffer`]) or never.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LeafTopology {
    /// Index of voxel 0 (a multiple of 8 on each axis).
    pub origin: IVec3,
    /// Active voxels (512 bits), slot order as [`Leaf::value_mask`].
    pub value_mask: [u64; 8],
}

/// A tree's topology section: the background, the tiles (root, upper and lower internal
/// nodes, kept as [`Tree`] keeps them, unsorted) and the leaves in the order of their
/// buffers. The cursor is left at the first leaf buffer.
pub struct TopologySection<T> {
    /// The root background.
    pub background: T,
    /// Tiles that are active or differ from the background.
    pub tiles: Vec<Tile<T>>,
    /// Leaves in buffer order (root children sorted by origin, then ascending slots).
    pub leaves: Vec<LeafTopology>,
}

/// Reads the topology section of one tree (everything before its leaf buffers).
pub fn read_topology<T: VdbValue>(c: &mut Cursor, comp: Compression, half: bool) -> VdbResult<TopologySection<T>> {
    let buffers = c.i32("tree buffer count")?;
    if buffers != 1 {
        return Err(c.err(format!("tree buffer count {buffers}, expected 1")));
    }
    let bg: T = read_value(c, "background")?;
    let num_tiles = c.u32("root tile count")? as usize;
    let num_children = c.u32("root child count")? as usize;
    c.need(num_tiles.saturating_mul(13 + T::SIZE), "root tiles")?;
    c.need(num_children.saturating_mul(12 + 2 * 4096), "root children")?;
    let mut tiles = Vec::new();
    let mut seen = std::collections::HashSet::new();
    for _ in 0..num_tiles {
        let origin = read_root_origin(c)?;
        let value = read_value(c, "root tile value")?;
        let active = read_bool(c, "root tile active flag")?;
        if !seen.insert(origin) {
            return Err(c.err(format!("two root entries at {origin}")));
        }
        if active || value != bg {
            tiles.push(Tile {
                origin,
                level: 3,
                value,
                active,
            });
        }
    }
    // All leaves go into one list, each root child's a range of it: the reference writes
    // root children sorted (from a sorted map), so the list is already in buffer order and a
    // gigabyte file's million leaves are not copied; otherwise it is rebuilt in that order.
    let mut uppers = Vec::new();
    let mut leaves = Vec::new();
    for _ in 0..num_children {
        let origin = read_root_origin(c)?;
        if !seen.insert(origin) {
            return Err(c.err(format!("two root entries at {origin}")));
        }
        let start = leaves.len();
        read_internal(c, origin, UPPER, bg, comp, half, &mut tiles, &mut leaves)?;
        uppers.push(UpperTopo {
            origin,
            leaves: start..leaves.len(),
        });
    }
    let key = |u: &UpperTopo| (u.origin.x, u.origin.y, u.origin.z);
    if !uppers.windows(2).all(|w| key(&w[0]) < key(&w[1])) {
        uppers.sort_by_key(key);
        let mut sorted = Vec::with_capacity(leaves.len());
        for u in &uppers {
            sorted.extend_from_slice(&leaves[u.leaves.clone()]);
        }
        leaves = sorted;
    }
    Ok(TopologySection {
        background: bg,
        tiles,
        leaves,
    })
}

/// Reads the mask copy at the start of a leaf buffer and checks it against the topology.
fn read_buffer_mask(c: &mut Cursor, leaf: &LeafTopology) -> VdbResult<Mask> {
    let mask = Mask::read(c, LEAF_VOXELS)?;
    if mask.words[..] != leaf.value_mask[..] {
        return Err(c.err(format!("leaf {}: buffer mask differs from topology mask", leaf.origin)));
    }
    Ok(mask)
}

/// Reads the buffer of `leaf` at the cursor into `dst` (512 values, slot order).
pub fn read_leaf_buffer<T: VdbValue>(
    c: &mut Cursor,
    leaf: &LeafTopology,
    bg: T,
    comp: Compression,
    half: bool,
    dst: &mut [T; LEAF_VOXELS],
) -> VdbResult<()> {
    let mask = read_buffer_mask(c, leaf)?;
    read_value_block(c, &mut dst[..], &mask, bg, comp, half)
}

/// Steps over the buffer of `leaf` at the cursor with every check of [`read_leaf_buffer`]
/// except the decoding of its values.
pub fn skip_leaf_buffer<T: VdbValue>(
    c: &mut Cursor,
    leaf: &LeafTopology,
    bg: T,
    comp: Compression,
    half: bool,
) -> VdbResult<()> {
    let mask = read_buffer_mask(c, leaf)?;
    skip_value_block(c, LEAF_VOXELS, &mask, bg, comp, half)
}

/// Reads the topology and buffers of one tree.
pub fn read_tree<T: VdbValue>(c: &mut Cursor, comp: Compression, half: bool) -> VdbResult<(Tree<T>, usize)> {
    let topo = read_topology::<T>(c, comp, half)?;
    let bg = topo.background;
    let block_pos = c.pos();
    let mut leaves = Vec::with_capacity(topo.leaves.len());
    for l in &topo.leaves {
        let mut values = Box::new([bg; LEAF_VOXELS]);
        read_leaf_buffer(c, l, bg, comp, half, &mut values)?;
        leaves.push(Leaf {
            origin: l.origin,
            values,
            value_mask: l.value_mask,
        });
    }
    let tree = Tree::new(bg, leaves, topo.tiles).map_err(|m| c.err(m.0))?;
    Ok((tree, block_pos))
}

fn read_root_origin(c: &mut Cursor) -> VdbResult<IVec3> {
    let o = c.vec3i("root entry origin")?;
    if o & 4095 != IVec3::ZERO {
        return Err(c.err(format!("root entry origin {o} is not a multiple of 4096")));
    }
    Ok(o)
}

fn read_bool(c: &mut Cursor, what: &str) -> VdbResult<bool> {
    match c.u8(what)? {
        0 => Ok(false),
        1 => Ok(true),
        b => Err(c.err(format!("{what} is {b}, expected 0 or 1"))),
    }
}

#[allow(clippy::too_many_arguments)]
fn read_internal<T: VdbValue>(
    c: &mut Cursor,
    origin: IVec3,
    shape: (u32, u32),
    bg: T,
    comp: Compression,
    half: bool,
    tiles: &mut Vec<Tile<T>>,
    leaves: &mut Vec<LeafTopology>,
) -> VdbResult<()> {
    let slots = 1usize << (3 * shape.0);
    let child_mask = Mask::read(c, slots)?;
    let value_mask = Mask::read(c, slots)?;
    if child_mask.words.iter().zip(&value_mask.words).any(|(a, b)| a & b != 0) {
        return Err(c.err(format!("node at {origin}: a slot is both a child and an active tile")));
    }
    let mut values = vec![bg; slots];
    read_value_block(c, &mut values, &value_mask, bg, comp, half)?;
    let level = if shape == UPPER { 2 } else { 1 };
    let keep = |n: usize| !child_mask.get(n) && (value_mask.get(n) || values[n] != bg);
    let count = (0..slots).filter(|&n| keep(n)).count();
    if tiles.capacity() - tiles.len() < count {
        // Grow by at least a quarter, not double: a dense node adds 32768 tiles at once.
        tiles.reserve_exact(count.max(tiles.len() / 4));
    }
    for (n, v) in values.iter().enumerate() {
        let active = value_mask.get(n);
        if !child_mask.get(n) && (active || *v != bg) {
            tiles.push(Tile {
                origin: origin + slot_offset(n, shape),
                level,
                value: *v,
                active,
            });
        }
    }
    drop(values);
    for n in child_mask.iter_on() {
        let child = origin + slot_offset(n, shape);
        if shape == UPPER {
            read_internal(c, child, LOWER, bg, comp, half, tiles, leaves)?;
        } else {
            let b = c.take(64, "leaf topology mask")?;
            let mut m = [0u64; 8];
            for (w, chunk) in m.iter_mut().zip(b.chunks_exact(8)) {
                *w = u64::from_le_bytes(chunk.try_into().unwrap_or([0; 8]));
            }
            leaves.push(LeafTopology {
                origin: child,
                value_mask: m,
            });
        }
    }
    Ok(())
}

/// One internal node being assembled for writing: child slots and tile slots.
struct NodeOut<T> {
    children: BTreeMap<usize, usize>,
    tiles: Vec<(usize, T, bool)>,
}

impl<T> Default for NodeOut<T> {
    fn default() -> Self {
        NodeOut {
            children: BTreeMap::new(),
            tiles: Vec::new(),
        }
    }
}

/// An upper node being assembled: its own slots and its lower nodes by slot.
type UpperOut<T> = (NodeOut<T>, BTreeMap<usize, NodeOut<T>>);

/// Writes the topology and the leaf buffers of `tree`; returns the buffer section's offset
/// within `out`. Fails when a tile covers a node that also holds finer data.
pub fn write_tree<T: VdbValue>(out: &mut Vec<u8>, tree: &Tree<T>, comp: Compression, half: bool) -> VdbResult<usize> {
    let err = |m: String| super::bytes::VdbError { offset: 0, message: m };
    let key = |v: IVec3| (v.x, v.y, v.z);
    // Upper nodes keyed by origin, each with lower nodes keyed by slot.
    let mut uppers: BTreeMap<(i32, i32, i32), UpperOut<T>> = BTreeMap::new();
    let mut root_tiles = Vec::new();
    for (i, l) in tree.leaves.iter().enumerate() {
        let (_, lowers) = uppers.entry(key(l.origin & !4095)).or_default();
        let lower = lowers.entry(slot_of(l.origin, UPPER)).or_default();
        lower.children.insert(slot_of(l.origin, LOWER), i);
    }
    for t in &tree.tiles {
        match t.level {
            3 => root_tiles.push(*t),
            2 => uppers.entry(key(t.origin & !4095)).or_default().0.tiles.push((
                slot_of(t.origin, UPPER),
                t.value,
                t.active,
            )),
            _ => {
                let (_, lowers) = uppers.entry(key(t.origin & !4095)).or_default();
                let lower = lowers.entry(slot_of(t.origin, UPPER)).or_default();
                lower.tiles.push((slot_of(t.origin, LOWER), t.value, t.active));
            }
        }
    }
    root_tiles.sort_by_key(|t| key(t.origin));
    for t in &root_tiles {
        if uppers.contains_key(&key(t.origin)) {
            return Err(err(format!("root tile at {} overlaps finer data", t.origin)));
        }
    }
    out.put_i32(1);
    tree.background.put_le(out);
    out.put_u32(root_tiles.len() as u32);
    out.put_u32(uppers.len() as u32);
    for t in &root_tiles {
        t.origin.to_array().iter().for_each(|c| out.put_i32(*c));
        t.value.put_le(out);
        out.push(t.active as u8);
    }
    for (&(x, y, z), (upper, lowers)) in &uppers {
        let origin = IVec3::new(x, y, z);
        origin.to_array().iter().for_each(|c| out.put_i32(*c));
        let child_slots: Vec<usize> = lowers.keys().copied().collect();
        write_node(out, UPPER, &child_slots, &upper.tiles, tree.background, comp, half).map_err(err)?;
        for (ls, lower) in lowers {
            let leaf_slots: Vec<usize> = lower.children.keys().copied().collect();
            write_node(out, LOWER, &leaf_slots, &lower.tiles, tree.background, comp, half)
                .map_err(|m| err(format!("lower node {}: {m}", origin + slot_offset(*ls, UPPER))))?;
            for &li in lower.children.values() {
                tree.leaves[li]
                    .value_mask
                    .iter()
                    .for_each(|w| out.extend_from_slice(&w.to_le_bytes()));
            }
        }
    }
    let block_pos = out.len();
    for (_, lowers) in uppers.values() {
        for lower in lowers.values() {
            for &li in lower.children.values() {
                let leaf = &tree.leaves[li];
                let mask = Mask {
                    words: leaf.value_mask.to_vec(),
                };
                mask.write(out);
                write_value_block(out, &leaf.values[..], &mask, None, tree.background, comp, half);
            }
        }
    }
    Ok(block_pos)
}

fn write_node<T: VdbValue>(
    out: &mut Vec<u8>,
    shape: (u32, u32),
    child_slots: &[usize],
    tiles: &[(usize, T, bool)],
    bg: T,
    comp: Compression,
    half: bool,
) -> Result<(), String> {
    let slots = 1usize << (3 * shape.0);
    let mut child_mask = Mask::new(slots);
    let mut value_mask = Mask::new(slots);
    let zero = T::from_le(&[0u8; 12]);
    let mut values = vec![bg; slots];
    for &s in child_slots {
        child_mask.set(s, true);
        values[s] = zero;
    }
    for &(s, v, active) in tiles {
        if child_mask.get(s) {
            return Err("a tile overlaps a child node".into());
        }
        values[s] = v;
        value_mask.set(s, active);
    }
    child_mask.write(out);
    value_mask.write(out);
    write_value_block(out, &values, &value_mask, Some(&child_mask), bg, comp, half);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slots_and_offsets_are_inverse() {
        for n in [0usize, 1, 31, 32, 1023, 1024, 32767] {
            assert_eq!(slot_of(slot_offset(n, UPPER), UPPER), n);
        }
        for n in [0usize, 1, 15, 16, 255, 256, 4095] {
            assert_eq!(slot_of(slot_offset(n, LOWER) + IVec3::new(-4096, 128, 0), LOWER), n);
        }
        assert_eq!(
            slot_of(IVec3::new(-1, -1, -1), UPPER),
            32767,
            "negative coordinates wrap like OpenVDB's"
        );
    }
}
