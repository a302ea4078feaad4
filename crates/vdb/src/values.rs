//! Voxel value types (float and vec3s, full or half precision) and the value block that every
//! internal node and leaf stores (OpenVDB `readCompressedValues` / `writeCompressedValues` and
//! `MaskCompress` in `io/Compression.h`; format notes §7-§8).
//!
//! A value block is a metadata byte (0-6), optionally one or two inactive values (full width
//! even in half grids), optionally a selection mask, then one data chunk holding either every
//! value or, with active-mask compression and metadata != 6, only the active ones. The
//! inactive slots are rebuilt as follows (`bg` = the root background):
//!
//! | meta | inactive value |
//! |---|---|
//! | 0 | `bg` |
//! | 1 | `-bg` |
//! | 2 | stored `v0` |
//! | 3 | selection ? `bg` : `-bg` |
//! | 4 | selection ? `bg` : `v0` |
//! | 5 | selection ? `v1` : `v0` |
//! | 6 | all values stored |

use glam::Vec3;
use half::f16;

use super::bytes::{Cursor, VdbResult};
use super::compression::{read_chunk, skip_chunk, write_chunk, Compression};
use super::tree::Mask;

/// A voxel value type that a VDB tree can hold.
pub trait VdbValue: Copy + PartialEq + std::fmt::Debug + Send + Sync + 'static {
    /// OpenVDB's tree type name, e.g. `Tree_float_5_4_3`.
    const TREE_TYPE: &'static str;
    /// Bytes per value at full precision.
    const SIZE: usize;
    /// Scalar components per value (1 or 3).
    const COMPONENTS: usize;
    /// Decodes a full-precision value (`SIZE` bytes).
    fn from_le(b: &[u8]) -> Self;
    /// Decodes a half-precision value (`2 * COMPONENTS` bytes).
    fn from_half_le(b: &[u8]) -> Self;
    /// Appends the full-precision bytes.
    fn put_le(&self, out: &mut Vec<u8>);
    /// Appends the half-precision bytes.
    fn put_half_le(&self, out: &mut Vec<u8>);
    /// The value rounded to half precision and back.
    fn round_to_half(self) -> Self;
    /// Component-wise negation (OpenVDB's `math::negative`).
    fn negative(self) -> Self;
    /// The components as a slice-like array of up to 3 (unused ones are 0).
    fn components(&self) -> [f32; 3];
}

impl VdbValue for f32 {
    const TREE_TYPE: &'static str = "Tree_float_5_4_3";
    const SIZE: usize = 4;
    const COMPONENTS: usize = 1;
    fn from_le(b: &[u8]) -> Self {
        f32::from_le_bytes([b[0], b[1], b[2], b[3]])
    }
    fn from_half_le(b: &[u8]) -> Self {
        f16::from_le_bytes([b[0], b[1]]).to_f32()
    }
    fn put_le(&self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.to_le_bytes());
    }
    fn put_half_le(&self, out: &mut Vec<u8>) {
        out.extend_from_slice(&f16::from_f32(*self).to_le_bytes());
    }
    fn round_to_half(self) -> Self {
        f16::from_f32(self).to_f32()
    }
    fn negative(self) -> Self {
        -self
    }
    fn components(&self) -> [f32; 3] {
        [*self, 0.0, 0.0]
    }
}

impl VdbValue for Vec3 {
    const TREE_TYPE: &'static str = "Tree_vec3s_5_4_3";
    const SIZE: usize = 12;
    const COMPONENTS: usize = 3;
    fn from_le(b: &[u8]) -> Self {
        Vec3::new(f32::from_le(&b[0..4]), f32::from_le(&b[4..8]), f32::from_le(&b[8..12]))
    }
    fn from_half_le(b: &[u8]) -> Self {
        Vec3::new(
            f32::from_half_le(&b[0..2]),
            f32::from_half_le(&b[2..4]),
            f32::from_half_le(&b[4..6]),
        )
    }
    fn put_le(&self, out: &mut Vec<u8>) {
        self.to_array().iter().for_each(|c| c.put_le(out));
    }
    fn put_half_le(&self, out: &mut Vec<u8>) {
        self.to_array().iter().for_each(|c| c.put_half_le(out));
    }
    fn round_to_half(self) -> Self {
        Vec3::from_array(self.to_array().map(f32::round_to_half))
    }
    fn negative(self) -> Self {
        -self
    }
    fn components(&self) -> [f32; 3] {
        self.to_array()
    }
}

