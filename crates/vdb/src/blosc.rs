//! The c-blosc 1 frame, decoded and encoded by hand on top of `lz4_flex` (LZ4 block format)
//! and `flate2` (zlib), with the byte shuffle.
//!
//! OpenVDB's default codec is blosc, but blosc's C library has no maintained Rust binding, so
//! this file implements the frame format of c-blosc 1.x (`README_CHUNK_FORMAT.rst`) that
//! OpenVDB writes: a 16-byte header (version, versionlz, flags, typesize, u32 nbytes, u32
//! blocksize, u32 cbytes), then, unless the frame is a plain copy, one `i32` start offset per
//! block, and for each block either one compressed stream or, when split, `typesize` streams,
//! each an `i32` length then that many bytes (a length equal to the stream's raw size means
//! stored raw). Flags: bit 0 byte shuffle, bit 1 memcpy'd (raw data after the header), bit 2
//! bit shuffle (refused), bit 4 "don't split", bits 5-7 codec (0 blosclz, 1 lz4, 3 zlib
//! supported as lz4 and zlib only; OpenVDB always uses lz4).
//!
//! Decoding is bounded: the output size is the size the caller expects (checked against the
//! header before anything is allocated), every offset and length is checked against the frame.

use std::io::Read;

use super::bytes::{Cursor, PutLe, VdbError, VdbResult};

const HEADER: usize = 16;
const FLAG_SHUFFLE: u8 = 0x1;
const FLAG_MEMCPYED: u8 = 0x2;
const FLAG_BITSHUFFLE: u8 = 0x4;
const FLAG_DONT_SPLIT: u8 = 0x10;
const CODEC_LZ4: u8 = 1;
const CODEC_ZLIB: u8 = 3;

/// Decodes one blosc frame into exactly `expected` bytes. `at` is the frame's file offset,
/// used in error messages.
pub fn decompress(frame: &[u8], expected: usize, at: usize) -> VdbResult<Vec<u8>> {
    let err = |m: String| VdbError {
        offset: at as u64,
        message: format!("blosc frame: {m}"),
    };
    let mut c = Cursor::new(frame);
    let h = c.array::<HEADER>("blosc header").map_err(|e| err(e.message))?;
    let (flags, typesize) = (h[2], h[3] as usize);
    let word = |i: usize| u32::from_le_bytes([h[i], h[i + 1], h[i + 2], h[i + 3]]) as usize;
    let (nbytes, blocksize, cbytes) = (word(4), word(8), word(12));
    if h[0] == 0 || h[0] > 3 {
        return Err(err(format!("unsupported blosc format version {}", h[0])));
    }
    if nbytes != expected {
        return Err(err(format!("holds {nbytes} bytes, expected {expected}")));
    }
    if cbytes != frame.len() {
        return Err(err(format!("header says {cbytes} bytes, chunk has {}", frame.len())));
    }
    if flags & FLAG_MEMCPYED != 0 {
        let raw = c.take(nbytes, "blosc raw data").map_err(|e| err(e.message))?;
        return Ok(raw.to_vec());
    }
    if nbytes == 0 {
        return Ok(Vec::new());
    }
    if flags & FLAG_BITSHUFFLE != 0 {
        return Err(err("bit shuffle is not supported".into()));
    }
    let codec = flags >> 5;
    if codec != CODEC_LZ4 && codec != CODEC_ZLIB {
        return Err(err(format!("codec {codec} is not supported (lz4 and zlib are)")));
    }
    if typesize == 0 || blocksize == 0 || blocksize > nbytes {
        return Err(err(format!("bad typesize {typesize} or block size {blocksize}")));
    }
    let nblocks = nbytes.div_ceil(blocksize);
    c.need(nblocks * 4, "blosc block starts").map_err(|e| err(e.message))?;
    let mut out = vec![0u8; nbytes];
    let mut tmp = vec![0u8; blocksize];
    for b in 0..nblocks {
        let start = u32::from_le_bytes(frame[HEADER + 4 * b..HEADER + 4 * b + 4].try_into().unwrap_or([0; 4]));
        let start = start as usize;
        if start < HEADER + 4 * nblocks || start >= frame.len() {
            return Err(err(format!("block {b} starts at {start}, outside the frame")));
        }
        let leftover = b == nblocks - 1 && nbytes % blocksize != 0;
        let bsize = if leftover { nbytes % blocksize } else { blocksize };
        let nsplits = if flags & FLAG_DONT_SPLIT == 0 && !leftover {
            typesize
        } else {
            1
        };
        if bsize % nsplits != 0 {
            return Err(err(format!(
                "block of {bsize} bytes does not split into {nsplits} streams"
            )));
        }
        let neblock = bsize / nsplits;
        let shuffled = flags & FLAG_SHUFFLE != 0 && typesize > 1;
        let mut bc = Cursor::new(&frame[start..]);
        for s in 0..nsplits {
            let n = bc.i32("blosc stream length").map_err(|e| err(e.message))?;
            if n <= 0 {
                return Err(err(format!("stream length {n}")));
            }
            let src = bc.take(n as usize, "blosc stream").map_err(|e| err(e.message))?;
            let dst = &mut tmp[s * neblock..(s + 1) * neblock];
            if n as usize == neblock {
                dst.copy_from_slice(src);
            } else if codec == CODEC_LZ4 {
                match lz4_flex::block::decompress_into(src, dst) {
                    Ok(k) if k == neblock => {}
                    Ok(k) => return Err(err(format!("lz4 stream gave {k} bytes, expected {neblock}"))),
                    Err(e) => return Err(err(format!("lz4: {e}"))),
                }
            } else {
                inflate_exact(src, dst).map_err(err)?;
            }
        }
        let dst = &mut out[b * blocksize..b * blocksize + bsize];
        if shuffled {
            unshuffle(typesize, &tmp[..bsize], dst);
        } else {
            dst.copy_from_slice(&tmp[..bsize]);
        }
    }
    Ok(out)
}

