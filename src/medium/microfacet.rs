//! Rough specular reflection at the dielectric boundary: the Trowbridge-Reitz (GGX)
//! microfacet BRDF with Smith's height-correlated masking (Walter et al. 2007; pbrt-v4
//! `TrowbridgeReitzDistribution`). Units: per steradian.
//!
//! This gives the surface layer its highlights from point and directional lights. A perfectly
//! smooth boundary (`roughness = 0`) reflects a point light only in one direction of measure
//! zero, so it adds no highlight; use a small roughness instead.

use glam::Vec3;
use std::f32::consts::PI;

use super::fresnel::fr_dielectric;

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
    let alpha = (roughness * roughness).max(1e-4);
    let a2 = alpha * alpha;
    let cos_h = h.dot(n).max(0.0);
    let d_denom = cos_h * cos_h * (a2 - 1.0) + 1.0;
    let d = a2 / (PI * d_denom * d_denom);
    let lambda = |c: f32| {
        let t2 = (1.0 - c * c).max(0.0) / (c * c);
        0.5 * ((1.0 + a2 * t2).sqrt() - 1.0)
    };
    let g = 1.0 / (1.0 + lambda(cos_o) + lambda(cos_i));
    let f = fr_dielectric(wo.dot(h), eta);
    d * g * f / (4.0 * cos_o * cos_i)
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
}
