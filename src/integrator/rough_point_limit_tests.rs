//! The rough connection's point-light path against its area-light path in the limit (issue 22,
//! "A point light behind a dielectric, where Mitsuba renders black"): [`super::in_scattered`]
//! takes a delta light's sample at the exit alone, and a sphere light's sample plus one BSDF
//! sample by the balance heuristic. A sphere light of radius `r` and radiance `L = I / (pi
//! r^2)` has the intensity `I` of a point light at its centre in every direction (its disc
//! `pi r^2` seen from anywhere), so as `r` falls its in-scattered light tends to the point
//! light's, the difference of order `(r / d)^2` (the light's angular radius squared, `d` its
//! distance). Checked point by point inside a homogeneous unit sphere, without images.
//!
//! Both lights are estimated with the same random numbers per sample (the context's generator
//! reseeded per sample on its own stream, the sphere's light value `u` from a second one), so
//! the per-sample difference has a far smaller spread than either estimate: its mean and
//! standard error are those of the paired differences, which are independent across samples.

use glam::{Vec2, Vec3};

use crate::field::ConstantDensity;
use crate::integrator::context::Context;
use crate::integrator::light_connection::Marched;
use crate::integrator::rough_connection::in_scattered;
use crate::sampling::Pcg32;
use crate::scene::{parse_scene, Scene};
use crate::stats::Stats;

/// The point light's position: about 5 from the unit sphere's centre.
const LIGHT: [f32; 3] = [3.0, 2.0, 3.5];

/// The point light's intensity (all channels), W/sr.
const INTENSITY: f32 = 10.0;

/// A homogeneous unit sphere (`sigma_t` 4, albedo 0.8, `g` 0.3, eta 1.3) behind a rough boundary,
/// lit by one light at [`LIGHT`]: a point light of [`INTENSITY`] (`radius` `None`) or a sphere
/// light of that radius and the same intensity, radiance `I / (pi r^2)`.
fn scene(roughness: f32, radius: Option<f32>) -> Scene {
    let [lx, ly, lz] = LIGHT;
    let light = match radius {
        None => format!("type = \"point\"\nintensity = [{INTENSITY}, {INTENSITY}, {INTENSITY}]\n"),
        Some(r) => {
            let l = INTENSITY / (std::f32::consts::PI * r * r);
            format!("type = \"sphere\"\nradius = {r}\nradiance = [{l}, {l}, {l}]\n")
        }
    };
    let src = format!(
        "[camera]\nposition = [0, 0, 4]\n[render]\nshadow_steps = 8\nview_steps = 8\n\
         [[lights]]\n{light}position = [{lx}, {ly}, {lz}]\n\
         [materials.m]\ntype = \"translucent\"\nsigma_a = [0.8, 0.8, 0.8]\nsigma_s = [3.2, 3.2, 3.2]\n\
         g = 0.3\neta = 1.3\nroughness = {roughness}\n\
         [[objects]]\ntype = \"sphere\"\nradius = 1\nmaterial = \"m\"\n"
    );
    parse_scene("test.toml", &src).unwrap_or_else(|e| panic!("{e}")).scene
}

/// One sample of the in-scattered light (green) at `x` toward `wo` in scene `s`, its context's
/// generator on stream `i` of `seed` and the light value `u`.
fn one(s: &Scene, x: Vec3, wo: Vec3, u: Vec2, seed: u64, i: u64) -> f64 {
    let m = s.objects()[0].medium().unwrap();
    let light = &s.lights[0];
    let Some(ls) = light.sample(x, u) else {
        return 0.0;
    };
    let (mut rng, mut stats) = (Pcg32::new(seed, i), Stats::default());
    let ctx = &mut Context::new(s, &mut rng, &mut stats);
    let density = ConstantDensity { value: 1.0 };
    let mut inside = Marched {
        density: &density,
        cut: f32::INFINITY,
        evals: 0,
        offset: None,
    };
    in_scattered(ctx, 0, m, x, wo, light, &ls, u, &mut inside).y as f64
}

/// Mean and standard error of `n` values.
#[derive(Clone, Copy, Debug, Default)]
struct Moments {
    sum: f64,
    sq: f64,
    n: u32,
}

impl Moments {
    fn add(&mut self, v: f64) {
        self.sum += v;
        self.sq += v * v;
        self.n += 1;
    }

