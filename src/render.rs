//! Image rendering: pixels in parallel over rayon, deterministic per-pixel seeding.
//!
//! Each pixel owns a [`Pcg32`] seeded from (scene seed, x, y), and each camera sample its
//! sampler state ([`CameraSample`]: Sobol streams seeded by the same and the sample index),
//! so the image does not depend on the thread count or on how rows are scheduled. Samples
//! are box-filtered (averaged) per pixel. The renderer reads a
//! [`Prepared`] scene and nothing else; its [`crate::integrator::Integrator`] (the fast one or
//! the Monte Carlo reference) was chosen when it was prepared and is dispatched once per
//! camera sample. Alpha and the optional AOVs of `settings.aovs` are gathered beside the
//! beauty by [`AovPixel`] (first hits, light groups), filtered the same way.
//!
//! A [`PixelWindow`] (a crop or a farm tile) renders a rectangle of the image; the full image
//! is the window that covers it, so a tile's pixels equal the full render's bit for bit.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use rayon::prelude::*;

use crate::image::film::Film;
pub use crate::image::window::PixelWindow;
use crate::integrator::aovs::{aov_channels, AovPixel, AovValues};
use crate::integrator::{Context, Layers};
use crate::prepare::Prepared;
use crate::sampling::{CameraSample, Dim, Pcg32};
use crate::spectrum::Rgb;
use crate::stats::Stats;

/// Progress callback: (rows done, rows in all).
pub type Progress<'a> = &'a (dyn Fn(u64, u64) + Sync);

/// A finished render.
pub struct RenderOutput {
    /// The image with its layers.
    pub film: Film,
    /// Counters.
    pub stats: Stats,
    /// Wall time of the render.
    pub elapsed: Duration,
}

/// The layers of one pixel, averaged over its samples. Sample `i`'s values come from the
/// scene's sampler ([`crate::sampling`]): its Sobol streams for sample index `i`, or the
/// pixel's generator, which carries on from sample to sample. Its AOVs go to `aov`.
pub fn render_pixel(prepared: &Prepared, x: u32, y: u32, stats: &mut Stats, aov: &mut AovPixel) -> Layers {
    let settings = &prepared.scene().settings;
    let spp = settings.spp;
    let mut rng = Pcg32::for_pixel(settings.seed, x, y);
    let mut sum = Layers::default();
    trace_samples(prepared, x, y, 0..spp, &mut rng, stats, aov, &mut sum, &mut |_| {});
    sum * Rgb::splat(1.0 / spp as f32)
}

/// Traces camera samples `samples` of pixel (`x`, `y`) in order, adding their layers to `sum`
/// and passing each finite sample's combined radiance to `each`; `rng` is the pixel's
/// generator, carried on from the samples before (so samples traced in several calls, as the
/// passes of [`crate::progressive`] trace them, are the samples of one call).
#[allow(clippy::too_many_arguments)]
pub fn trace_samples(
    prepared: &Prepared,
    x: u32,
    y: u32,
    samples: std::ops::Range<u32>,
    rng: &mut Pcg32,
    stats: &mut Stats,
    aov: &mut AovPixel,
    sum: &mut Layers,
    each: &mut dyn FnMut(Rgb),
) {
    let scene = prepared.scene();
    let settings = &scene.settings;
    for i in samples {
        let sample = CameraSample::new(settings.sampler, settings.seed, x, y, i);
        let mut ctx = Context::for_sample(scene, rng, stats, sample);
        let ray = scene.camera.ray(x, y, ctx.get2d(Dim::Pixel));
        aov.add_first_hit(scene, &ray);
        ctx.groups = aov.sample_groups();
        let l = prepared.integrator().trace(&mut ctx, &ray);
        stats.camera_samples += 1;
        if l.is_finite() {
            aov.keep_sample();
            *sum += l;
            each(l.combined());
        } else {
            stats.nonfinite_samples += 1;
        }
    }
}

/// Renders `prepared` on the current rayon pool; reads it and nothing else. The whole image:
/// [`render_window`] over [`PixelWindow::full`].
pub fn render(prepared: &Prepared, progress: Option<Progress>) -> RenderOutput {
    let camera = &prepared.scene().camera;
    render_window(prepared, PixelWindow::full(camera.width, camera.height), progress)
}

/// Renders the pixels of `window` (in full-image coordinates) on the current rayon pool. Each
/// pixel is seeded by its own (x, y), so every pixel equals the same pixel of a full render;
/// the film is the window's size, row-major from its top-left pixel. Progress counts the
/// window's rows.
pub fn render_window(prepared: &Prepared, window: PixelWindow, progress: Option<Progress>) -> RenderOutput {
    let never = AtomicBool::new(false);
    render_window_cancellable(prepared, window, progress, &never).expect("a render that is never cancelled finishes")
}

/// The render was cancelled: its flag was set before every row was rendered.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("the render was cancelled")]
pub struct Cancelled;

