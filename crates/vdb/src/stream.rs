//! Topology-only reading and leaf-by-leaf decoding: what OpenVDB's delayed loading does, for
//! files of gigabytes (issue 17).
//!
//! [`VdbTopology::parse`] reads every grid record up to its leaf buffers (descriptor,
//! metadata, transform, root, internal nodes with their tiles, leaf masks) and steps over the
//! buffers with the descriptor's end offset, so names, counts and bounds come without
//! decoding one voxel and in the memory of the topology (80 bytes per leaf). A grid's values
//! are then decoded when wanted: [`TreeTopology::buffers`] walks the leaf buffers in file
//! order, checking each one's mask copy and chunk framing but decoding nothing, and gives
//! each leaf's byte offset; [`TreeTopology::decode_leaf`] decodes one leaf from its offset.
//! The leaves are independent, so a caller can decode them in parallel, straight into its
//! own storage, a batch at a time. [`MappedFile`] maps the file instead of reading it and
//! lets the caller hand back the pages of a batch it has decoded, so the file's bytes, a
//! tree of values and the caller's grid are never all in memory at once.
//!
//! The checks are those of [`crate::VdbFile::parse`], split between the phases: the
//! topology phase checks everything before the buffers and that the buffers start and the
//! record ends where the descriptor says; the walk checks each buffer's framing and that the
//! last one ends at the record's end; decoding checks the chunks' contents. A file without
//! grid offsets (never written by OpenVDB 3+) has its buffers walked in the topology phase to
//! find the next record. So a walk and decode of every grid fails exactly when `parse`
//! fails, and gives the same values ([`TreeTopology::read_tree`]; tests `stream_*`).

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{DVec3, IVec3, Vec3};

use super::bytes::{Cursor, VdbResult};
use super::compression::Compression;
use super::grid::{read_grid_head, world_box, GridClass, GridHead, Head, SkippedGrid, Value, ValueType};
use super::metadata::{self, FileHeader, MetaValue};
use super::topology::{read_leaf_buffer, read_topology, skip_leaf_buffer, LeafTopology};
use super::transform::Transform;
use super::tree::{bounds_active, check_tiles, count_active, Leaf, Tile, Tree, LEAF_VOXELS};
use super::values::VdbValue;
use super::FileError;

/// A tree without its leaf values: what the topology section holds, and where the leaf
/// buffers are.
#[derive(Clone, Debug)]
pub struct TreeTopology<T> {
    /// Value of every voxel not in a leaf or tile.
    pub background: T,
    /// Leaves in file (buffer) order, as [`Tree::leaves`] orders them.
    pub leaves: Vec<LeafTopology>,
    /// Tiles that are active or differ from the background, sorted as [`Tree::tiles`].
    pub tiles: Vec<Tile<T>>,
    /// How the leaf buffers are encoded (the flags of the grid that holds them).
    pub compression: Compression,
    /// Whether the leaf buffers hold binary16 values.
    pub half: bool,
    /// Byte range of the leaf buffers in the file.
    buffers: Range<usize>,
}

/// Where one leaf's buffer is, as found by [`LeafBuffers`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LeafBuffer {
    /// The leaf's index in [`TreeTopology::leaves`].
    pub leaf: usize,
    /// Byte offset of its buffer in the file.
    pub offset: usize,
    /// Byte offset just past its buffer.
    pub end: usize,
}

impl<T: VdbValue> TreeTopology<T> {
    /// Byte range of the leaf buffers in the file.
    pub fn buffer_range(&self) -> Range<usize> {
        self.buffers.clone()
    }

    /// Walks the leaf buffers of this tree in `data` (the whole file the topology was parsed
    /// from), giving each leaf's buffer offset in turn.
    pub fn buffers<'a>(&'a self, data: &'a [u8]) -> LeafBuffers<'a, T> {
        let mut c = Cursor::new(data);
        // The range was checked against this file's length; a shorter `data` fails the walk.
        let start = c.seek(self.buffers.start).err();
        LeafBuffers {
            tree: self,
            c,
            next: 0,
            pending: start,
            done: false,
        }
    }

    /// Decodes the leaf of `buf` (from [`TreeTopology::buffers`] over the same `data`) into
    /// `dst`, 512 values in [`Leaf::values`] slot order.
    pub fn decode_leaf(&self, data: &[u8], buf: &LeafBuffer, dst: &mut [T; LEAF_VOXELS]) -> VdbResult<()> {
        let mut c = Cursor::new(data);
        c.seek(buf.offset)?;
        let leaf = self
            .leaves
            .get(buf.leaf)
            .ok_or_else(|| c.err(format!("leaf {} of {}", buf.leaf, self.leaves.len())))?;
        read_leaf_buffer(&mut c, leaf, self.background, self.compression, self.half, dst)
    }

