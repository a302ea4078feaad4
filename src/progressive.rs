//! Progressive and adaptive rendering: a window rendered in passes, each pass taking every
//! still-active pixel to the next sample count, with a snapshot of the image after each pass
//! (what `render --checkpoint` writes and a viewer watches).
//!
//! **Passes.** The first pass takes every pixel to `first_pass_spp(spp)` samples (`spp / 16`,
//! at least 8, at most `spp`); each later pass doubles the count of the pixels still active,
//! up to `render.spp`. A pixel's samples are the samples `0, 1, 2, ...` of
//! [`crate::render::trace_samples`], its generator carried from pass to pass, so a pixel that
//! reaches `spp` holds exactly what [`crate::render::render_window`] gives it, bit for bit,
//! and with `noise_target = 0` and no time limit the whole image is that render's.
//!
//! **Adaptive sampling** (`render.noise_target = E > 0`; Cycles' adaptive sampling works
//! alike): after each pass a pixel's error is the standard error of its mean luminance
//! (Rec. 709, of the combined radiance of its finite samples) over `max(mean, floor)`, where
//! `floor` is the radiance that displays as [`DISPLAY_FLOOR`] at the scene's exposure
//! (`DISPLAY_FLOOR / 2^exposure`), so a near-black pixel is held to an error small on screen
//! and not against itself. A pixel stops when its error and that of each of its 8 neighbours
//! is at most `E` (the neighbours' test, Cycles' dilation of the convergence mask, keeps a
//! lone pixel whose few samples missed a rare bright path from stopping among noisy ones).
//! A stopped pixel does not resume. Each neighbour's error is taken at its count then: the
//! pass's, or the count it stopped at.
//!
//! **The same image for any tile split and thread count.** The decisions depend on the
//! samples only, and a pixel's state after pass `k` depends on the pixels within `k` of it
//! (one ring per pass, through the neighbours' test). So a window is rendered with an apron
//! of [`max_passes`] pixels around it (within the image), which gives every pixel of the
//! window the state it has in a render of the whole image; the apron's pixels cost samples
//! (counted in the stats) and are not written. A full image has no apron.
//!
//! **Time limit.** After the first pass (which always completes, so every pixel has samples),
//! no pixel starts a batch of samples after the deadline; the pass in progress ends with the
//! pixels it reached, and no pass follows. The image then depends on
//! the machine's speed (each pixel is still an unbiased estimate of its own).

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use rayon::prelude::*;

use crate::image::film::Film;
use crate::integrator::aovs::{AovPixel, AovValues};
use crate::integrator::Layers;
use crate::prepare::Prepared;
use crate::render::{film_with_aovs, trace_samples, PixelWindow, RenderOutput};
use crate::sampling::Pcg32;
use crate::spectrum::{luminance, Rgb};
use crate::stats::Stats;

/// The displayed value (after the exposure) below which a pixel's error is measured against
/// this value instead of its own mean: a quarter of an 8-bit step.
pub const DISPLAY_FLOOR: f64 = 1e-3;

/// The luminance floor of the error's denominator at `exposure` stops.
pub fn luminance_floor(exposure: f32) -> f64 {
    DISPLAY_FLOOR / 2f64.powf(exposure as f64)
}

/// The most passes a render of `spp` samples per pixel makes: the first, then one per doubling
/// up to `spp`.
pub fn max_passes(spp: u32) -> u32 {
    let mut n = first_pass_spp(spp);
    let mut passes = 1;
    while n < spp {
        n = next_pass_spp(n, spp);
        passes += 1;
    }
    passes
}

/// The sample count of the pass after one that took pixels to `n`: double, at most `spp`.
fn next_pass_spp(n: u32, spp: u32) -> u32 {
    n.saturating_mul(2).min(spp)
}

/// The sample count of the first pass for a pixel budget of `spp`: `spp / 16`, at least 8
/// (enough for a variance), at most `spp`.
pub fn first_pass_spp(spp: u32) -> u32 {
    (spp / 16).max(8).min(spp)
}

/// When a progressive render stops early.
#[derive(Clone, Copy, Debug, Default)]
pub struct Limits<'a> {
    /// Wall-clock limit from the start of the render.
    pub time: Option<Duration>,
    /// Once set, no pixel starts more samples (the Python module's Ctrl-C); the output then
    /// says [`ProgressiveOutput::cancelled`].
    pub cancel: Option<&'a AtomicBool>,
}

/// The EXR channel of each pixel's sample count under adaptive sampling.
pub const SAMPLES_CHANNEL: &str = "adaptive.samples";