/// [`render_window`] that stops early once `cancel` is set: each row checks the flag before it
/// starts (a row in flight finishes), and a render with a skipped row returns [`Cancelled`].
/// The Python module sets it from a Ctrl-C or a progress callback's exception.
pub fn render_window_cancellable(
    prepared: &Prepared,
    window: PixelWindow,
    progress: Option<Progress>,
    cancel: &AtomicBool,
) -> Result<RenderOutput, Cancelled> {
    let start = Instant::now();
    let (w, h) = (window.width(), window.height());
    let done = AtomicU64::new(0);
    let scene = prepared.scene();
    let set = scene.settings.aovs;
    let rows: Vec<(Vec<(Layers, AovValues)>, Stats)> = (window.y0..window.y1)
        .into_par_iter()
        .map(|y| {
            let mut stats = Stats::default();
            if cancel.load(Ordering::Relaxed) {
                return (Vec::new(), stats);
            }
            let row: Vec<(Layers, AovValues)> = (window.x0..window.x1)
                .map(|x| {
                    let mut aov = AovPixel::new(scene, set);
                    let l = render_pixel(prepared, x, y, &mut stats, &mut aov);
                    (l, aov.finish())
                })
                .collect();
            let n = done.fetch_add(1, Ordering::Relaxed) + 1;
            if let Some(p) = progress {
                p(n, h as u64);
            }
            (row, stats)
        })
        .collect();
    if cancel.load(Ordering::Relaxed) && rows.iter().any(|(row, _)| row.is_empty()) {
        return Err(Cancelled);
    }
    let mut stats = Stats::default();
    let mut pixels = Vec::with_capacity((w * h) as usize);
    let mut aovs = Vec::with_capacity((w * h) as usize);
    for (row, s) in rows {
        stats += s;
        for (l, a) in row {
            pixels.push(l);
            aovs.push(a);
        }
    }
    let film = film_with_aovs(prepared, w, h, pixels, &aovs);
    Ok(RenderOutput {
        film,
        stats,
        elapsed: start.elapsed(),
    })
}

/// The film of a `w` x `h` window from its pixels' layers and AOV values, row-major: the
/// layers ([`film_of`]), alpha and the AOVs the scene asks for.
pub fn film_with_aovs(prepared: &Prepared, w: u32, h: u32, pixels: Vec<Layers>, aovs: &[AovValues]) -> Film {
    let scene = prepared.scene();
    let mut film = film_of(w, h, &pixels);
    drop(pixels);
    let (channels, layers) = aov_channels(scene, scene.settings.aovs, aovs);
    film.channels = channels;
    film.layers.extend(layers);
    film
}

/// The film of per-pixel layers: the combined image (named `""`), then one layer per
/// component in [`Layers::NAMES`] order; no single channels (the renderer adds alpha and
/// the AOVs).
pub fn film_of(width: u32, height: u32, pixels: &[Layers]) -> Film {
    let mut layers = vec![(String::new(), pixels.iter().map(|l| l.combined()).collect())];
    for (i, name) in Layers::NAMES.iter().enumerate() {
        layers.push((name.to_string(), pixels.iter().map(|l| l.to_array()[i]).collect()));
    }
    Film {
        width,
        height,
        layers,
        channels: Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A flag set before the render stops it with [`Cancelled`]; a flag never set gives the
    /// image of [`render_window`], bit for bit.
    #[test]
    fn a_cancelled_render_stops_and_an_uncancelled_one_is_unchanged() {
        let src = "[camera]\nposition = [0, 0, 5]\nresolution = [6, 4]\n[render]\nspp = 1\n\
                   [[lights]]\ntype = \"point\"\nposition = [0, 3, 3]\nintensity = [5, 5, 5]\n\
                   [materials.m]\ntype = \"diffuse\"\nalbedo = [0.5, 0.5, 0.5]\n\
                   [[objects]]\ntype = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1\nmaterial = \"m\"\n";
        let scene = crate::scene::parse_scene("s.toml", src).unwrap().scene;
        let prepared = Prepared::procedural(scene);
        let window = PixelWindow::full(6, 4);
        let cancel = AtomicBool::new(true);
        assert_eq!(
            render_window_cancellable(&prepared, window, None, &cancel).err(),
            Some(Cancelled)
        );
        cancel.store(false, Ordering::Relaxed);
        let out = render_window_cancellable(&prepared, window, None, &cancel).unwrap();
        assert_eq!(out.film, render_window(&prepared, window, None).film);
        assert!(out.film.combined().iter().any(|p| p.max_element() > 0.0));
    }

    /// The per-pixel values a render holds before its film is built stay within the budget
    /// [`crate::image::film::PEAK_BYTES_PER_PIXEL`] counts for them (48 B of layers, at most
    /// 112 B of AOV values; light groups' own heap is counted per channel).
    #[test]
    fn per_pixel_values_fit_the_peak_memory_estimate() {
        assert_eq!(std::mem::size_of::<Layers>(), 48);
        assert!(
            std::mem::size_of::<AovValues>() <= 112,
            "{}",
            std::mem::size_of::<AovValues>()
        );
    }
}
