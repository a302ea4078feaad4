//! Sparse voxel grids: the baked density and colour caches (issue: the paper's "caching system
//! that pre-cached all the data needed").
//!
//! # Conventions
//! - Voxel `(i, j, k)`'s value sits at index point `(i, j, k)` (OpenVDB/NanoVDB), so the value
//!   at a position is the trilinear interpolation of the 8 index points around it, and a field
//!   that is linear in space is reproduced exactly.
//! - Every grid carries an explicit [`GridTransform`] from index space to the object space of
//!   the object it belongs to (scene units, origin at the object's origin).
//!
//! # Layout, chosen for lookup speed and memory
//! The index box of the object is split into bricks of 8^3 voxels (512 values, 2 KiB in f32, a
//! few cache lines per row of 8). A dense top-level *brick table* (one `u32` per brick, 0.2 %
//! of a brick's payload) maps each brick either to an allocated brick or to a *tile*: one value
//! for the whole brick. Bricks that do not touch the object are the background tile; bricks
//! whose 512 values are identical (fbm clamped at `min` or `max`) become tiles too. So storage
//! is spent only where the object is and the values vary.
//!
//! A lookup reads one table entry and then, when the 8 corners fall in one brick (7/8 per
//! axis, 67 % of lookups), the 8 values at fixed offsets from one base index: there is no
//! per-corner search. The remaining lookups straddle a brick face and fetch each corner through
//! the table (still O(1) each). A tile answers with no interpolation at all. We chose a table
//! plus fast path over bricks with a one-voxel apron because the apron costs 9^3/8^3 - 1 = 42 %
//! more memory for 8^3 bricks; the table's dense top level is fine for the object-sized
//! domains of a cache (a 1024^3 domain needs a 2 M-entry, 8 MiB table), unlike OpenVDB's
//! unbounded index space, which needs its tree.
//!
//! Marches do not call the lookup point by point: [`march`] steps a line through index space
//! and, on CPUs with AVX2, runs 8 steps at once through a branch-free gather kernel
//! (`march_avx2`), in which a corner across a brick face costs the same as one inside.
//!
//! Each allocated brick keeps its min and max per channel, to skip empty space; a density
//! grid's [`MajorantGrid`] (`majorant.rs`, built on first use) bounds its trilinear values per
//! brick-sized cell for the reference's delta and ratio tracking. Values are stored as f32 or, optionally, f16.

pub mod bake;
pub(crate) mod dense;
pub(crate) mod error;
pub mod file;
pub(crate) mod key;
pub mod lock;
pub mod majorant;
pub(crate) mod march;
#[cfg(target_arch = "x86_64")]
mod march_avx2;
pub(crate) mod sparse;
pub(crate) mod transform;
pub(crate) mod voxel;

pub use dense::DenseGrid;
pub use error::{CacheError, CacheResult, GridCheckError};
pub use key::CacheKey;
pub use majorant::{DensityBounds, MajorantGrid, MajorantSegment, MajorantWalk};
pub use sparse::SparseGrid;
pub use transform::GridTransform;
pub use voxel::Voxel;

/// Side length of a brick in voxels.
pub const BRICK: i32 = 8;
/// Voxels per brick.
pub const BRICK_VOXELS: usize = 512;