/// Adds each pixel's sample count to `film` as [`SAMPLES_CHANNEL`] where adaptive sampling
/// (`noise_target > 0`) made the counts differ.
pub fn add_sample_counts(film: &mut Film, samples: &[u32], noise_target: f32) {
    if noise_target > 0.0 {
        film.channels
            .push((SAMPLES_CHANNEL.to_string(), samples.iter().map(|&n| n as f32).collect()));
    }
}

/// The state of the render after a pass.
pub struct Pass<'a> {
    /// Passes done, from 1.
    pub number: u32,
    /// Pixels still taking samples.
    pub active: u64,
    /// Pixels in the window.
    pub pixels: u64,
    /// Wall time so far.
    pub elapsed: Duration,
    /// Whether the time limit (or [`Limits::cancel`]) ended this pass (no pass follows).
    pub timed_out: bool,
    pixels_state: &'a [PixelState],
    prepared: &'a Prepared,
    window: PixelWindow,
}

/// Whether pixel `st` is in `w` (not in the apron around it).
fn inside(w: &PixelWindow, st: &PixelState) -> bool {
    st.x >= w.x0 && st.x < w.x1 && st.y >= w.y0 && st.y < w.y1
}

impl Pass<'_> {
    /// The image so far: each pixel's mean over the samples it has, with its AOVs.
    pub fn film(&self) -> Film {
        let (pixels, aovs) = snapshot(self.pixels_state, &self.window, |st| st.aov.clone().finish());
        film_with_aovs(self.prepared, self.window.width(), self.window.height(), pixels, &aovs)
    }

    /// Each pixel's sample count so far, row-major over the window.
    pub fn samples(&self) -> Vec<u32> {
        let w = &self.window;
        self.pixels_state
            .iter()
            .filter(|st| inside(w, st))
            .map(|st| st.n)
            .collect()
    }
}

/// A finished progressive render.
pub struct ProgressiveOutput {
    /// The image, counters and wall time, as [`crate::render::render_window`] gives them.
    pub output: RenderOutput,
    /// Each pixel's sample count, row-major.
    pub samples: Vec<u32>,
    /// Passes made.
    pub passes: u32,
    /// Whether the time limit stopped the render.
    pub timed_out: bool,
    /// Whether [`Limits::cancel`] stopped it (some pixels may have no samples).
    pub cancelled: bool,
}

/// One pixel between passes.
struct PixelState {
    x: u32,
    y: u32,
    rng: Pcg32,
    sum: Layers,
    /// Samples traced.
    n: u32,
    /// Finite samples: their count, luminance sum and sum of squares (f64: sums over up to
    /// 2^20 samples).
    finite: u32,
    lum: f64,
    lum2: f64,
    aov: AovPixel,
    active: bool,
}

impl PixelState {
    /// The error of the pixel's mean luminance relative to `max(mean, floor)`; infinite with
    /// fewer than two samples.
    fn error(&self, floor: f64) -> f64 {
        let k = self.finite as f64;
        if k < 2.0 {
            return f64::INFINITY;
        }
        let mean = self.lum / k;
        let var = ((self.lum2 - k * mean * mean) / (k - 1.0)).max(0.0);
        (var / k).sqrt() / mean.max(floor)
    }

    /// The pixel's layers: the mean over its samples.
    fn mean(&self) -> Layers {
        self.sum * Rgb::splat(1.0 / self.n.max(1) as f32)
    }
}

/// The layers (mean over each pixel's samples) and AOVs of every pixel of `window`.
fn snapshot(
    states: &[PixelState],
    window: &PixelWindow,
    aov: impl Fn(&PixelState) -> AovValues + Sync,
) -> (Vec<Layers>, Vec<AovValues>) {
    states
        .par_iter()
        .filter(|st| inside(window, st))
        .map(|st| (st.mean(), aov(st)))
        .unzip()
}