/// Inflates a zlib stream into exactly `dst.len()` bytes.
fn inflate_exact(src: &[u8], dst: &mut [u8]) -> Result<(), String> {
    let mut d = flate2::read::ZlibDecoder::new(src);
    d.read_exact(dst).map_err(|e| format!("zlib: {e}"))?;
    let mut extra = [0u8; 1];
    match d.read(&mut extra) {
        Ok(0) => Ok(()),
        Ok(_) => Err("zlib stream holds more data than expected".into()),
        Err(e) => Err(format!("zlib: {e}")),
    }
}

/// Blosc's byte shuffle: byte `j` of element `i` goes to `j * n + i`; trailing bytes that do
/// not fill an element are copied as they are.
pub fn shuffle(typesize: usize, src: &[u8], dst: &mut [u8]) {
    let n = src.len() / typesize;
    for i in 0..n {
        for j in 0..typesize {
            dst[j * n + i] = src[i * typesize + j];
        }
    }
    dst[n * typesize..].copy_from_slice(&src[n * typesize..]);
}

/// The inverse of [`shuffle`].
pub fn unshuffle(typesize: usize, src: &[u8], dst: &mut [u8]) {
    let n = src.len() / typesize;
    if typesize == 4 {
        // OpenVDB's case; iterators over the four streams avoid a bounds check per byte.
        let (a, rest) = src.split_at(n);
        let (b, rest) = rest.split_at(n);
        let (c, rest) = rest.split_at(n);
        let d = &rest[..n];
        for (o, ((&x, &y), (&z, &w))) in dst.chunks_exact_mut(4).zip(a.iter().zip(b).zip(c.iter().zip(d))) {
            o.copy_from_slice(&[x, y, z, w]);
        }
        dst[n * 4..].copy_from_slice(&src[n * 4..]);
        return;
    }
    for i in 0..n {
        for j in 0..typesize {
            dst[i * typesize + j] = src[j * n + i];
        }
    }
    dst[n * typesize..].copy_from_slice(&src[n * typesize..]);
}

/// Encodes `data` as one blosc frame as OpenVDB does (LZ4, byte shuffle, typesize 4, one
/// block), but as one stream with the "don't split" flag where c-blosc 1.21 would split the
/// block into 4 streams; both are valid frames for every c-blosc 1.x since 1.14. Returns `None` when the frame would not be smaller than
/// the data, in which case the caller stores the data raw (OpenVDB's `-n` form).
pub fn compress(data: &[u8]) -> Option<Vec<u8>> {
    const TYPESIZE: usize = 4;
    let mut out = Vec::with_capacity(data.len() + 32);
    out.extend_from_slice(&[2, 1, 0, TYPESIZE as u8]);
    out.put_u32(data.len() as u32);
    out.put_u32(data.len() as u32);
    out.put_u32(0); // cbytes, patched below
    if data.is_empty() {
        // OpenVDB writes a bare 16-byte header for an empty chunk.
        out[2] = FLAG_MEMCPYED | FLAG_SHUFFLE | FLAG_DONT_SPLIT | (CODEC_LZ4 << 5);
        out[8] = 1; // block size 1, as c-blosc writes it
    } else if data.len() < 128 {
        // Blosc would only copy buffers this small; the raw form is shorter.
        return None;
    } else {
        out[2] = FLAG_SHUFFLE | FLAG_DONT_SPLIT | (CODEC_LZ4 << 5);
        let mut shuffled = vec![0u8; data.len()];
        shuffle(TYPESIZE, data, &mut shuffled);
        let packed = lz4_flex::block::compress(&shuffled);
        if packed.len() + HEADER + 8 >= data.len() {
            return None;
        }
        out.put_u32((HEADER + 4) as u32); // the single block's start
        out.put_i32(packed.len() as i32);
        out.extend_from_slice(&packed);
    }
    let n = out.len();
    out[12..16].copy_from_slice(&(n as u32).to_le_bytes());
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shuffle_inverts() {
        let src: Vec<u8> = (0..103).collect();
        for ts in [2, 3, 4, 12] {
            let mut a = vec![0; 103];
            let mut b = vec![0; 103];
            shuffle(ts, &src, &mut a);
            assert_eq!(a[1], ts as u8, "second byte is byte 0 of element 1");
            unshuffle(ts, &a, &mut b);
            assert_eq!(b, src);
        }
    }

    #[test]
    fn frames_round_trip_and_sizes_are_checked() {
        let data: Vec<u8> = (0..2048u32).flat_map(|i| ((i % 7) as f32).to_le_bytes()).collect();
        let frame = compress(&data).expect("compressible");
        assert!(frame.len() < data.len());
        assert_eq!(decompress(&frame, data.len(), 0).unwrap(), data);
        assert!(decompress(&frame, data.len() + 4, 0).is_err());
        assert!(compress(&[1u8, 2, 3, 4]).is_none(), "tiny chunks are stored raw");
        assert!(decompress(&compress(&[]).unwrap(), 0, 0).unwrap().is_empty());
    }
}
