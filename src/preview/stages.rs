//! The preview's pass schedule and its coarse passes: a first image fast, then the render.
//!
//! A preview shows, in order ([`schedule`]):
//! 1. [`Stage::Coarse`] with `step = 16`, for an image of at least [`BLOCKS_16_PIXELS`]
//!    pixels: one pixel of each 16 x 16 block traced at 1 sample and shown over its block
//!    (1/256 of a 1-spp frame: 1,024 samples at 512 x 512, where a studio scene's sample
//!    costs milliseconds);
//! 2. the same with `step = 4` (a sixteenth of a 1-spp frame);
//! 3. [`Stage::Coarse`] with `step = 1`: every pixel at 1 sample;
//! 4. [`Stage::Progressive`]: [`crate::progressive::render_progressive`]'s passes (its first
//!    at `first_pass_spp(spp)` samples, then doubling), up to `render.spp`.
//!
//! A coarse pass traces sample 0 of each pixel it covers with the pixel's own generator
//! ([`crate::render::trace_samples`]), so its pixels are those of a 1-spp render of the
//! scene. Stages that would show nothing new are left out (no 1-spp frame when the render
//! itself is 1 spp; no blocks in an image smaller than one block).

use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use crate::image::film::Film;
use crate::integrator::aovs::AovPixel;
use crate::integrator::Layers;
use crate::prepare::Prepared;
use crate::progressive::first_pass_spp;
use crate::render::{film_of, trace_samples};
use crate::sampling::Pcg32;
use crate::stats::Stats;

/// The block sides of the coarse stages, coarsest first.
pub const STEPS: [u32; 2] = [16, 4];

/// The pixel count from which the preview starts with 16 x 16 blocks (256 x 256): below it a
/// 4 x 4 pass is at most 4,096 samples.
pub const BLOCKS_16_PIXELS: u64 = 256 * 256;

/// One stage of the preview.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    /// One pixel of each `step` x `step` block at 1 sample, shown over its block.
    Coarse {
        /// The block's side in pixels (1: every pixel).
        step: u32,
    },
    /// The progressive render's passes, up to `render.spp`.
    Progressive,
}

impl Stage {
    /// What the stage shows, for the window's title and the log.
    pub fn label(self) -> String {
        match self {
            Stage::Coarse { step: 1 } => "full resolution, 1 spp".to_string(),
            Stage::Coarse { step } => format!("1/{step} resolution, 1 spp"),
            Stage::Progressive => "progressive".to_string(),
        }
    }
}

/// The stages of a preview of a `width` x `height` image at `spp` samples per pixel.
pub fn schedule(width: u32, height: u32, spp: u32) -> Vec<Stage> {
    let mut stages = Vec::new();
    for step in STEPS {
        let large = step < STEPS[0] || width as u64 * height as u64 >= BLOCKS_16_PIXELS;
        if large && width >= 2 * step && height >= 2 * step {
            stages.push(Stage::Coarse { step });
        }
    }
    // The progressive render's first pass is 1 spp itself when the render is.
    if first_pass_spp(spp) > 1 {
        stages.push(Stage::Coarse { step: 1 });
    }
    stages.push(Stage::Progressive);
    stages
}

/// The pixel that stands for block (`bx`, `by`) of side `step`: its centre, within the image.
fn representative(b: u32, step: u32, size: u32) -> u32 {
    (b * step + step / 2).min(size - 1)
}

