//! The typed error of the prepare stage ([`super::prepare`]): a cache that cannot be read,
//! written, locked or baked ([`CacheError`], passed on as it is), a cache named in the scene
//! that is unreadable or was baked from other parameters (its key path in the scene, e.g.
//! `materials.wax.density.cache` or `lights[0].cache`, first), a field that cannot be baked,
//! and the OpenVDB export of baked fields.
//!
//! `{}` prints the error's own message and `{:#}` the whole chain, `outer: cause: ...`, the
//! form the CLI prints.

use std::fmt;
use std::path::PathBuf;

use crate::field::grid::CacheError;

/// What went wrong while preparing a scene.
#[derive(Debug)]
pub enum PrepareError {
    /// A cache file could not be read, written or locked, or a grid could not be baked.
    Cache(CacheError),
    /// The cache the scene names at `key` could not be read (`<key>` or `<key>: <advice>`).
    NamedCache {
        /// The key path in the scene, e.g. `materials.wax.density.cache`.
        key: String,
        /// What to do about it, e.g. "bake it with `translucent bake`"; may be empty.
        advice: &'static str,
        /// Why it could not be read.
        source: CacheError,
    },
    /// The cache the scene names at `key` was baked from other parameters than the scene's.
    StaleNamedCache {
        /// The key path in the scene.
        key: String,
        /// The cache file.
        path: PathBuf,
        /// The first parameter that differs, with both values.
        why: String,
        /// How `translucent bake` mends it, e.g. "on this scene (it writes the named file)";
        /// may be empty.
        rebake: &'static str,
    },
    /// A field or light that cannot be baked, e.g. "only closed shapes can be baked".
    NotBakeable(&'static str),
    /// A folder could not be created (`cannot create <dir>`).
    CreateDir {
        /// The folder.
        path: PathBuf,
        /// The system's error.
        source: std::io::Error,
    },
    /// An OpenVDB file of baked fields could not be written.
    Vdb(crate::vdb::FileError),
}

/// A result with a [`PrepareError`].
pub type PrepareResult<T> = Result<T, PrepareError>;

impl fmt::Display for PrepareError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if f.alternate() {
            return f.write_str(&crate::error::chain(self));
        }
        match self {
            PrepareError::Cache(e) => fmt::Display::fmt(e, f),
            PrepareError::NamedCache { key, advice: "", .. } => f.write_str(key),
            PrepareError::NamedCache { key, advice, .. } => write!(f, "{key}: {advice}"),
            PrepareError::StaleNamedCache { key, path, why, rebake } => {
                write!(
                    f,
                    "{key}: {} was baked from other parameters than the scene's: {why}; re-bake it with `translucent bake`",
                    path.display()
                )?;
                if !rebake.is_empty() {
                    write!(f, " {rebake}")?;
                }
                Ok(())
            }
            PrepareError::NotBakeable(what) => f.write_str(what),
            PrepareError::CreateDir { path, .. } => write!(f, "cannot create {}", path.display()),
            PrepareError::Vdb(e) => fmt::Display::fmt(e, f),
        }
    }
}

impl std::error::Error for PrepareError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            PrepareError::Cache(e) => e.source(),
            PrepareError::NamedCache { source, .. } => Some(source),
            PrepareError::CreateDir { source, .. } => Some(source),
            PrepareError::Vdb(e) => e.source(),
            PrepareError::StaleNamedCache { .. } | PrepareError::NotBakeable(_) => None,
        }
    }
}

impl From<CacheError> for PrepareError {
    fn from(e: CacheError) -> Self {
        PrepareError::Cache(e)
    }
}

impl From<crate::vdb::FileError> for PrepareError {
    fn from(e: crate::vdb::FileError) -> Self {
        PrepareError::Vdb(e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A named cache that cannot be read: the key, the advice, then the cache's own chain.
    #[test]
    fn a_named_cache_error_chains_key_advice_and_cause() {
        let e = PrepareError::NamedCache {
            key: "lights[0].cache".into(),
            advice: "bake it with `translucent bake`",
            source: CacheError::Io {
                what: "cannot open cache c.tcache".into(),
                source: std::io::Error::new(std::io::ErrorKind::NotFound, "gone"),
            },
        };
        assert_eq!(e.to_string(), "lights[0].cache: bake it with `translucent bake`");
        assert_eq!(
            format!("{e:#}"),
            "lights[0].cache: bake it with `translucent bake`: cannot open cache c.tcache: gone"
        );
        let stale = PrepareError::StaleNamedCache {
            key: "materials.wax.density.cache".into(),
            path: "w.tcache".into(),
            why: "density.octaves: scene has 5, cache has 6".into(),
            rebake: "on this scene (it writes the named file)",
        };
        assert_eq!(
            stale.to_string(),
            "materials.wax.density.cache: w.tcache was baked from other parameters than the scene's: density.octaves: scene has 5, cache has 6; re-bake it with `translucent bake` on this scene (it writes the named file)"
        );
    }
}