/// Reads one full-width value.
pub fn read_value<T: VdbValue>(c: &mut Cursor, what: &str) -> VdbResult<T> {
    Ok(T::from_le(c.take(T::SIZE, what)?))
}

/// The part of a value block before its data chunk: how the inactive slots are rebuilt and
/// how many values the chunk holds.
struct BlockHead<T> {
    inactive0: T,
    inactive1: T,
    selection: Option<Mask>,
    /// Values in the data chunk.
    count: usize,
    /// Bytes per stored value.
    elem: usize,
}

impl<T> BlockHead<T> {
    /// Half grids write no chunk at all for zero values (see [`write_chunk`]).
    fn has_chunk(&self, half: bool) -> bool {
        !(half && self.count == 0)
    }
}

fn read_block_head<T: VdbValue>(
    c: &mut Cursor,
    n: usize,
    mask: &Mask,
    bg: T,
    comp: Compression,
    half: bool,
) -> VdbResult<BlockHead<T>> {
    let meta = c.u8("value block metadata")?;
    if meta > 6 {
        return Err(c.err(format!("value block metadata {meta}, expected 0-6")));
    }
    let mut inactive0 = if meta == 0 { bg } else { bg.negative() };
    let mut inactive1 = bg;
    if matches!(meta, 2 | 4 | 5) {
        inactive0 = read_value(c, "inactive value")?;
        if meta == 5 {
            inactive1 = read_value(c, "second inactive value")?;
        }
    }
    let selection = if matches!(meta, 3..=5) {
        Some(Mask::read(c, n)?)
    } else {
        None
    };
    let count = if comp.active_mask && meta != 6 {
        mask.count_on()
    } else {
        n
    };
    let elem = if half { 2 * T::COMPONENTS } else { T::SIZE };
    Ok(BlockHead {
        inactive0,
        inactive1,
        selection,
        count,
        elem,
    })
}

/// Reads a value block over `N` slots into `dst` (`dst.len() == N`, `mask` = the node's value
/// mask). `bg` is the root background, `half` whether the data chunk holds binary16.
pub fn read_value_block<T: VdbValue>(
    c: &mut Cursor,
    dst: &mut [T],
    mask: &Mask,
    bg: T,
    comp: Compression,
    half: bool,
) -> VdbResult<()> {
    let n = dst.len();
    let h = read_block_head(c, n, mask, bg, comp, half)?;
    let (count, elem) = (h.count, h.elem);
    let bytes = if h.has_chunk(half) {
        read_chunk(c, count * elem, comp)?
    } else {
        Vec::new()
    };
    let decode = |b: &[u8]| if half { T::from_half_le(b) } else { T::from_le(b) };
    let mut stored = bytes.chunks_exact(elem).map(decode);
    if count == n {
        dst.iter_mut().zip(stored).for_each(|(d, v)| *d = v);
    } else {
        for (i, d) in dst.iter_mut().enumerate() {
            *d = if mask.get(i) {
                // `count` is the mask's popcount here, so the stored values never run out.
                stored.next().unwrap_or(h.inactive0)
            } else if h.selection.as_ref().is_some_and(|s| s.get(i)) {
                h.inactive1
            } else {
                h.inactive0
            };
        }
    }
    Ok(())
}

/// Steps over a value block of `n` slots with every check of [`read_value_block`] except the
/// decoding of its data chunk (see [`super::compression::skip_chunk`]).
pub fn skip_value_block<T: VdbValue>(
    c: &mut Cursor,
    n: usize,
    mask: &Mask,
    bg: T,
    comp: Compression,
    half: bool,
) -> VdbResult<()> {
    let h = read_block_head(c, n, mask, bg, comp, half)?;
    if h.has_chunk(half) {
        skip_chunk(c, h.count * h.elem, comp)?;
    }
    Ok(())
}