/// Traces one pixel of every `step` x `step` block of the full image at 1 sample and fills
/// the block with it; `None` once `cancel` is set (checked before each pixel). The
/// film is the full image's size, with its layers and no AOVs.
pub fn coarse_pass(prepared: &Prepared, step: u32, cancel: &AtomicBool) -> Option<(Film, Stats)> {
    let scene = prepared.scene();
    let (w, h) = (scene.camera.width, scene.camera.height);
    let step = step.max(1);
    let (bw, bh) = (w.div_ceil(step), h.div_ceil(step));
    let rows: Vec<Option<(Vec<Layers>, Stats)>> = (0..bh)
        .into_par_iter()
        .map(|by| {
            let mut stats = Stats::default();
            let y = representative(by, step, h);
            // Checked per pixel: a row of a studio scene at 1 spp is seconds of work.
            let row = (0..bw)
                .map(|bx| {
                    if cancel.load(Ordering::Relaxed) {
                        return None;
                    }
                    let x = representative(bx, step, w);
                    let mut rng = Pcg32::for_pixel(scene.settings.seed, x, y);
                    let mut aov = AovPixel::new(scene, scene.settings.aovs);
                    let mut sum = Layers::default();
                    trace_samples(
                        prepared,
                        x,
                        y,
                        0..1,
                        &mut rng,
                        &mut stats,
                        &mut aov,
                        &mut sum,
                        &mut |_| {},
                    );
                    Some(sum)
                })
                .collect::<Option<Vec<Layers>>>()?;
            Some((row, stats))
        })
        .collect();
    let mut stats = Stats::default();
    let mut blocks = Vec::with_capacity((bw * bh) as usize);
    for row in rows {
        let (row, s) = row?;
        stats += s;
        blocks.extend(row);
    }
    let pixels: Vec<Layers> = (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .map(|(x, y)| blocks[((y / step) * bw + x / step) as usize])
        .collect();
    Some((film_of(w, h, &pixels), stats))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::{render_window, PixelWindow};

    const SCENE: &str = "[camera]\nposition = [0, 0, 5]\nresolution = [10, 9]\n[render]\nspp = 1\n\
                         [[lights]]\ntype = \"point\"\nposition = [0, 3, 3]\nintensity = [5, 5, 5]\n\
                         [materials.m]\ntype = \"diffuse\"\nalbedo = [0.5, 0.5, 0.5]\n\
                         [[objects]]\ntype = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1.5\nmaterial = \"m\"\n";

    /// A small image skips the blocks (the 16-pixel ones below 256 x 256 pixels), a 1-spp
    /// render the 1-spp frame; the progressive passes always come last.
    #[test]
    fn the_schedule_leaves_out_stages_that_show_nothing_new() {
        let coarse = |step| Stage::Coarse { step };
        assert_eq!(schedule(300, 200, 64), vec![coarse(4), coarse(1), Stage::Progressive]);
        assert_eq!(
            schedule(256, 256, 64),
            vec![coarse(16), coarse(4), coarse(1), Stage::Progressive]
        );
        assert_eq!(schedule(1920, 1080, 1), vec![coarse(16), coarse(4), Stage::Progressive]);
        assert_eq!(schedule(300, 200, 1), vec![coarse(4), Stage::Progressive]);
        assert_eq!(schedule(7, 240, 64), vec![coarse(1), Stage::Progressive]);
        assert_eq!(schedule(4, 4, 1), vec![Stage::Progressive]);
    }

    /// At step 1 the coarse pass is a 1-spp render, bit for bit; at step 4 each block holds
    /// the 1-spp value of its centre pixel (the blocks at the image's edge, of the last one
    /// within); a set flag stops it.
    #[test]
    fn coarse_passes_are_one_spp_pixels_spread_over_their_blocks() {
        let scene = crate::scene::parse_scene("s.toml", SCENE).unwrap().scene;
        let prepared = Prepared::procedural(scene);
        let never = AtomicBool::new(false);
        let full = render_window(&prepared, PixelWindow::full(10, 9), None).film;
        let (one, _) = coarse_pass(&prepared, 1, &never).unwrap();
        assert_eq!(one.combined(), full.combined());
        assert!(full.combined().iter().any(|p| p.max_element() > 0.0));
        let (blocks, stats) = coarse_pass(&prepared, 4, &never).unwrap();
        assert_eq!(stats.camera_samples, 3 * 3);
        let at = |f: &Film, x: u32, y: u32| f.combined()[(y * 10 + x) as usize];
        for (x, y) in [(0, 0), (3, 3), (5, 2), (9, 8), (8, 4)] {
            let (cx, cy) = ((x / 4 * 4 + 2).min(9), (y / 4 * 4 + 2).min(8));
            assert_eq!(at(&blocks, x, y), at(&full, cx, cy), "pixel ({x}, {y})");
        }
        assert!(coarse_pass(&prepared, 4, &AtomicBool::new(true)).is_none());
    }
}
