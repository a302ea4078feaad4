//! Rough specular reflection at the dielectric boundary: the Trowbridge-Reitz (GGX)
//! microfacet BRDF with Smith's height-correlated masking (Walter et al. 2007; pbrt-v4
//! `TrowbridgeReitzDistribution`). Units: per steradian.
//!
//! This gives the surface layer its highlights from point and directional lights, and from
//! area lights by light sampling and by sampling the visible normals of the distribution
//! ([`sample_ggx_reflection`], Heitz 2018, "Sampling the GGX Distribution of Visible
//! Normals", JCGT 7(4)), combined by multiple importance sampling in
//! `integrator::surface`. A perfectly smooth boundary (`roughness = 0`) reflects a point light
//! only in one direction of measure zero, so it adds no highlight; use a small roughness
//! instead.

use glam::{Vec2, Vec3};
use std::f32::consts::PI;

use super::fresnel::fr_dielectric;

/// The GGX `alpha` of a perceptual `roughness`: `roughness^2`, at least 1e-4 (a lobe narrower
/// than that overflows f32 in `D`).
#[inline]
pub fn ggx_alpha(roughness: f32) -> f32 {
    (roughness * roughness).max(1e-4)
}

/// GGX normal distribution `D(h)` for `cos_h = h . n` and `alpha`.
#[inline]
pub(crate) fn ggx_d(cos_h: f32, alpha: f32) -> f32 {
    let a2 = alpha * alpha;
    let d_denom = cos_h * cos_h * (a2 - 1.0) + 1.0;
    a2 / (PI * d_denom * d_denom)
}

/// Smith's `Lambda` for GGX at a direction of cosine `c` to the normal.
#[inline]
pub(crate) fn ggx_lambda(c: f32, alpha: f32) -> f32 {
    let t2 = (1.0 - c * c).max(0.0) / (c * c);
    0.5 * ((1.0 + alpha * alpha * t2).sqrt() - 1.0)
}

/// GGX BRDF value `f(wo, wi)` for outward directions `wo`, `wi` above the surface with unit
/// normal `n`, perceptual `roughness` in (0, 1] (alpha = roughness^2) and relative index `eta`.
pub fn ggx_reflection(wo: Vec3, wi: Vec3, n: Vec3, roughness: f32, eta: f32) -> f32 {
    let cos_o = wo.dot(n);
    let cos_i = wi.dot(n);
    if cos_o <= 0.0 || cos_i <= 0.0 || roughness <= 0.0 {
        return 0.0;
    }
    let h = (wo + wi).normalize_or_zero();
    if h == Vec3::ZERO {
        return 0.0;
    }
    let alpha = ggx_alpha(roughness);
    let d = ggx_d(h.dot(n).max(0.0), alpha);
    let g = 1.0 / (1.0 + ggx_lambda(cos_o, alpha) + ggx_lambda(cos_i, alpha));
    let f = fr_dielectric(wo.dot(h), eta);
    d * g * f / (4.0 * cos_o * cos_i)
}

/// The solid-angle density with which [`sample_ggx_reflection`] picks `wi` from `wo` (both
/// outward, unit; normal `n`): `G1(wo) D(h) / (4 cos_o)`, the visible-normal density of `h =
/// normalize(wo + wi)` times the Jacobian `1 / (4 wo . h)` of reflection. 0 where `wo` is below
/// the surface or the roughness is 0.
pub fn ggx_reflection_pdf(wo: Vec3, wi: Vec3, n: Vec3, roughness: f32) -> f32 {
    let cos_o = wo.dot(n);
    if cos_o <= 0.0 || roughness <= 0.0 {
        return 0.0;
    }
    let h = (wo + wi).normalize_or_zero();
    let cos_h = h.dot(n);
    if cos_h <= 0.0 || wo.dot(h) <= 0.0 {
        return 0.0;
    }
    let alpha = ggx_alpha(roughness);
    let g1 = 1.0 / (1.0 + ggx_lambda(cos_o, alpha));
    g1 * ggx_d(cos_h, alpha) / (4.0 * cos_o)
}

