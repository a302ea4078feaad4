//! translucent-vdb: OpenVDB `.vdb` files, a bounded, validating reader and a writer for the
//! standard 5-4-3 tree of `float` and `vec3s` grids, full or half precision, file format
//! 222-224. It depends on nothing of the translucent renderer, which uses it for its volume
//! fields; any Rust tool that needs a reader that never panics on a corrupt file can use it.
//!
//! Why our own reader: vdb-rs 0.6 panics or aborts on corrupt input (sizes from the file go
//! straight into allocations), reads vec3s grids as empty, drops root tiles, hides the
//! background and refuses scale and affine transforms (issue 6). This reader takes the file
//! as one byte slice; every size read from it is checked against the remaining length before
//! anything is allocated, every failure is a [`VdbError`] naming the byte offset, and the
//! magic, version, offsets and node structure are validated. Blosc (OpenVDB's default codec)
//! is decoded by hand ([`blosc`]) because c-blosc has no maintained Rust crate.
//!
//! Layout, one concept per file: [`bytes`] (cursor, errors), [`metadata`] (file header and
//! metadata maps), [`transform`] (linear maps), [`compression`] and [`blosc`] (data chunk
//! codecs), [`values`] (value types and value blocks), [`tree`] (the in-memory sparse tree),
//! [`topology`] (tree sections on disk, read and write), [`grid`] (grid records and the
//! in-memory grid), [`writer`] (file and grid record encoding), [`stream`] (topology-only
//! reading of a mapped file and leaf-by-leaf decoding, for files of gigabytes).
//!
//! Coordinates: voxel `(i, j, k)` sits at index point `(i, j, k)` (it covers `[i - 1/2,
//! i + 1/2]`), and each grid's [`Transform`] maps index to world space. For a consumer such as
//! a sparse grid cache, [`Tree`] exposes its leaves (origin, 512 values, active mask) and tiles
//! (origin, level, value, active) as plain lists, and [`VdbGrid::value_at`] looks up one voxel.
//!
//! ```no_run
//! use translucent_vdb::{GridTree, Transform, Tree, VdbFile, VdbGrid};
//! # fn main() -> Result<(), translucent_vdb::FileError> {
//! let file = VdbFile::read("cloud.vdb".as_ref())?;
//! let grid = file.grid("density").expect("a density grid");
//! let tree = grid.float_tree().expect("a float grid");
//! let world_from_index = grid.transform.world_from_index();
//! for leaf in &tree.leaves { /* leaf.origin, leaf.values[slot], leaf.is_active(slot) */ }
//! for tile in &tree.tiles { /* tile.origin, tile.level, tile.value, tile.active */ }
//! let v = grid.value_at(glam::IVec3::new(1, 2, 3));
//!
//! // A big file: its topology only (names, counts, bounds), then one grid's leaves decoded
//! // one by one (or in parallel batches) into the caller's own storage.
//! let (mapped, topo) = translucent_vdb::VdbTopology::open("cloud.vdb".as_ref())?;
//! let t = topo.grid("density").and_then(|g| g.float_tree()).expect("a float grid");
//! let mut values = [0.0f32; 512];
//! for buf in t.buffers(mapped.bytes()) {
//!     let buf = buf.map_err(|source| translucent_vdb::FileError::Format { path: "cloud.vdb".into(), source })?;
//!     t.decode_leaf(mapped.bytes(), &buf, &mut values).ok();
//!     // t.leaves[buf.leaf].origin, values[slot]
//! }
//!
//! // Export: active voxels into leaves, then write.
//! let baked = Tree::from_active_voxels(0.0f32, [(glam::IVec3::ZERO, 0.5)]);
//! let out = VdbGrid::new("density", Transform::uniform(0.1, glam::DVec3::ZERO), GridTree::Float(baked.into()));
//! VdbFile::new(vec![out]).write("baked.vdb".as_ref())?;
//! # let _ = (world_from_index, v);
//! # Ok(())
//! # }
//! ```
//!
//! Limits: bool, mask, int, double and point grids are skipped (listed in
//! [`VdbFile::skipped`]); frustum transforms, bit-shuffled or blosclz/snappy/zstd blosc frames
//! and format versions before 222 are refused with an error.

#![deny(missing_docs)]

