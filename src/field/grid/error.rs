//! The typed error of cache files (`.tcache`: reading, writing, locking) and of baking grids
//! ([`super::bake`]): every message names the path or the parameter and the check that
//! failed, as the CLI prints it (`{:#}` of the chain, or [`crate::error::chain`]).

use thiserror::Error;

use crate::memory::NotEnoughMemory;

/// What went wrong with a cache file or a bake.
#[derive(Debug, Error)]
pub enum CacheError {
    /// A file-system operation on a cache path failed; `what` says which and where, e.g.
    /// "cannot open cache c/x.tcache".
    #[error("{what}")]
    Io {
        /// The operation and its path.
        what: String,
        /// The system's error.
        #[source]
        source: std::io::Error,
    },
    /// A cache file that fails a check: not a cache, another format version, truncated,
    /// corrupt (header, checksum, structure, per-brick ranges), impossible values, the wrong
    /// kind of grid. The message names the path and the check.
    #[error("{0}")]
    Invalid(String),
    /// A cache that cannot be written or a grid that cannot be baked with these parameters
    /// (voxel size, a grid too large for a cache, a field with non-finite values).
    #[error("{0}")]
    Unsupported(String),
    /// A bake whose estimated memory exceeds what is available.
    #[error(transparent)]
    Memory(#[from] NotEnoughMemory),
}

/// A grid or cache header that fails one of its checks (per-brick ranges, value bounds,
/// header fields, the layout a key gives, an imported transform): the message names the
/// field or voxel and the check. The caller adds the path ([`CacheError::Invalid`]).
#[derive(Clone, Debug, PartialEq, Eq, Error)]
#[error("{0}")]
pub struct GridCheckError(pub String);

impl From<String> for GridCheckError {
    fn from(s: String) -> Self {
        GridCheckError(s)
    }
}

impl From<&str> for GridCheckError {
    fn from(s: &str) -> Self {
        GridCheckError(s.to_string())
    }
}

/// A result with a [`CacheError`].
pub type CacheResult<T> = Result<T, CacheError>;

/// Context for I/O results: `.at(|| "cannot open cache x")` makes a [`CacheError::Io`].
pub(crate) trait IoContext<T> {
    /// The error, if any, as [`CacheError::Io`] with `what` as its message.
    fn at(self, what: impl FnOnce() -> String) -> CacheResult<T>;
}

impl<T> IoContext<T> for std::io::Result<T> {
    fn at(self, what: impl FnOnce() -> String) -> CacheResult<T> {
        self.map_err(|source| CacheError::Io { what: what(), source })
    }
}

/// Returns a [`CacheError::Invalid`] with a formatted message.
macro_rules! invalid {
    ($($t:tt)*) => {
        return Err($crate::field::grid::error::CacheError::Invalid(format!($($t)*)))
    };
}

/// Returns a [`CacheError::Invalid`] with a formatted message unless `cond` holds.
macro_rules! ensure_valid {
    ($cond:expr, $($t:tt)*) => {
        if !$cond {
            return Err($crate::field::grid::error::CacheError::Invalid(format!($($t)*)));
        }
    };
}

pub(crate) use {ensure_valid, invalid};
