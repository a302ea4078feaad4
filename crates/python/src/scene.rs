//! `translucent.Scene`: a scene description, edited from Python, built by the renderer's one
//! validated build.
//!
//! A `Scene` holds the [`SceneSource`] the CLI builds from: the parsed TOML, every default
//! filled in. An edit (`scene.set("render.spp", 16)`, `scene.render_settings.spp = 16`,
//! `scene.materials["jade"].albedo = ...`) writes the value into the description as TOML would
//! hold it (serialise, set the key, deserialise: a value of the wrong type is refused at once)
//! and records it with [`SceneSource::edit`], as a CLI flag does; the build (at `validate`,
//! `render`, `bake`, `info`) checks it with the file's ranges, and its error names the edit
//! (`render.spp = 0: render.spp: must be in [1, 1048576], got 0`). So Python can build only
//! scenes the file format could describe. The built scene is kept until the next edit.
//!
//! [`Section`] is the proxy of a table or an array of tables (`scene.materials["jade"]`,
//! `scene.lights[0]`): attribute and item access read and edit the keys below it.

use std::path::PathBuf;

use pyo3::exceptions::{PyAttributeError, PyKeyError, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use toml::Value;

use translucent::scene::desc::SceneDesc;
use translucent::scene::error::SceneError as RustSceneError;
use translucent::scene::{LoadedScene, SceneSource, DEFAULT_SCENE};

use crate::errors::{load_error, scene_error, SceneError};
use crate::value::{self, join_path, parse_path, Step};

/// A scene: its description (every default filled in) and the edits made to it.
#[pyclass(module = "translucent")]
pub struct Scene {
    pub(crate) source: SceneSource,
    /// The build of the current description, until the next edit.
    built: Option<LoadedScene>,
}

impl Scene {
    fn new(source: SceneSource) -> Scene {
        Scene { source, built: None }
    }

    /// The description as a TOML value.
    fn value(&self) -> PyResult<Value> {
        Value::try_from(self.source.desc())
            .map_err(|e| SceneError::new_err(format!("cannot write the scene description as TOML: {e}")))
    }

    /// Builds the description (once per edit), with the GIL released: meshes and grids load.
    pub(crate) fn loaded(&mut self, py: Python<'_>) -> PyResult<&LoadedScene> {
        if self.built.is_none() {
            let source = self.source.clone();
            let built = py.detach(|| source.build(None)).map_err(|e| scene_error(&e))?;
            self.built = Some(built);
        }
        Ok(self.built.as_ref().expect("built above"))
    }

    /// Sets `key` to `value` (`None` removes it) in the description, as an edit named `flag`.
    pub(crate) fn set_value(&mut self, key: &str, value: Option<Value>, flag: String) -> PyResult<()> {
        let steps = parse_path(key)?;
        let mut root = self.value()?;
        value::set(&mut root, &steps, value)?;
        let key = join_path(&steps);
        let desc: SceneDesc = root.try_into().map_err(|e: toml::de::Error| {
            scene_error(&RustSceneError {
                file: flag.clone(),
                line: 0,
                col: 0,
                key: key.clone(),
                message: e.message().trim().to_string(),
            })
        })?;
        self.source.edit(&flag, &key, |d| *d = desc);
        self.built = None;
        Ok(())
    }
}

/// The text an edit is named by in errors: `render.spp = 0`.
fn edit_name(key: &str, value: &Bound<'_, PyAny>) -> PyResult<String> {
    if value.is_none() {
        return Ok(format!("del {key}"));
    }
    Ok(format!("{key} = {}", value.repr()?))
}

/// Reads and parses a scene file, and builds it (raising `SceneError` when it does not
/// validate).
pub fn load_path(py: Python<'_>, path: PathBuf) -> PyResult<Scene> {
    let source = py.detach(|| SceneSource::read(&path)).map_err(|e| load_error(&e))?;
    let mut scene = Scene::new(source);
    scene.loaded(py)?;
    Ok(scene)
}

/// Parses TOML text named `name` (relative paths resolve against its folder) and builds it.
pub fn load_text(py: Python<'_>, text: &str, name: &str) -> PyResult<Scene> {
    let source = SceneSource::parse(name, text).map_err(|e| scene_error(&e))?;
    let mut scene = Scene::new(source);
    scene.loaded(py)?;
    Ok(scene)
}

/// The TOML text of a dict (what a file with those keys would hold).
pub fn dict_to_toml(d: &Bound<'_, PyDict>) -> PyResult<String> {
    let v = value::to_toml(d.as_any())?;
    toml::to_string(&v).map_err(|e| PyTypeError::new_err(format!("the dict is not a TOML document: {e}")))
}

#[pymethods]
impl Scene {
    /// Loads a scene file (TOML) and validates it; relative paths resolve against its folder.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Scene> {
        load_path(py, path)
    }

    /// A scene from TOML text; `path` names it in errors and relative paths resolve against
    /// its folder (default: `<string>` in the working folder).
    #[staticmethod]
    #[pyo3(signature = (text, path = None))]
    fn from_toml(py: Python<'_>, text: &str, path: Option<PathBuf>) -> PyResult<Scene> {
        let name = path.map_or("<string>".to_string(), |p| p.display().to_string());
        load_text(py, text, &name)
    }

    /// A scene from a dict of the file's tables (`{"camera": {...}, "lights": [{...}]}`);
    /// `path` as for `from_toml` (default `<dict>`).
    #[staticmethod]
    #[pyo3(signature = (d, path = None))]
    fn from_dict(py: Python<'_>, d: &Bound<'_, PyDict>, path: Option<PathBuf>) -> PyResult<Scene> {
        let name = path.map_or("<dict>".to_string(), |p| p.display().to_string());
        load_text(py, &dict_to_toml(d)?, &name)
    }

    /// The built-in default scene (`translucent render` without a scene file).
    #[staticmethod]
    fn default(py: Python<'_>) -> PyResult<Scene> {
        load_text(py, DEFAULT_SCENE, "<built-in default scene>")
    }

    /// The value at a key path (`"render.spp"`, `"lights[0].power"`): tables as dicts.
    fn get(&self, py: Python<'_>, key: &str) -> PyResult<Py<PyAny>> {
        value::get_py(py, &self.value()?, &parse_path(key)?)
    }

    /// Sets the value at a key path (`None` removes the key, where the format allows it);
    /// checked by the next build, whose errors name this edit.
    fn set(&mut self, key: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let flag = edit_name(key, value)?;
        let v = if value.is_none() {
            None
        } else {
            Some(value::to_toml(value)?)
        };
        self.set_value(key, v, flag)
    }

    /// Builds the scene as a render would (every value checked, meshes and grids loaded),
    /// raising `SceneError`.
    fn validate(&mut self, py: Python<'_>) -> PyResult<()> {
        self.loaded(py).map(|_| ())
    }

    /// The text of `translucent info`: the validated scene with every default, the estimated
    /// work, and what the light caches already in the default cache folder would do (as the
    /// command reads them: `$TRANSLUCENT_CACHE_DIR` or `translucent-cache`; nothing is baked).
    fn info(&mut self, py: Python<'_>) -> PyResult<String> {
        let loaded = self.loaded(py)?;
        let dir = translucent::prepare::field_cache::default_dir();
        translucent::info::scene_info_with_caches(loaded, Some(&dir))
            .map_err(|e| SceneError::new_err(crate::errors::chain(&e)))
    }

    /// The description as a dict, every default filled in.
    fn to_dict(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        value::to_py(py, &self.value()?)
    }

    /// The description as TOML text (what `translucent render` would read to render the same).
    fn to_toml(&self) -> PyResult<String> {
        toml::to_string(self.source.desc()).map_err(|e| SceneError::new_err(e.to_string()))
    }

    /// The scene's fingerprint (hex): the identity of the description and the files it names.
    #[getter]
    fn fingerprint(&mut self, py: Python<'_>) -> PyResult<String> {
        Ok(format!("{:032x}", self.loaded(py)?.fingerprint.hash()))
    }

    /// `[render]`: `scene.render_settings.spp = 16`.
    #[getter]
    fn render_settings(slf: Py<Self>) -> Section {
        Section::new(slf, "render")
    }

    /// `[camera]`.
    #[getter]
    fn camera(slf: Py<Self>) -> Section {
        Section::new(slf, "camera")
    }

    /// `[materials]`: `scene.materials["jade"].g = 0.5`.
    #[getter]
    fn materials(slf: Py<Self>) -> Section {
        Section::new(slf, "materials")
    }

    /// `[[lights]]`: `scene.lights[0].power = [1, 1, 1]`.
    #[getter]
    fn lights(slf: Py<Self>) -> Section {
        Section::new(slf, "lights")
    }

    /// `[[objects]]`.
    #[getter]
    fn objects(slf: Py<Self>) -> Section {
        Section::new(slf, "objects")
    }

    /// The image size `(width, height)` of the current description.
    #[getter]
    fn resolution(&self) -> (u32, u32) {
        let r = self.source.desc().camera.resolution;
        (r[0], r[1])
    }

    /// Renders the scene as `translucent render` does; see the stubs for the arguments.
    #[pyo3(signature = (threads = None, progress = None, integrator = "fast", max_scatter = None, cache = "auto", light_cache = "auto", frame = None, crop = None))]
    #[allow(clippy::too_many_arguments)]
    fn render(
        &mut self,
        py: Python<'_>,
        threads: Option<usize>,
        progress: Option<Py<PyAny>>,
        integrator: &str,
        max_scatter: Option<u32>,
        cache: &str,
        light_cache: &str,
        frame: Option<i64>,
        crop: Option<(u32, u32, u32, u32)>,
    ) -> PyResult<crate::image::Image> {
        let options = crate::render::RenderOptions::new(integrator, max_scatter, cache, light_cache, frame, crop)?;
        let loaded = match frame {
            // A frame's camera is the build's: not the cached build of no frame.
            Some(_) => None,
            None => Some(self.loaded(py)?.clone()),
        };
        crate::render::render(py, &self.source, loaded, threads, progress, &options)
    }

    /// Bakes the density, colour and light caches, as `translucent bake`; returns what was
    /// baked (one dict per cache file).
    #[pyo3(signature = (output = None, threads = None, light_caches = true))]
    fn bake(
        &mut self,
        py: Python<'_>,
        output: Option<PathBuf>,
        threads: Option<usize>,
        light_caches: bool,
    ) -> PyResult<Vec<Py<PyAny>>> {
        let loaded = self.loaded(py)?.clone();
        crate::render::bake(py, loaded, output, threads, light_caches)
    }

    /// The edits made so far: `(key, edit)` pairs, in order.
    #[getter]
    fn edits(&self) -> Vec<(String, String)> {
        self.source.edits().to_vec()
    }

    fn __repr__(&self) -> String {
        let r = self.source.desc().camera.resolution;
        format!(
            "<translucent.Scene {}x{}, {} light(s), {} object(s), {} edit(s)>",
            r[0],
            r[1],
            self.source.desc().lights.len(),
            self.source.desc().objects.len(),
            self.source.edits().len()
        )
    }
}

