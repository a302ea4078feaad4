//! Python values and TOML values, both ways, and key paths into a description.
//!
//! A scene is edited as its TOML description: a Python value (bool, int, float, str, list,
//! tuple, dict, numpy arrays and scalars through `tolist()`) becomes the TOML value the file
//! would hold, and the description's values come back as Python ones (tables as dicts, arrays
//! as lists). A key path is the one the scene's errors use: `render.spp`,
//! `materials.jade.albedo`, `lights[0].power`.

use pyo3::exceptions::{PyKeyError, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use pyo3::IntoPyObjectExt;
use toml::Value;

/// The TOML value of a Python value.
pub fn to_toml(obj: &Bound<'_, PyAny>) -> PyResult<Value> {
    // bool before int: Python's bool is an int.
    if obj.is_instance_of::<PyBool>() {
        return Ok(Value::Boolean(obj.extract()?));
    }
    if obj.is_instance_of::<PyInt>() {
        return Ok(Value::Integer(obj.extract()?));
    }
    if obj.is_instance_of::<PyFloat>() {
        return Ok(Value::Float(obj.extract()?));
    }
    if obj.is_instance_of::<PyString>() {
        return Ok(Value::String(obj.extract()?));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut table = toml::Table::new();
        for (k, v) in d.iter() {
            let Ok(key) = k.extract::<String>() else {
                return Err(PyTypeError::new_err(format!(
                    "scene keys are strings, got {}",
                    k.repr()?
                )));
            };
            table.insert(key, to_toml(&v)?);
        }
        return Ok(Value::Table(table));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let items: Vec<Bound<'_, PyAny>> = obj.try_iter()?.collect::<PyResult<_>>()?;
        return Ok(Value::Array(items.iter().map(to_toml).collect::<PyResult<_>>()?));
    }
    // numpy arrays and scalars (np.float32(0.5), np.array([1, 2, 3])): their Python values.
    if obj.hasattr("tolist")? {
        let plain = obj.call_method0("tolist")?;
        if !plain.is(obj) {
            return to_toml(&plain);
        }
    }
    Err(PyTypeError::new_err(format!(
        "a scene value is a bool, int, float, str, list, tuple or dict; got {} ({})",
        obj.repr()?,
        obj.get_type().name()?
    )))
}

/// The Python value of a TOML value: tables as dicts, arrays as lists.
pub fn to_py(py: Python<'_>, v: &Value) -> PyResult<Py<PyAny>> {
    Ok(match v {
        Value::String(s) => s.into_py_any(py)?,
        Value::Integer(i) => i.into_py_any(py)?,
        // The description's numbers are f32: shown as the f32's shortest text (0.55, not
        // 0.550000011920929), which converts back to the same f32.
        Value::Float(f) if (*f as f32) as f64 == *f => {
            format!("{}", *f as f32).parse::<f64>().unwrap_or(*f).into_py_any(py)?
        }
        Value::Float(f) => f.into_py_any(py)?,
        Value::Boolean(b) => b.into_py_any(py)?,
        Value::Datetime(d) => d.to_string().into_py_any(py)?,
        Value::Array(a) => {
            let list = PyList::empty(py);
            for item in a {
                list.append(to_py(py, item)?)?;
            }
            list.into_any().unbind()
        }
        Value::Table(t) => {
            let dict = PyDict::new(py);
            for (k, item) in t {
                dict.set_item(k, to_py(py, item)?)?;
            }
            dict.into_any().unbind()
        }
    })
}

/// One step of a key path: a table key or an array index.
#[derive(Clone, Debug, PartialEq)]
pub enum Step {
    /// `name` in `a.name`.
    Key(String),
    /// `i` in `a[i]`.
    Index(usize),
}

/// The steps of `render.spp` or `lights[0].power`.
pub fn parse_path(path: &str) -> PyResult<Vec<Step>> {
    let bad = || {
        PyKeyError::new_err(format!(
            "bad key path {path:?}: expected keys joined by '.', with [N] for array items (lights[0].power)"
        ))
    };
    let mut steps = Vec::new();
    for part in path.split('.') {
        let (name, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if name.is_empty() && (steps.is_empty() || rest.is_empty()) {
            return Err(bad());
        }
        if !name.is_empty() {
            steps.push(Step::Key(name.to_string()));
        }
        while !rest.is_empty() {
            let close = rest.find(']').ok_or_else(bad)?;
            let i: usize = rest[1..close].parse().map_err(|_| bad())?;
            steps.push(Step::Index(i));
            rest = &rest[close + 1..];
            if !rest.is_empty() && !rest.starts_with('[') {
                return Err(bad());
            }
        }
    }
    Ok(steps)
}

/// The key path of `steps` (`lights[0].power`).
pub fn join_path(steps: &[Step]) -> String {
    let mut s = String::new();
    for step in steps {
        match step {
            Step::Key(k) if s.is_empty() => s.push_str(k),
            Step::Key(k) => {
                s.push('.');
                s.push_str(k);
            }
            Step::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

/// The value at `steps` below `root`, if there is one.
pub fn get<'a>(root: &'a Value, steps: &[Step]) -> Option<&'a Value> {
    let mut v = root;
    for step in steps {
        v = match (step, v) {
            (Step::Key(k), Value::Table(t)) => t.get(k)?,
            (Step::Index(i), Value::Array(a)) => a.get(*i)?,
            _ => return None,
        };
    }
    Some(v)
}

/// Sets the value at `steps` below `root` (`None` removes the key), making the tables on the way
/// that do not exist yet; an array index must name an existing item.
pub fn set(root: &mut Value, steps: &[Step], value: Option<Value>) -> PyResult<()> {
    let Some((last, parents)) = steps.split_last() else {
        return Err(PyKeyError::new_err("an empty key path"));
    };
    let mut v = root;
    for (n, step) in parents.iter().enumerate() {
        let here = || join_path(&steps[..n]);
        v = match (step, v) {
            (Step::Key(k), Value::Table(t)) => t.entry(k.clone()).or_insert_with(|| Value::Table(toml::Table::new())),
            (Step::Index(i), Value::Array(a)) => {
                let len = a.len();
                a.get_mut(*i)
                    .ok_or_else(|| PyKeyError::new_err(format!("{}: no item [{i}] (it has {len})", here())))?
            }
            (_, _) => {
                return Err(PyKeyError::new_err(format!(
                    "{}: not a table or an array",
                    join_path(&steps[..=n])
                )))
            }
        };
    }
    match (last, v, value) {
        (Step::Key(k), Value::Table(t), Some(x)) => {
            t.insert(k.clone(), x);
        }
        (Step::Key(k), Value::Table(t), None) => {
            t.remove(k);
        }
        (Step::Index(i), Value::Array(a), Some(x)) if *i < a.len() => a[*i] = x,
        (Step::Index(i), Value::Array(a), Some(x)) if *i == a.len() => a.push(x),
        (Step::Index(i), Value::Array(a), None) if *i < a.len() => {
            a.remove(*i);
        }
        _ => return Err(PyKeyError::new_err(format!("{}: no such key", join_path(steps)))),
    }
    Ok(())
}

/// The Python value at `steps`, or a `KeyError` naming the path.
pub fn get_py(py: Python<'_>, root: &Value, steps: &[Step]) -> PyResult<Py<PyAny>> {
    match get(root, steps) {
        Some(v) => to_py(py, v),
        None => Err(PyKeyError::new_err(join_path(steps))),
    }
}

/// Whether `v` is a table or an array (a section a proxy stands for), not a plain value.
pub fn is_section(v: &Value) -> bool {
    match v {
        Value::Table(_) => true,
        // An array of tables ([[lights]]) is a section; an array of numbers is a value.
        Value::Array(a) => a.first().is_some_and(|x| matches!(x, Value::Table(_))),
        _ => false,
    }
}
