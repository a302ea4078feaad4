//! The rough dielectric boundary as a whole: GGX reflection and transmission (Walter, Marschner,
//! Li, Torrance 2007, "Microfacet Models for Refraction through Rough Surfaces", eq. 20 and
//! 21; pbrt-v4 `DielectricBxDF`, the model followed here), with Smith's height-correlated
//! masking and the visible-normal sampling of [`super::microfacet`] (Heitz 2018). Units: per
//! steradian; world space, any orientation of the normal.
//!
//! Directions point away from the surface (`wo` toward the camera side of the path, `wi`
//! toward where the light comes from); `n` is the outward normal and a material's `eta` the
//! inside index over the outside. For `wo` on the side of `n'` (`n` or `-n`) the relative
//! index of the other side is `eta'` (`eta` from outside, `1 / eta` from inside), and
//! - reflection (`wi` on `wo`'s side): `h = normalize(wo + wi)`, `f = D G F / (4 |cos_o cos_i|)`;
//! - transmission: the generalized half vector `h = normalize(wo + eta' wi)` (turned to `n'`),
//!   `f = D G (1 - F) |wi.h| |wo.h| / (|cos_o cos_i| (wi.h + wo.h / eta')^2) / eta'^2`,
//!
//! with `F = F_r(wo.h, eta')` the microfacet's Fresnel reflectance, `D` the GGX distribution,
//! `G = 1 / (1 + Lambda(wo) + Lambda(wi))`. The last `1 / eta'^2` is the radiance scaling of
//! pbrt-v4's radiance mode: radiance carried by a camera path (adjoint to the light's flow)
//! is scaled by `eta^2` where light enters the higher index. Back-facing microfacets (`wo.h
//! <= 0` or `wi.h` on the wrong side) give 0. Reciprocity holds in the form `f(wo, wi) /
//! n_o^2 = f(wi, wo) / n_i^2` (`n_o`, `n_i` the indices of the two directions' sides).
//!
//! Sampling ([`RoughDielectric::sample`]): a normal `h` visible from `wo`, then reflection with
//! probability `F(wo.h)`, otherwise refraction about `h`; a direction that lands on the wrong
//! side is no sample (the single-scattering microfacet model loses that energy, as pbrt-v4 and
//! Mitsuba 3 do). The sample's weight `f |cos_i| / pdf` is `G / G1(wo)`, over `eta'^2` when
//! transmitted. [`RoughDielectric::sample_transmission`] is the transmitted half alone, for
//! the integrators' camera side, which keeps the smooth Fresnel split for the reflection.
//! As `roughness -> 0` both approach the smooth boundary of [`super::fresnel`]; at `roughness
//! = 0` the integrators keep the smooth one (a delta lobe has no density to evaluate).

use glam::{Vec2, Vec3};

use super::fresnel::{fr_dielectric, refract};
use super::microfacet::{ggx_alpha, ggx_d, ggx_lambda, sample_visible_normal};

/// A rough dielectric boundary: perceptual GGX `roughness` (alpha = roughness^2) and the
/// relative index `eta` of the inside over the outside.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RoughDielectric {
    /// Perceptual roughness in [0, 1].
    pub roughness: f32,
    /// Inside index over the outside.
    pub eta: f32,
}

/// A direction drawn from a [`RoughDielectric`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoundarySample {
    /// The sampled unit direction, away from the surface.
    pub wi: Vec3,
    /// `f |cos_i| / pdf`.
    pub weight: f32,
    /// Whether `wi` lies on `wo`'s side.
    pub reflected: bool,
}

impl RoughDielectric {
    /// The boundary of translucent material `t`.
    #[inline]
    pub fn of(t: &super::Translucent) -> Self {
        RoughDielectric {
            roughness: t.roughness(),
            eta: t.eta(),
        }
    }

    /// Whether the boundary takes the rough model: a refractive (`eta != 1`), rough
    /// (`roughness > 0`) boundary. Elsewhere the integrators keep the smooth one, so
    /// index-matched and smooth scenes render as before.
    #[inline]
    pub fn is_rough(self) -> bool {
        self.roughness > 0.0 && self.eta != 1.0
    }

    /// The normal on `wo`'s side and the relative index of the other side over `wo`'s.
    #[inline]
    fn oriented(self, wo: Vec3, n: Vec3) -> (Vec3, f32) {
        if wo.dot(n) >= 0.0 {
            (n, self.eta)
        } else {
            (-n, 1.0 / self.eta)
        }
    }

    /// The half vector of `wo`, `wi` on `n'`'s side (see the module docs), with `cos_i` the
    /// cosine of `wi` to `n'`, and the length of `wo + eta' wi` before normalising (the
    /// transmission's `(wi.h + wo.h / eta') eta'`, free of the cancellation of the two dot
    /// products, which cost 1 % in f32 near grazing); `None` where it is degenerate or the
    /// microfacet faces away.
    #[inline]
    fn half(wo: Vec3, wi: Vec3, n: Vec3, etap: f32, cos_i: f32) -> Option<(Vec3, f32)> {
        let h = if cos_i > 0.0 { wo + wi } else { wo + wi * etap };
        let len = h.length();
        if len.is_nan() || len <= 0.0 {
            return None;
        }
        let h = h / len;
        let h = if h.dot(n) < 0.0 { -h } else { h };
        (wo.dot(h) > 0.0 && wi.dot(h) * cos_i > 0.0).then_some((h, len))
    }

    /// `f(wo, wi)` for unit directions away from the surface of outward unit normal `n`
    /// (radiance mode, module docs); 0 for a smooth boundary.
    pub fn eval(self, wo: Vec3, wi: Vec3, n: Vec3) -> f32 {
        self.eval_pdf(wo, wi, n).0
    }