/// Renders `window` of `prepared` in passes (see the module docs), calling `on_pass` after
/// each with the state so far; on the current rayon pool.
pub fn render_progressive(
    prepared: &Prepared,
    window: PixelWindow,
    limits: Limits<'_>,
    on_pass: &mut dyn FnMut(&Pass),
) -> ProgressiveOutput {
    let start = Instant::now();
    let deadline = limits.time.map(|t| start + t);
    let scene = prepared.scene();
    let settings = &scene.settings;
    let spp = settings.spp;
    // The window and its apron (see the module docs), within the image.
    let apron = if settings.noise_target > 0.0 {
        max_passes(spp)
    } else {
        0
    };
    let (iw, ih) = (scene.camera.width, scene.camera.height);
    let grown = PixelWindow {
        x0: window.x0.saturating_sub(apron),
        y0: window.y0.saturating_sub(apron),
        x1: window.x1.saturating_add(apron).min(iw.max(window.x1)),
        y1: window.y1.saturating_add(apron).min(ih.max(window.y1)),
    };
    let (w, h) = (grown.width(), grown.height());
    let mut states: Vec<PixelState> = (grown.y0..grown.y1)
        .flat_map(|y| (grown.x0..grown.x1).map(move |x| (x, y)))
        .map(|(x, y)| PixelState {
            x,
            y,
            rng: Pcg32::for_pixel(settings.seed, x, y),
            sum: Layers::default(),
            n: 0,
            finite: 0,
            lum: 0.0,
            lum2: 0.0,
            aov: AovPixel::new(scene, settings.aovs),
            active: true,
        })
        .collect();
    let target_error = settings.noise_target as f64;
    let floor = luminance_floor(settings.exposure);
    let mut target = first_pass_spp(spp);
    let mut stats = Stats::default();
    let mut number = 0;
    let timed_out = AtomicBool::new(false);
    let cancelled = AtomicBool::new(false);
    loop {
        stats += states
            .par_iter_mut()
            .filter(|st| st.active)
            .map(|st| {
                let mut s = Stats::default();
                if limits.cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
                    cancelled.store(true, Ordering::Relaxed);
                    return s;
                }
                // The first pass always completes, so every pixel has samples.
                if number > 0 && deadline.is_some_and(|d| Instant::now() >= d) {
                    timed_out.store(true, Ordering::Relaxed);
                    return s;
                }
                let (mut finite, mut lum, mut lum2) = (st.finite, st.lum, st.lum2);
                trace_samples(
                    prepared,
                    st.x,
                    st.y,
                    st.n..target,
                    &mut st.rng,
                    &mut s,
                    &mut st.aov,
                    &mut st.sum,
                    &mut |l| {
                        let y = luminance(l) as f64;
                        finite += 1;
                        lum += y;
                        lum2 += y * y;
                    },
                );
                (st.finite, st.lum, st.lum2, st.n) = (finite, lum, lum2, target);
                s
            })
            .reduce(Stats::default, |mut a, b| {
                a += b;
                a
            });
        number += 1;
        if target_error > 0.0 {
            let converged: Vec<bool> = states.par_iter().map(|st| st.error(floor) <= target_error).collect();
            let at = |x: i64, y: i64| converged[(y * w as i64 + x) as usize];
            let stop: Vec<bool> = (0..states.len())
                .into_par_iter()
                .map(|i| {
                    let (x, y) = ((i as u32 % w) as i64, (i as u32 / w) as i64);
                    (-1..=1).all(|dy| {
                        (-1..=1).all(|dx| {
                            let (nx, ny) = (x + dx, y + dy);
                            nx < 0 || ny < 0 || nx >= w as i64 || ny >= h as i64 || at(nx, ny)
                        })
                    })
                })
                .collect();
            // A pixel that stops does not resume (its neighbours' counts then stay what they
            // were when it stopped, or grow with theirs: what a test can recompute).
            for (st, stop) in states.iter_mut().zip(stop) {
                st.active = st.active && st.n < spp && !stop;
            }
        } else {
            for st in &mut states {
                st.active = st.n < spp;
            }
        }
        let timed = timed_out.load(Ordering::Relaxed) || cancelled.load(Ordering::Relaxed);
        let active = states.iter().filter(|st| st.active && inside(&window, st)).count() as u64;
        on_pass(&Pass {
            number,
            active,
            pixels: window.width() as u64 * window.height() as u64,
            elapsed: start.elapsed(),
            timed_out: timed,
            pixels_state: &states,
            prepared,
            window,
        });
        if timed || active == 0 || target >= spp {
            break;
        }
        target = next_pass_spp(target, spp);
    }
    let samples = states.iter().filter(|st| inside(&window, st)).map(|st| st.n).collect();
    let (pixels, aovs): (Vec<Layers>, Vec<AovValues>) = states
        .into_par_iter()
        .filter(|st| inside(&window, st))
        .map(|st| (st.mean(), st.aov.finish()))
        .unzip();
    let film = film_with_aovs(prepared, window.width(), window.height(), pixels, &aovs);
    ProgressiveOutput {
        output: RenderOutput {
            film,
            stats,
            elapsed: start.elapsed(),
        },
        samples,
        passes: number,
        timed_out: timed_out.load(Ordering::Relaxed),
        cancelled: cancelled.load(Ordering::Relaxed),
    }
}
