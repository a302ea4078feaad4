//! `Scene.render` and `Scene.bake`: the CLI's stages from Python, with the GIL released.
//!
//! A render runs the library calls `translucent render` makes (the build, [`prepare`],
//! [`render_window_cancellable`], the header of [`exr_meta`]) on a thread of its own, on a
//! rayon pool of `threads` workers, while the calling thread waits without the GIL: every
//! [`POLL`] it takes the GIL back for a moment to run `Python::check_signals` (Ctrl-C) and the
//! progress callback with the rows done. A pending `KeyboardInterrupt`, or an exception the
//! callback raises, sets the render's cancel flag: rows not yet started are skipped, the
//! render returns early and the exception is raised. Cancellation takes effect between rows;
//! a cache being baked in the prepare stage finishes first. Other Python threads run for the
//! whole render.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc;
use std::time::Duration;

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use translucent::image::exr_header::ExrMeta;
use translucent::image::film::estimated_peak_bytes;
use translucent::image::window::PixelWindow;
use translucent::memory::NotEnoughMemory as RustNotEnoughMemory;
use translucent::prepare::light_cache::{self, LightCacheKind};
use translucent::prepare::{
    default_dir, prepare, prepare_fields, CacheMode, IntegratorKind, PrepareError, PrepareOptions,
};
use translucent::render::{render_window_cancellable, RenderOutput};
use translucent::render_header::{exr_meta, scene_hash, RenderSetup};
use translucent::scene::error::SceneError as RustSceneError;
use translucent::scene::{LoadedScene, ReferenceLights, SceneSource};

use crate::errors::{chain, prepare_error, scene_error, NotEnoughMemory};
use crate::image::Image;

/// How often the waiting thread checks for Ctrl-C and reports progress.
const POLL: Duration = Duration::from_millis(50);

/// The render's options other than the scene's keys, checked before any work.
pub struct RenderOptions {
    integrator: IntegratorKind,
    cache: CacheMode,
    light_cache: CacheMode,
    frame: Option<i64>,
    crop: Option<(u32, u32, u32, u32)>,
}

/// `auto`, `off` or a folder, as `--cache` and `--light-cache` take them.
fn cache_mode(arg: &str) -> CacheMode {
    match arg {
        "off" => CacheMode::Off,
        "auto" => CacheMode::Dir(default_dir()),
        dir => CacheMode::Dir(PathBuf::from(dir)),
    }
}

impl RenderOptions {
    /// The options of `Scene.render`, or a `ValueError` with the CLI's message for its flag.
    pub fn new(
        integrator: &str,
        max_scatter: Option<u32>,
        cache: &str,
        light_cache: &str,
        frame: Option<i64>,
        crop: Option<(u32, u32, u32, u32)>,
    ) -> PyResult<RenderOptions> {
        let integrator = match (integrator, max_scatter) {
            ("fast", None) => IntegratorKind::Fast,
            ("fast", Some(_)) => {
                return Err(PyValueError::new_err("max_scatter needs integrator=\"reference\""));
            }
            ("reference", Some(0)) => return Err(PyValueError::new_err("max_scatter must be at least 1")),
            ("reference", k) => IntegratorKind::Reference {
                max_scatter: k.unwrap_or(u32::MAX),
            },
            (other, _) => {
                return Err(PyValueError::new_err(format!(
                    "integrator must be \"fast\" or \"reference\", got {other:?}"
                )));
            }
        };
        Ok(RenderOptions {
            integrator,
            cache: cache_mode(cache),
            light_cache: cache_mode(light_cache),
            frame,
            crop,
        })
    }
}

/// Why a render on the worker thread failed.
enum Failure {
    Scene(RustSceneError),
    Prepare(PrepareError),
    Memory(RustNotEnoughMemory),
    Value(String),
    Cancelled,
}

