//! Per-grid compression flags and the data-chunk codecs (OpenVDB `io/Compression.{h,cc}`;
//! format notes §7).
//!
//! A grid's `u32` flags are ZIP = 0x1, ACTIVE_MASK = 0x2, BLOSC = 0x4 (blosc wins over zip).
//! Active-mask compression is handled by the value blocks ([`super::values`]); this file
//! reads and writes the data chunk itself:
//! * none: the raw bytes;
//! * zip: `i64 n`, then `n` bytes of zlib, or for `n <= 0` exactly `-n` raw bytes;
//! * blosc: `i64 n`, then an `n`-byte c-blosc frame ([`super::blosc`]), or `-n` raw bytes.
//!
//! The caller always knows how many bytes the chunk must decode to (at most 32768 values of
//! 12 bytes), so every chunk is checked against that size and the remaining file before
//! anything is allocated, and the zlib decoder stops at the expected size.

use std::io::{Read, Write};

use super::blosc;
use super::bytes::{Cursor, PutLe, VdbResult};

/// A grid's compression flags.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Compression {
    /// Data chunks are zlib streams (ignored when `blosc` is set).
    pub zip: bool,
    /// Only active values are stored, inactive ones are rebuilt from the background.
    pub active_mask: bool,
    /// Data chunks are blosc frames (OpenVDB's default, with `active_mask`).
    pub blosc: bool,
}

impl Compression {
    /// No compression at all: every value of every node stored raw.
    pub const NONE: Compression = Compression {
        zip: false,
        active_mask: false,
        blosc: false,
    };
    /// OpenVDB's default: blosc plus active mask.
    pub const DEFAULT: Compression = Compression {
        zip: false,
        active_mask: true,
        blosc: true,
    };
    /// zlib plus active mask.
    pub const ZIP: Compression = Compression {
        zip: true,
        active_mask: true,
        blosc: false,
    };

    /// Decodes the file's flag word; unknown bits are an error.
    pub fn from_flags(flags: u32, c: &Cursor) -> VdbResult<Compression> {
        if flags & !0x7 != 0 {
            return Err(c.err(format!("unknown compression flags {flags:#x}")));
        }
        Ok(Compression {
            zip: flags & 1 != 0,
            active_mask: flags & 2 != 0,
            blosc: flags & 4 != 0,
        })
    }

    /// The file's flag word.
    pub fn flags(&self) -> u32 {
        self.zip as u32 | (self.active_mask as u32) << 1 | (self.blosc as u32) << 2
    }

    /// A short description, e.g. `blosc + active mask`.
    pub fn describe(&self) -> String {
        let codec = if self.blosc {
            "blosc"
        } else if self.zip {
            "zip"
        } else {
            "none"
        };
        if self.active_mask {
            format!("{codec} + active mask")
        } else {
            codec.to_string()
        }
    }
}

/// Reads one data chunk that must decode to exactly `nbytes` bytes.
pub fn read_chunk(c: &mut Cursor, nbytes: usize, comp: Compression) -> VdbResult<Vec<u8>> {
    if !comp.blosc && !comp.zip {
        return Ok(c.take(nbytes, "uncompressed values")?.to_vec());
    }
    let n = c.i64("compressed chunk size")?;
    if n <= 0 {
        let raw = n.unsigned_abs();
        if raw != nbytes as u64 {
            return Err(c.err(format!("uncompressed chunk of {raw} bytes, expected {nbytes}")));
        }
        return Ok(c.take(nbytes, "uncompressed values")?.to_vec());
    }
    let at = c.pos();
    c.need(n as usize, "compressed chunk")?;
    let src = c.take(n as usize, "compressed chunk")?;
    if comp.blosc {
        blosc::decompress(src, nbytes, at)
    } else {
        let mut out = vec![0u8; nbytes];
        let mut d = flate2::read::ZlibDecoder::new(src);
        d.read_exact(&mut out)
            .map_err(|e| c.err(format!("zip chunk at byte {at}: {e}")))?;
        let mut extra = [0u8; 1];
        match d.read(&mut extra) {
            Ok(0) => Ok(out),
            Ok(_) => Err(c.err(format!("zip chunk at byte {at} holds more than {nbytes} bytes"))),
            Err(e) => Err(c.err(format!("zip chunk at byte {at}: {e}"))),
        }
    }
}

