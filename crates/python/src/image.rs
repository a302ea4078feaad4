//! `translucent.Image`: a render's film as float32 numpy arrays, and its EXR.
//!
//! Arrays are row-major, top row first, `(H, W)` for a single channel and `(H, W, C)` for
//! colours, C-contiguous. The renderer's buffers become arrays without a copy where a film
//! buffer has the array's layout: each RGB layer (`Vec<Rgb>` is three f32 per pixel) and each
//! single channel (`A`, `Z`, `id`) is moved into the array that owns it from then on. Two
//! arrays are assembled, one copy each: the beauty `(H, W, 4)` (the combined layer and alpha
//! interleaved) and the channels of one AOV (`P.X`, `P.Y`, `P.Z` as `P`, `(H, W, 3)`).
//! `layers["combined"]` is a view of the beauty's RGB.
//!
//! The arrays are read-only (copy one to change it), so `write` writes the render: it gathers
//! the film back from them in the film's own order of layers and channels and writes it with
//! the header of the render (`translucent render`'s EXR, byte for byte with
//! `reproducible=True` and `render --reproducible`).

use std::time::Instant;

use numpy::ndarray::{Array, IxDyn};
use numpy::{PyArray, PyArrayDyn, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PySlice, PyTuple};

use translucent::image::exr_header::ExrMeta;
use translucent::image::exr_io::write_exr_meta;
use translucent::image::film::Film;
use translucent::image::png_out;
use translucent::integrator::Layers;
use translucent::spectrum::Rgb;
use translucent::stats::Stats;

use crate::errors::image_error;
use crate::render::Rendered;

/// Named single channels, as the film holds them.
type Channels = Vec<(String, Vec<f32>)>;

/// Where a film entry's values are: an array and the components of its last axis.
struct Source {
    array: Py<PyArrayDyn<f32>>,
    /// The components of the array's last axis the entry takes (one for a channel, three for
    /// a layer); empty for an `(H, W)` array.
    comps: Vec<usize>,
}

/// A render: its arrays, and what writing its EXR needs.
#[pyclass(module = "translucent", frozen)]
pub struct Image {
    width: u32,
    height: u32,
    beauty: Py<PyArrayDyn<f32>>,
    layers: Py<PyDict>,
    aovs: Py<PyDict>,
    lights: Py<PyDict>,
    /// The film's layers, in its order: name and source.
    film_layers: Vec<(String, Source)>,
    /// The film's single channels, in its order.
    film_channels: Vec<(String, Source)>,
    meta: ExrMeta,
    meta_reproducible: ExrMeta,
    exposure: f32,
    stats: Stats,
    elapsed: f64,
    conversion: f64,
}

/// An owned, read-only array of `shape` over `values` (moved, not copied).
fn owned<'py>(py: Python<'py>, shape: &[usize], values: Vec<f32>) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
    let a = Array::from_shape_vec(IxDyn(shape), values).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let array = PyArray::from_owned_array(py, a);
    read_only(array.as_any())?;
    Ok(array)
}

fn read_only(array: &Bound<'_, PyAny>) -> PyResult<()> {
    let kwargs = PyDict::new(array.py());
    kwargs.set_item("write", false)?;
    array.call_method("setflags", (), Some(&kwargs))?;
    Ok(())
}

/// The f32 values of RGB pixels, in place where the allocation allows (it always does:
/// `Rgb` is three f32 with f32's alignment), else copied.
fn rgb_values(v: Vec<Rgb>) -> Vec<f32> {
    match bytemuck::allocation::try_cast_vec::<Rgb, f32>(v) {
        Ok(flat) => flat,
        Err((_, v)) => bytemuck::cast_slice(&v).to_vec(),
    }
}

