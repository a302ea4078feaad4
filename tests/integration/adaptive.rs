//! Progressive and adaptive rendering (`translucent::progressive`): without a noise target the
//! passes give the plain render bit for bit; with one, a pixel stops only where its own
//! samples (and its neighbours') say its error reached the target, the flat background stops
//! after the first pass while the lit object goes on, and at an equal number of camera samples
//! the adaptive image is closer to a long render than the uniform one.

use glam::Vec3;
use translucent::integrator::aovs::AovPixel;
use translucent::integrator::Layers;
use translucent::prepare::Prepared;
use translucent::progressive::{first_pass_spp, render_progressive, Limits, FLOOR_FRACTION};
use translucent::render::{render_window, trace_samples, PixelWindow};
use translucent::sampling::Pcg32;
use translucent::scene::{parse_scene, Scene};
use translucent::spectrum::luminance;
use translucent::stats::Stats;

const SIZE: u32 = 20;

/// A translucent sphere lit by a sphere light and a point light over a black background,
/// filling the middle of a `SIZE` x `SIZE` image: noisy on the sphere (the light's samples,
/// the view jitter), exact (zero variance) around it.
fn scene(spp: u32, noise_target: f32) -> Scene {
    let src = format!(
        "[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\nfov = 30\nresolution = [{SIZE}, {SIZE}]\n\
         [render]\nspp = {spp}\nnoise_target = {noise_target}\nview_steps = 8\nshadow_steps = 4\nseed = 3\n\
         [materials.wax]\ntype = \"translucent\"\nsigma_a = [0.2, 0.3, 0.4]\nsigma_s = [2, 2, 2]\n\
         [[objects]]\ntype = \"sphere\"\ncentre = [0, 0, 0]\nradius = 0.4\nmaterial = \"wax\"\n\
         [[lights]]\ntype = \"sphere\"\nposition = [2, 2.5, 2]\nradius = 0.6\npower = [400, 400, 400]\n\
         [[lights]]\ntype = \"point\"\nposition = [-3, 0, 3]\nintensity = [3, 3, 3]\n"
    );
    parse_scene("adaptive.toml", &src)
        .unwrap_or_else(|e| panic!("{e}"))
        .scene
}

fn full() -> PixelWindow {
    PixelWindow::full(SIZE, SIZE)
}

fn bits(px: &[Vec3]) -> Vec<[u32; 3]> {
    px.iter().map(|p| p.to_array().map(f32::to_bits)).collect()
}

/// With `noise_target = 0` and no time limit every pixel is taken to `spp` in passes of 8,
/// 16, 32 samples, and the image is the one-pass render's, layer for layer and bit for bit.
#[test]
fn without_a_target_the_passes_give_the_plain_render_bit_for_bit() {
    let prepared = Prepared::procedural(scene(32, 0.0));
    let plain = render_window(&prepared, full(), None);
    let mut counts = Vec::new();
    let p = render_progressive(&prepared, full(), Limits::default(), &mut |pass| {
        counts.push((pass.number, pass.active, pass.samples().iter().max().copied()));
        // A snapshot is the image so far, with every layer.
        assert_eq!(pass.film().layers.len(), plain.film.layers.len());
    });
    assert_eq!(counts, [(1, 400, Some(8)), (2, 400, Some(16)), (3, 0, Some(32))]);
    assert_eq!(p.passes, 3);
    assert!(p.samples.iter().all(|&n| n == 32));
    assert_eq!(p.output.stats, plain.stats);
    for ((na, a), (nb, b)) in p.output.film.layers.iter().zip(&plain.film.layers) {
        assert_eq!(na, nb);
        assert_eq!(bits(a), bits(b), "layer {na:?}");
    }
    assert_eq!(p.output.film.channels, plain.film.channels);
}

/// Luminance count, sum and sum of squares of pixel (x, y)'s first `n` samples, traced again.
fn luminance_moments(prepared: &Prepared, x: u32, y: u32, n: u32) -> (f64, f64, f64) {
    let scene = prepared.scene();
    let mut rng = Pcg32::for_pixel(scene.settings.seed, x, y);
    let mut aov = AovPixel::new(scene, scene.settings.aovs);
    let (mut k, mut s, mut s2) = (0.0, 0.0, 0.0);
    trace_samples(
        prepared,
        x,
        y,
        0..n,
        &mut rng,
        &mut Stats::default(),
        &mut aov,
        &mut Layers::default(),
        &mut |l| {
            let v = luminance(l) as f64;
            k += 1.0;
            s += v;
            s2 += v * v;
        },
    );
    (k, s, s2)
}