impl Failure {
    fn into_py(self) -> PyErr {
        match self {
            Failure::Scene(e) => scene_error(&e),
            Failure::Prepare(e) => prepare_error(&e),
            Failure::Memory(e) => NotEnoughMemory::new_err(chain(&e)),
            Failure::Value(m) => PyValueError::new_err(m),
            Failure::Cancelled => PyRuntimeError::new_err("the render was cancelled"),
        }
    }
}

/// A finished render and what its image needs beside the film.
pub struct Rendered {
    /// The film, statistics and time.
    pub out: RenderOutput,
    /// The EXR header with the render time.
    pub meta: ExrMeta,
    /// The EXR header without it (`write(..., reproducible=True)`, `render --reproducible`).
    pub meta_reproducible: ExrMeta,
    /// `render.exposure`, for PNGs.
    pub exposure: f32,
    /// Each light's name, in the scene's order (the light-group layers are `light_<name>`).
    pub light_names: Vec<String>,
}

/// The stages of `translucent render` on `pool`, on the worker thread.
fn work(
    pool: &rayon::ThreadPool,
    source: &SceneSource,
    loaded: Option<LoadedScene>,
    options: &RenderOptions,
    rows: &AtomicU64,
    cancel: &AtomicBool,
) -> Result<Rendered, Failure> {
    let loaded = match loaded {
        Some(l) => l,
        None => pool
            .install(|| source.clone().build(options.frame))
            .map_err(Failure::Scene)?,
    };
    let scene = loaded.scene;
    if options.integrator == IntegratorKind::Fast && scene.settings.reference_lights == ReferenceLights::Hit {
        return Err(Failure::Value(
            "render.reference_lights = \"hit\" is a mode of the reference integrator; render with \
             integrator=\"reference\" (the fast integrator connects to lights)"
                .into(),
        ));
    }
    let (w, h) = (scene.camera.width, scene.camera.height);
    let window = match options.crop {
        Some((x0, y0, x1, y1)) => {
            PixelWindow::crop(x0, y0, x1, y1, w, h).map_err(|e| Failure::Value(format!("crop: {e}")))?
        }
        None => PixelWindow::full(w, h),
    };
    let (ww, wh) = (window.width(), window.height());
    translucent::memory::ensure_fits(
        &format!("a {ww} x {wh} render"),
        estimated_peak_bytes(ww, wh, scene.settings.aovs.channel_count(scene.lights.len())),
        |f| {
            let s = f.sqrt();
            format!(
                "at most about {} x {} pixels would fit (camera.resolution)",
                (ww as f64 * s) as u64,
                (wh as f64 * s) as u64
            )
        },
    )
    .map_err(Failure::Memory)?;
    let opts = PrepareOptions {
        cache: options.cache.clone(),
        force_bake: false,
        progress: None,
        integrator: options.integrator,
        light_cache: options.light_cache.clone(),
    };
    let setup = RenderSetup {
        integrator: options.integrator,
        field_caches: !matches!(opts.cache, CacheMode::Off),
        light_caches: !matches!(opts.light_cache, CacheMode::Off),
        frame: options.frame,
    };
    let hash = scene_hash(&loaded.fingerprint, &setup);
    let prepared = pool.install(|| prepare(scene, &opts)).map_err(Failure::Prepare)?;
    let progress = |done: u64, _total: u64| {
        rows.fetch_max(done, Ordering::Relaxed);
    };
    let noise_target = prepared.scene().settings.noise_target;
    let out = if noise_target > 0.0 {
        // Adaptive sampling, as `translucent render` does it (with its sample-count channel).
        let limits = translucent::progressive::Limits {
            time: None,
            cancel: Some(cancel),
        };
        let h = window.height() as u64;
        let p = pool.install(|| {
            translucent::progressive::render_progressive(&prepared, window, limits, &mut |pass| {
                // Progress as rows: the share of pixels that stopped sampling.
                let done = pass.pixels - pass.active;
                rows.fetch_max(done * h / pass.pixels.max(1), Ordering::Relaxed);
            })
        });
        if p.cancelled {
            return Err(Failure::Cancelled);
        }
        let mut out = p.output;
        translucent::progressive::add_sample_counts(&mut out.film, &p.samples, noise_target);
        out
    } else {
        pool.install(|| render_window_cancellable(&prepared, window, Some(&progress), cancel))
            .map_err(|_| Failure::Cancelled)?
    };
    let scene = prepared.scene();
    Ok(Rendered {
        meta: exr_meta(scene, &setup, &hash, window, Some(out.elapsed)),
        meta_reproducible: exr_meta(scene, &setup, &hash, window, None),
        exposure: scene.settings.exposure,
        light_names: (0..scene.lights.len()).map(|i| scene.light_name(i)).collect(),
        out,
    })
}

