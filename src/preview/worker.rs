//! The preview's render thread: load and prepare the scene, render the stages, start again
//! when asked.
//!
//! [`Worker::spawn`] starts a thread with its own rayon pool and a loader (the caller's:
//! parse, edit, build and prepare, so the flags and cache folders of the command line apply).
//! [`Worker::restart`] asks for a new load: generation `g + 1`. The thread drops whatever it
//! was rendering at the next pixel (the coarse passes check the cancel flag before each
//! pixel, [`crate::progressive`] before each pixel's batch of a pass), loads anew and sends [`Event`]s tagged with their generation, so
//! the window ignores a stale frame. A load in progress is not interrupted (the prepare stage
//! has no cancel flag): its result is dropped when a newer generation is wanted.
//!
//! Ordering: `restart` stores the wanted generation, then sets the flag; the thread clears
//! the flag, then reads the wanted generation. So a request made while the thread starts a
//! generation is either the one it reads or sets the flag after it was cleared.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{channel, Receiver, Sender};
use std::sync::Arc;
use std::time::{Duration, Instant};

use super::stages::{coarse_pass, schedule, Stage};
use crate::image::exr_header::ExrMeta;
use crate::image::film::Film;
use crate::prepare::Prepared;
use crate::progressive::{render_progressive, Limits};
use crate::render::PixelWindow;

/// What a loader gives: the prepared scene, the files to watch, a line on what it baked.
pub struct Loaded {
    /// The scene, prepared.
    pub prepared: Prepared,
    /// The scene file and the inputs it names ([`super::watch::input_files`]).
    pub files: Vec<PathBuf>,
    /// What the prepare baked and loaded ([`super::prepare_summary`]).
    pub summary: String,
    /// The header `translucent render` would write for the full image (camera matrices,
    /// settings, scene hash: [`crate::render_header::exr_meta`]), which snapshots carry
    /// ([`super::snapshot`]); `None`: a loader without one.
    pub header: Option<Arc<ExrMeta>>,
}

/// Why a load failed: the caller's error (a scene, cache or prepare error), any type.
pub type LoadFailure = Box<dyn std::error::Error + Send + Sync>;

/// Loads and prepares the scene anew.
pub type Loader = Box<dyn FnMut() -> Result<Loaded, LoadFailure> + Send>;

/// An image to show.
pub struct Frame {
    /// The image so far (its `""` layer is the combined image).
    pub film: Film,
    /// The scene's exposure, stops.
    pub exposure: f32,
    /// What it is: `1/4 resolution, 1 spp`, `pass 3, 32 spp`.
    pub label: String,
    /// Whether no stage follows it in this generation.
    pub last: bool,
    /// The load's render header ([`Loaded::header`]).
    pub header: Option<Arc<ExrMeta>>,
}

/// What the thread reports, each tagged with the generation it belongs to.
pub enum Event {
    /// A load succeeded.
    Loaded {
        /// The generation.
        generation: u64,
        /// The files to watch from now on.
        files: Vec<PathBuf>,
        /// What it baked and loaded.
        summary: String,
        /// The load and prepare's wall time.
        elapsed: Duration,
    },
    /// A load failed.
    Failed {
        /// The generation.
        generation: u64,
        /// Why, one line: the error and its sources (`scene.toml:3: ...: cause`).
        message: String,
    },
    /// An image.
    Frame {
        /// The generation.
        generation: u64,
        /// The image.
        frame: Frame,
    },
}

/// The render thread and its requests (see the module doc).
pub struct Worker {
    wanted: Arc<AtomicU64>,
    cancel: Arc<AtomicBool>,
    wake: Option<Sender<()>>,
    events: Receiver<Event>,
}

struct Shared {
    wanted: Arc<AtomicU64>,
    cancel: Arc<AtomicBool>,
    events: Sender<Event>,
}

impl Shared {
    /// Whether generation `g` is no longer the one wanted.
    fn stale(&self, g: u64) -> bool {
        self.wanted.load(Ordering::SeqCst) != g
    }

    /// Sends `e`; false when the receiver is gone (the window closed).
    fn send(&self, e: Event) -> bool {
        self.events.send(e).is_ok()
    }
}