/// Steps over one data chunk that must decode to exactly `nbytes` bytes, with every check of
/// [`read_chunk`] except the decoding itself: the topology-only reader walks leaf buffers
/// this way to find where each one starts, and decodes them later (or never).
pub fn skip_chunk(c: &mut Cursor, nbytes: usize, comp: Compression) -> VdbResult<()> {
    if !comp.blosc && !comp.zip {
        c.take(nbytes, "uncompressed values")?;
        return Ok(());
    }
    let n = c.i64("compressed chunk size")?;
    if n <= 0 {
        let raw = n.unsigned_abs();
        if raw != nbytes as u64 {
            return Err(c.err(format!("uncompressed chunk of {raw} bytes, expected {nbytes}")));
        }
        c.take(nbytes, "uncompressed values")?;
        return Ok(());
    }
    c.take(n as usize, "compressed chunk")?;
    Ok(())
}

/// Writes one data chunk in the form [`read_chunk`] reads. `half` grids write nothing at all
/// for an empty chunk (OpenVDB's `HalfWriter` returns before touching the stream).
pub fn write_chunk(out: &mut Vec<u8>, data: &[u8], comp: Compression, half: bool) {
    if data.is_empty() && half {
        return;
    }
    if comp.blosc {
        match blosc::compress(data) {
            Some(frame) => {
                out.put_i64(frame.len() as i64);
                out.extend_from_slice(&frame);
            }
            None => raw(out, data),
        }
    } else if comp.zip {
        let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
        let packed = z.write_all(data).and_then(|_| z.finish()).unwrap_or_default();
        if !packed.is_empty() && packed.len() < data.len() {
            out.put_i64(packed.len() as i64);
            out.extend_from_slice(&packed);
        } else {
            raw(out, data);
        }
    } else {
        out.extend_from_slice(data);
    }
}

fn raw(out: &mut Vec<u8>, data: &[u8]) {
    out.put_i64(-(data.len() as i64));
    out.extend_from_slice(data);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chunks_round_trip_in_every_codec() {
        let data: Vec<u8> = (0..600u32).flat_map(|i| ((i / 50) as f32).to_le_bytes()).collect();
        for comp in [Compression::NONE, Compression::ZIP, Compression::DEFAULT] {
            for d in [&data[..], &data[..8], &[]] {
                let mut out = Vec::new();
                write_chunk(&mut out, d, comp, false);
                let mut c = Cursor::new(&out);
                assert_eq!(read_chunk(&mut c, d.len(), comp).unwrap(), d, "{comp:?}");
                assert_eq!(c.remaining(), 0);
                let mut c = Cursor::new(&out);
                skip_chunk(&mut c, d.len(), comp).unwrap();
                assert_eq!(c.remaining(), 0, "skipping steps over exactly the chunk");
            }
        }
    }

    #[test]
    fn wrong_sizes_are_errors() {
        let mut out = Vec::new();
        write_chunk(&mut out, &[0u8; 400], Compression::ZIP, false);
        assert!(read_chunk(&mut Cursor::new(&out), 404, Compression::ZIP).is_err());
        assert!(read_chunk(&mut Cursor::new(&out), 396, Compression::ZIP).is_err());
        let mut out = Vec::new();
        out.put_i64(i64::MAX);
        assert!(read_chunk(&mut Cursor::new(&out), 4, Compression::DEFAULT).is_err());
        assert!(skip_chunk(&mut Cursor::new(&out), 4, Compression::DEFAULT).is_err());
        let mut out = Vec::new();
        out.put_i64(i64::MIN);
        assert!(read_chunk(&mut Cursor::new(&out), 4, Compression::ZIP).is_err());
        assert!(skip_chunk(&mut Cursor::new(&out), 4, Compression::ZIP).is_err());
        let mut out = Vec::new();
        out.put_i64(-8);
        out.extend_from_slice(&[0; 8]);
        assert!(skip_chunk(&mut Cursor::new(&out), 4, Compression::ZIP).is_err());
    }
}