/// A reflected direction `wi` for outward `wo` (unit, above the surface of unit normal `n`)
/// with density [`ggx_reflection_pdf`], from the 2D sample `u`: a microfacet normal `h` drawn
/// from the distribution of normals visible from `wo` (Heitz 2018, listing 1, isotropic) and
/// `wo` mirrored about it. `wi` may fall below the surface (then `f(wo, wi)` is 0 and the
/// sample is wasted, as in pbrt-v4); `None` where `wo` is below it or the roughness is 0.
pub fn sample_ggx_reflection(wo: Vec3, n: Vec3, roughness: f32, u: Vec2) -> Option<Vec3> {
    let h = sample_visible_normal(wo, n, roughness, u)?;
    Some(2.0 * wo.dot(h) * h - wo)
}

/// A microfacet normal `h` drawn from the GGX distribution of normals visible from `wo`
/// (unit, above the surface of unit normal `n`), density `G1(wo) max(0, wo . h) D(h) /
/// cos_o` (Heitz 2018, listing 1, isotropic; `alpha = roughness^2`, [`ggx_alpha`]), from the
/// 2D sample `u`; `None` where `wo` is below the surface or the roughness is 0.
pub fn sample_visible_normal(wo: Vec3, n: Vec3, roughness: f32, u: Vec2) -> Option<Vec3> {
    let cos_o = wo.dot(n);
    if cos_o <= 0.0 || roughness <= 0.0 {
        return None;
    }
    let alpha = ggx_alpha(roughness);
    // The local frame of `n`: `wo = (x, y, z)` with `z = cos_o`.
    let (t, b) = n.any_orthonormal_pair();
    let wl = Vec3::new(wo.dot(t), wo.dot(b), cos_o);
    // Stretch to the hemisphere configuration of alpha 1.
    let vh = Vec3::new(alpha * wl.x, alpha * wl.y, wl.z).normalize();
    let lensq = vh.x * vh.x + vh.y * vh.y;
    let t1 = if lensq > 0.0 {
        Vec3::new(-vh.y, vh.x, 0.0) / lensq.sqrt()
    } else {
        Vec3::X
    };
    let t2 = vh.cross(t1);
    // A uniform point on the disc, warped onto the visible half of the projected hemisphere.
    let r = u.x.sqrt();
    let phi = 2.0 * PI * u.y;
    let p1 = r * phi.cos();
    let s = 0.5 * (1.0 + vh.z);
    let p2 = (1.0 - s) * (1.0 - p1 * p1).max(0.0).sqrt() + s * r * phi.sin();
    let nh = p1 * t1 + p2 * t2 + (1.0 - p1 * p1 - p2 * p2).max(0.0).sqrt() * vh;
    // Unstretch.
    let hl = Vec3::new(alpha * nh.x, alpha * nh.y, nh.z.max(1e-6)).normalize();
    Some(hl.x * t + hl.y * b + hl.z * n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reflects_at_most_the_fresnel_fraction_of_energy() {
        // Directional albedo: integral of f cos over the hemisphere <= F(normal) ~ small; and > 0.
        let n = Vec3::Z;
        let wo = Vec3::new(0.5, 0.0, 0.866).normalize();
        let steps = 400;
        let mut albedo = 0.0;
        for i in 0..steps {
            let cos_t = (i as f32 + 0.5) / steps as f32;
            let sin_t = (1.0 - cos_t * cos_t).sqrt();
            for j in 0..steps {
                let phi = 2.0 * PI * (j as f32 + 0.5) / steps as f32;
                let wi = Vec3::new(sin_t * phi.cos(), sin_t * phi.sin(), cos_t);
                albedo += ggx_reflection(wo, wi, n, 0.5, 1.5) * cos_t;
            }
        }
        albedo *= 2.0 * PI / (steps * steps) as f32;
        assert!(albedo > 0.02 && albedo < 0.1, "{albedo}");
    }

    #[test]
    fn zero_below_horizon_and_for_smooth_surfaces() {
        assert_eq!(ggx_reflection(Vec3::Z, Vec3::NEG_Z, Vec3::Z, 0.5, 1.5), 0.0);
        assert_eq!(ggx_reflection(Vec3::Z, Vec3::Z, Vec3::Z, 0.0, 1.5), 0.0);
    }

    /// The sampling density integrates to the share of sampled directions that stay above
    /// the surface (at most 1), and a histogram of samples over cells of the hemisphere matches
    /// the density integrated over each cell.
    #[test]
    fn the_visible_normal_sample_has_the_stated_density() {
        let n = Vec3::Z;
        for (roughness, theta_o) in [(0.3_f32, 0.4_f32), (0.6, 1.2), (0.25, 0.9)] {
            let wo = Vec3::new(theta_o.sin(), 0.0, theta_o.cos());
            // Cells in (cos theta, phi): 16 x 32.
            let (nc, np) = (16usize, 32usize);
            let mut hist = vec![0u32; nc * np];
            let samples = 400_000u32;
            let mut below = 0u32;
            let mut rng = crate::sampling::pcg::Pcg32::new(7, 3);
            for _ in 0..samples {
                let u = Vec2::new(rng.next_f32(), rng.next_f32());
                let wi = sample_ggx_reflection(wo, n, roughness, u).unwrap();
                assert!((wi.length() - 1.0).abs() < 1e-3, "{wi}");
                if wi.z <= 0.0 {
                    below += 1;
                    continue;
                }
                let c = ((wi.z * nc as f32) as usize).min(nc - 1);
                let phi = wi.y.atan2(wi.x).rem_euclid(2.0 * PI);
                let k = ((phi / (2.0 * PI) * np as f32) as usize).min(np - 1);
                hist[c * np + k] += 1;
            }
            let sub = 16;
            let mut total = 0.0;
            for c in 0..nc {
                for k in 0..np {
                    let mut mass = 0.0;
                    for a in 0..sub {
                        for b in 0..sub {
                            let cos = (c as f32 + (a as f32 + 0.5) / sub as f32) / nc as f32;
                            let phi = 2.0 * PI * (k as f32 + (b as f32 + 0.5) / sub as f32) / np as f32;
                            let sin = (1.0 - cos * cos).sqrt();
                            let wi = Vec3::new(sin * phi.cos(), sin * phi.sin(), cos);
                            mass += ggx_reflection_pdf(wo, wi, n, roughness);
                        }
                    }
                    // d omega = d cos d phi.
                    mass *= (1.0 / nc as f32) * (2.0 * PI / np as f32) / (sub * sub) as f32;
                    total += mass;
                    let expected = mass * samples as f32;
                    let got = hist[c * np + k] as f32;
                    let sigma = expected.max(1.0).sqrt();
                    assert!(
                        (got - expected).abs() < 5.0 * sigma + 0.02 * expected,
                        "roughness {roughness} theta_o {theta_o} cell ({c}, {k}): {got} samples, {expected} expected"
                    );
                }
            }
            let above = 1.0 - below as f32 / samples as f32;
            assert!(
                (total - above).abs() < 0.01,
                "pdf integrates to {total}, samples above {above}"
            );
        }
    }

    /// `f cos / pdf` of a sampled direction is `F G2 / G1`, at most the Fresnel factor of its
    /// microfacet: the sample's weight never exceeds 1.
    #[test]
    fn a_sampled_direction_weighs_at_most_one() {
        let n = Vec3::Z;
        let wo = Vec3::new(0.6, 0.2, 0.77).normalize();
        let mut rng = crate::sampling::pcg::Pcg32::new(1, 1);
        for _ in 0..10_000 {
            let u = Vec2::new(rng.next_f32(), rng.next_f32());
            let wi = sample_ggx_reflection(wo, n, 0.3, u).unwrap();
            if wi.z <= 0.0 {
                continue;
            }
            let w = ggx_reflection(wo, wi, n, 0.3, 1.5) * wi.z / ggx_reflection_pdf(wo, wi, n, 0.3);
            assert!(w.is_finite() && w > 0.0 && w <= 1.0, "{w}");
        }
    }
}