/// What `progress=` asked for: nothing, the built-in bar on `sys.stderr`, or a callable.
enum Reporter {
    Quiet,
    Bar { shown: Option<u64> },
    Callback(Py<PyAny>),
}

impl Reporter {
    fn new(py: Python<'_>, progress: Option<Py<PyAny>>) -> PyResult<Reporter> {
        let Some(p) = progress else { return Ok(Reporter::Quiet) };
        let p = p.into_bound(py);
        if p.is_callable() {
            return Ok(Reporter::Callback(p.unbind()));
        }
        Ok(if p.is_truthy()? {
            Reporter::Bar { shown: None }
        } else {
            Reporter::Quiet
        })
    }

    /// Reports `done` of `total` rows.
    fn report(&mut self, py: Python<'_>, done: u64, total: u64) -> PyResult<()> {
        match self {
            Reporter::Quiet => Ok(()),
            Reporter::Callback(f) => f.call1(py, (done, total)).map(|_| ()),
            Reporter::Bar { shown } => {
                if *shown == Some(done) {
                    return Ok(());
                }
                *shown = Some(done);
                let width = 40;
                let filled = (done * width / total.max(1)) as usize;
                let line = format!(
                    "\rrendering [{}{}] {:>3}% rows {done}/{total}{}",
                    "=".repeat(filled),
                    " ".repeat(width as usize - filled),
                    done * 100 / total.max(1),
                    if done == total { "\n" } else { "" }
                );
                let stderr = py.import("sys")?.getattr("stderr")?;
                stderr.call_method1("write", (line,))?;
                stderr.call_method0("flush")?;
                Ok(())
            }
        }
    }
}

/// A rayon pool of `threads` workers (all cores when `None` or 0), as `--threads`.
fn pool(threads: Option<usize>) -> PyResult<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| PyRuntimeError::new_err(format!("cannot start worker threads: {e}")))
}

