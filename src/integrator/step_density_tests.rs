//! The derived step counts against very fine marches: the measurements behind
//! [`SHADOW_TAU_PER_STEP`] and the view rule (ignored tests that print the tables of
//! docs/scene-format.md, "How many steps"), and the checks that the derived counts keep the
//! stated bounds on a thin and a dense medium while a sparse given count is worse and warned of.

use super::*;
use glam::Vec3;

use crate::integrator::context::Context;
use crate::integrator::march::{cutoff, density_integral};
use crate::integrator::single_scatter::{single_scatter, ViewSegment};
use crate::sampling::Pcg32;
use crate::scene::{parse_scene, Scene};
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

/// The view segments of `chords`.
fn segments(rays: &[(Vec3, Vec3, f32)]) -> Vec<ViewSegment> {
    rays.iter()
        .map(|&(p, d, l)| ViewSegment {
            object: 0,
            start: p,
            dir: d,
            length: l,
        })
        .collect()
}

/// Per segment, the mean of `trials` marches of 1024 view steps: the reference.
fn view_references(s: &mut Scene, segs: &[ViewSegment], trials: u64) -> Vec<f64> {
    s.settings.view = StepRule::Count(1024);
    segs.iter()
        .map(|seg| (0..trials).map(|k| view_estimate(s, seg, 1000 + k)).sum::<f64>() / trials as f64)
        .collect()
}

/// The relative RMS error of one view march of `steps(length)` steps against `refs`
/// (the root of the summed squared errors over the summed squared references).
fn view_error(s: &mut Scene, segs: &[ViewSegment], refs: &[f64], steps: impl Fn(f32) -> u32, trials: u64) -> f64 {
    let (mut e2, mut norm) = (0.0, 0.0);
    for (seg, r) in segs.iter().zip(refs) {
        s.settings.view = StepRule::Count(steps(seg.length));
        for k in 0..trials {
            let v = view_estimate(s, seg, k);
            e2 += (v - r) * (v - r) / trials as f64;
        }
        norm += r * r;
    }
    (e2 / norm).sqrt()
}

/// The relative RMS error of one shadow march's transmittance (most extinguishing channel) of
/// `steps(length)` steps from the middle of each chord to its exit, against 8192 steps.
fn shadow_error(s: &Scene, rays: &[(Vec3, Vec3, f32)], steps: impl Fn(f32) -> u32) -> f64 {
    let m = s.objects()[0].medium().unwrap();
    let sig = m.sigma_t().max_element();
    let cut = cutoff(m.sigma_t().min_element(), 1e-4);
    let (mut e2, mut norm) = (0.0f64, 0.0f64);
    for (i, &(p, d, l)) in rays.iter().enumerate() {
        let (o, len) = (p + d * 0.5 * l, 0.5 * l);
        let mut rng = Pcg32::new(i as u64, 3);
        let fine = crate::with_density!(m.density(), |f| density_integral(f, o, d, len, 8192, cut, &mut rng));
        let t_ref = (-sig * fine.density_integral).exp() as f64;
        let n = steps(len);
        for k in 0..8 {
            let mut rng = Pcg32::new(i as u64 * 100 + k, 9);
            let r = crate::with_density!(m.density(), |f| density_integral(f, o, d, len, n, cut, &mut rng));
            let t = (-sig * r.density_integral).exp() as f64;
            e2 += (t - t_ref) * (t - t_ref) / 8.0;
        }
        norm += t_ref * t_ref;
    }
    (e2 / norm).sqrt()
}

fn view_estimate(s: &Scene, seg: &ViewSegment, seed: u64) -> f64 {
    let m = s.objects()[0].medium().unwrap();
    let (mut rng, mut stats) = (Pcg32::new(seed, 7), Stats::default());
    let ctx = &mut Context::new(s, &mut rng, &mut stats);
    let r = crate::with_fields!(m.density(), m.colour(), |d, c| single_scatter(
        ctx,
        m,
        d,
        c,
        seg,
        &[],
        None
    ));
    luminance(r.radiance)
}

