//! Tests of [`super::RoughDielectric`]: reciprocity, energy (the white furnace), the sampled
//! density against a histogram and against the evaluated `f`, and the smooth limit.

use super::*;
use crate::medium::fresnel::fr_dielectric;
use crate::sampling::pcg::Pcg32;
use std::f32::consts::PI;

fn unit(rng: &mut Pcg32) -> Vec3 {
    let z = 2.0 * rng.next_f32() - 1.0;
    let phi = 2.0 * PI * rng.next_f32();
    let r = (1.0 - z * z).max(0.0).sqrt();
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

/// The index of the side `w` lies on (outside 1, inside `eta`), normal +z.
fn index_of(w: Vec3, eta: f32) -> f32 {
    if w.z > 0.0 {
        1.0
    } else {
        eta
    }
}

/// `f(wo, wi) / n_o^2 = f(wi, wo) / n_i^2` for random pairs on both sides, reflected and
/// transmitted, and `f` is positive somewhere on each side.
#[test]
fn the_btdf_is_reciprocal_in_the_radiance_form() {
    let mut rng = Pcg32::new(3, 9);
    for (roughness, eta) in [(0.3_f32, 1.3_f32), (0.6, 1.5), (0.5, 1.0 / 1.33)] {
        let b = RoughDielectric { roughness, eta };
        let (mut reflected, mut transmitted, mut loose) = (0, 0, 0u32);
        for _ in 0..20_000 {
            let (wo, wi) = (unit(&mut rng), unit(&mut rng));
            let a = b.eval(wo, wi, Vec3::Z) / index_of(wo, eta).powi(2);
            let c = b.eval(wi, wo, Vec3::Z) / index_of(wi, eta).powi(2);
            assert!(a >= 0.0 && a.is_finite(), "{a}");
            // f32's Fresnel loses digits within a hair of the critical angle (1 - F from a
            // cosine of 1e-3): a few pairs agree to 3 %, the rest to 1e-3.
            assert!((a - c).abs() <= 3e-2 * a.max(c) + 1e-5, "{wo} {wi}: {a} vs {c}");
            loose += ((a - c).abs() > 1e-3 * a.max(c) + 1e-5) as u32;
            if a > 0.0 {
                if wo.z * wi.z > 0.0 {
                    reflected += 1;
                } else {
                    transmitted += 1;
                }
            }
        }
        assert!(reflected > 100 && transmitted > 100, "{reflected} {transmitted}");
        assert!(loose < 40, "{loose} of 20000 pairs beyond 1e-3");
    }
}

/// Energy with the radiance scaling taken out (transmitted weights times `eta'^2`): the mean
/// sample weight, an unbiased estimate of the directional albedo, is at most 1 and, at low
/// roughness away from grazing, within 1 % of 1; and it agrees with the albedo integrated
/// from `f` over the sphere (uniform directions), which checks `f` against the sampling.
#[test]
fn reflection_and_transmission_conserve_energy_in_a_white_furnace() {
    let mut rng = Pcg32::new(5, 1);
    for (roughness, eta) in [(0.05_f32, 1.3_f32), (0.3, 1.3), (0.7, 1.5), (0.3, 1.0 / 1.3)] {
        let b = RoughDielectric { roughness, eta };
        for theta in [0.2_f32, 0.8, 1.3] {
            for side in [1.0_f32, -1.0] {
                let wo = Vec3::new(theta.sin(), 0.0, side * theta.cos());
                let etap = if side > 0.0 { eta } else { 1.0 / eta };
                let n = 200_000;
                let (mut sampled, mut sq) = (0.0_f64, 0.0_f64);
                for _ in 0..n {
                    let u = Vec2::new(rng.next_f32(), rng.next_f32());
                    let w = match b.sample(wo, Vec3::Z, rng.next_f32(), u) {
                        Some(s) if s.reflected => s.weight,
                        Some(s) => s.weight * etap * etap,
                        None => 0.0,
                    } as f64;
                    sampled += w;
                    sq += w * w;
                }
                let mean = sampled / n as f64;
                let se = ((sq / n as f64 - mean * mean).max(0.0) / n as f64).sqrt();
                let mut integrated = 0.0_f64;
                for _ in 0..n {
                    let wi = unit(&mut rng);
                    let scale = if wi.z * wo.z > 0.0 { 1.0 } else { etap * etap };
                    integrated += (b.eval(wo, wi, Vec3::Z) * wi.z.abs() * scale) as f64 * 4.0 * PI as f64;
                }
                let integrated = integrated / n as f64;
                let what = format!("roughness {roughness} eta {eta} theta {theta} side {side}");
                assert!(mean <= 1.0 + 3.0 * se, "{what}: albedo {mean} +- {se}");
                if roughness < 0.1 && theta < 1.0 {
                    assert!(mean > 0.99, "{what}: albedo {mean}");
                }
                // Uniform directions find a narrow lobe too rarely: wide lobes only.
                assert!(
                    roughness < 0.5 || (integrated - mean).abs() < 0.04 * mean + 0.02,
                    "{what}: integrated {integrated}, sampled {mean}"
                );
            }
        }
    }
}

/// A histogram of sampled directions over cells of the whole sphere matches the density
/// integrated over each cell, and the density integrates to the share of valid samples.
#[test]
fn the_sample_has_the_stated_density() {
    for (roughness, eta, wo) in [
        (0.3_f32, 1.3_f32, Vec3::new(0.5, 0.0, 0.866)),
        (0.5, 1.5, Vec3::new(0.8, 0.1, -0.59)),
        (0.2, 1.3, Vec3::new(-0.3, 0.2, -0.93)),
    ] {
        let b = RoughDielectric { roughness, eta };
        let wo = wo.normalize();
        let (nc, np) = (32usize, 32usize);
        let mut hist = vec![0u32; nc * np];
        let samples = 400_000u32;
        let mut valid = 0u32;
        let mut rng = Pcg32::new(7, 3);
        for _ in 0..samples {
            let u = Vec2::new(rng.next_f32(), rng.next_f32());
            let Some(s) = b.sample(wo, Vec3::Z, rng.next_f32(), u) else {
                continue;
            };
            valid += 1;
            let wi = s.wi;
            assert!((wi.length() - 1.0).abs() < 1e-3, "{wi}");
            let (f, pdf) = b.eval_pdf(wo, wi, Vec3::Z);
            if pdf > 1e-3 {
                let w = f * wi.z.abs() / pdf;
                assert!((w - s.weight).abs() < 2e-3 * s.weight.max(1.0), "{w} vs {}", s.weight);
            }
            let c = (((wi.z + 1.0) * 0.5 * nc as f32) as usize).min(nc - 1);
            let phi = wi.y.atan2(wi.x).rem_euclid(2.0 * PI);
            let k = ((phi / (2.0 * PI) * np as f32) as usize).min(np - 1);
            hist[c * np + k] += 1;
        }
        let sub = 12;
        let mut total = 0.0;
        for c in 0..nc {
            for k in 0..np {
                let mut mass = 0.0;
                for a in 0..sub {
                    for bb in 0..sub {
                        let z = -1.0 + 2.0 * (c as f32 + (a as f32 + 0.5) / sub as f32) / nc as f32;
                        let phi = 2.0 * PI * (k as f32 + (bb as f32 + 0.5) / sub as f32) / np as f32;
                        let r = (1.0 - z * z).sqrt();
                        mass += b.pdf(wo, Vec3::new(r * phi.cos(), r * phi.sin(), z), Vec3::Z);
                    }
                }
                mass *= (2.0 / nc as f32) * (2.0 * PI / np as f32) / (sub * sub) as f32;
                total += mass;
                let expected = mass * samples as f32;
                let got = hist[c * np + k] as f32;
                assert!(
                    (got - expected).abs() < 5.0 * expected.max(1.0).sqrt() + 0.03 * expected,
                    "roughness {roughness} wo {wo} cell ({c}, {k}): {got} samples, {expected} expected"
                );
            }
        }
        let share = valid as f32 / samples as f32;
        assert!(
            (total - share).abs() < 0.01,
            "pdf integrates to {total}, valid samples {share}"
        );
    }
}

/// As the roughness goes to 0 the boundary becomes the smooth one: sampled directions fall
/// on the mirror or the Snell direction, reflected with probability `F`, each weighing 1 (the
/// transmitted `1 / eta'^2`), and the transmitted half alone weighs `(1 - F) / eta'^2`.
#[test]
fn the_smooth_limit_is_the_smooth_boundary() {
    let mut rng = Pcg32::new(2, 2);
    for side in [1.0_f32, -1.0] {
        let eta = 1.3;
        let b = RoughDielectric { roughness: 0.02, eta };
        let etap = if side > 0.0 { eta } else { 1.0 / eta };
        let n = Vec3::new(0.0, 0.0, side);
        let wo = Vec3::new(0.4, 0.0, side * 0.9165).normalize();
        let f_smooth = fr_dielectric(wo.dot(n), etap);
        let snell = refract(-wo, n, etap).unwrap();
        let mirror = 2.0 * wo.dot(n) * n - wo;
        let count = 20_000;
        let (mut reflected, mut transmission) = (0, 0.0);
        for _ in 0..count {
            let u = Vec2::new(rng.next_f32(), rng.next_f32());
            let s = b.sample(wo, Vec3::Z, rng.next_f32(), u).unwrap();
            let target = if s.reflected { mirror } else { snell };
            assert!(s.wi.dot(target) > 0.999, "{} vs {target}", s.wi);
            let expected = if s.reflected { 1.0 } else { 1.0 / (etap * etap) };
            assert!((s.weight - expected).abs() < 2e-3, "{} vs {expected}", s.weight);
            reflected += s.reflected as u32;
            let (wt, w) = b.sample_transmission(wo, Vec3::Z, u).unwrap();
            assert!(wt.dot(snell) > 0.999);
            transmission += w as f64;
        }
        let share = reflected as f32 / count as f32;
        let se = (f_smooth * (1.0 - f_smooth) / count as f32).sqrt();
        assert!((share - f_smooth).abs() < 4.0 * se + 1e-3, "{share} vs {f_smooth}");
        let t = (transmission / count as f64) as f32 * etap * etap;
        assert!((t - (1.0 - f_smooth)).abs() < 2e-3, "{t} vs {}", 1.0 - f_smooth);
    }
    assert!(RoughDielectric {
        roughness: 0.0,
        eta: 1.3
    }
    .sample(Vec3::Z, Vec3::Z, 0.5, Vec2::splat(0.5))
    .is_none());
    assert!(!RoughDielectric {
        roughness: 0.0,
        eta: 1.3
    }
    .is_rough());
    assert!(!RoughDielectric {
        roughness: 0.3,
        eta: 1.0
    }
    .is_rough());
}
