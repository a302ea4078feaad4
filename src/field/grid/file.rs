//! The cache file (`.tcache`): a TOML header and raw little-endian arrays.
//!
//! ```text
//! offset 0   8 bytes  magic "TLUCACHE"
//!        8   u32 LE   format version (FORMAT_VERSION, 3; 2 is read too)
//!        12  u32 LE   header length H (at most 1 MiB)
//!        16  H bytes  header: TOML text (serde, the `toml` crate), see [`Header`]
//!        16+H 8 bytes u64 LE xxh3-64 of bytes [0, 16 + H): magic, version, length and text
//!        ..  zero padding to a multiple of 64 (checked to be zero)
//!        P   payload: brick table (u32), tiles, brick voxels, per-brick ranges (f32), each
//!            section padded to 64 bytes; lengths follow from the header's counts
//! ```
//!
//! The header is text so `head -c 2000 x.tcache` shows what a cache holds and why its key is
//! what it is; it is written and read with a maintained serde format (bincode is unusable:
//! its 3.0.0 release is a `compile_error!` and the crate is unmaintained, RUSTSEC-2025-0141).
//! The payload is the in-memory arrays' bytes, read straight into the final `Vec`s with one
//! `read_exact` per section (no per-element decoding), so loading costs about the time to read
//! the bytes. Every byte read is checked: an xxh3-64 checksum over the header bytes (format
//! version 2; version 1 had none, so a 2-byte edit of the origin went unnoticed) and one over
//! the payload catch corruption, the padding must be zero, and every header field must lie in
//! a documented range ([`check_header`]: a buggy writer with a valid checksum is refused too).
//! Every count in the header is checked against the file's length before anything is
//! allocated. The values are then checked for any grid (finite, per-brick ranges equal to the
//! min and max of their voxels, [`SparseGrid::check_ranges`]); role-specific value bounds
//! (density >= 0, colour in [0, 1]) are [`read_grid_within`]'s. Files are
//! written to a temporary name and renamed, so an interrupted bake never leaves a partial file
//! under the final name, and replace only a regular file or nothing (a symbolic link is
//! refused: [`crate::image::atomic_file`]).

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Read, Write};
use std::path::Path;

use super::error::{ensure_valid, invalid, CacheError, CacheResult, GridCheckError, IoContext};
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
/// Current format version, the one written; files of versions other than
/// [`READABLE_VERSIONS`] are refused.
///
/// Version 2 added the header checksum after the header text; version 3 the header's
/// `baked_for` ([`Provenance`]: the scene, object and light a cache was baked for), which
/// changes no value, so version-2 files are still read (without provenance).
pub const FORMAT_VERSION: u32 = 3;

/// The versions read: 2 (no `baked_for`) and 3.
pub const READABLE_VERSIONS: [u32; 2] = [2, 3];

/// The layout version of a cache's values, in every cache key (`format.version`): 2 since
/// format version 2 (version 3 added only provenance), so a version-2 cache keeps its name
/// and key and is read, not re-baked. Raise it with any change to what the values mean.
pub const KEY_FORMAT_VERSION: u32 = 2;
/// Largest accepted header.
pub const MAX_HEADER: u32 = 1 << 20;
const ALIGN: u64 = 64;
/// Largest accepted `|origin|` component and grid extent, scene units: the scene format's
/// coordinate bound ([`crate::geometry::MAX_COORD`]), so lookups cannot overflow.
pub const MAX_GRID_COORD: f32 = crate::geometry::MAX_COORD;
/// Accepted voxel sizes, scene units: `[MIN_VOXEL_SIZE, MAX_GRID_COORD]`.
pub const MIN_VOXEL_SIZE: f32 = 1e-6;
/// Largest `|index|` of any voxel of a cache grid (index arithmetic stays exact in f32 and
/// far from i32 overflow).
pub const MAX_INDEX: i64 = 1 << 24;

/// What a cache was baked for (format version 3): names for people (`cache list`), in no key,
/// so a cache another scene also uses records the first scene that baked it. Empty strings:
/// not known (a version-2 file, a bake outside a scene file).
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Provenance {
    /// The scene file, as the command line named it.
    #[serde(default)]
    pub scene: String,
    /// The object (`objects[I]`) and its material: `objects[0] (marble)`.
    #[serde(default)]
    pub object: String,
    /// The light's name, for a light cache.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub light: String,
}