/// The derived view steps keep one march's error within [`VIEW_ERROR_BOUND`] on a thin and a
/// dense homogeneous medium and an fbm one; a given count at a third of the derived one (below
/// [`SPARSE_FRACTION`]) is visibly worse.
#[test]
fn derived_view_steps_keep_the_bound_and_a_sparse_count_is_worse() {
    let rays = chords(48);
    let segs = segments(&rays);
    for (scale, fbm) in [(0.1f32, false), (30.0, false), (3.0, true)] {
        let mut s = scene(scale, fbm);
        let m = s.objects()[0].medium().unwrap().clone();
        let refs = view_references(&mut s, &segs, 8);
        let derived = view_error(&mut s, &segs, &refs, |l| auto_view_steps(&m, l), 16);
        let sparse = view_error(&mut s, &segs, &refs, |l| auto_view_steps(&m, l).div_ceil(3), 16);
        println!("scale {scale} fbm {fbm}: derived {derived}, a third {sparse}");
        assert!(
            derived <= VIEW_ERROR_BOUND as f64,
            "scale {scale} fbm {fbm}: derived error {derived}"
        );
        assert!(
            sparse > 1.8 * derived,
            "scale {scale} fbm {fbm}: sparse {sparse} vs derived {derived}"
        );
    }
}

/// The derived shadow steps keep one march's error within [`SHADOW_ERROR_BOUND`] through a thin
/// and a dense fbm medium, take one step through a homogeneous one (exact), and a third of them
/// is visibly worse.
#[test]
fn derived_shadow_steps_keep_the_bound_and_a_sparse_count_is_worse() {
    let rays = chords(60);
    for scale in [0.3f32, 30.0] {
        let s = scene(scale, true);
        let m = s.objects()[0].medium().unwrap().clone();
        let derived = shadow_error(&s, &rays, |l| auto_shadow_steps(&m, l));
        let sparse = shadow_error(&s, &rays, |l| auto_shadow_steps(&m, l).div_ceil(3));
        println!("scale {scale}: derived {derived}, a third {sparse}");
        assert!(
            derived <= SHADOW_ERROR_BOUND as f64,
            "scale {scale}: derived error {derived}"
        );
        assert!(
            sparse > 2.0 * derived,
            "scale {scale}: sparse {sparse} vs derived {derived}"
        );
    }
    let s = scene(0.3, false);
    let m = s.objects()[0].medium().unwrap();
    assert_eq!(auto_shadow_steps(m, 2.0), 1);
    assert!(shadow_error(&s, &rays, |_| 1) < 1e-5);
}

/// Counts follow the optical depth: more steps for a denser medium and a longer ray, the
/// view's saturating, and none past the bounds.
#[test]
fn derived_counts_grow_with_the_optical_depth_and_saturate() {
    let thin = scene(0.1, false);
    let dense = scene(100.0, false);
    let (t, d) = (
        thin.objects()[0].medium().unwrap(),
        dense.objects()[0].medium().unwrap(),
    );
    assert!(auto_view_steps(t, 2.0) < auto_view_steps(d, 2.0));
    assert!(auto_view_steps(t, 1.0) <= auto_view_steps(t, 2.0));
    assert_eq!(auto_view_steps(d, 2.0), auto_view_steps(d, 20.0), "saturated");
    assert_eq!(auto_view_steps(t, 0.0), VIEW_MIN_STEPS as u32);
    let fbm = scene(1.0, true);
    let f = fbm.objects()[0].medium().unwrap();
    assert!(auto_shadow_steps(f, 1.0) < auto_shadow_steps(f, 2.0));
    assert_eq!(auto_shadow_steps(f, f32::INFINITY), MAX_STEPS);
}

