//! The Python module `translucent` (`import translucent as tl`): load a scene, edit it through
//! the description the CLI builds from, render it to float32 numpy arrays with the GIL
//! released, write the CLI's EXR, bake its caches and print its `info`.
//!
//! The layer is thin by design: a scene is a [`translucent::scene::SceneSource`] edited key by
//! key (`scene.rs`), a render the library calls of `translucent render` (`render.rs`), an
//! image the film moved into arrays (`image.rs`), errors the renderer's typed errors as
//! exceptions with the CLI's messages (`errors.rs`). `translucent.pyi` beside Cargo.toml is
//! the typed interface; docs/python.md the guide.

mod errors;
mod image;
mod render;
mod scene;
mod value;

use std::path::PathBuf;

use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Loads a scene file (TOML) and validates it: `tl.load("volumes/jade_studio.toml")`.
#[pyfunction]
fn load(py: Python<'_>, path: PathBuf) -> PyResult<scene::Scene> {
    scene::load_path(py, path)
}

/// A scene from TOML text; `path` names it in errors and relative paths resolve against its
/// folder.
#[pyfunction]
#[pyo3(signature = (text, path = None))]
fn from_toml(py: Python<'_>, text: &str, path: Option<PathBuf>) -> PyResult<scene::Scene> {
    let name = path.map_or("<string>".to_string(), |p| p.display().to_string());
    scene::load_text(py, text, &name)
}

/// A scene from a dict of the file's tables.
#[pyfunction]
#[pyo3(signature = (d, path = None))]
fn from_dict(py: Python<'_>, d: &Bound<'_, PyDict>, path: Option<PathBuf>) -> PyResult<scene::Scene> {
    let name = path.map_or("<dict>".to_string(), |p| p.display().to_string());
    scene::load_text(py, &scene::dict_to_toml(d)?, &name)
}

/// translucent: a CPU renderer for translucent materials, from Python. Load a scene
/// (`load`, `from_toml`, `from_dict`), edit it through its description
/// (`scene.render_settings.spp = 16`), render it to float32 numpy arrays with the GIL released
/// (`scene.render()`), write the CLI's EXR (`img.write("out.exr")`). See docs/python.md.
#[pymodule(name = "translucent")]
fn translucent_module(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<scene::Scene>()?;
    m.add_class::<scene::Section>()?;
    m.add_class::<image::Image>()?;
    m.add_function(wrap_pyfunction!(load, m)?)?;
    m.add_function(wrap_pyfunction!(from_toml, m)?)?;
    m.add_function(wrap_pyfunction!(from_dict, m)?)?;
    m.add_function(wrap_pyfunction!(image::write_png, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    errors::register(m)?;
    Ok(())
}