/// A table or array of tables of a scene's description: attribute and item access read and
/// edit the keys below it.
#[pyclass(module = "translucent")]
pub struct Section {
    scene: Py<Scene>,
    path: Vec<Step>,
}

impl Section {
    fn new(scene: Py<Scene>, key: &str) -> Section {
        Section {
            scene,
            path: vec![Step::Key(key.to_string())],
        }
    }

    fn child(&self, py: Python<'_>, step: Step) -> Section {
        let mut path = self.path.clone();
        path.push(step);
        Section {
            scene: self.scene.clone_ref(py),
            path,
        }
    }

    /// The step an item key stands for: an index into an array, a key into a table.
    fn step(&self, py: Python<'_>, key: &Bound<'_, PyAny>) -> PyResult<Step> {
        let here = self.scene.borrow(py).value()?;
        let is_array = matches!(value::get(&here, &self.path), Some(Value::Array(_)));
        if is_array {
            let len = match value::get(&here, &self.path) {
                Some(Value::Array(a)) => a.len() as i64,
                _ => 0,
            };
            let i: i64 = key.extract().map_err(|_| {
                PyTypeError::new_err(format!("{} is an array: index it with an int", join_path(&self.path)))
            })?;
            let i = if i < 0 { i + len } else { i };
            if i < 0 || i >= len {
                return Err(pyo3::exceptions::PyIndexError::new_err(format!(
                    "{}: no item [{i}] (it has {len})",
                    join_path(&self.path)
                )));
            }
            Ok(Step::Index(i as usize))
        } else {
            Ok(Step::Key(key.extract()?))
        }
    }

