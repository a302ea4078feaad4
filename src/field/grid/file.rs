//! The cache file (`.tcache`): a TOML header and raw little-endian arrays.
//!
//! ```text
//! offset 0   8 bytes  magic "TLUCACHE"
//!        8   u32 LE   format version (FORMAT_VERSION)
//!        12  u32 LE   header length H (at most 1 MiB)
//!        16  H bytes  header: TOML text (serde, the `toml` crate), see [`Header`]
//!        ..  zero padding to a multiple of 64
//!        P   payload: brick table (u32), tiles, brick voxels, per-brick ranges (f32), each
//!            section padded to 64 bytes; lengths follow from the header's counts
//! ```
//!
//! The header is text so `head -c 2000 x.tcache` shows what a cache holds and why its key is
//! what it is; it is written and read with a maintained serde format (bincode is unusable:
//! its 3.0.0 release is a `compile_error!` and the crate is unmaintained, RUSTSEC-2025-0141).
//! The payload is the in-memory arrays' bytes, read straight into the final `Vec`s with one
//! `read_exact` per section (no per-element decoding), so loading costs about the time to read
//! the bytes. An xxh3-64 checksum over the payload catches corruption. Every count in the
//! header is checked against the file's length before anything is allocated. Files are
//! written to a temporary name and renamed, so an interrupted bake never leaves a partial file
//! under the final name.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Read, Write};
use std::path::Path;

use anyhow::{bail, ensure, Context};
use glam::{IVec3, UVec3};
use serde::{Deserialize, Serialize};
use xxhash_rust::xxh3::Xxh3;

use super::key::CacheKey;
use super::sparse::SparseGrid;
use super::transform::GridTransform;
use super::voxel::Voxel;
use super::BRICK_VOXELS;

/// File magic.
pub const MAGIC: &[u8; 8] = b"TLUCACHE";
/// Current format version; files of other versions are refused.
pub const FORMAT_VERSION: u32 = 1;
/// Largest accepted header.
pub const MAX_HEADER: u32 = 1 << 20;
const ALIGN: u64 = 64;

/// The header of a cache file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Header {
    /// Format version (repeats the binary field).
    pub format_version: u32,
    /// Voxel storage type (`f32`, `f16`, `rgb_f32`, `rgb_f16`).
    pub voxel: String,
    /// Hash of `params`.
    pub key: String,
    /// The parameters that determined the values.
    pub params: BTreeMap<String, String>,
    /// Index to object space.
    pub transform: GridTransform,
    /// Index of the first voxel of brick (0, 0, 0).
    pub index_min: [i32; 3],
    /// Bricks per axis.
    pub bricks: [u32; 3],
    /// Number of tiles (including the background, tile 0).
    pub tiles: u64,
    /// Number of allocated bricks.
    pub allocated_bricks: u64,
    /// Payload length in bytes.
    pub payload_bytes: u64,
    /// xxh3-64 of the payload, 16 hex digits.
    pub payload_xxh3: String,
}

fn pad(n: u64) -> u64 {
    n.div_ceil(ALIGN) * ALIGN
}

struct Layout {
    table: u64,
    tiles: u64,
    data: u64,
    ranges: u64,
}

impl Layout {
    fn new<S: Voxel>(n_table: u64, tiles: u64, bricks: u64) -> Option<Layout> {
        let vs = std::mem::size_of::<S>() as u64;
        Some(Layout {
            table: n_table.checked_mul(4)?,
            tiles: tiles.checked_mul(vs)?,
            data: bricks.checked_mul(BRICK_VOXELS as u64)?.checked_mul(vs)?,
            ranges: bricks.checked_mul(2 * S::CHANNELS as u64 * 4)?,
        })
    }

    fn total(&self) -> Option<u64> {
        pad(self.table)
            .checked_add(pad(self.tiles))?
            .checked_add(pad(self.data))?
            .checked_add(pad(self.ranges))
    }
}

fn padding_of(bytes: &[u8]) -> Vec<u8> {
    vec![0u8; (pad(bytes.len() as u64) - bytes.len() as u64) as usize]
}