impl Image {
    /// The arrays of a finished render (see the module doc for which are copies).
    pub fn new(py: Python<'_>, r: Rendered) -> PyResult<Image> {
        let start = Instant::now();
        let Film {
            width,
            height,
            layers,
            channels,
        } = r.out.film;
        let (w, h) = (width as usize, height as usize);
        let layers_dict = PyDict::new(py);
        let aovs = PyDict::new(py);
        let lights = PyDict::new(py);
        let mut film_layers = Vec::new();
        let mut film_channels = Vec::new();

        let alpha = channels
            .iter()
            .find(|(n, _)| n == "A")
            .map(|(_, a)| a.clone())
            .unwrap_or_else(|| vec![1.0; w * h]);
        let mut beauty = Vec::with_capacity(4 * w * h);
        for (p, a) in layers[0].1.iter().zip(&alpha) {
            beauty.extend_from_slice(&[p.x, p.y, p.z, *a]);
        }
        let beauty = owned(py, &[h, w, 4], beauty)?;
        let rgb = PyTuple::new(
            py,
            [
                PySlice::full(py).into_any(),
                PySlice::full(py).into_any(),
                PySlice::new(py, 0, 3, 1).into_any(),
            ],
        )?;
        layers_dict.set_item("combined", beauty.get_item(rgb)?)?;

        for (name, pixels) in layers {
            if name.is_empty() {
                film_layers.push((
                    name,
                    Source {
                        array: beauty.clone().unbind(),
                        comps: vec![0, 1, 2],
                    },
                ));
                continue;
            }
            let array = owned(py, &[h, w, 3], rgb_values(pixels))?;
            let dict = if Layers::NAMES.contains(&name.as_str()) {
                &layers_dict
            } else if let Some(light) = name.strip_prefix("light_") {
                lights.set_item(light, &array)?;
                film_layers.push((
                    name,
                    Source {
                        array: array.unbind(),
                        comps: vec![0, 1, 2],
                    },
                ));
                continue;
            } else if name == "background" {
                &lights
            } else {
                &aovs
            };
            dict.set_item(&name, &array)?;
            film_layers.push((
                name,
                Source {
                    array: array.unbind(),
                    comps: vec![0, 1, 2],
                },
            ));
        }

        // Channels named `P.X`, `P.Y`, `P.Z` make one array `P`; the others are their own.
        let mut groups: Vec<(String, Channels)> = Vec::new();
        for (name, values) in channels {
            let prefix = name.split_once('.').map_or(name.as_str(), |(p, _)| p).to_string();
            match groups.iter_mut().find(|(p, _)| *p == prefix && prefix != name) {
                Some((_, members)) => members.push((name, values)),
                None => groups.push((prefix, vec![(name, values)])),
            }
        }
        for (prefix, members) in groups {
            // A layer of one channel (`A`, `Z`, `id.object`, `adaptive.samples`) is an (H, W)
            // array under its layer's name.
            if members.len() == 1 {
                let (name, values) = members.into_iter().next().expect("one member");
                let array = owned(py, &[h, w], values)?;
                aovs.set_item(&prefix, &array)?;
                film_channels.push((
                    name,
                    Source {
                        array: array.unbind(),
                        comps: Vec::new(),
                    },
                ));
                continue;
            }
            let k = members.len();
            let mut values = vec![0.0f32; w * h * k];
            for (c, (_, v)) in members.iter().enumerate() {
                for (i, x) in v.iter().enumerate() {
                    values[i * k + c] = *x;
                }
            }
            let array = owned(py, &[h, w, k], values)?;
            aovs.set_item(&prefix, &array)?;
            for (c, (name, _)) in members.into_iter().enumerate() {
                film_channels.push((
                    name,
                    Source {
                        array: array.clone().unbind(),
                        comps: vec![c],
                    },
                ));
            }
        }
        Ok(Image {
            width,
            height,
            beauty: beauty.unbind(),
            layers: layers_dict.unbind(),
            aovs: aovs.unbind(),
            lights: lights.unbind(),
            film_layers,
            film_channels,
            meta: r.meta,
            meta_reproducible: r.meta_reproducible,
            exposure: r.exposure,
            stats: r.out.stats,
            elapsed: r.out.elapsed.as_secs_f64(),
            conversion: start.elapsed().as_secs_f64(),
        })
    }

    /// The values of `source`, pixel by pixel: `comps.len()` values per pixel.
    fn gather(&self, py: Python<'_>, source: &Source) -> PyResult<Vec<f32>> {
        let array = source.array.bind(py).readonly();
        let view = array.as_array();
        let (w, h) = (self.width as usize, self.height as usize);
        let mut out = Vec::with_capacity(w * h * source.comps.len().max(1));
        for y in 0..h {
            for x in 0..w {
                if source.comps.is_empty() {
                    out.push(view[[y, x].as_slice()]);
                }
                for &c in &source.comps {
                    out.push(view[[y, x, c].as_slice()]);
                }
            }
        }
        Ok(out)
    }

    /// The film again, from the arrays, in the film's order.
    fn film(&self, py: Python<'_>) -> PyResult<Film> {
        let mut layers = Vec::with_capacity(self.film_layers.len());
        for (name, s) in &self.film_layers {
            let v = self.gather(py, s)?;
            layers.push((
                name.clone(),
                v.chunks_exact(3).map(|c| Rgb::new(c[0], c[1], c[2])).collect(),
            ));
        }
        let mut channels = Vec::with_capacity(self.film_channels.len());
        for (name, s) in &self.film_channels {
            channels.push((name.clone(), self.gather(py, s)?));
        }
        Ok(Film {
            width: self.width,
            height: self.height,
            layers,
            channels,
        })
    }
}

#[pymethods]
impl Image {
    /// RGBA, `(H, W, 4)` float32, linear: the combined image and alpha.
    #[getter]
    fn beauty(&self, py: Python<'_>) -> Py<PyArrayDyn<f32>> {
        self.beauty.clone_ref(py)
    }