impl Worker {
    /// Starts the thread on a pool of `threads` workers (0: one per core) and asks for the
    /// first load (generation 1).
    pub fn spawn(mut loader: Loader, threads: usize) -> std::io::Result<Worker> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(std::io::Error::other)?;
        let (wake_tx, wake_rx) = channel::<()>();
        let (ev_tx, ev_rx) = channel();
        let shared = Shared {
            wanted: Arc::new(AtomicU64::new(0)),
            cancel: Arc::new(AtomicBool::new(false)),
            events: ev_tx,
        };
        let worker = Worker {
            wanted: shared.wanted.clone(),
            cancel: shared.cancel.clone(),
            wake: Some(wake_tx),
            events: ev_rx,
        };
        std::thread::Builder::new()
            .name("preview render".into())
            .spawn(move || {
                let mut done = 0;
                // A wake-up per request; several pending ones are one load.
                while wake_rx.recv().is_ok() {
                    shared.cancel.store(false, Ordering::SeqCst);
                    let g = shared.wanted.load(Ordering::SeqCst);
                    if g == done {
                        continue;
                    }
                    done = g;
                    if !pool.install(|| run_generation(&shared, g, &mut loader)) {
                        return;
                    }
                }
            })?;
        let mut worker = worker;
        worker.restart();
        Ok(worker)
    }

    /// Asks for a new load; the generation whose events answer it.
    pub fn restart(&mut self) -> u64 {
        let g = self.wanted.fetch_add(1, Ordering::SeqCst) + 1;
        self.cancel.store(true, Ordering::SeqCst);
        if let Some(w) = &self.wake {
            let _ = w.send(());
        }
        g
    }

    /// The generation last asked for.
    pub fn generation(&self) -> u64 {
        self.wanted.load(Ordering::SeqCst)
    }

    /// The next event, if one is waiting.
    pub fn try_event(&self) -> Option<Event> {
        self.events.try_recv().ok()
    }

    /// The next event, waiting at most `timeout`.
    pub fn event_timeout(&self, timeout: Duration) -> Option<Event> {
        self.events.recv_timeout(timeout).ok()
    }
}

impl Drop for Worker {
    /// Stops the render at its next pixel and lets the thread end (not joined: a load in
    /// progress finishes first, and the process's exit does not wait for it).
    fn drop(&mut self) {
        self.wake = None;
        self.cancel.store(true, Ordering::SeqCst);
        self.wanted.fetch_add(1, Ordering::SeqCst);
    }
}