/// Writes `grid` with its `key` to `path` atomically (temporary file, then rename).
pub fn write_grid<S: Voxel>(path: &Path, grid: &SparseGrid<S>, key: &CacheKey) -> anyhow::Result<u64> {
    ensure!(
        cfg!(target_endian = "little"),
        "cache files are little-endian; this host is not"
    );
    let sections: [&[u8]; 4] = [
        bytemuck::cast_slice(&grid.table),
        bytemuck::cast_slice(&grid.tiles),
        bytemuck::cast_slice(&grid.data),
        bytemuck::cast_slice(&grid.ranges),
    ];
    let mut hasher = Xxh3::new();
    let mut payload_bytes = 0;
    for s in sections {
        hasher.update(s);
        hasher.update(&padding_of(s));
        payload_bytes += pad(s.len() as u64);
    }
    let header = Header {
        format_version: FORMAT_VERSION,
        voxel: S::NAME.to_string(),
        key: key.hash_hex(),
        params: key.params.clone(),
        transform: grid.transform,
        index_min: grid.index_min.to_array(),
        bricks: grid.bricks.to_array(),
        tiles: grid.tiles.len() as u64,
        allocated_bricks: grid.allocated_bricks() as u64,
        payload_bytes,
        payload_xxh3: format!("{:016x}", hasher.digest()),
    };
    let text = toml::to_string(&header).context("cannot encode cache header")?;
    ensure!(text.len() as u64 <= MAX_HEADER as u64, "cache header too large");

    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create cache folder {}", dir.display()))?;
    let name = path
        .file_name()
        .context("cache path has no file name")?
        .to_string_lossy();
    let tmp = dir.join(format!(".{name}.tmp.{}", std::process::id()));
    let result = (|| -> anyhow::Result<u64> {
        let file = File::create(&tmp).with_context(|| format!("cannot create {}", tmp.display()))?;
        let mut w = BufWriter::new(file);
        w.write_all(MAGIC)?;
        w.write_all(&FORMAT_VERSION.to_le_bytes())?;
        w.write_all(&(text.len() as u32).to_le_bytes())?;
        w.write_all(text.as_bytes())?;
        let head = 16 + text.len() as u64;
        w.write_all(&vec![0u8; (pad(head) - head) as usize])?;
        for s in sections {
            w.write_all(s)?;
            w.write_all(&padding_of(s))?;
        }
        let file = w.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        Ok(pad(head) + payload_bytes)
    })();
    match result {
        Ok(size) => {
            std::fs::rename(&tmp, path)
                .with_context(|| format!("cannot move the cache into place at {}", path.display()))?;
            Ok(size)
        }
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e.context(format!("cannot write cache {}", path.display())))
        }
    }
}

/// Reads and validates the header of a cache file; returns it, the offset where its text ends
/// (the file's read position) and the payload offset.
pub fn read_header(path: &Path, file: &mut File, file_len: u64) -> anyhow::Result<(Header, u64, u64)> {
    let p = path.display();
    let mut fixed = [0u8; 16];
    ensure!(
        file_len >= 16,
        "{p}: not a translucent cache file (only {file_len} bytes)"
    );
    file.read_exact(&mut fixed)
        .with_context(|| format!("cannot read {p}"))?;
    if &fixed[..8] != MAGIC {
        bail!("{p}: not a translucent cache file (wrong magic)");
    }
    let version = u32::from_le_bytes(fixed[8..12].try_into().expect("4 bytes"));
    if version != FORMAT_VERSION {
        bail!("{p}: cache format version {version} is not supported (this build reads version {FORMAT_VERSION}); re-bake it");
    }
    let header_len = u32::from_le_bytes(fixed[12..16].try_into().expect("4 bytes"));
    ensure!(
        header_len <= MAX_HEADER && 16 + header_len as u64 <= file_len,
        "{p}: corrupt cache file (header length {header_len} exceeds the file)"
    );
    let mut text = vec![0u8; header_len as usize];
    file.read_exact(&mut text).with_context(|| format!("cannot read {p}"))?;
    let text = std::str::from_utf8(&text).map_err(|_| anyhow::anyhow!("{p}: corrupt cache header (not UTF-8)"))?;
    let header: Header =
        toml::from_str(text).map_err(|e| anyhow::anyhow!("{p}: corrupt cache header: {}", e.message()))?;
    ensure!(
        header.format_version == FORMAT_VERSION,
        "{p}: corrupt cache header (version fields disagree)"
    );
    let end = 16 + header_len as u64;
    Ok((header, end, pad(end)))
}