    fn mean(&self) -> f64 {
        self.sum / self.n as f64
    }

    fn se(&self) -> f64 {
        let m = self.mean();
        ((self.sq / self.n as f64 - m * m).max(0.0) / self.n as f64).sqrt()
    }
}

/// The radii of the sphere lights, falling.
const RADII: [f32; 3] = [0.1, 0.03, 0.01];

/// Samples per point and light.
const SAMPLES: u32 = 100_000;

/// The bound on the sphere's systematic difference from the point light, in units of `(r /
/// d)^2` times the point light's value. Averaging a smooth function `f` of the light's
/// direction over a disc of angular radius `theta = r / d` moves it by `theta^2 / 8` times its
/// Laplacian there, so 1 allows a relative Laplacian of 8 per square radian. (At 200,000
/// samples every difference was within 0.25 % and 2 paired standard errors, below this term
/// plus 3 se at every radius.)
const R2_SCALE: f64 = 1.0;

/// At points inside the sphere (the side facing the light, the centre, the far side), for
/// roughness 0.3 and 0.1, the sphere lights' in-scattered light is the point light's within 3
/// standard errors of the paired difference plus [`R2_SCALE`] `(r / d)^2` of the point's
/// value, and that bound falls with `r`: the sphere's per-sample estimate (its light sample
/// and its BSDF sample by the balance heuristic) approaches the point light's.
#[test]
fn sphere_lights_converge_to_the_point_light_at_a_rough_boundary() {
    let light = Vec3::from(LIGHT);
    let points = [
        (Vec3::new(0.4, 0.3, 0.45), Vec3::new(0.0, 0.0, 1.0)),
        (Vec3::new(0.0, 0.0, 0.0), Vec3::new(0.6, -0.8, 0.0)),
        (Vec3::new(-0.45, -0.3, -0.5), Vec3::new(-0.6, 0.0, 0.8)),
    ];
    for roughness in [0.3f32, 0.1] {
        let point = scene(roughness, None);
        let spheres = RADII.map(|r| scene(roughness, Some(r)));
        for (k, &(x, wo)) in points.iter().enumerate() {
            let wo = wo.normalize();
            let d = (light - x).length() as f64;
            let seed = 100 * k as u64 + (roughness * 10.0) as u64;
            let mut p = Moments::default();
            let mut s = [Moments::default(); 3];
            let mut diff = [Moments::default(); 3];
            let mut lights_u = Pcg32::new(seed, 1 << 40);
            for i in 0..SAMPLES as u64 {
                let u = Vec2::new(lights_u.next_f32(), lights_u.next_f32());
                let lp = one(&point, x, wo, u, seed, i);
                p.add(lp);
                for j in 0..RADII.len() {
                    let ls = one(&spheres[j], x, wo, u, seed, i);
                    s[j].add(ls);
                    diff[j].add(ls - lp);
                }
            }
            let mut last_bound = f64::INFINITY;
            for (j, &r) in RADII.iter().enumerate() {
                let r2 = R2_SCALE * (r as f64 / d).powi(2) * p.mean().abs();
                let bound = 3.0 * diff[j].se() + r2;
                eprintln!(
                    "roughness {roughness}, x {x}, r {r}: point {:.6e} (se {:.2e}), sphere {:.6e} (se {:.2e}), \
                     difference {:+.3e} (paired se {:.2e}, {:+.3} %), bound {bound:.2e}",
                    p.mean(),
                    p.se(),
                    s[j].mean(),
                    s[j].se(),
                    diff[j].mean(),
                    diff[j].se(),
                    100.0 * diff[j].mean() / p.mean()
                );
                assert!(
                    p.mean() > 0.0,
                    "roughness {roughness}, x {x}: the point light gives nothing"
                );
                assert!(
                    diff[j].mean().abs() <= bound,
                    "roughness {roughness}, x {x}, r {r}: sphere {:.6e} vs point {:.6e}: difference {:.3e} \
                     beyond 3 paired se ({:.2e}) plus the (r / d)^2 term ({r2:.2e})",
                    s[j].mean(),
                    p.mean(),
                    diff[j].mean(),
                    diff[j].se()
                );
                assert!(
                    bound < last_bound,
                    "roughness {roughness}, x {x}, r {r}: the difference's bound {bound:.2e} does not fall \
                     (was {last_bound:.2e})"
                );
                last_bound = bound;
            }
        }
    }
}