pub mod blosc;
pub mod bytes;
pub mod compression;
pub mod grid;
pub mod metadata;
pub mod stream;
pub mod topology;
pub mod transform;
pub mod tree;
pub mod values;
pub mod writer;

use std::path::{Path, PathBuf};

pub use bytes::{VdbError, VdbResult};
pub use compression::Compression;
pub use grid::{GridClass, GridTree, SkippedGrid, Value, ValueType, VdbGrid};
pub use metadata::{FileHeader, MetaValue};
pub use stream::{GridTopology, LeafBuffer, LeafBuffers, MappedFile, TopologyTree, TreeTopology, VdbTopology};
pub use topology::LeafTopology;
pub use transform::Transform;
pub use tree::{InvalidTree, Leaf, Tile, Tree};
pub use values::VdbValue;

use bytes::Cursor;
use grid::GridRecord;

/// The contents of a `.vdb` file.
#[derive(Clone, Debug)]
pub struct VdbFile {
    /// The file header (version, UUID, file metadata).
    pub header: FileHeader,
    /// The grids of supported types, in file order.
    pub grids: Vec<VdbGrid>,
    /// Grids of unsupported types that were skipped.
    pub skipped: Vec<SkippedGrid>,
}

impl VdbFile {
    /// A file holding `grids`, with an empty file metadata map.
    pub fn new(grids: Vec<VdbGrid>) -> VdbFile {
        let header = FileHeader {
            version: metadata::MAX_VERSION,
            library: (10, 0),
            has_grid_offsets: true,
            uuid: "7472616e-736c-7563-656e-740000000000".into(),
            metadata: Vec::new(),
        };
        VdbFile {
            header,
            grids,
            skipped: Vec::new(),
        }
    }

    /// Parses a whole file held in memory.
    pub fn parse(data: &[u8]) -> VdbResult<VdbFile> {
        let mut c = Cursor::new(data);
        let (header, count) = metadata::read_header(&mut c)?;
        // Each grid record takes at least its three empty strings and three offsets.
        c.need(count.saturating_mul(36), "grid records")?;
        let mut grids = Vec::new();
        let mut trees: Vec<(String, GridTree)> = Vec::new();
        let mut skipped = Vec::new();
        for _ in 0..count {
            match grid::read_grid(&mut c, &trees, header.has_grid_offsets)? {
                GridRecord::Grid(g, unique) => {
                    trees.push((unique, g.tree.clone()));
                    grids.push(*g);
                }
                GridRecord::Skipped(s) => skipped.push(s),
            }
        }
        if c.remaining() != 0 {
            return Err(c.err(format!("{} bytes after the last grid", c.remaining())));
        }
        Ok(VdbFile { header, grids, skipped })
    }

    /// Reads and parses the file at `path`.
    pub fn read(path: &Path) -> Result<VdbFile, FileError> {
        let data = std::fs::read(path).map_err(|source| FileError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        VdbFile::parse(&data).map_err(|source| FileError::Format {
            path: path.to_path_buf(),
            source,
        })
    }

    /// The first grid named `name`.
    pub fn grid(&self, name: &str) -> Option<&VdbGrid> {
        self.grids.iter().find(|g| g.name == name)
    }

    /// Encodes the file (format 224, readable by OpenVDB 6 and later); see [`writer`].
    pub fn to_bytes(&self) -> VdbResult<Vec<u8>> {
        writer::to_bytes(self)
    }

    /// Writes the file to `path`.
    pub fn write(&self, path: &Path) -> Result<(), FileError> {
        let bytes = self.to_bytes().map_err(|source| FileError::Format {
            path: path.to_path_buf(),
            source,
        })?;
        std::fs::write(path, bytes).map_err(|source| FileError::Io {
            path: path.to_path_buf(),
            source,
        })
    }
}

/// An error reading or writing a `.vdb` file on disk: the file system's, or the format's
/// ([`VdbError`], with its byte offset). The message names the path; the cause is the
/// error's source.
#[derive(Debug, thiserror::Error)]
pub enum FileError {
    /// The file could not be read or written.
    #[error("cannot access {}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The bytes are not a valid file (reading), or the grids cannot be encoded (writing).
    #[error("{}", path.display())]
    Format {
        /// The file.
        path: PathBuf,
        /// What is wrong, and where.
        source: VdbError,
    },
}
