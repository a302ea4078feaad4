//! Bounded little-endian byte cursor and the error type of the VDB reader.
//!
//! Every read goes through [`Cursor`], which checks the remaining length before it touches or
//! allocates anything: a size taken from the file is compared with what is left of the file,
//! so a corrupt length gives a [`VdbError`] naming the byte offset, never an oversized
//! allocation or a panic. OpenVDB files are little-endian with no padding or alignment.

use std::fmt;

/// An error reading or writing a `.vdb` file: what went wrong and at which byte offset.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct VdbError {
    /// Byte offset in the file where the problem was found (0 for writer errors).
    pub offset: u64,
    /// What went wrong.
    pub message: String,
}

impl fmt::Display for VdbError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "at byte {}: {}", self.offset, self.message)
    }
}

impl std::error::Error for VdbError {}

/// The reader's and writer's result.
pub type VdbResult<T> = Result<T, VdbError>;

/// A read position in a byte slice, with bounds-checked primitive reads.
#[derive(Clone, Debug)]
pub struct Cursor<'a> {
    data: &'a [u8],
    pos: usize,
}

impl<'a> Cursor<'a> {
    /// A cursor at the start of `data`.
    pub fn new(data: &'a [u8]) -> Self {
        Cursor { data, pos: 0 }
    }

    /// The current byte offset.
    pub fn pos(&self) -> usize {
        self.pos
    }

    /// Moves to absolute offset `pos` (at most the length).
    pub fn seek(&mut self, pos: usize) -> VdbResult<()> {
        if pos > self.data.len() {
            return Err(self.err(format!(
                "offset {pos} is past the end of the file ({})",
                self.data.len()
            )));
        }
        self.pos = pos;
        Ok(())
    }

    /// Bytes left after the current position.
    pub fn remaining(&self) -> usize {
        self.data.len() - self.pos
    }

    /// The whole underlying slice.
    pub fn data(&self) -> &'a [u8] {
        self.data
    }

    /// An error at the current position.
    pub fn err(&self, message: impl Into<String>) -> VdbError {
        VdbError {
            offset: self.pos as u64,
            message: message.into(),
        }
    }

    /// Fails unless `n` more bytes are available; `what` names the item for the message.
    pub fn need(&self, n: usize, what: &str) -> VdbResult<()> {
        if n > self.remaining() {
            Err(self.err(format!(
                "{what} needs {n} bytes but only {} remain (truncated or corrupt file)",
                self.remaining()
            )))
        } else {
            Ok(())
        }
    }

    /// The next `n` bytes, borrowed.
    pub fn take(&mut self, n: usize, what: &str) -> VdbResult<&'a [u8]> {
        self.need(n, what)?;
        let s = &self.data[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    /// The next `N` bytes as an array.
    pub fn array<const N: usize>(&mut self, what: &str) -> VdbResult<[u8; N]> {
        let s = self.take(N, what)?;
        let mut a = [0u8; N];
        a.copy_from_slice(s);
        Ok(a)
    }

    /// One byte.
    pub fn u8(&mut self, what: &str) -> VdbResult<u8> {
        Ok(self.array::<1>(what)?[0])
    }

    /// A little-endian `u32`.
    pub fn u32(&mut self, what: &str) -> VdbResult<u32> {
        Ok(u32::from_le_bytes(self.array(what)?))
    }

    /// A little-endian `i32`.
    pub fn i32(&mut self, what: &str) -> VdbResult<i32> {
        Ok(i32::from_le_bytes(self.array(what)?))
    }

    /// A little-endian `i64`.
    pub fn i64(&mut self, what: &str) -> VdbResult<i64> {
        Ok(i64::from_le_bytes(self.array(what)?))
    }

    /// A little-endian `f32`.
    pub fn f32(&mut self, what: &str) -> VdbResult<f32> {
        Ok(f32::from_le_bytes(self.array(what)?))
    }

    /// A little-endian `f64`.
    pub fn f64(&mut self, what: &str) -> VdbResult<f64> {
        Ok(f64::from_le_bytes(self.array(what)?))
    }

    /// Three little-endian `f64`.
    pub fn vec3d(&mut self, what: &str) -> VdbResult<glam::DVec3> {
        Ok(glam::DVec3::new(self.f64(what)?, self.f64(what)?, self.f64(what)?))
    }

    /// Three little-endian `i32`.
    pub fn vec3i(&mut self, what: &str) -> VdbResult<glam::IVec3> {
        Ok(glam::IVec3::new(self.i32(what)?, self.i32(what)?, self.i32(what)?))
    }

    /// A `u32`-length-prefixed byte string (OpenVDB `Name`), bounded by the remaining length.
    pub fn bytes_u32(&mut self, what: &str) -> VdbResult<&'a [u8]> {
        let n = self.u32(what)? as usize;
        self.take(n, what)
    }

    /// A `u32`-length-prefixed string, decoded as UTF-8 (invalid sequences replaced).
    pub fn string(&mut self, what: &str) -> VdbResult<String> {
        Ok(String::from_utf8_lossy(self.bytes_u32(what)?).into_owned())
    }
}

/// Little-endian output helpers for the writer.
pub trait PutLe {
    /// Appends a `u32`.
    fn put_u32(&mut self, v: u32);
    /// Appends an `i32`.
    fn put_i32(&mut self, v: i32);
    /// Appends an `i64`.
    fn put_i64(&mut self, v: i64);
    /// Appends an `f64`.
    fn put_f64(&mut self, v: f64);
    /// Appends a `u32`-length-prefixed string.
    fn put_str(&mut self, s: &str);
}

impl PutLe for Vec<u8> {
    fn put_u32(&mut self, v: u32) {
        self.extend_from_slice(&v.to_le_bytes());
    }
    fn put_i32(&mut self, v: i32) {
        self.extend_from_slice(&v.to_le_bytes());
    }
    fn put_i64(&mut self, v: i64) {
        self.extend_from_slice(&v.to_le_bytes());
    }
    fn put_f64(&mut self, v: f64) {
        self.extend_from_slice(&v.to_le_bytes());
    }
    fn put_str(&mut self, s: &str) {
        self.put_u32(s.len() as u32);
        self.extend_from_slice(s.as_bytes());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_past_the_end_are_errors() {
        let mut c = Cursor::new(&[1, 0, 0, 0, 5, 0]);
        assert_eq!(c.u32("a").unwrap(), 1);
        assert!(c.u32("b").is_err());
        assert_eq!(c.pos(), 4, "a failed read consumes nothing");
        // A length prefix larger than the file is refused before anything is allocated.
        let mut c = Cursor::new(&[0xff, 0xff, 0xff, 0xff, b'x']);
        assert!(c.string("name").is_err());
    }
}