    /// Decodes every leaf, one after the other, into a [`Tree`]: the same tree
    /// [`crate::VdbFile::parse`] gives.
    pub fn read_tree(&self, data: &[u8]) -> VdbResult<Tree<T>> {
        let mut leaves = Vec::with_capacity(self.leaves.len());
        for buf in self.buffers(data) {
            let buf = buf?;
            let mut values = Box::new([self.background; LEAF_VOXELS]);
            self.decode_leaf(data, &buf, &mut values)?;
            let l = &self.leaves[buf.leaf];
            leaves.push(Leaf {
                origin: l.origin,
                values,
                value_mask: l.value_mask,
            });
        }
        Tree::new(self.background, leaves, self.tiles.clone()).map_err(|m| crate::VdbError {
            offset: self.buffers.end as u64,
            message: m.0,
        })
    }

    /// Active voxels: active leaf voxels plus the voxels of active tiles (from the masks).
    pub fn active_voxel_count(&self) -> u64 {
        count_active(self.leaves.iter().map(|l| &l.value_mask), &self.tiles)
    }

    /// Inclusive index bounds `(min, max)` of the active voxels, `None` when there are none.
    pub fn active_bounds(&self) -> Option<(IVec3, IVec3)> {
        bounds_active(self.leaves.iter().map(|l| (l.origin, &l.value_mask)), &self.tiles)
    }
}

/// The walk over a tree's leaf buffers ([`TreeTopology::buffers`]): yields each leaf's
/// [`LeafBuffer`] in file order, or one error (a bad mask copy or chunk framing, or buffers
/// that do not end where the grid record does) and then nothing.
pub struct LeafBuffers<'a, T> {
    tree: &'a TreeTopology<T>,
    c: Cursor<'a>,
    next: usize,
    pending: Option<crate::VdbError>,
    done: bool,
}

impl<T> LeafBuffers<'_, T> {
    /// The byte offset the walk has reached: every byte before it belongs to a leaf already
    /// given (or to the topology before the buffers).
    pub fn pos(&self) -> usize {
        self.c.pos()
    }
}

impl<T: VdbValue> Iterator for LeafBuffers<'_, T> {
    type Item = VdbResult<LeafBuffer>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        if let Some(e) = self.pending.take() {
            self.done = true;
            return Some(Err(e));
        }
        let t = self.tree;
        let Some(leaf) = t.leaves.get(self.next) else {
            self.done = true;
            if self.c.pos() != t.buffers.end {
                return Some(Err(self.c.err(format!(
                    "the leaf buffers end at {}, the grid record at {}",
                    self.c.pos(),
                    t.buffers.end
                ))));
            }
            return None;
        };
        let offset = self.c.pos();
        if let Err(e) = skip_leaf_buffer(&mut self.c, leaf, t.background, t.compression, t.half) {
            self.done = true;
            return Some(Err(e));
        }
        let buf = LeafBuffer {
            leaf: self.next,
            offset,
            end: self.c.pos(),
        };
        self.next += 1;
        Some(Ok(buf))
    }
}

/// A grid's topology tree, by value type; shared between a grid and its instances.
#[derive(Clone, Debug)]
pub enum TopologyTree {
    /// A `Tree_float_5_4_3`.
    Float(Arc<TreeTopology<f32>>),
    /// A `Tree_vec3s_5_4_3`.
    Vec3(Arc<TreeTopology<Vec3>>),
}

/// One grid without its leaf values: everything [`crate::VdbGrid`] has but the values.
#[derive(Clone, Debug)]
pub struct GridTopology {
    /// The grid's name (`name` metadata, else the descriptor name).
    pub name: String,
    /// The grid class (`class` metadata).
    pub grid_class: GridClass,
    /// Whether leaf and internal values are stored as binary16.
    pub half: bool,
    /// The grid's compression flags.
    pub compression: Compression,
    /// The index-to-world map.
    pub transform: Transform,
    /// All grid metadata, as stored.
    pub metadata: Vec<(String, MetaValue)>,
    /// The topology.
    pub tree: TopologyTree,
    /// The unique name of the grid whose tree this grid shares, if it is an instance.
    pub instance_parent: Option<String>,
}

macro_rules! with_topology {
    ($self:expr, $t:ident => $body:expr) => {
        match &$self.tree {
            TopologyTree::Float($t) => $body,
            TopologyTree::Vec3($t) => $body,
        }
    };
}

impl GridTopology {
    /// The topology of a `float` grid.
    pub fn float_tree(&self) -> Option<&TreeTopology<f32>> {
        match &self.tree {
            TopologyTree::Float(t) => Some(t),
            TopologyTree::Vec3(_) => None,
        }
    }