/// A pixel stopped before `spp` only where the standard error of its mean luminance,
/// recomputed here from its samples, over `max(mean, floor)`, is at most the target, and so
/// is each neighbour's at the same pass; the black surround stops after the first pass and
/// the sphere takes more samples.
#[test]
fn pixels_stop_only_where_their_samples_say_they_converged() {
    let (spp, target) = (128, 0.03);
    let prepared = Prepared::procedural(scene(spp, target));
    let p = render_progressive(&prepared, full(), Limits::default(), &mut |_| {});
    let first = first_pass_spp(spp);
    assert_eq!(first, 8);
    let at = |x: u32, y: u32| p.samples[(y * SIZE + x) as usize];
    // The floor: a fraction of the window's mean luminance after the first pass.
    let mut mean = 0.0;
    for y in 0..SIZE {
        for x in 0..SIZE {
            let (k, s, _) = luminance_moments(&prepared, x, y, first);
            mean += s / k.max(1.0);
        }
    }
    let floor = FLOOR_FRACTION * mean / (SIZE * SIZE) as f64;
    let error = |x: u32, y: u32, n: u32| {
        let (k, s, s2) = luminance_moments(&prepared, x, y, n);
        let m = s / k;
        let var = ((s2 - k * m * m) / (k - 1.0)).max(0.0);
        (var / k).sqrt() / m.max(floor)
    };
    let (mut early, mut checked) = (0, 0);
    for y in 0..SIZE {
        for x in 0..SIZE {
            let n = at(x, y);
            assert!(n >= first && n <= spp && n.is_power_of_two(), "({x}, {y}): {n}");
            if n == spp {
                continue;
            }
            early += 1;
            // Stopped at pass `n`: it and its neighbours had converged with `n` samples
            // (a neighbour still sampling then had at least `n`, its first `n` the ones tested).
            for dy in -1i32..=1 {
                for dx in -1i32..=1 {
                    let (nx, ny) = (x as i32 + dx, y as i32 + dy);
                    if nx < 0 || ny < 0 || nx >= SIZE as i32 || ny >= SIZE as i32 {
                        continue;
                    }
                    let e = error(nx as u32, ny as u32, n);
                    assert!(
                        e <= target as f64,
                        "({x}, {y}) stopped at {n} samples, but ({nx}, {ny}) had error {e}"
                    );
                    checked += 1;
                }
            }
        }
    }
    assert!(early > 0 && checked > early);
    // The corners see only the black background; the centre the lit sphere.
    assert_eq!(at(0, 0), first);
    assert!(at(SIZE / 2, SIZE / 2) > first, "{}", at(SIZE / 2, SIZE / 2));
}

/// At an equal number of camera samples (the adaptive render's total, spread evenly), the
/// adaptive image's RMS error against a long render is lower than the uniform one's: its
/// samples went where the noise was.
#[test]
fn at_equal_samples_adaptive_is_closer_to_the_long_render() {
    let long = render_window(&Prepared::procedural(scene(1024, 0.0)), full(), None);
    let adaptive = render_progressive(
        &Prepared::procedural(scene(256, 0.02)),
        full(),
        Limits::default(),
        &mut |_| {},
    );
    let total: u64 = adaptive.samples.iter().map(|&n| n as u64).sum();
    assert_eq!(adaptive.output.stats.camera_samples, total);
    let even = (total / (SIZE * SIZE) as u64) as u32;
    assert!((8..256).contains(&even), "{even}");
    let uniform = render_window(&Prepared::procedural(scene(even, 0.0)), full(), None);
    assert!(uniform.stats.camera_samples <= total);
    let rmse = |img: &[Vec3]| {
        let truth = long.film.combined();
        let s: f64 = img
            .iter()
            .zip(truth)
            .map(|(a, b)| (*a - *b).length_squared() as f64)
            .sum();
        (s / img.len() as f64).sqrt()
    };
    let (ea, eu) = (rmse(adaptive.output.film.combined()), rmse(uniform.film.combined()));
    assert!(ea < 0.6 * eu, "adaptive RMSE {ea} vs uniform {eu} at {even} spp");
}

/// The CLI: `--noise-target` edits `render.noise_target` (out of range: refused naming the
/// flag), `--time-limit` must be a positive number of seconds, and `--checkpoint` writes the
/// outputs after each pass; the EXR carries each pixel's sample count.
#[test]
fn the_command_line_renders_in_passes_and_writes_the_sample_counts() {
    let dir = tempfile::tempdir().unwrap();
    let src = "[camera]\nposition = [0, 0, 5]\nfov = 30\nresolution = [12, 10]\n\
               [render]\nview_steps = 4\nshadow_steps = 4\n\
               [materials.wax]\ntype = \"translucent\"\nsigma_a = [0.2, 0.3, 0.4]\nsigma_s = [2, 2, 2]\n\
               [[objects]]\ntype = \"sphere\"\ncentre = [0, 0, 0]\nradius = 0.5\nmaterial = \"wax\"\n\
               [[lights]]\ntype = \"sphere\"\nposition = [2, 2.5, 2]\nradius = 0.6\npower = [400, 400, 400]\n";
    std::fs::write(dir.path().join("s.toml"), src).unwrap();
    let err = crate::util::ok(
        dir.path(),
        &[
            "render",
            "s.toml",
            "--spp",
            "64",
            "--noise-target",
            "0.05",
            "--checkpoint",
            "-o",
            "a.exr",
            "--cache",
            "off",
        ],
    );
    assert!(err.contains("pass 1:") && err.contains("progressive: "), "{err}");
    let film = translucent::image::exr_io::read_exr(&dir.path().join("a.exr")).unwrap();
    let counts = film.channel("adaptive.samples").expect("the sample counts");
    assert_eq!(counts.len(), 120);
    assert!(counts.iter().all(|&n| (8.0..=64.0).contains(&n)));
    assert!(counts.contains(&8.0) && counts.iter().any(|&n| n > 8.0), "{counts:?}");
    let e = crate::util::fails(dir.path(), &["render", "s.toml", "--noise-target", "2", "-o", "b.exr"]);
    assert!(e.contains("--noise-target") && e.contains("render.noise_target"), "{e}");
    let e = crate::util::fails(dir.path(), &["render", "s.toml", "--time-limit", "0", "-o", "b.exr"]);
    assert!(e.contains("--time-limit"), "{e}");
    // A time limit alone: one pass at least, and the image written.
    let err = crate::util::ok(
        dir.path(),
        &[
            "render",
            "s.toml",
            "--spp",
            "16",
            "--time-limit",
            "1e-9",
            "-o",
            "c.exr",
            "-q",
        ],
    );
    assert!(
        err.contains("stopped by --time-limit") || err.contains("progressive: 2 passes"),
        "{err}"
    );
    assert!(dir.path().join("c.exr").exists());
}