fn read_section<T: bytemuck::Pod>(file: &mut File, hasher: &mut Xxh3, count: u64) -> std::io::Result<Vec<T>> {
    let mut v = vec![T::zeroed(); count as usize];
    file.read_exact(bytemuck::cast_slice_mut(&mut v))?;
    let bytes: &[u8] = bytemuck::cast_slice(&v);
    hasher.update(bytes);
    let padding = (pad(bytes.len() as u64) - bytes.len() as u64) as usize;
    let mut pad_buf = [0u8; ALIGN as usize];
    file.read_exact(&mut pad_buf[..padding])?;
    hasher.update(&pad_buf[..padding]);
    Ok(v)
}

/// Reads a cache file written by [`write_grid`]; the grid's voxel type must be `S`.
/// Returns the grid and the key stored with it.
pub fn read_grid<S: Voxel>(path: &Path) -> anyhow::Result<(SparseGrid<S>, CacheKey)> {
    ensure!(
        cfg!(target_endian = "little"),
        "cache files are little-endian; this host is not"
    );
    let p = path.display();
    let mut file = File::open(path).with_context(|| format!("cannot open cache {p}"))?;
    let file_len = file.metadata().with_context(|| format!("cannot stat {p}"))?.len();
    let (h, header_end, offset) = read_header(path, &mut file, file_len)?;
    ensure!(
        h.voxel == S::NAME,
        "{p}: the cache holds {} voxels, expected {}",
        h.voxel,
        S::NAME
    );
    let bricks = UVec3::from_array(h.bricks);
    let n_table = (bricks.x as u64)
        .checked_mul(bricks.y as u64)
        .and_then(|n| n.checked_mul(bricks.z as u64));
    let layout = n_table.and_then(|n| Layout::new::<S>(n, h.tiles, h.allocated_bricks));
    let total = layout.as_ref().and_then(Layout::total);
    let (Some(n_table), Some(layout), Some(total)) = (n_table, layout, total) else {
        bail!("{p}: corrupt cache header (counts overflow)");
    };
    ensure!(
        total == h.payload_bytes && offset.checked_add(total) == Some(file_len),
        "{p}: truncated or corrupt cache file ({file_len} bytes; the header describes {})",
        offset.saturating_add(total)
    );
    debug_assert_eq!(
        pad(layout.table) + pad(layout.tiles) + pad(layout.data) + pad(layout.ranges),
        total
    );
    // read_header stopped at the end of the header text; skip its padding.
    let mut padding = vec![0u8; (offset - header_end) as usize];
    file.read_exact(&mut padding)
        .with_context(|| format!("cannot read {p}"))?;
    let mut hasher = Xxh3::new();
    let mut read = || -> std::io::Result<_> {
        let table: Vec<u32> = read_section(&mut file, &mut hasher, n_table)?;
        let tiles: Vec<S> = read_section(&mut file, &mut hasher, h.tiles)?;
        let data: Vec<S> = read_section(&mut file, &mut hasher, h.allocated_bricks * BRICK_VOXELS as u64)?;
        let ranges: Vec<f32> = read_section(&mut file, &mut hasher, h.allocated_bricks * 2 * S::CHANNELS as u64)?;
        Ok((table, tiles, data, ranges))
    };
    let (table, tiles, data, ranges) = read().with_context(|| format!("{p}: truncated cache file"))?;
    let digest = format!("{:016x}", hasher.digest());
    ensure!(
        digest == h.payload_xxh3,
        "{p}: corrupt cache file (payload checksum {digest} does not match the header's {})",
        h.payload_xxh3
    );
    let grid = SparseGrid::new(
        h.transform,
        IVec3::from_array(h.index_min),
        bricks,
        table,
        tiles,
        data,
        ranges,
    );
    grid.validate()
        .map_err(|e| anyhow::anyhow!("{p}: corrupt cache file: {e}"))?;
    let key = CacheKey { params: h.params };
    ensure!(
        key.hash_hex() == h.key,
        "{p}: corrupt cache header (key hash does not match its parameters)"
    );
    Ok((grid, key))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::grid::bake::bake;
    use crate::geometry::Aabb;
    use glam::Vec3;

    fn sample_grid() -> (SparseGrid<f32>, CacheKey) {
        let bounds = Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0));
        let ball = |b: &Aabb| Vec3::ZERO.clamp(b.min, b.max).length() <= 1.0;
        let (g, _) = bake::<f32>(&bounds, 0.1, 0.0, |p| (p.x * 3.0).sin().max(0.0) + p.y, ball, None).unwrap();
        let mut key = CacheKey::default();
        key.set("density.octaves", 6).set("grid.voxel_size", 0.1f32);
        (g, key)
    }

    fn written() -> (tempfile::TempDir, std::path::PathBuf, SparseGrid<f32>, CacheKey) {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("g.tcache");
        let (g, key) = sample_grid();
        write_grid(&path, &g, &key).unwrap();
        (dir, path, g, key)
    }

    fn err_of(path: &Path) -> String {
        format!("{:#}", read_grid::<f32>(path).unwrap_err())
    }

    #[test]
    fn round_trip_is_identical_and_leaves_no_temporary_file() {
        let (dir, path, g, key) = written();
        let (back, back_key) = read_grid::<f32>(&path).unwrap();
        assert_eq!(back, g);
        assert_eq!(back_key, key);
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1, "{names:?}");
        // The wrong voxel type is refused by name.
        assert!(format!("{:#}", read_grid::<[f32; 3]>(&path).unwrap_err()).contains("f32"));
    }

    #[test]
    fn truncated_files_are_refused_at_every_length() {
        let (_d, path, _, _) = written();
        let bytes = std::fs::read(&path).unwrap();
        let cut = path.with_extension("cut");
        for len in [0, 7, 15, 16, 100, bytes.len() / 2, bytes.len() - 64, bytes.len() - 1] {
            std::fs::write(&cut, &bytes[..len]).unwrap();
            let e = err_of(&cut);
            assert!(
                e.contains("truncated") || e.contains("not a translucent cache") || e.contains("corrupt"),
                "len {len}: {e}"
            );
        }
    }

    #[test]
    fn a_flipped_payload_byte_fails_the_checksum() {
        let (_d, path, _, _) = written();
        let mut bytes = std::fs::read(&path).unwrap();
        let at = bytes.len() - 200;
        bytes[at] ^= 0x40;
        std::fs::write(&path, &bytes).unwrap();
        let e = err_of(&path);
        assert!(e.contains("checksum"), "{e}");
    }

    #[test]
    fn wrong_magic_and_future_version_are_named() {
        let (_d, path, _, _) = written();
        let mut bytes = std::fs::read(&path).unwrap();
        bytes[0] = b'X';
        std::fs::write(&path, &bytes).unwrap();
        assert!(err_of(&path).contains("wrong magic"));
        bytes[0] = b'T';
        bytes[8..12].copy_from_slice(&(FORMAT_VERSION + 1).to_le_bytes());
        std::fs::write(&path, &bytes).unwrap();
        let e = err_of(&path);
        assert!(e.contains("version 2") && e.contains("re-bake"), "{e}");
    }

    #[test]
    fn huge_counts_in_a_forged_header_do_not_allocate() {
        let (_d, path, _, _) = written();
        let bytes = std::fs::read(&path).unwrap();
        let len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
        let text = std::str::from_utf8(&bytes[16..16 + len]).unwrap();
        let forged = text.replace("allocated_bricks = ", "allocated_bricks = 4000000000");
        let mut out = bytes[..12].to_vec();
        out.extend_from_slice(&(forged.len() as u32).to_le_bytes());
        out.extend_from_slice(forged.as_bytes());
        out.extend_from_slice(&bytes[16 + len..]);
        std::fs::write(&path, &out).unwrap();
        let e = err_of(&path);
        assert!(e.contains("corrupt") || e.contains("truncated"), "{e}");
    }
}