/// Loads and renders generation `g`; false when the window is gone.
fn run_generation(shared: &Shared, g: u64, loader: &mut Loader) -> bool {
    let start = Instant::now();
    let loaded = match loader() {
        Ok(l) => l,
        Err(e) => {
            let message = crate::error_chain(&*e);
            return shared.send(Event::Failed { generation: g, message });
        }
    };
    if shared.stale(g) {
        return true;
    }
    let Loaded {
        prepared,
        files,
        summary,
        header,
    } = loaded;
    if !shared.send(Event::Loaded {
        generation: g,
        files,
        summary,
        elapsed: start.elapsed(),
    }) {
        return false;
    }
    let scene = prepared.scene();
    let (w, h, spp) = (scene.camera.width, scene.camera.height, scene.settings.spp);
    let exposure = scene.settings.exposure;
    let stages = schedule(w, h, spp);
    for (i, stage) in stages.iter().enumerate() {
        let frame = |film, label, last| Event::Frame {
            generation: g,
            frame: Frame {
                film,
                exposure,
                label,
                last,
                header: header.clone(),
            },
        };
        match *stage {
            Stage::Coarse { step } => {
                let Some((film, _)) = coarse_pass(&prepared, step, &shared.cancel) else {
                    return true;
                };
                if shared.stale(g) {
                    return true;
                }
                if !shared.send(frame(film, stage.label(), i + 1 == stages.len())) {
                    return false;
                }
            }
            Stage::Progressive => {
                let limits = Limits {
                    time: None,
                    cancel: Some(&shared.cancel),
                };
                let mut alive = true;
                let mut on_pass = |pass: &crate::progressive::Pass| {
                    if pass.timed_out || shared.stale(g) || !alive {
                        return;
                    }
                    let n = pass.samples().into_iter().max().unwrap_or(0);
                    let last = pass.active == 0 || n >= spp;
                    let label = format!("pass {}, {n} spp", pass.number);
                    alive = shared.send(frame(pass.film(), label, last));
                };
                render_progressive(&prepared, PixelWindow::full(w, h), limits, &mut on_pass);
                if !alive {
                    return false;
                }
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;

    const SCENE: &str = "[camera]\nposition = [0, 0, 5]\nresolution = [16, 12]\n[render]\nspp = 16\n\
                         [[lights]]\ntype = \"point\"\nposition = [0, 3, 3]\nintensity = [5, 5, 5]\n\
                         [materials.m]\ntype = \"diffuse\"\nalbedo = [0.5, 0.5, 0.5]\n\
                         [[objects]]\ntype = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1.5\nmaterial = \"m\"\n";

    /// A loader of `SCENE` (its light's intensity from `intensity`), counting its calls.
    fn loader(intensity: Arc<Mutex<f32>>, calls: Arc<AtomicU64>) -> Loader {
        Box::new(move || {
            calls.fetch_add(1, Ordering::SeqCst);
            let i = *intensity.lock().unwrap();
            let src = SCENE.replace("[5, 5, 5]", &format!("[{i}, {i}, {i}]"));
            let loaded = crate::scene::parse_scene("s.toml", &src)?;
            Ok(Loaded {
                prepared: Prepared::procedural(loaded.scene),
                files: vec![PathBuf::from("s.toml")],
                summary: "nothing baked".into(),
                header: None,
            })
        })
    }

    /// The events of generation `g` up to its last frame (others skipped), as labels.
    fn frames_of(worker: &Worker, g: u64) -> (Vec<String>, Film) {
        let mut labels = Vec::new();
        loop {
            match worker
                .event_timeout(Duration::from_secs(60))
                .expect("an event within a minute")
            {
                Event::Frame { generation, frame } if generation == g => {
                    labels.push(frame.label);
                    if frame.last {
                        return (labels, frame.film);
                    }
                }
                Event::Failed { message, .. } => panic!("{message}"),
                _ => {}
            }
        }
    }

    /// A generation loads once and shows the stages in order, ending with the full render's
    /// image; a restart loads again and shows the edit, and the old generation's events are
    /// not mistaken for the new one's.
    #[test]
    fn stages_arrive_in_order_and_a_restart_loads_the_edit() {
        let intensity = Arc::new(Mutex::new(5.0));
        let calls = Arc::new(AtomicU64::new(0));
        let mut worker = Worker::spawn(loader(intensity.clone(), calls.clone()), 2).unwrap();
        assert_eq!(worker.generation(), 1);
        let (labels, first) = frames_of(&worker, 1);
        assert_eq!(labels[..2], ["1/4 resolution, 1 spp", "full resolution, 1 spp"]);
        assert_eq!(labels.last().unwrap(), "pass 2, 16 spp");
        let scene = crate::scene::parse_scene("s.toml", SCENE).unwrap().scene;
        let full = crate::render::render(&Prepared::procedural(scene), None).film;
        assert_eq!(
            first.combined(),
            full.combined(),
            "the last frame is the render's image"
        );

        *intensity.lock().unwrap() = 20.0;
        let g = worker.restart();
        assert_eq!(g, 2);
        let (_, second) = frames_of(&worker, 2);
        let sum = |f: &Film| f.combined().iter().map(|p| p.x as f64).sum::<f64>();
        assert!(sum(&second) > 3.0 * sum(&first), "the edit is not shown");
        assert_eq!(calls.load(Ordering::SeqCst), 2);
    }

    /// A loader's error is reported for its generation, and the next restart loads again.
    #[test]
    fn a_failed_load_is_reported_and_the_next_one_renders() {
        let fail = Arc::new(AtomicBool::new(true));
        let f = fail.clone();
        let ok = loader(Arc::new(Mutex::new(5.0)), Arc::new(AtomicU64::new(0)));
        let mut ok = Some(ok);
        let worker_loader: Loader = Box::new(move || {
            if f.load(Ordering::SeqCst) {
                return Err(std::io::Error::other("scene.toml:3: bad").into());
            }
            (ok.as_mut().unwrap())()
        });
        let mut worker = Worker::spawn(worker_loader, 1).unwrap();
        match worker.event_timeout(Duration::from_secs(60)) {
            Some(Event::Failed { generation: 1, message }) => assert_eq!(message, "scene.toml:3: bad"),
            _ => panic!("expected the failure of generation 1"),
        }
        fail.store(false, Ordering::SeqCst);
        let g = worker.restart();
        let (labels, _) = frames_of(&worker, g);
        assert!(!labels.is_empty());
    }
}
