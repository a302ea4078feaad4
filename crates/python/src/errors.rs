//! The module's exceptions and the conversion of the renderer's typed errors into them.
//!
//! Every exception derives from `translucent.Error`; its message is the one the CLI prints
//! after `Error: ` (the error and its causes, `outer: cause: ...`, as anyhow's `{:#}`), so a
//! script and a terminal say the same. [`SceneError`] also carries the file, line, column and
//! key of the error as attributes.

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

use translucent::prepare::PrepareError as RustPrepareError;

create_exception!(
    translucent,
    Error,
    PyException,
    "The base class of translucent's errors."
);
create_exception!(
    translucent,
    SceneError,
    Error,
    "A scene that does not parse or validate, or a scene file that cannot be read: the message \
     names the file, line and key (or the edit that set the key). Attributes: file, line, col, key."
);
create_exception!(
    translucent,
    PrepareError,
    Error,
    "The prepare stage failed: a field or light that cannot be baked, a folder that cannot be created."
);
create_exception!(
    translucent,
    CacheError,
    PrepareError,
    "A cache file could not be read, written, locked or baked, or a cache the scene names is stale."
);
create_exception!(translucent, ImageError, Error, "An EXR or PNG could not be written.");
create_exception!(
    translucent,
    NotEnoughMemory,
    Error,
    "The render would not fit in the available memory."
);

/// The error and its causes, `outer: cause: ...` (what the CLI prints, anyhow's `{:#}`).
pub use translucent::error_chain as chain;

/// A scene error with its position as attributes (`file`, `line`, `col`, `key`).
pub fn scene_error(e: &translucent::scene::error::SceneError) -> PyErr {
    let err = SceneError::new_err(chain(e));
    Python::attach(|py| {
        let value = err.value(py);
        // Setting attributes on a fresh exception instance cannot fail in practice; if it did,
        // the message still says everything.
        let _ = value.setattr("file", e.file.clone());
        let _ = value.setattr("line", e.line);
        let _ = value.setattr("col", e.col);
        let _ = value.setattr("key", e.key.clone());
    });
    err
}

/// A scene file that cannot be read, or a scene error.
pub fn load_error(e: &translucent::scene::LoadError) -> PyErr {
    match e {
        translucent::scene::LoadError::Scene(s) => scene_error(s),
        read => {
            let err = SceneError::new_err(chain(read));
            if let translucent::scene::LoadError::Read { path, .. } = read {
                Python::attach(|py| {
                    let value = err.value(py);
                    let _ = value.setattr("file", path.display().to_string());
                    let _ = value.setattr("line", 0);
                    let _ = value.setattr("col", 0);
                    let _ = value.setattr("key", "");
                });
            }
            err
        }
    }
}

/// A cache error (`CacheError`) or another prepare error (`PrepareError`).
pub fn prepare_error(e: &RustPrepareError) -> PyErr {
    match e {
        RustPrepareError::Cache(_) | RustPrepareError::NamedCache { .. } | RustPrepareError::StaleNamedCache { .. } => {
            CacheError::new_err(chain(e))
        }
        _ => PrepareError::new_err(chain(e)),
    }
}

/// An image that could not be written.
pub fn image_error(e: &(dyn std::error::Error + 'static)) -> PyErr {
    ImageError::new_err(chain(e))
}

/// Registers the exception classes on the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("Error", py.get_type::<Error>())?;
    m.add("SceneError", py.get_type::<SceneError>())?;
    m.add("PrepareError", py.get_type::<PrepareError>())?;
    m.add("CacheError", py.get_type::<CacheError>())?;
    m.add("ImageError", py.get_type::<ImageError>())?;
    m.add("NotEnoughMemory", py.get_type::<NotEnoughMemory>())?;
    Ok(())
}
