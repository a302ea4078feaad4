//! The error of [`super::load_scene`]: the scene file could not be read, or it is not a valid
//! scene ([`SceneError`], with file, line, column and key).
//!
//! `{}` prints the error's own message and `{:#}` the whole chain, `outer: cause: ...`, the
//! form the CLI prints.

use std::fmt;
use std::path::PathBuf;

use super::error::SceneError;

/// Why a scene file could not be loaded.
#[derive(Debug)]
pub enum LoadError {
    /// The file could not be read (`cannot read scene file <path>`).
    Read {
        /// The scene file's path.
        path: PathBuf,
        /// The system's error.
        source: std::io::Error,
    },
    /// The file was read but does not parse or validate.
    Scene(SceneError),
}

impl fmt::Display for LoadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if f.alternate() {
            return f.write_str(&crate::error::chain(self));
        }
        match self {
            LoadError::Read { path, .. } => write!(f, "cannot read scene file {}", path.display()),
            LoadError::Scene(e) => fmt::Display::fmt(e, f),
        }
    }
}

impl std::error::Error for LoadError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            LoadError::Read { source, .. } => Some(source),
            LoadError::Scene(e) => e.source(),
        }
    }
}

impl From<SceneError> for LoadError {
    fn from(e: SceneError) -> Self {
        LoadError::Scene(e)
    }
}

#[cfg(test)]
mod tests {
    /// A missing file names the path and the system's reason under `{:#}`.
    #[test]
    fn a_missing_file_names_the_path_and_the_cause() {
        let e = super::super::load_scene(std::path::Path::new("no/such/scene.toml")).unwrap_err();
        assert_eq!(e.to_string(), "cannot read scene file no/such/scene.toml");
        let full = format!("{e:#}");
        assert!(
            full.starts_with("cannot read scene file no/such/scene.toml: ") && full.len() > 43,
            "{full}"
        );
    }
}
