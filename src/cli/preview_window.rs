//! The window of `translucent preview` (see `preview.rs`): minifb over X11, its event loop at
//! 30 frames per second, the file poll and the keys. The render thread
//! ([`translucent::preview::worker`]) sends images; this thread shows the newest of the current
//! generation and never blocks on the render.

use std::path::Path;
use std::time::{Duration, Instant, SystemTime};

use anyhow::Context;
use minifb::{Key, KeyRepeat, ScaleMode, Window, WindowOptions};

use super::{display, load, Edits, PreviewArgs, POLL_MS};
use translucent::image::exr_io::write_exr_meta;
use translucent::preview::framebuffer::to_0rgb;
use translucent::preview::watch::{saved_at, Debounce, Watch};
use translucent::preview::worker::{Event, Frame, Worker};

/// The largest window opened at first (a larger image is shown scaled down; the window can be
/// resized).
const MAX_WINDOW: (u32, u32) = (1600, 1000);

/// The window's size for a `w` x `h` image: the image's, halved until it fits [`MAX_WINDOW`].
fn window_size(mut w: u32, mut h: u32) -> (usize, usize) {
    while w > MAX_WINDOW.0 || h > MAX_WINDOW.1 {
        w = w.div_ceil(2);
        h = h.div_ceil(2);
    }
    (w.max(1) as usize, h.max(1) as usize)
}

/// Opens the window, naming the display in the error when there is none to open.
fn open(display: &str, title: &str, w: u32, h: u32) -> anyhow::Result<Window> {
    let (ww, wh) = window_size(w, h);
    let opts = WindowOptions {
        resize: true,
        scale_mode: ScaleMode::AspectRatioStretch,
        ..WindowOptions::default()
    };
    let mut window = Window::new(title, ww, wh, opts).map_err(|e| {
        anyhow::anyhow!(
            "no X display: cannot open a window on DISPLAY={display} ({e}); is an X server running there \
             (Xvfb {display} for one without a screen)?"
        )
    })?;
    window.set_target_fps(30);
    Ok(window)
}

/// Writes the image shown to `path` (EXR, atomically), with the render's header and its stage.
fn snapshot(path: &Path, frame: &Frame) {
    let meta = translucent::preview::snapshot::snapshot_meta(frame.header.as_deref(), &frame.film, &frame.label);
    match write_exr_meta(path, &frame.film, &meta) {
        Ok(()) => errln!("preview: wrote {} ({})", path.display(), frame.label),
        Err(e) => errln!("error: preview: {}", translucent::error_chain(&e)),
    }
}

/// The event loop (see the module doc).
pub fn run(args: PreviewArgs) -> anyhow::Result<()> {
    let start = Instant::now();
    anyhow::ensure!(
        args.output.extension().is_some_and(|e| e.eq_ignore_ascii_case("exr")),
        "-o {}: the snapshot is an EXR; give a path ending in .exr",
        args.output.display()
    );
    let display = display()?;
    let edits = Edits {
        spp: args.spp,
        size: args.size,
    };
    // The scene is read once here, so that a bad file or flag fails before the window opens.
    let mut source = translucent::scene::SceneSource::read(&args.scene)?;
    edits.apply(&mut source);
    let [w, h] = source.desc().camera.resolution;
    let name = args.scene.display().to_string();
    let mut window = open(&display, &format!("translucent preview: {name}"), w, h)?;

    let scene = args.scene.clone();
    let (cache, light_cache) = (args.cache.clone(), args.light_cache.clone());
    let loader = Box::new(move || load(&scene, &edits, &cache, &light_cache).map_err(Into::into));
    let mut worker = Worker::spawn(loader, args.threads.unwrap_or(0)).context("cannot start the render thread")?;
    let mut watch = Watch::new(vec![args.scene.clone()]);
    let mut debounce = Debounce::default();
    let mut shown: Option<Frame> = None;
    let mut buffer = (vec![0u32; (w * h) as usize], w as usize, h as usize);
    // The save a reload answers, until its first image.
    let mut pending: Option<SystemTime> = None;
    let mut generation_start = start;
    let mut last_poll = Instant::now();
    errln!("preview: {name} (S writes {}, Esc or Q quits)", args.output.display());
    while window.is_open() && !window.is_key_down(Key::Escape) && !window.is_key_down(Key::Q) {
        while let Some(event) = worker.try_event() {
            let current = worker.generation();
            match event {
                Event::Loaded {
                    generation,
                    files,
                    summary,
                    elapsed,
                } if generation == current => {
                    watch.set_files(files);
                    errln!("preview: loaded in {:.2} s: {summary}", elapsed.as_secs_f64());
                }
                Event::Failed { generation, message } if generation == current => {
                    errln!("error: {message}");
                    errln!("preview: keeping the last image; save a fixed file to reload");
                    pending = None;
                }
                Event::Frame { generation, frame } if generation == current => {
                    let (fw, fh) = (frame.film.width as usize, frame.film.height as usize);
                    buffer = (to_0rgb(frame.film.combined(), frame.exposure), fw, fh);
                    window.set_title(&format!("translucent preview: {name}: {}", frame.label));
                    if shown.is_none() {
                        errln!(
                            "preview: first image after {:.2} s ({})",
                            start.elapsed().as_secs_f64(),
                            frame.label
                        );
                    }
                    if let Some(saved) = pending.take() {
                        let after = SystemTime::now().duration_since(saved).unwrap_or_default();
                        errln!(
                            "preview: updated image {:.2} s after the save ({})",
                            after.as_secs_f64(),
                            frame.label
                        );
                    }
                    if frame.last {
                        errln!(
                            "preview: done, {} after {:.2} s",
                            frame.label,
                            generation_start.elapsed().as_secs_f64()
                        );
                    }
                    shown = Some(frame);
                }
                // An older generation's event: superseded by a restart.
                _ => {}
            }
        }
        if last_poll.elapsed() >= Duration::from_millis(POLL_MS) {
            last_poll = Instant::now();
            let changed = watch.poll();
            if let Some(changed) = debounce.update(changed, last_poll) {
                let names: Vec<String> = changed.iter().map(|(p, _)| p.display().to_string()).collect();
                errln!("preview: {} changed: reloading", names.join(", "));
                pending = saved_at(&changed).or(Some(SystemTime::now()));
                generation_start = Instant::now();
                worker.restart();
            }
        }
        if window.is_key_pressed(Key::S, KeyRepeat::No) {
            match &shown {
                Some(frame) => snapshot(&args.output, frame),
                None => errln!("preview: no image yet to write"),
            }
        }
        let (pixels, bw, bh) = &buffer;
        window
            .update_with_buffer(pixels, *bw, *bh)
            .context("cannot draw the preview window")?;
    }
    Ok(())
}