    /// The solid-angle density with which [`RoughDielectric::sample`] draws `wi` from `wo`.
    pub fn pdf(self, wo: Vec3, wi: Vec3, n: Vec3) -> f32 {
        self.eval_pdf(wo, wi, n).1
    }

    /// `f(wo, wi)` and the sampling density of `wi` together (they share the half vector).
    pub fn eval_pdf(self, wo: Vec3, wi: Vec3, n: Vec3) -> (f32, f32) {
        if self.roughness <= 0.0 {
            return (0.0, 0.0);
        }
        let (n, etap) = self.oriented(wo, n);
        let (cos_o, cos_i) = (wo.dot(n), wi.dot(n));
        if cos_o <= 0.0 || cos_i == 0.0 {
            return (0.0, 0.0);
        }
        let Some((h, len)) = Self::half(wo, wi, n, etap, cos_i) else {
            return (0.0, 0.0);
        };
        let alpha = ggx_alpha(self.roughness);
        let d = ggx_d(h.dot(n), alpha);
        let (lo, li) = (ggx_lambda(cos_o, alpha), ggx_lambda(cos_i, alpha));
        let g = 1.0 / (1.0 + lo + li);
        // The density of visible normals, G1(wo) D(h) (wo.h) / cos_o.
        let d_vis = d * wo.dot(h) / ((1.0 + lo) * cos_o);
        let fr = fr_dielectric(wo.dot(h), etap);
        if cos_i > 0.0 {
            let f = d * g * fr / (4.0 * cos_o * cos_i);
            (f, d_vis / (4.0 * wo.dot(h)) * fr)
        } else {
            let (ih, oh) = (wi.dot(h), wo.dot(h));
            // (wi.h + wo.h / eta')^2, from the unnormalised half vector's length.
            let denom = (len / etap) * (len / etap);
            let f = d * g * (1.0 - fr) * ih.abs() * oh / (cos_o * cos_i.abs() * denom) / (etap * etap);
            (f, d_vis * ih.abs() / denom * (1.0 - fr))
        }
    }

    /// A direction from `wo` (unit, either side of the outward unit normal `n`): a visible
    /// normal from the 2D sample `u`, then reflection if `uc < F` else refraction (module
    /// docs). `None` for a smooth boundary or where the direction lands on the wrong side.
    pub fn sample(self, wo: Vec3, n: Vec3, uc: f32, u: Vec2) -> Option<BoundarySample> {
        if self.roughness <= 0.0 {
            return None;
        }
        let (n, etap) = self.oriented(wo, n);
        let cos_o = wo.dot(n);
        let h = sample_visible_normal(wo, n, self.roughness, u)?;
        let fr = fr_dielectric(wo.dot(h), etap);
        let reflected = uc < fr;
        let wi = if reflected {
            2.0 * wo.dot(h) * h - wo
        } else {
            refract(-wo, h, etap)?
        };
        let cos_i = wi.dot(n);
        if (reflected && cos_i <= 0.0) || (!reflected && cos_i >= 0.0) {
            return None;
        }
        let alpha = ggx_alpha(self.roughness);
        let (lo, li) = (ggx_lambda(cos_o, alpha), ggx_lambda(cos_i, alpha));
        let g_over_g1 = (1.0 + lo) / (1.0 + lo + li);
        let weight = if reflected {
            g_over_g1
        } else {
            g_over_g1 / (etap * etap)
        };
        Some(BoundarySample { wi, weight, reflected })
    }

    /// The solid-angle density with which [`RoughDielectric::sample_transmission`] draws `wi`
    /// from `wo` (0 where `wi` is on `wo`'s side or no half vector joins them).
    pub fn pdf_transmission(self, wo: Vec3, wi: Vec3, n: Vec3) -> f32 {
        if self.roughness <= 0.0 {
            return 0.0;
        }
        let (n, etap) = self.oriented(wo, n);
        let (cos_o, cos_i) = (wo.dot(n), wi.dot(n));
        if cos_o <= 0.0 || cos_i >= 0.0 {
            return 0.0;
        }
        let Some((h, len)) = Self::half(wo, wi, n, etap, cos_i) else {
            return 0.0;
        };
        let alpha = ggx_alpha(self.roughness);
        let d_vis = ggx_d(h.dot(n), alpha) * wo.dot(h) / ((1.0 + ggx_lambda(cos_o, alpha)) * cos_o);
        let denom = (len / etap) * (len / etap);
        d_vis * wi.dot(h).abs() / denom
    }

    /// The transmitted half alone: a visible normal from `u`, `wo` refracted about it, weight
    /// `f |cos_i| / p = (1 - F(wo.h)) G / G1(wo) / eta'^2` for the density `p` of this strategy
    /// (no reflection choice). `None` for a smooth boundary, under the microfacet's total
    /// internal reflection or where the direction stays on `wo`'s side.
    pub fn sample_transmission(self, wo: Vec3, n: Vec3, u: Vec2) -> Option<(Vec3, f32)> {
        if self.roughness <= 0.0 {
            return None;
        }
        let (n, etap) = self.oriented(wo, n);
        let cos_o = wo.dot(n);
        let h = sample_visible_normal(wo, n, self.roughness, u)?;
        let wi = refract(-wo, h, etap)?;
        let cos_i = wi.dot(n);
        if cos_i >= 0.0 {
            return None;
        }
        let alpha = ggx_alpha(self.roughness);
        let (lo, li) = (ggx_lambda(cos_o, alpha), ggx_lambda(cos_i, alpha));
        let t = 1.0 - fr_dielectric(wo.dot(h), etap);
        Some((wi, t * (1.0 + lo) / (1.0 + lo + li) / (etap * etap)))
    }
}

#[cfg(test)]
#[path = "rough_dielectric_tests.rs"]
mod tests;