impl Provenance {
    /// True when nothing is known.
    pub fn is_empty(&self) -> bool {
        self.scene.is_empty() && self.object.is_empty() && self.light.is_empty()
    }
}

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
    /// What the cache was baked for (version 3; empty in version 2).
    #[serde(default, skip_serializing_if = "Provenance::is_empty")]
    pub baked_for: Provenance,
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

/// The folder of cache file `path` (created if missing; `.` for a bare name) and the file's
/// name: where its temporaries and its lock file go.
pub(super) fn folder_and_name(path: &Path) -> CacheResult<(&Path, String)> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).at(|| format!("cannot create cache folder {}", dir.display()))?;
    let name = path
        .file_name()
        .ok_or_else(|| CacheError::Unsupported(format!("cache path {} has no file name", path.display())))?
        .to_string_lossy()
        .into_owned();
    Ok((dir, name))
}

/// Writes `grid` with its `key` to `path` atomically (temporary file, then rename), with no
/// provenance ([`write_grid_for`]).
pub fn write_grid<S: Voxel>(path: &Path, grid: &SparseGrid<S>, key: &CacheKey) -> CacheResult<u64> {
    write_grid_for(path, grid, key, &Provenance::default())
}

/// Writes `grid` with its `key` and what it was baked for to `path` atomically (temporary file,
/// then rename); returns the bytes written.
pub fn write_grid_for<S: Voxel>(
    path: &Path,
    grid: &SparseGrid<S>,
    key: &CacheKey,
    baked_for: &Provenance,
) -> CacheResult<u64> {
    if cfg!(target_endian = "big") {
        return Err(CacheError::Unsupported(
            "cache files are little-endian; this host is not".into(),
        ));
    }
    let sections: [&[u8]; 4] = [
        bytemuck::cast_slice(grid.table()),
        bytemuck::cast_slice(grid.tiles()),
        bytemuck::cast_slice(grid.data()),
        bytemuck::cast_slice(grid.ranges()),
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
        transform: grid.transform(),
        index_min: grid.index_min().to_array(),
        bricks: grid.bricks().to_array(),
        tiles: grid.tiles().len() as u64,
        allocated_bricks: grid.allocated_bricks() as u64,
        payload_bytes,
        payload_xxh3: format!("{:016x}", hasher.digest()),
        baked_for: baked_for.clone(),
    };
    let text =
        toml::to_string(&header).map_err(|e| CacheError::Unsupported(format!("cannot encode cache header: {e}")))?;
    if text.len() as u64 > MAX_HEADER as u64 {
        return Err(CacheError::Unsupported("cache header too large".into()));
    }

    let (dir, name) = folder_and_name(path)?;
    let tmp = dir.join(format!(".{name}.tmp.{}", std::process::id()));
    // An output replaces only a regular file or nothing (`image::atomic_file`'s rule): refused
    // before the work of writing.
    crate::image::atomic_file::check_replaceable(path).at(|| format!("cannot write cache {}", path.display()))?;
    let result = (|| -> std::io::Result<u64> {
        let file = crate::image::atomic_file::create_temporary(&tmp)?;
        let mut w = BufWriter::new(file);
        w.write_all(MAGIC)?;
        w.write_all(&FORMAT_VERSION.to_le_bytes())?;
        w.write_all(&(text.len() as u32).to_le_bytes())?;
        w.write_all(text.as_bytes())?;
        w.write_all(&header_digest(FORMAT_VERSION, text.len() as u32, text.as_bytes()).to_le_bytes())?;
        let head = 16 + text.len() as u64 + 8;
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
            crate::image::atomic_file::replace_with(&tmp, path)
                .at(|| format!("cannot move the cache into place at {}", path.display()))?;
            Ok(size)
        }
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e).at(|| format!("cannot write cache {} (through {})", path.display(), tmp.display()))
        }
    }
}

/// True only in the coverage-guided fuzz targets (`--cfg fuzzing`, tools/checks/fuzz.sh): a mutated
/// file then reaches the checks behind the two checksums (header fields, structure, ranges,
/// values) instead of failing at the checksum, as fuzzing a format with checksums needs.
/// Never set in a build of the library or the CLI.
const CHECKSUMS_OFF: bool = cfg!(fuzzing);