/// Writes a value block over `values` the way OpenVDB chooses its metadata byte. `skip` marks
/// slots that hold child nodes (their values are ignored when picking the inactive values).
/// Values must already be rounded to half precision for half grids.
pub fn write_value_block<T: VdbValue>(
    out: &mut Vec<u8>,
    values: &[T],
    mask: &Mask,
    skip: Option<&Mask>,
    bg: T,
    comp: Compression,
    half: bool,
) {
    let n = values.len();
    let (meta, v0, v1) = if comp.active_mask {
        choose_meta(values, mask, skip, bg)
    } else {
        (6, bg, bg)
    };
    out.push(meta);
    if matches!(meta, 2 | 4 | 5) {
        v0.put_le(out);
        if meta == 5 {
            v1.put_le(out);
        }
    }
    if matches!(meta, 3..=5) {
        let mut sel = Mask::new(n);
        for (i, v) in values.iter().enumerate() {
            if !mask.get(i) && *v == v1 {
                sel.set(i, true);
            }
        }
        sel.write(out);
    }
    let all = !comp.active_mask || meta == 6;
    let mut data = Vec::new();
    for (i, v) in values.iter().enumerate() {
        if all || mask.get(i) {
            if half {
                v.put_half_le(&mut data)
            } else {
                v.put_le(&mut data)
            }
        }
    }
    write_chunk(out, &data, comp, half);
}

/// OpenVDB's `MaskCompress`: the metadata byte and the inactive values `(v0, v1)` it stores.
fn choose_meta<T: VdbValue>(values: &[T], mask: &Mask, skip: Option<&Mask>, bg: T) -> (u8, T, T) {
    let mut uniq: Vec<T> = Vec::with_capacity(3);
    for (i, v) in values.iter().enumerate() {
        if mask.get(i) || skip.is_some_and(|s| s.get(i)) {
            continue;
        }
        if !uniq.contains(v) {
            uniq.push(*v);
            if uniq.len() > 2 {
                return (6, bg, bg);
            }
        }
    }
    let neg = bg.negative();
    match uniq[..] {
        [] => (0, bg, bg),
        [a] if a == bg => (0, bg, bg),
        [a] if a == neg => (1, bg, bg),
        [a] => (2, a, bg),
        [a, b] if a != bg && b != bg => (5, a, b),
        [a, b] if b == bg => (if a == neg { 3 } else { 4 }, a, bg),
        [a, _] => (if uniq[1] == neg { 3 } else { 4 }, uniq[1], a),
        _ => (6, bg, bg),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn round_trip(values: &[f32], mask: &Mask, comp: Compression, half: bool) -> (u8, Vec<f32>) {
        let mut out = Vec::new();
        write_value_block(&mut out, values, mask, None, 3.0, comp, half);
        let mut dst = vec![0f32; values.len()];
        let mut c = Cursor::new(&out);
        read_value_block(&mut c, &mut dst, mask, 3.0, comp, half).unwrap();
        assert_eq!(c.remaining(), 0);
        let mut c = Cursor::new(&out);
        skip_value_block(&mut c, values.len(), mask, 3.0, comp, half).unwrap();
        assert_eq!(c.remaining(), 0, "skipping steps over exactly the block");
        (out[0], dst)
    }

    #[test]
    fn every_metadata_case_rebuilds_the_inactive_values() {
        let mut mask = Mask::new(512);
        (0..512).step_by(3).for_each(|i| mask.set(i, true));
        let cases: [(&[f32], u8); 6] = [
            (&[3.0], 0),
            (&[-3.0], 1),
            (&[7.0], 2),
            (&[3.0, -3.0], 3),
            (&[3.0, 7.0], 4),
            (&[5.0, 7.0], 5),
        ];
        for (inactive, want_meta) in cases {
            let values: Vec<f32> = (0..512)
                .map(|i| {
                    if mask.get(i) {
                        i as f32 * 0.5
                    } else {
                        inactive[i % inactive.len()]
                    }
                })
                .collect();
            for comp in [
                Compression::DEFAULT,
                Compression::ZIP,
                Compression {
                    zip: false,
                    ..Compression::ZIP
                },
            ] {
                let (meta, got) = round_trip(&values, &mask, comp, false);
                assert_eq!(meta, want_meta, "{inactive:?}");
                assert_eq!(got, values);
            }
        }
        let many: Vec<f32> = (0..512).map(|i| i as f32).collect();
        let (meta, got) = round_trip(&many, &mask, Compression::DEFAULT, true);
        assert_eq!((meta, got), (6, many), "small integers are exact in half precision");
    }
}