/// Renders `source` (or its build `loaded`) as `translucent render` does; see the module doc.
pub fn render(
    py: Python<'_>,
    source: &SceneSource,
    loaded: Option<LoadedScene>,
    threads: Option<usize>,
    progress: Option<Py<PyAny>>,
    options: &RenderOptions,
) -> PyResult<Image> {
    let pool = pool(threads)?;
    let mut reporter = Reporter::new(py, progress)?;
    let total = match (options.crop, loaded.as_ref()) {
        (Some((_, y0, _, y1)), _) => y1.saturating_sub(y0) as u64,
        (None, Some(l)) => l.scene.camera.height as u64,
        (None, None) => source.desc().camera.resolution[1] as u64,
    };
    let rows = AtomicU64::new(0);
    let cancel = AtomicBool::new(false);
    let (rows_ref, cancel_ref, pool_ref) = (&rows, &cancel, &pool);
    let mut raised: Option<PyErr> = None;
    let result = py.detach(|| {
        std::thread::scope(|s| {
            let (tx, rx) = mpsc::channel::<()>();
            let worker = s.spawn(move || {
                let r = work(pool_ref, source, loaded, options, rows_ref, cancel_ref);
                // The receiver may be gone only if the waiting thread panicked.
                let _ = tx.send(());
                r
            });
            let mut poll = |last: bool| {
                if raised.is_some() {
                    return;
                }
                let done = rows.load(Ordering::Relaxed);
                let r = Python::attach(|py| {
                    py.check_signals()?;
                    // The bar's last line only for a finished render, not a cancelled one.
                    if !last || done == total {
                        reporter.report(py, done, total)?;
                    }
                    Ok::<(), PyErr>(())
                });
                if let Err(e) = r {
                    cancel.store(true, Ordering::Relaxed);
                    raised = Some(e);
                }
            };
            loop {
                match rx.recv_timeout(POLL) {
                    Ok(()) | Err(mpsc::RecvTimeoutError::Disconnected) => break,
                    Err(mpsc::RecvTimeoutError::Timeout) => poll(false),
                }
            }
            poll(true);
            worker.join()
        })
    });
    let result = result.map_err(|_| PyRuntimeError::new_err("the render panicked"))?;
    if let Some(e) = raised {
        return Err(e);
    }
    let rendered = result.map_err(Failure::into_py)?;
    Image::new(py, rendered)
}

/// Bakes the caches of `loaded` into `output` (default: $TRANSLUCENT_CACHE_DIR or
/// ./translucent-cache, where `render(cache="auto")` looks), as `translucent bake`: the density
/// and colour caches, then the light caches from the baked fields. One dict per cache.
pub fn bake(
    py: Python<'_>,
    loaded: LoadedScene,
    output: Option<PathBuf>,
    threads: Option<usize>,
    light_caches: bool,
) -> PyResult<Vec<Py<PyAny>>> {
    let pool = pool(threads)?;
    let dir = output.unwrap_or_else(default_dir);
    let (fields, lights) = py
        .detach(|| {
            let mut scene = loaded.scene;
            let opts = PrepareOptions {
                cache: CacheMode::Dir(dir.clone()),
                force_bake: true,
                progress: None,
                ..Default::default()
            };
            let fields = pool.install(|| prepare_fields(&mut scene, &opts))?;
            let lights = if light_caches {
                let mode = CacheMode::Dir(dir.clone());
                pool.install(|| light_cache::apply(&scene, &mode, true, None))?.1
            } else {
                Vec::new()
            };
            Ok::<_, PrepareError>((fields, lights))
        })
        .map_err(|e| prepare_error(&e))?;
    let mut out = Vec::new();
    for r in &fields {
        let d = PyDict::new(py);
        d.set_item("cache", r.role.name())?;
        d.set_item("object", r.object)?;
        d.set_item("material", &r.material)?;
        d.set_item("path", r.path.clone())?;
        d.set_item("baked", r.baked.is_some())?;
        d.set_item("seconds", r.baked.as_ref().map(|s| s.seconds))?;
        d.set_item("file_bytes", r.file_bytes)?;
        out.push(d.into_any().unbind());
    }
    for r in &lights {
        let d = PyDict::new(py);
        let kind = match r.kind {
            LightCacheKind::Delta => "light",
            LightCacheKind::Sh { .. } => "sh_light",
            LightCacheKind::Marched { .. } | LightCacheKind::MarchedExact | LightCacheKind::MarchedRough => "marched",
            LightCacheKind::MarchedFlagged { .. } => "marched_flagged",
        };
        d.set_item("cache", kind)?;
        d.set_item("object", r.object)?;
        d.set_item("light", r.light)?;
        d.set_item("path", r.path.clone())?;
        d.set_item("baked", r.baked.is_some())?;
        d.set_item("seconds", r.baked.as_ref().map(|s| s.seconds))?;
        d.set_item("file_bytes", r.file_bytes)?;
        out.push(d.into_any().unbind());
    }
    Ok(out)
}