    /// The value at `step` below this section: a section for a table, a Python value otherwise.
    fn read(&self, py: Python<'_>, step: Step) -> PyResult<Py<PyAny>> {
        let root = self.scene.borrow(py).value()?;
        let mut path = self.path.clone();
        path.push(step.clone());
        match value::get(&root, &path) {
            Some(v) if value::is_section(v) => Ok(Py::new(py, self.child(py, step))?.into_any()),
            Some(v) => value::to_py(py, v),
            None => Err(PyKeyError::new_err(join_path(&path))),
        }
    }

    fn write(&self, py: Python<'_>, step: Step, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let mut path = self.path.clone();
        path.push(step);
        let key = join_path(&path);
        let flag = edit_name(&key, value)?;
        let v = if value.is_none() {
            None
        } else {
            Some(value::to_toml(value)?)
        };
        self.scene.borrow_mut(py).set_value(&key, v, flag)
    }
}

#[pymethods]
impl Section {
    fn __getattr__(&self, py: Python<'_>, name: &str) -> PyResult<Py<PyAny>> {
        self.read(py, Step::Key(name.to_string()))
            .map_err(|_| PyAttributeError::new_err(format!("{}: no key {name:?}", join_path(&self.path))))
    }

    fn __setattr__(&self, py: Python<'_>, name: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        self.write(py, Step::Key(name.to_string()), value)
    }