    /// The topology of a `vec3s` grid.
    pub fn vec3_tree(&self) -> Option<&TreeTopology<Vec3>> {
        match &self.tree {
            TopologyTree::Vec3(t) => Some(t),
            TopologyTree::Float(_) => None,
        }
    }

    /// The value type.
    pub fn value_type(&self) -> ValueType {
        match self.tree {
            TopologyTree::Float(_) => ValueType::Float,
            TopologyTree::Vec3(_) => ValueType::Vec3,
        }
    }

    /// The background value.
    pub fn background(&self) -> Value {
        match &self.tree {
            TopologyTree::Float(t) => Value::Float(t.background),
            TopologyTree::Vec3(t) => Value::Vec3(t.background),
        }
    }

    /// Active voxels, tiles counted by their voxels.
    pub fn active_voxel_count(&self) -> u64 {
        with_topology!(self, t => t.active_voxel_count())
    }

    /// Number of leaves and of stored tiles.
    pub fn node_counts(&self) -> (usize, usize) {
        with_topology!(self, t => (t.leaves.len(), t.tiles.len()))
    }

    /// Inclusive index bounds of the active voxels.
    pub fn index_bounds(&self) -> Option<(IVec3, IVec3)> {
        with_topology!(self, t => t.active_bounds())
    }

    /// World-space axis-aligned bounds of the active voxels, as [`crate::VdbGrid::world_bounds`].
    pub fn world_bounds(&self) -> Option<(DVec3, DVec3)> {
        let (lo, hi) = self.index_bounds()?;
        Some(world_box(&self.transform, lo, hi))
    }
}

/// The topology of every grid of a `.vdb` file: [`crate::VdbFile`] without leaf values.
#[derive(Clone, Debug)]
pub struct VdbTopology {
    /// The file header (version, UUID, file metadata).
    pub header: FileHeader,
    /// The grids of supported types, in file order.
    pub grids: Vec<GridTopology>,
    /// Grids of unsupported types that were skipped.
    pub skipped: Vec<SkippedGrid>,
}

impl VdbTopology {
    /// Parses the topology of a whole file held in memory (or mapped: only the topology
    /// sections are touched when the file has grid offsets, as every file of format 222+ has).
    pub fn parse(data: &[u8]) -> VdbResult<VdbTopology> {
        let mut c = Cursor::new(data);
        let (header, count) = metadata::read_header(&mut c)?;
        // Each grid record takes at least its three empty strings and three offsets.
        c.need(count.saturating_mul(36), "grid records")?;
        let offsets = header.has_grid_offsets;
        let mut grids = Vec::new();
        let mut trees: Vec<(String, TopologyTree)> = Vec::new();
        let mut skipped = Vec::new();
        for _ in 0..count {
            let head = match read_grid_head(&mut c, offsets)? {
                Head::Skipped(s) => {
                    skipped.push(s);
                    continue;
                }
                Head::Grid(h) => h,
            };
            let tree = if let Some(p) = &head.instance_parent {
                let found = trees.iter().find(|(n, _)| n == p).map(|(_, t)| t.clone());
                let parent_type = found.as_ref().map(|t| match t {
                    TopologyTree::Float(_) => ValueType::Float,
                    TopologyTree::Vec3(_) => ValueType::Vec3,
                });
                head.check_parent_type(&c, parent_type)?;
                found.ok_or_else(|| c.err("unreachable: parent checked"))?
            } else {
                match head.value_type {
                    ValueType::Float => TopologyTree::Float(Arc::new(read_tree_topology(&mut c, &head, offsets)?)),
                    ValueType::Vec3 => TopologyTree::Vec3(Arc::new(read_tree_topology(&mut c, &head, offsets)?)),
                }
            };
            head.check_end(&c, offsets)?;
            let (name, grid_class) = head.name_and_class();
            let head = *head;
            trees.push((head.unique_name, tree.clone()));
            grids.push(GridTopology {
                name,
                grid_class,
                half: head.half,
                compression: head.compression,
                transform: head.transform,
                metadata: head.metadata,
                tree,
                instance_parent: head.instance_parent,
            });
        }
        if c.remaining() != 0 {
            return Err(c.err(format!("{} bytes after the last grid", c.remaining())));
        }
        Ok(VdbTopology { header, grids, skipped })
    }

    /// Maps the file at `path` and parses its topology.
    pub fn open(path: &Path) -> Result<(MappedFile, VdbTopology), FileError> {
        let file = MappedFile::open(path)?;
        let topo = VdbTopology::parse(file.bytes()).map_err(|source| FileError::Format {
            path: path.to_path_buf(),
            source,
        })?;
        Ok((file, topo))
    }