/// The xxh3-64 of the fixed prefix (with the file's `version`) and the header text (what the
/// header checksum covers).
fn header_digest(version: u32, header_len: u32, text: &[u8]) -> u64 {
    let mut h = Xxh3::new();
    h.update(MAGIC);
    h.update(&version.to_le_bytes());
    h.update(&header_len.to_le_bytes());
    h.update(text);
    h.digest()
}

fn is_hex(s: &str, digits: usize) -> bool {
    s.len() == digits && s.bytes().all(|b| b.is_ascii_hexdigit() && !b.is_ascii_uppercase())
}

/// Checks that every field of a parsed header lies in its documented range and that the
/// fields agree with each other; the error names the field. Holds for any grid role.
pub fn check_header(h: &Header) -> Result<(), GridCheckError> {
    let t = &h.transform;
    if !t.is_valid() {
        return Err("transform: a non-finite entry, a voxel size <= 0 or degenerate axes".into());
    }
    if let Some(c) = t.origin.iter().find(|c| c.abs() > MAX_GRID_COORD) {
        return Err(format!("transform.origin: {c} is outside [-{MAX_GRID_COORD:e}, {MAX_GRID_COORD:e}]").into());
    }
    if let Some(v) = t
        .voxel_size
        .iter()
        .find(|v| !(MIN_VOXEL_SIZE..=MAX_GRID_COORD).contains(*v))
    {
        return Err(format!("transform.voxel_size: {v} is outside [{MIN_VOXEL_SIZE:e}, {MAX_GRID_COORD:e}]").into());
    }
    if h.bricks.contains(&0) {
        return Err(format!("bricks: {:?} has an empty axis", h.bricks).into());
    }
    let n_table = h.bricks.iter().map(|&b| b as u64).product::<u64>();
    if n_table > super::bake::MAX_TABLE_BRICKS {
        return Err(format!(
            "bricks: {:?} is {n_table} bricks, more than {}",
            h.bricks,
            super::bake::MAX_TABLE_BRICKS
        )
        .into());
    }
    for a in 0..3 {
        let lo = h.index_min[a] as i64;
        let hi = lo + h.bricks[a] as i64 * super::BRICK as i64;
        if lo.abs() > MAX_INDEX || hi.abs() > MAX_INDEX {
            return Err(
                format!("index_min: axis {a} spans indices {lo}..{hi}, outside [-{MAX_INDEX}, {MAX_INDEX}]").into(),
            );
        }
        // Every voxel's object-space position stays inside the coordinate bound.
        let reach = t.origin[a].abs() as f64 + t.voxel_size[a] as f64 * lo.abs().max(hi.abs()) as f64;
        if reach > MAX_GRID_COORD as f64 {
            return Err(format!(
                "index_min, bricks and transform: axis {a} reaches {reach:e} scene units, beyond {MAX_GRID_COORD:e}"
            )
            .into());
        }
    }
    if h.tiles == 0 || h.tiles > n_table + 1 {
        return Err(format!("tiles: {} is not in [1, {}]", h.tiles, n_table + 1).into());
    }
    if h.allocated_bricks > n_table {
        return Err(format!(
            "allocated_bricks: {} is more than the table's {n_table} bricks",
            h.allocated_bricks
        )
        .into());
    }
    if !is_hex(&h.key, 32) {
        return Err(format!("key: {:?} is not 32 lower-case hex digits", h.key).into());
    }
    if !is_hex(&h.payload_xxh3, 16) {
        return Err(format!("payload_xxh3: {:?} is not 16 lower-case hex digits", h.payload_xxh3).into());
    }
    Ok(())
}

