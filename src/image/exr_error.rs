//! The typed error of reading and writing OpenEXR files ([`super::exr_io`]): every message
//! names the path, and the cause (the `exr` crate's error, the system's, the memory check) is
//! its [`source`](std::error::Error::source).
//!
//! `{}` prints the error's own message and `{:#}` the whole chain, `outer: cause: ...`, as
//! `anyhow`'s `{:#}` does (the CLI prints errors that way, so both read the same).

use std::fmt;
use std::path::PathBuf;

use crate::memory::NotEnoughMemory;

/// What went wrong with an EXR file.
#[derive(Debug)]
pub enum ExrError {
    /// The `exr` crate could not encode the image (`cannot write EXR <path>`).
    Encode {
        /// The EXR's path.
        path: PathBuf,
        /// The crate's error.
        source: exr::error::Error,
    },
    /// The encoded header could not be put in name order (`cannot write EXR <path>: <why>`).
    SortHeader {
        /// The EXR's path.
        path: PathBuf,
        /// Why.
        why: String,
    },
    /// The file could not be written (`cannot write EXR <path>`).
    Write {
        /// The EXR's path.
        path: PathBuf,
        /// The system's error.
        source: std::io::Error,
    },
    /// The file could not be opened or its length read (`cannot read EXR <path>`).
    Access {
        /// The EXR's path.
        path: PathBuf,
        /// The system's error.
        source: std::io::Error,
    },
    /// The `exr` crate could not read the file (`cannot read EXR <path>`).
    Read {
        /// The EXR's path.
        path: PathBuf,
        /// The crate's error.
        source: exr::error::Error,
    },
    /// The file has no image part.
    NoImagePart {
        /// The EXR's path.
        path: PathBuf,
    },
    /// The first part has no `R`, `G`, `B` channels.
    NoRgb {
        /// The EXR's path.
        path: PathBuf,
    },
    /// The header claims more than the file can hold (`<path>: corrupt EXR (...)`).
    Corrupt {
        /// The EXR's path.
        path: PathBuf,
        /// What the header claims and why it cannot be, e.g. "corrupt EXR (part 0 claims ...)".
        what: String,
    },
    /// The data window cannot be placed in the display window (it starts left of or above
    /// it): `<path>: <what>`.
    Window {
        /// The EXR's path.
        path: PathBuf,
        /// Where the windows lie.
        what: String,
    },
    /// The decoded image would not fit in memory.
    Memory(NotEnoughMemory),
}

impl fmt::Display for ExrError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if f.alternate() {
            return f.write_str(&crate::error::chain(self));
        }
        match self {
            ExrError::Encode { path, .. } | ExrError::Write { path, .. } => {
                write!(f, "cannot write EXR {}", path.display())
            }
            ExrError::SortHeader { path, why } => write!(f, "cannot write EXR {}: {why}", path.display()),
            ExrError::Access { path, .. } | ExrError::Read { path, .. } => {
                write!(f, "cannot read EXR {}", path.display())
            }
            ExrError::NoImagePart { path } => write!(f, "{}: the EXR file has no image part", path.display()),
            ExrError::NoRgb { path } => write!(f, "{}: the EXR file has no R, G, B channels", path.display()),
            ExrError::Corrupt { path, what } | ExrError::Window { path, what } => {
                write!(f, "{}: {what}", path.display())
            }
            ExrError::Memory(e) => fmt::Display::fmt(e, f),
        }
    }
}

impl std::error::Error for ExrError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            ExrError::Encode { source, .. } | ExrError::Read { source, .. } => Some(source),
            ExrError::Write { source, .. } | ExrError::Access { source, .. } => Some(source),
            ExrError::Memory(e) => e.source(),
            ExrError::SortHeader { .. } | ExrError::NoImagePart { .. } | ExrError::NoRgb { .. } => None,
            ExrError::Corrupt { .. } | ExrError::Window { .. } => None,
        }
    }
}

impl From<NotEnoughMemory> for ExrError {
    fn from(e: NotEnoughMemory) -> Self {
        ExrError::Memory(e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `{}` is the error's own message, `{:#}` its chain (what the CLI prints).
    #[test]
    fn alternate_display_prints_the_chain() {
        let e = ExrError::Access {
            path: "a.exr".into(),
            source: std::io::Error::new(std::io::ErrorKind::NotFound, "gone"),
        };
        assert_eq!(e.to_string(), "cannot read EXR a.exr");
        assert_eq!(format!("{e:#}"), "cannot read EXR a.exr: gone");
    }
}