/// Left out, both rules are derived and `info` says so; a given count far below the derived
/// one sets off the guard rail, one near it does not.
#[test]
fn info_prints_the_derived_steps_and_a_sparse_count_is_warned_of() {
    let base = |render: &str| {
        format!(
            "[camera]\nposition = [0, 0, 5]\n[render]\n{render}\n[[lights]]\ntype = \"point\"\nposition = [0, 3, 3]\nintensity = [5, 5, 5]\n\
             [materials.m]\ntype = \"translucent\"\nsigma_s = [20, 30, 40]\nsigma_a = [1, 1, 1]\nroughness = 0.0\n{FBM}\n\
             [[objects]]\ntype = \"sphere\"\ncentre = [0, 0, 0]\nradius = 1.0\nmaterial = \"m\"\n"
        )
    };
    let rails = |render: &str| {
        let loaded = parse_scene("test", &base(render)).unwrap();
        crate::scene::guard_rails::guard_rails(&loaded.desc, &loaded.scene)
            .into_iter()
            .map(|r| r.key)
            .collect::<Vec<_>>()
    };
    let auto = parse_scene("test", &base("")).unwrap();
    let d = step_density(&auto.scene, 0).unwrap();
    assert!(d.view_derived && d.shadow_derived);
    assert!(d.view > 4 && d.shadow > 1, "{d:?}");
    assert!(rails("").is_empty());
    let sparse = format!("view_steps = {}\nshadow_steps = {}", d.view / 4, d.shadow / 4);
    assert_eq!(rails(&sparse), ["render.view_steps", "render.shadow_steps"]);
    let near = format!("view_steps = {}\nshadow_steps = {}", d.view / 2, d.shadow / 2);
    assert!(rails(&near).is_empty());
    let text = crate::info::scene_info(&auto).unwrap();
    assert!(
        text.contains("march steps") && text.contains("(derived: render.view_steps not given)"),
        "{text}"
    );
}

#[test]
#[ignore = "a measurement"]
fn view_error_table() {
    let rays = chords(24);
    let ns = [1u32, 2, 4, 8, 16, 32, 64, 128];
    for fbm in [false, true] {
        for scale in [0.1f32, 1.0, 10.0, 100.0] {
            let mut s = scene(scale, fbm);
            s.settings.shadow = if fbm {
                StepRule::Length(0.01 / scale.max(1.0))
            } else {
                StepRule::Count(1)
            };
            let segs = segments(&rays);
            let refs = view_references(&mut s, &segs, 8);
            let m = s.objects()[0].medium().unwrap().clone();
            let mean_tau = rays.iter().map(|r| m.sigma_t().max_element() * r.2).sum::<f32>() / rays.len() as f32;
            let mut row = format!("| {} | {mean_tau:.3} |", if fbm { "fbm" } else { "homogeneous" });
            for &n in &ns {
                row += &format!(" {:.2} % |", 100.0 * view_error(&mut s, &segs, &refs, |_| n, 16));
            }
            let derived = view_error(&mut s, &segs, &refs, |l| auto_view_steps(&m, l), 16);
            let mean_n = segs.iter().map(|g| auto_view_steps(&m, g.length) as f32).sum::<f32>() / segs.len() as f32;
            row += &format!(" {:.2} % ({mean_n:.0}) |", 100.0 * derived);
            println!("{row}");
        }
    }
}

#[test]
#[ignore = "a measurement"]
fn shadow_error_table() {
    let rays = chords(200);
    let taus = [0.03f32, 0.1, 0.15, 0.3, 1.0, 3.0, 10.0];
    for scale in [0.3f32, 1.0, 3.0, 10.0, 30.0] {
        let s = scene(scale, true);
        let m = s.objects()[0].medium().unwrap().clone();
        let sig = m.sigma_t().max_element();
        let range = m.density_bound() - m.density_floor();
        let mut row = format!("| {sig:.2} |");
        for tau in taus {
            let h = tau / (sig * range);
            let e = shadow_error(&s, &rays, |len| ((len / h).ceil() as u32).max(1));
            row += &format!(" {:.2} % |", 100.0 * e);
        }
        println!("{row}");
    }
}
