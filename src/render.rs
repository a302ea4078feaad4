//! Image rendering: pixels in parallel over rayon, deterministic per-pixel seeding.
//!
//! Each pixel owns a [`Pcg32`] seeded from (scene seed, x, y) and draws all of its samples'
//! random numbers from it, so the image does not depend on the thread count or on how rows
//! are scheduled. Samples are box-filtered (averaged) per pixel. The [`Integrator`] is chosen
//! once per render: the fast one ([`crate::integrator::path`]) or the Monte Carlo reference
//! ([`crate::integrator::reference`]).

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use rayon::prelude::*;

use crate::image::film::Film;
use crate::integrator::{reference, trace, Layers};
use crate::sampling::Pcg32;
use crate::scene::Scene;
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

/// Which integrator renders the image.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Integrator {
    /// Single scattering by marching, plus the dipole where materials ask for it.
    #[default]
    Fast,
    /// The brute-force volumetric path tracer, with at most `max_scatter` scattering events.
    Reference {
        /// Scattering events per path (`u32::MAX`: unlimited; 1: single scattering only).
        max_scatter: u32,
    },
}

/// The layers of one pixel with the fast integrator, averaged over its samples.
pub fn render_pixel(scene: &Scene, x: u32, y: u32, stats: &mut Stats) -> Layers {
    render_pixel_with(scene, Integrator::Fast, x, y, stats)
}

/// The layers of one pixel with `integrator`, averaged over its samples.
pub fn render_pixel_with(scene: &Scene, integrator: Integrator, x: u32, y: u32, stats: &mut Stats) -> Layers {
    let spp = scene.settings.spp;
    let mut rng = Pcg32::for_pixel(scene.settings.seed, x, y);
    let mut sum = Layers::default();
    for _ in 0..spp {
        let ray = scene.camera.ray(x, y, rng.next_vec2());
        let l = match integrator {
            Integrator::Fast => trace(scene, &ray, 0, &mut rng, stats),
            Integrator::Reference { max_scatter } => reference::trace(scene, &ray, max_scatter, &mut rng, stats),
        };
        stats.camera_samples += 1;
        if l.is_finite() {
            sum += l;
        } else {
            stats.nonfinite_samples += 1;
        }
    }
    sum * Rgb::splat(1.0 / spp as f32)
}

/// Renders `scene` with the fast integrator on the current rayon pool.
pub fn render(scene: &Scene, progress: Option<Progress>) -> RenderOutput {
    render_with(scene, Integrator::Fast, progress)
}

/// Renders `scene` with `integrator` on the current rayon pool.
pub fn render_with(scene: &Scene, integrator: Integrator, progress: Option<Progress>) -> RenderOutput {
    let start = Instant::now();
    let (w, h) = (scene.camera.width, scene.camera.height);
    let done = AtomicU64::new(0);
    let rows: Vec<(Vec<Layers>, Stats)> = (0..h)
        .into_par_iter()
        .map(|y| {
            let mut stats = Stats::default();
            let row: Vec<Layers> = (0..w)
                .map(|x| render_pixel_with(scene, integrator, x, y, &mut stats))
                .collect();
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
        film: Film::from_layers(w, h, &pixels),
        stats,
        elapsed: start.elapsed(),
    }
}
