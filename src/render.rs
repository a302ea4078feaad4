//! Image rendering: pixels in parallel over rayon, deterministic per-pixel seeding.
//!
//! Each pixel owns a [`Pcg32`] seeded from (scene seed, x, y), and each camera sample its
//! sampler state ([`CameraSample`]: Sobol streams seeded by the same and the sample index),
//! so the image does not depend on the thread count or on how rows are scheduled. Samples are box-filtered (averaged) per pixel. The renderer reads a
//! [`Prepared`] scene and nothing else; its [`crate::integrator::Integrator`] (the fast one or
//! the Monte Carlo reference) was chosen when it was prepared and is dispatched once per
//! camera sample.

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use rayon::prelude::*;

use crate::image::film::Film;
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
/// pixel's generator, which carries on from sample to sample.
pub fn render_pixel(prepared: &Prepared, x: u32, y: u32, stats: &mut Stats) -> Layers {
    let scene = prepared.scene();
    let settings = &scene.settings;
    let spp = settings.spp;
    let mut rng = Pcg32::for_pixel(settings.seed, x, y);
    let mut sum = Layers::default();
    for i in 0..spp {
        let sample = CameraSample::new(settings.sampler, settings.seed, x, y, i);
        let ctx = &mut Context::for_sample(scene, &mut rng, stats, sample);
        let ray = scene.camera.ray(x, y, ctx.get2d(Dim::Pixel));
        let l = prepared.integrator().trace(ctx, &ray);
        stats.camera_samples += 1;
        if l.is_finite() {
            sum += l;
        } else {
            stats.nonfinite_samples += 1;
        }
    }
    sum * Rgb::splat(1.0 / spp as f32)
}

/// Renders `prepared` on the current rayon pool; reads it and nothing else.
pub fn render(prepared: &Prepared, progress: Option<Progress>) -> RenderOutput {
    let start = Instant::now();
    let camera = &prepared.scene().camera;
    let (w, h) = (camera.width, camera.height);
    let done = AtomicU64::new(0);
    let rows: Vec<(Vec<Layers>, Stats)> = (0..h)
        .into_par_iter()
        .map(|y| {
            let mut stats = Stats::default();
            let row: Vec<Layers> = (0..w).map(|x| render_pixel(prepared, x, y, &mut stats)).collect();
            let n = done.fetch_add(1, Ordering::Relaxed) + 1;
            if let Some(p) = progress {
                p(n, h as u64);
            }
            (row, stats)
        })
        .collect();
    let mut stats = Stats::default();
    let mut pixels = Vec::with_capacity((w * h) as usize);
    for (row, s) in rows {
        stats += s;
        pixels.extend(row);
    }
    RenderOutput {
        film: film_of(w, h, &pixels),
        stats,
        elapsed: start.elapsed(),
    }
}

/// The film of per-pixel layers: the combined image (named `""`), then one layer per
/// component in [`Layers::NAMES`] order.
pub fn film_of(width: u32, height: u32, pixels: &[Layers]) -> Film {
    let mut layers = vec![(String::new(), pixels.iter().map(|l| l.combined()).collect())];
    for (i, name) in Layers::NAMES.iter().enumerate() {
        layers.push((name.to_string(), pixels.iter().map(|l| l.to_array()[i]).collect()));
    }
    Film { width, height, layers }
}