    fn __delattr__(&self, py: Python<'_>, name: &str) -> PyResult<()> {
        self.write(py, Step::Key(name.to_string()), &py.None().into_bound(py))
    }

    fn __getitem__(&self, py: Python<'_>, key: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        let step = self.step(py, key)?;
        self.read(py, step)
    }

    fn __setitem__(&self, py: Python<'_>, key: &Bound<'_, PyAny>, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let step = self.step(py, key)?;
        self.write(py, step, value)
    }

    fn __delitem__(&self, py: Python<'_>, key: &Bound<'_, PyAny>) -> PyResult<()> {
        let step = self.step(py, key)?;
        self.write(py, step, &py.None().into_bound(py))
    }

    fn __contains__(&self, py: Python<'_>, key: &str) -> PyResult<bool> {
        let root = self.scene.borrow(py).value()?;
        Ok(match value::get(&root, &self.path) {
            Some(Value::Table(t)) => t.contains_key(key),
            _ => false,
        })
    }

    fn __len__(&self, py: Python<'_>) -> PyResult<usize> {
        let root = self.scene.borrow(py).value()?;
        Ok(match value::get(&root, &self.path) {
            Some(Value::Table(t)) => t.len(),
            Some(Value::Array(a)) => a.len(),
            _ => 0,
        })
    }

    /// The keys of a table (`list(scene.materials)`), or the indices of an array.
    fn keys(&self, py: Python<'_>) -> PyResult<Vec<Py<PyAny>>> {
        use pyo3::IntoPyObjectExt;
        let root = self.scene.borrow(py).value()?;
        match value::get(&root, &self.path) {
            Some(Value::Table(t)) => t.keys().map(|k| k.into_py_any(py)).collect(),
            Some(Value::Array(a)) => (0..a.len()).map(|i| i.into_py_any(py)).collect(),
            _ => Ok(Vec::new()),
        }
    }

    fn __iter__(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let keys = pyo3::types::PyList::new(py, self.keys(py)?)?;
        Ok(keys.try_iter()?.into_any().unbind())
    }

    /// The section as a dict (or a list for an array of tables).
    fn to_dict(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        value::get_py(py, &self.scene.borrow(py).value()?, &self.path)
    }

    /// The key path of this section (`materials.jade`).
    #[getter]
    fn key(&self) -> String {
        join_path(&self.path)
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let d = self.to_dict(py)?;
        Ok(format!(
            "<translucent.Section {}: {}>",
            join_path(&self.path),
            d.bind(py).repr()?
        ))
    }
}