    /// The layers, each `(H, W, 3)`: `combined` (a view of the beauty's RGB), `surface`,
    /// `single`, `multiple`, `unscattered`.
    #[getter]
    fn layers<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.layers.bind(py).copy()
    }

    /// The AOVs: `A` (alpha), and those `render.aovs` asks for: `Z` and `id` (the EXR's
    /// `id.object`) `(H, W)`, `P`, `N` and `albedo` `(H, W, 3)`, Cryptomatte's `CryptoObject00`
    /// ... `(H, W, 4)` and its previews `CryptoObject`, `CryptoMaterial` `(H, W, 3)`; under adaptive sampling `adaptive` (the EXR's `adaptive.samples`,
    /// each pixel's sample count) `(H, W)`.
    #[getter]
    fn aovs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.aovs.bind(py).copy()
    }

    /// The light groups (`render.aovs` with `lights`): one `(H, W, 3)` per light by its name,
    /// and `background`.
    #[getter]
    fn lights<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.lights.bind(py).copy()
    }

    /// Width in pixels (of the crop, for a cropped render).
    #[getter]
    fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    #[getter]
    fn height(&self) -> u32 {
        self.height
    }

    /// Wall time of the render stage, seconds (what the CLI's "rendered ... in" line says).
    #[getter]
    fn elapsed(&self) -> f64 {
        self.elapsed
    }

    /// Seconds spent turning the film into arrays.
    #[getter]
    fn conversion_seconds(&self) -> f64 {
        self.conversion
    }

    /// The render's counters (`render --stats`'s): camera samples, shaded points, ...
    #[getter]
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = &self.stats;
        let d = PyDict::new(py);
        d.set_item("camera_samples", s.camera_samples)?;
        d.set_item("shaded_points", s.shaded_points)?;
        d.set_item("noise_evals", s.noise_evals)?;
        d.set_item("cache_lookups", s.cache_lookups)?;
        d.set_item("density_evals", s.density_evals)?;
        d.set_item("shadow_marches", s.shadow_marches)?;
        d.set_item("light_cache_lookups", s.light_cache_lookups)?;
        d.set_item("nonfinite_samples", s.nonfinite_samples)?;
        Ok(d)
    }

    /// Writes `OUT.exr` (every layer and channel, the header of `translucent render`; without
    /// the render time with `reproducible=True`, as `--reproducible`) or `OUT.png` (sRGB at
    /// `render.exposure`), atomically.
    #[pyo3(signature = (path, reproducible = false))]
    fn write(&self, py: Python<'_>, path: std::path::PathBuf, reproducible: bool) -> PyResult<()> {
        let film = self.film(py)?;
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .unwrap_or_default();
        let meta = if reproducible {
            &self.meta_reproducible
        } else {
            &self.meta
        };
        match ext.as_str() {
            "exr" => py
                .detach(|| write_exr_meta(&path, &film, meta))
                .map_err(|e| image_error(&e)),
            "png" => py
                .detach(|| png_out::write_png(&path, film.width, film.height, film.combined(), self.exposure))
                .map_err(|e| image_error(&e)),
            _ => Err(PyValueError::new_err(format!(
                "{}: expected OUT.exr (the EXR with every layer) or OUT.png (sRGB)",
                path.display()
            ))),
        }
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let names = |d: &Py<PyDict>| -> PyResult<String> {
            Ok(d.bind(py)
                .keys()
                .iter()
                .map(|k| k.to_string())
                .collect::<Vec<_>>()
                .join(", "))
        };
        Ok(format!(
            "<translucent.Image {}x{}: layers [{}], aovs [{}], lights [{}]>",
            self.width,
            self.height,
            names(&self.layers)?,
            names(&self.aovs)?,
            names(&self.lights)?
        ))
    }
}

/// Writes an `(H, W, 3)` or `(H, W, 4)` array of linear RGB(A) as an sRGB PNG at `exposure`
/// stops (alpha is dropped), as `translucent render` writes its PNG: for contact sheets and
/// other images assembled in numpy.
#[pyfunction]
#[pyo3(signature = (path, pixels, exposure = 0.0))]
pub fn write_png(
    py: Python<'_>,
    path: std::path::PathBuf,
    pixels: numpy::PyReadonlyArrayDyn<'_, f32>,
    exposure: f32,
) -> PyResult<()> {
    let view = pixels.as_array();
    let shape = view.shape().to_vec();
    if shape.len() != 3 || !(shape[2] == 3 || shape[2] == 4) {
        return Err(PyValueError::new_err(format!(
            "write_png takes an (H, W, 3) or (H, W, 4) float32 array, got shape {shape:?}"
        )));
    }
    let (h, w) = (shape[0], shape[1]);
    let mut rgb = Vec::with_capacity(w * h);
    for y in 0..h {
        for x in 0..w {
            rgb.push(Rgb::new(
                view[[y, x, 0].as_slice()],
                view[[y, x, 1].as_slice()],
                view[[y, x, 2].as_slice()],
            ));
        }
    }
    py.detach(|| png_out::write_png(&path, w as u32, h as u32, &rgb, exposure))
        .map_err(|e| image_error(&e))
}