    /// The first grid named `name`.
    pub fn grid(&self, name: &str) -> Option<&GridTopology> {
        self.grids.iter().find(|g| g.name == name)
    }
}

/// Reads one tree's topology at the cursor and leaves the cursor at the record's end: the
/// descriptor's end offset, or (without grid offsets) past a walk of the buffers.
fn read_tree_topology<T: VdbValue>(c: &mut Cursor, head: &GridHead, offsets: bool) -> VdbResult<TreeTopology<T>> {
    let (comp, half) = (head.compression, head.half);
    let section = read_topology::<T>(c, comp, half)?;
    let start = c.pos();
    head.check_blocks(c, start, offsets)?;
    let mut tiles = section.tiles;
    check_tiles(&mut tiles).map_err(|m| c.err(m))?;
    let mut tree = TreeTopology {
        background: section.background,
        leaves: section.leaves,
        tiles,
        compression: comp,
        half,
        buffers: start..start,
    };
    if offsets {
        // Every leaf buffer holds at least its 64-byte mask copy and a metadata byte: a
        // caller may size a grid by the leaf count before walking, so that count is bounded
        // by the file's length here (the whole-file reader fails on such a file too).
        let need = tree.leaves.len().saturating_mul(LEAF_VOXELS / 8 + 1);
        let have = (head.end_pos as usize).saturating_sub(start);
        if need > have {
            return Err(c.err(format!(
                "{} leaves need at least {need} bytes of leaf buffers, the grid record holds {have}",
                tree.leaves.len()
            )));
        }
        // Checked against the file length by `read_grid_head`; the walk checks the rest.
        c.seek(head.end_pos as usize)?;
    } else {
        for l in &tree.leaves {
            skip_leaf_buffer(c, l, tree.background, comp, half)?;
        }
    }
    tree.buffers = start..c.pos();
    Ok(tree)
}

/// A `.vdb` file mapped into memory (read-only), for [`VdbTopology`] and the leaf decoding
/// after it: pages are read from the file when first touched, and a caller that has decoded
/// a range of leaf buffers hands their pages back with [`MappedFile::release`], so a
/// gigabyte file never becomes a gigabyte of resident memory.
///
/// Like every memory-mapped reader (OpenVDB's delayed loading maps files too), this assumes
/// the file is not truncated by another process while it is mapped.
pub struct MappedFile {
    map: Option<memmap2::Mmap>,
    path: PathBuf,
}

impl MappedFile {
    /// Maps the file at `path` (an empty file maps to no bytes).
    pub fn open(path: &Path) -> Result<MappedFile, FileError> {
        let io = |source| FileError::Io {
            path: path.to_path_buf(),
            source,
        };
        let file = std::fs::File::open(path).map_err(io)?;
        let len = file.metadata().map_err(io)?.len();
        // SAFETY: the map is read-only and private to this value; its bytes are only read
        // through `bytes`, which bounds every access by the length. The remaining hazard of
        // any file mapping (another process truncating the file) is documented above.
        let map = if len == 0 {
            None
        } else {
            Some(unsafe { memmap2::Mmap::map(&file) }.map_err(io)?)
        };
        Ok(MappedFile {
            map,
            path: path.to_path_buf(),
        })
    }

    /// The file's bytes.
    pub fn bytes(&self) -> &[u8] {
        self.map.as_deref().unwrap_or(&[])
    }

    /// The path the file was opened from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Hands the resident pages of `range` (byte offsets; clipped to whole pages inside it)
    /// back to the system. Their bytes stay readable: a later read faults them in again from
    /// the page cache or the file. Failures only cost memory, so they are ignored.
    pub fn release(&self, range: Range<usize>) {
        let Some(map) = &self.map else { return };
        let page = 4096usize;
        let start = range.start.div_ceil(page) * page;
        let end = range.end.min(map.len()) / page * page;
        if start >= end {
            return;
        }
        #[cfg(unix)]
        // SAFETY: MADV_DONTNEED on a shared, read-only file mapping drops this process's page
        // table entries only; the pages' contents are the file's, so any later access (even
        // through a slice borrowed before) reads the same bytes back. The hazard memmap2
        // marks it unsafe for (private or anonymous mappings losing their contents) does not
        // apply to a read-only `Mmap::map` of a file.
        unsafe {
            let _ = map.unchecked_advise_range(memmap2::UncheckedAdvice::DontNeed, start, end - start);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_leaf_costs_80_bytes_of_topology() {
        // What the module docs and docs/vdb.md promise `info` holds per leaf.
        assert_eq!(std::mem::size_of::<LeafTopology>(), 80);
    }
}