/// Reads and validates the header of a cache file (its checksum and every field,
/// [`check_header`]); returns it, the offset where the header and its checksum end (the
/// file's read position) and the payload offset.
pub fn read_header(path: &Path, file: &mut File, file_len: u64) -> CacheResult<(Header, u64, u64)> {
    let p = path.display();
    let mut fixed = [0u8; 16];
    ensure_valid!(
        file_len >= 16,
        "{p}: not a translucent cache file (only {file_len} bytes)"
    );
    file.read_exact(&mut fixed).at(|| format!("cannot read {p}"))?;
    if &fixed[..8] != MAGIC {
        invalid!("{p}: not a translucent cache file (wrong magic)");
    }
    let version = u32::from_le_bytes(fixed[8..12].try_into().expect("4 bytes"));
    if !READABLE_VERSIONS.contains(&version) {
        invalid!(
            "{p}: cache format version {version} is not supported (this build reads versions {} and {}); re-bake it",
            READABLE_VERSIONS[0],
            READABLE_VERSIONS[1]
        );
    }
    let header_len = u32::from_le_bytes(fixed[12..16].try_into().expect("4 bytes"));
    ensure_valid!(
        header_len <= MAX_HEADER && 16 + header_len as u64 <= file_len,
        "{p}: corrupt cache file (header length {header_len} exceeds the file)"
    );
    let mut text = vec![0u8; header_len as usize];
    file.read_exact(&mut text).at(|| format!("cannot read {p}"))?;
    let end = 16 + header_len as u64 + 8;
    ensure_valid!(end <= file_len, "{p}: truncated cache file (no header checksum)");
    let mut stored = [0u8; 8];
    file.read_exact(&mut stored).at(|| format!("cannot read {p}"))?;
    let digest = header_digest(version, header_len, &text);
    ensure_valid!(
        CHECKSUMS_OFF || u64::from_le_bytes(stored) == digest,
        "{p}: corrupt cache header (header checksum {:016x} does not match the stored {:016x})",
        digest,
        u64::from_le_bytes(stored)
    );
    let text = std::str::from_utf8(&text)
        .map_err(|_| CacheError::Invalid(format!("{p}: corrupt cache header (not UTF-8)")))?;
    let header: Header =
        toml::from_str(text).map_err(|e| CacheError::Invalid(format!("{p}: corrupt cache header: {}", e.message())))?;
    ensure_valid!(
        header.format_version == version,
        "{p}: corrupt cache header (version fields disagree)"
    );
    check_header(&header).map_err(|e| CacheError::Invalid(format!("{p}: corrupt cache header: {e}")))?;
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
pub fn read_grid<S: Voxel>(path: &Path) -> CacheResult<(SparseGrid<S>, CacheKey)> {
    ensure_valid!(
        cfg!(target_endian = "little"),
        "cache files are little-endian; this host is not"
    );
    let p = path.display();
    let mut file = File::open(path).at(|| format!("cannot open cache {p}"))?;
    let file_len = file.metadata().at(|| format!("cannot stat {p}"))?.len();
    let (h, header_end, offset) = read_header(path, &mut file, file_len)?;
    ensure_valid!(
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
        invalid!("{p}: corrupt cache header (counts overflow)");
    };
    ensure_valid!(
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
    file.read_exact(&mut padding).at(|| format!("cannot read {p}"))?;
    ensure_valid!(
        padding.iter().all(|&b| b == 0),
        "{p}: corrupt cache file (non-zero bytes in the header's padding)"
    );
    let mut hasher = Xxh3::new();
    let mut read = || -> std::io::Result<_> {
        let table: Vec<u32> = read_section(&mut file, &mut hasher, n_table)?;
        let tiles: Vec<S> = read_section(&mut file, &mut hasher, h.tiles)?;
        let data: Vec<S> = read_section(&mut file, &mut hasher, h.allocated_bricks * BRICK_VOXELS as u64)?;
        let ranges: Vec<f32> = read_section(&mut file, &mut hasher, h.allocated_bricks * 2 * S::CHANNELS as u64)?;
        Ok((table, tiles, data, ranges))
    };
    let (table, tiles, data, ranges) = read().at(|| format!("{p}: truncated cache file"))?;
    let digest = format!("{:016x}", hasher.digest());
    ensure_valid!(
        CHECKSUMS_OFF || digest == h.payload_xxh3,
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
    )
    .map_err(|e| GridCheckError(e.into()))
    .and_then(|grid| grid.check_ranges().map(|()| grid))
    .map_err(|e| CacheError::Invalid(format!("{p}: corrupt cache file: {e}")))?;
    let key = CacheKey { params: h.params };
    ensure_valid!(
        key.hash_hex() == h.key,
        "{p}: corrupt cache header (key hash does not match its parameters)"
    );
    Ok((grid, key))
}

/// [`read_grid`], then checks that every stored value (tiles, the background and every voxel,
/// each channel) lies in `[lo, hi]`: the role's bounds, such as `[0, inf)` for densities and
/// optical depths or `[0, 1]` for colours and transmission factors.
pub fn read_grid_within<S: Voxel>(path: &Path, lo: f32, hi: f32) -> CacheResult<(SparseGrid<S>, CacheKey)> {
    let (grid, key) = read_grid::<S>(path)?;
    grid.check_values(lo, hi)
        .map_err(|e| CacheError::Invalid(format!("{}: impossible values in the cache: {e}", path.display())))?;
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
        assert!(
            e.contains(&format!("version {} is not supported", FORMAT_VERSION + 1)) && e.contains("re-bake"),
            "{e}"
        );
    }

    /// A version-3 file carries what it was baked for; a version-2 file (no `baked_for`, its
    /// checksum over version 2) is read, grid and key equal, provenance empty.
    #[test]
    fn provenance_is_written_and_version_2_files_are_still_read() {
        let (_d, path, grid, key) = written();
        let baked_for = Provenance {
            scene: "volumes/marble.toml".into(),
            object: "objects[0] (marble)".into(),
            light: "key".into(),
        };
        write_grid_for(&path, &grid, &key, &baked_for).unwrap();
        let header = |p: &Path| {
            let mut f = File::open(p).unwrap();
            let len = f.metadata().unwrap().len();
            read_header(p, &mut f, len).unwrap().0
        };
        assert_eq!(header(&path).baked_for, baked_for);
        assert_eq!(header(&path).format_version, 3);
        // The same file as version 2 wrote it.
        let bytes = std::fs::read(&path).unwrap();
        let len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
        let text = std::str::from_utf8(&bytes[16..16 + len]).unwrap();
        let v2: String = text
            .split("\n[baked_for]")
            .next()
            .unwrap()
            .replace("format_version = 3", "format_version = 2");
        assert!(!v2.contains("baked_for") && v2 != text, "{v2}");
        let mut out = bytes[..8].to_vec();
        out.extend_from_slice(&2u32.to_le_bytes());
        out.extend_from_slice(&(v2.len() as u32).to_le_bytes());
        out.extend_from_slice(v2.as_bytes());
        out.extend_from_slice(&header_digest(2, v2.len() as u32, v2.as_bytes()).to_le_bytes());
        out.resize(pad(out.len() as u64) as usize, 0);
        out.extend_from_slice(&bytes[pad(16 + len as u64 + 8) as usize..]);
        std::fs::write(&path, &out).unwrap();
        assert_eq!(header(&path).baked_for, Provenance::default());
        let (back, back_key) = read_grid::<f32>(&path).unwrap();
        assert_eq!((back.data(), back_key), (grid.data(), key));
    }

    /// Rewrites the header text of the cache at `path` with `f` and stores a valid header
    /// checksum for it: what a buggy writer would produce.
    fn forge_header(path: &Path, f: impl Fn(&str) -> String) {
        let bytes = std::fs::read(path).unwrap();
        let len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
        let text = std::str::from_utf8(&bytes[16..16 + len]).unwrap();
        let forged = f(text);
        let mut out = bytes[..12].to_vec();
        out.extend_from_slice(&(forged.len() as u32).to_le_bytes());
        out.extend_from_slice(forged.as_bytes());
        out.extend_from_slice(&header_digest(FORMAT_VERSION, forged.len() as u32, forged.as_bytes()).to_le_bytes());
        out.resize(pad(out.len() as u64) as usize, 0);
        out.extend_from_slice(&bytes[pad(16 + len as u64 + 8) as usize..]);
        std::fs::write(path, &out).unwrap();
    }

    /// Replaces the header line that starts with `key = ` by `key = value`.
    fn with_line(text: &str, key: &str, value: &str) -> String {
        let prefix = format!("{key} = ");
        assert!(text.lines().any(|l| l.starts_with(&prefix)), "{key} not in {text}");
        text.lines()
            .map(|l| {
                if l.starts_with(&prefix) {
                    format!("{prefix}{value}")
                } else {
                    l.to_string()
                }
            })
            .collect::<Vec<_>>()
            .join("\n")
            + "\n"
    }

    #[test]
    fn huge_counts_in_a_forged_header_do_not_allocate() {
        let (_d, path, _, _) = written();
        forge_header(&path, |text| {
            text.replace("allocated_bricks = ", "allocated_bricks = 4000000000")
        });
        let e = err_of(&path);
        assert!(e.contains("corrupt") || e.contains("truncated"), "{e}");
    }

    /// Issue 12, item 1: a 2-byte edit of the header (the origin) was used silently; the
    /// header checksum refuses it.
    #[test]
    fn a_two_byte_header_edit_fails_the_header_checksum() {
        let (_d, path, _, _) = written();
        let mut bytes = std::fs::read(&path).unwrap();
        let at = bytes.windows(9).position(|w| w == b"origin = ").unwrap() + 10;
        bytes[at] = if bytes[at] == b'1' { b'2' } else { b'1' };
        bytes[at + 1] = if bytes[at + 1] == b'.' { b'5' } else { b'.' };
        std::fs::write(&path, &bytes).unwrap();
        let e = err_of(&path);
        assert!(e.contains("header checksum"), "{e}");
    }

    /// Issue 12, item 1: a checksum-valid header with values outside the documented ranges
    /// (a buggy writer) is refused, naming the field.
    #[test]
    fn out_of_range_header_fields_are_refused_by_name() {
        for (key, value, named) in [
            ("voxel_size", "[9.2e18, 0.1, 0.1]", "transform.voxel_size"),
            ("origin", "[3.4e38, 0.0, 0.0]", "transform.origin"),
            ("index_min", "[2000000000, 0, 0]", "index_min"),
            ("tiles", "0", "tiles"),
            ("key", "\"zz\"", "key"),
        ] {
            let (_d, path, _, _) = written();
            forge_header(&path, |text| with_line(text, key, value));
            let e = err_of(&path);
            assert!(e.contains("corrupt cache header") && e.contains(named), "{key}: {e}");
        }
        // The forging itself keeps a valid file valid.
        let (_d, path, g, _) = written();
        forge_header(&path, |text| text.to_string());
        assert_eq!(read_grid::<f32>(&path).unwrap().0, g);
    }

    /// Issue 12, item 1: non-zero padding after the header is refused (every byte read is
    /// checked).
    #[test]
    fn non_zero_header_padding_is_refused() {
        let (_d, path, _, _) = written();
        let mut bytes = std::fs::read(&path).unwrap();
        let len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
        let end = 16 + len + 8;
        assert!(pad(end as u64) as usize > end, "no padding to test");
        bytes[end] = 1;
        std::fs::write(&path, &bytes).unwrap();
        assert!(err_of(&path).contains("padding"));
    }

    /// Issue 12, item 2: per-brick ranges that are not their voxels' min and max (NaN, or
    /// simply wrong) are refused even with a valid checksum; values outside a role's bounds
    /// (every voxel -5 for a density) pass the generic read and fail `read_grid_within`.
    #[test]
    fn wrong_ranges_and_impossible_values_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("g.tcache");
        let (g, key) = sample_grid();
        let mut r = g.ranges().to_vec();
        r[0] = f32::NAN;
        let g = g.with_ranges(r);
        write_grid(&path, &g, &key).unwrap();
        assert!(err_of(&path).contains("stored range"), "{}", err_of(&path));
        let (g, key) = sample_grid();
        let mut r = g.ranges().to_vec();
        r[1] += 1.0;
        let g = g.with_ranges(r);
        write_grid(&path, &g, &key).unwrap();
        assert!(err_of(&path).contains("stored range"));

        let (g, key) = sample_grid();
        let constant = |v: f32| {
            SparseGrid::new(
                g.transform(),
                g.index_min(),
                g.bricks(),
                g.table().to_vec(),
                vec![v; g.tiles().len()],
                vec![v; g.data().len()],
                vec![v; g.ranges().len()],
            )
            .unwrap()
        };
        write_grid(&path, &constant(-5.0), &key).unwrap();
        assert!(read_grid::<f32>(&path).is_ok());
        let e = format!("{:#}", read_grid_within::<f32>(&path, 0.0, f32::MAX).unwrap_err());
        assert!(e.contains("impossible values") && e.contains("-5"), "{e}");
        write_grid(&path, &constant(0.5), &key).unwrap();
        assert!(read_grid_within::<f32>(&path, 0.0, f32::MAX).is_ok());
    }
}
