use glam::Vec3;

use crate::integrator::context::Context;
use crate::integrator::march::{cutoff, density_integral};
use crate::integrator::single_scatter::{single_scatter, ViewSegment};
use crate::sampling::Pcg32;
use crate::scene::{parse_scene, Scene, StepRule};
use crate::stats::Stats;

const FBM: &str = "density = { type = \"fbm\", octaves = 6, frequency = 1.5, lacunarity = 2.0, persistence = 0.5, seed = 7, offset = 0.5, scale = 1.2, min = 0.05, max = 1.5 }";

/// A unit sphere of medium `sigma_t = scale [1, 1.5, 2.5]`, albedo 0.9, `eta = 1`, under a point light.
fn scene(scale: f32, fbm: bool) -> Scene {
    let density = if fbm { FBM } else { "" };
    let src = format!(
        "[camera]\nposition = [0, 0, 5]\n[render]\nlight_path = \"straight\"\n\
         [[lights]]\ntype = \"point\"\nposition = [1.5, 2.0, 2.0]\nintensity = [10, 10, 10]\n\
         [materials.m]\ntype = \"translucent\"\nsigma_s = [{a}, {b}, {c}]\nsigma_a = [{da}, {db}, {dc}]\ng = 0.3\neta = 1.0\nroughness = 0.0\n{density}\n\
         [[objects]]\ntype = \"sphere\"\ncentre = [0, 0, 0]\nradius = 1.0\nmaterial = \"m\"\n",
        a = 0.9 * scale,
        b = 1.35 * scale,
        c = 2.25 * scale,
        da = 0.1 * scale,
        db = 0.15 * scale,
        dc = 0.25 * scale,
    );
    parse_scene("test", &src).unwrap().scene
}

/// Random chords of the unit sphere: a start on the sphere facing +z, a direction into it.
fn chords(n: usize) -> Vec<(Vec3, Vec3, f32)> {
    let mut rng = Pcg32::new(11, 5);
    let mut out = Vec::new();
    while out.len() < n {
        let z = rng.next_f32() * 2.0 - 1.0;
        let phi = rng.next_f32() * std::f32::consts::TAU;
        let r = (1.0 - z * z).sqrt();
        let p = Vec3::new(r * phi.cos(), r * phi.sin(), z);
        if p.z < 0.0 {
            continue;
        }
        // Cosine-weighted inward direction.
        let (u1, u2) = (rng.next_f32(), rng.next_f32());
        let (rr, a) = (u1.sqrt(), u2 * std::f32::consts::TAU);
        let local = Vec3::new(rr * a.cos(), rr * a.sin(), (1.0 - u1).sqrt());
        let n = -p;
        let t = if n.x.abs() > 0.5 { Vec3::Y } else { Vec3::X }.cross(n).normalize();
        let b = n.cross(t);
        let d = (t * local.x + b * local.y + n * local.z).normalize();
        let len = -2.0 * p.dot(d);
        out.push((p * 0.9999, d, len * 0.9998));
    }
    out
}

fn luminance(v: crate::spectrum::Rgb) -> f64 {
    (v.x + v.y + v.z) as f64 / 3.0
}

fn view_estimate(s: &Scene, seg: &ViewSegment, seed: u64) -> f64 {
    let m = s.objects()[0].medium().unwrap();
    let (mut rng, mut stats) = (Pcg32::new(seed, 7), Stats::default());
    let ctx = &mut Context::new(s, &mut rng, &mut stats);
    let r = crate::with_fields!(m.density(), m.colour(), |d, c| single_scatter(ctx, m, d, c, seg, &[], None));
    luminance(r.radiance)
}

#[test]
#[ignore = "a measurement"]
fn view_error_table() {
    let rays = chords(24);
    let ns = [1u32, 2, 4, 8, 16, 32, 64, 128];
    for fbm in [false, true] {
        for scale in [0.1f32, 1.0, 10.0, 100.0] {
            let mut s = scene(scale, fbm);
            s.settings.shadow = if fbm { StepRule::Length(0.01 / scale.max(1.0)) } else { StepRule::Count(1) };
            s.settings.view = StepRule::Count(1024);
            let segs: Vec<ViewSegment> =
                rays.iter().map(|&(p, d, l)| ViewSegment { object: 0, start: p, dir: d, length: l }).collect();
            let refs: Vec<f64> =
                segs.iter().map(|seg| (0..8).map(|k| view_estimate(&s, seg, 1000 + k)).sum::<f64>() / 8.0).collect();
            let norm: f64 = refs.iter().map(|r| r * r).sum();
            let mut row = format!("fbm {fbm:5} scale {scale:6}: ");
            for &n in &ns {
                s.settings.view = StepRule::Count(n);
                let mut e2 = 0.0;
                let trials = 16;
                for (seg, r) in segs.iter().zip(&refs) {
                    for k in 0..trials {
                        let v = view_estimate(&s, seg, k);
                        e2 += (v - r) * (v - r) / trials as f64;
                    }
                }
                row += &format!(" {n}:{:.4}", (e2 / norm).sqrt());
            }
            println!("{row}");
        }
    }
}

#[test]
#[ignore = "a measurement"]
fn shadow_error_table() {
    let rays = chords(200);
    for scale in [0.3f32, 1.0, 3.0, 10.0, 30.0] {
        let s = scene(scale, true);
        let m = s.objects()[0].medium().unwrap();
        let sig = m.sigma_t().max_element();
        let cut = cutoff(m.sigma_t().min_element(), 1e-4);
        let range = 1.5 - 0.05;
        let mut row = format!("scale {scale:5} (sigma_max {sig:6.2}): ");
        for tau in [0.03f32, 0.1, 0.3, 1.0, 3.0, 10.0] {
            let h = tau / (sig * range);
            let (mut e2, mut norm) = (0.0f64, 0.0f64);
            for (i, &(p, d, l)) in rays.iter().enumerate() {
                // From a point inside, halfway along the chord, to the exit.
                let (o, len) = (p + d * 0.5 * l, 0.5 * l);
                let mut rng = Pcg32::new(i as u64, 3);
                let fine = crate::with_density!(m.density(), |f| density_integral(f, o, d, len, 8192, cut, &mut rng)).density_integral;
                let t_ref = (-sig * fine).exp() as f64;
                let n = ((len / h).ceil() as u32).max(1);
                for k in 0..8 {
                    let mut rng = Pcg32::new(i as u64 * 100 + k, 9);
                    let dd = crate::with_density!(m.density(), |f| density_integral(f, o, d, len, n, cut, &mut rng)).density_integral;
                    let t = (-sig * dd).exp() as f64;
                    e2 += (t - t_ref) * (t - t_ref) / 8.0;
                }
                norm += t_ref * t_ref;
            }
            row += &format!(" {tau}:{:.4}", (e2 / norm).sqrt());
        }
        println!("{row}");
    }
}
