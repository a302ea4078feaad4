//! The light connection through a rough refractive boundary (`roughness > 0`, `eta != 1`,
//! `light_path = "exact"`): the in-scattered light at a point `x` inside, for both
//! integrators (issue 22, "Rough boundaries"). World space.
//!
//! A rough boundary spreads the light's transmission lobe, so the smooth exact connection's
//! one Snell path per solution ([`super::refracted_path`]) no longer carries the light: every
//! exit point `x_e` near it does, weighted by the rough BTDF. The estimator is next-event
//! estimation at the exit of a direction sampled from `x`:
//!
//! `L_s(x, wo) ~ p(wo, w) T_in(x, x_e) f_t(-w, w_l) |cos_l| E_l(x_e) V(x_e, y) / q(w)`
//!
//! - `w` drawn from the defensive mixture `q = lambda p_HG(wo, w) + (1 - lambda) p_vMF(w)`,
//!   `lambda =` [`PHASE_SHARE`]: a von Mises-Fisher lobe centred on the smooth exact path's
//!   inside direction to the light's centre (the Fermat point's direction, the first
//!   solution of [`super::refracted_path::refracted_paths`]) with concentration `1 /
//!   sigma^2`, `sigma^2 = (2 alpha k)^2 + (theta_L / eta)^2` (`alpha = roughness^2`, `k` how
//!   far the refracted direction turns per turn of the microfacet normal, [`refraction_gain`],
//!   the 2 [`LOBE_SCALE`]; `theta_L` the light's angular radius from `x`), mixed with HG
//!   phase sampling, whose density is positive in every direction, so `q` covers every exit the GGX tails reach (and the
//!   other Snell solutions); an environment light's lobe is centred on the Fermat direction
//!   toward its own sample from `x` (drawn with the same light value `u` as the exit's
//!   sample below: for every `u` the mixture still covers every direction, so the estimator
//!   stays unbiased); without a Fermat direction (none found) `q` is the phase function alone;
//! - `x_e` where the ray from `x` along `w` leaves the object, `T_in` the medium's
//!   transmittance along it ([`InsideTransmittance`]: the march, or ratio tracking);
//! - `w_l`, `E_l = L / p` (area lights) or `I / r^2`, `y`: the light's own sample from `x_e`
//!   (the light value `u` of the caller's sample), `V` the scene's transmittance beyond; for
//!   area lights the exit's integral `int f_t L |cos| dw_l` takes this light sample and one
//!   sample of the BSDF that meets the light, by the balance heuristic (Veach 1997, ch. 9),
//!   since a BTDF lobe narrower than the light makes light sampling alone sparkle;
//! - `f_t` the rough dielectric BSDF ([`RoughDielectric::eval`], radiance mode: the `eta^2`
//!   of light entering is in it) between the inside direction `-w` and `w_l` about the exit's
//!   shading normal ([`super::shading::boundary_normal`]), `cos_l` taken from that normal.
//!
//! Unbiased for any `sigma`: `q > 0` wherever `p > 0`, and the light sample at `x_e` is the
//! light's own. The lobe only reduces variance. Light reflected inside the rough boundary
//! before reaching `x`, and paths that re-enter the object beyond the exit, are left out, as
//! in the smooth exact connection ([`super::light_connection`]); a light inside the object is
//! reached straight through the medium. Random numbers: the mixture's choice and direction
//! and the BSDF sample's three values from the context's generator (drawn only here, so smooth
//! and index-matched scenes draw what they drew), then the inside estimate, then the `V`s.

use glam::{Vec2, Vec3};
use std::f32::consts::PI;

use super::context::Context;
use super::light_connection::{exact_for, light_through_boundary, target_of, InsideTransmittance};
use super::refracted_path::{refracted_paths, Target};
use super::shading::boundary_normal;
use super::visibility::transmittance_to;
use crate::geometry::ray::offset_origin;
use crate::geometry::{Ray, Shape};
use crate::light::{Light, LightSample};
use crate::medium::microfacet::ggx_alpha;
use crate::medium::phase::{hg, sample_hg};
use crate::medium::rough_dielectric::RoughDielectric;
use crate::medium::Medium;
use crate::scene::Scene;
use crate::spectrum::Rgb;

/// The share `lambda` of phase-function samples in the direction mixture.
pub const PHASE_SHARE: f32 = 0.5;

/// Whether object `object` (medium `m`) of `scene` takes the rough connection: the exact
/// connection ([`exact_for`]) at a rough refractive boundary.
pub fn rough_for(scene: &Scene, object: usize, m: &Medium) -> bool {
    exact_for(scene, object, m) && RoughDielectric::of(m).is_rough()
}

/// A von Mises-Fisher lobe on the sphere: mean direction `mu`, concentration `kappa`.
#[derive(Clone, Copy, Debug)]
pub struct Lobe {
    mu: Vec3,
    kappa: f32,
}

impl Lobe {
    /// A unit direction from the 2D sample `u` (Wood 1994, in `t = 1 - cos`, which keeps
    /// the digits a narrow lobe needs).
    pub fn sample(&self, u: Vec2) -> Vec3 {
        let e = (-2.0 * self.kappa).exp();
        let t = (-(u.x + (1.0 - u.x) * e).ln() / self.kappa).clamp(0.0, 2.0);
        let sin = (t * (2.0 - t)).max(0.0).sqrt();
        let phi = 2.0 * PI * u.y;
        let (a, b) = self.mu.any_orthonormal_pair();
        (a * (sin * phi.cos()) + b * (sin * phi.sin()) + self.mu * (1.0 - t)).normalize()
    }

    /// The lobe about the same mean `factor` times as wide (in angle).
    pub fn widened(&self, factor: f32) -> Lobe {
        Lobe {
            mu: self.mu,
            kappa: self.kappa / (factor * factor),
        }
    }

    /// The solid-angle density of [`Lobe::sample`] at unit `w`.
    pub fn pdf(&self, w: Vec3) -> f32 {
        let t = 0.5 * (w - self.mu).length_squared();
        self.kappa / (2.0 * PI * (1.0 - (-2.0 * self.kappa).exp())) * (-self.kappa * t).exp()
    }
}

/// The light's angular radius as `x` sees it (0 for delta lights and the environment).
fn angular_radius(light: &Light, x: Vec3) -> f32 {
    match light {
        Light::Sphere { centre, radius, .. } => (radius / (*centre - x).length().max(*radius)).asin(),
        Light::Rect { rect, .. } => {
            let half = 0.5 * (rect.edge_u().length_squared() + rect.edge_v().length_squared()).sqrt();
            (half / (rect.centre() - x).length().max(1e-6)).atan()
        }
        _ => 0.0,
    }
}

/// The vMF lobe of the mixture at `x` for `light` (module docs): centred on the smooth exact
/// path's inside direction to the light's centre (the environment: to the direction of its
/// sample `ls` from `x`); `None` without one.
pub fn lobe_at(shape: &Shape, x: Vec3, b: RoughDielectric, light: &Light, ls: &LightSample) -> Option<Lobe> {
    let target = match light {
        Light::Point { position, .. } => Target::Point(*position),
        Light::Directional { to_light, .. } => Target::Direction(*to_light),
        Light::Sphere { centre, .. } => Target::Point(*centre),
        Light::Rect { rect, .. } => Target::Point(rect.centre()),
        // The environment's own sample from `x` (drawn with the value `u` the exit's sample
        // reuses): unbiased all the same, since for every `u` the mixture covers every
        // direction, and it finds a sun that a centre-less phase sample would rarely meet.
        Light::Environment(_) => Target::Direction(ls.wi),
    };
    let path = *refracted_paths(shape, x, b.eta, target).iter().next()?;
    Some(Lobe::about(path.wi, path.cos_exit, b, angular_radius(light, x) / b.eta))
}

impl Lobe {
    /// The lobe about a Snell path's inside direction `wi` (unit) whose inside cosine at the exit is
    /// `cos_exit`, through boundary `b`, for a light of angular radius `theta` inside (module docs).
    pub fn about(wi: Vec3, cos_exit: f32, b: RoughDielectric, theta: f32) -> Lobe {
        let spread = LOBE_SCALE * ggx_alpha(b.roughness) * refraction_gain(cos_exit, b.eta);
        let sigma2 = (spread * spread + theta * theta).max(1e-6);
        Lobe {
            mu: wi,
            kappa: 1.0 / sigma2,
        }
    }

    /// [`Lobe::about`] for a delta light.
    pub fn of_delta(wi: Vec3, cos_exit: f32, b: RoughDielectric) -> Lobe {
        Lobe::about(wi, cos_exit, b, 0.0)
    }
}

/// The vMF lobe's width over the transmitted lobe's scale `alpha k` ([`refraction_gain`]).
/// Measured (per-sample variance of [`in_scattered`] for a point light 5.8 away from a unit
/// sphere of eta 1.3, `src/integrator/rough_light_cache_tests.rs`): at roughness 0.3 the
/// relative standard error over 40,000 samples was 2.45 % with the lobe `alpha` wide (no
/// `k`), 4.8 % at scale 0.5, 0.92 % at 1, 1.05 % at 2, 2.25 % at 4; at roughness 0.1, 2.4 %
/// without `k`, 7.7 % at 1 (the lobe narrower than the Fermat direction's own accuracy), 1.3 %
/// at 2. 2 is near the best at both. In images (the same sphere under three point lights,
/// 48 x 48 at 16 spp, relative RMSE between two seeds): 24 % with the lobe `alpha` wide, 9.9 %
/// at scale 1, 12.6 % at 2, 23 % at 4.
pub const LOBE_SCALE: f32 = 2.0;

/// How far the refracted direction inside turns per radian that the microfacet normal turns
/// about the Snell path of inside cosine `cos_t` (relative index `eta`, light outside):
/// `k = 1 - cos_l / (eta cos_t)`, from differentiating Snell's law about the normal (`1 - 1 /
/// eta` at normal incidence, toward 1 at grazing light). The transmitted lobe of a delta light
/// is about `alpha k` wide inside, not `alpha`: at eta 1.3 about normal incidence a quarter of
/// it.
fn refraction_gain(cos_t: f32, eta: f32) -> f32 {
    let cos_t = cos_t.abs().max(1e-3);
    let cos_l = (1.0 - eta * eta * (1.0 - cos_t * cos_t)).max(0.0).sqrt();
    (1.0 - cos_l / (eta * cos_t)).abs()
}

/// The in-scattered light `p L_i` at `x` inside object `object` (medium `m`) toward `wo` from
/// `light` through the rough boundary, one sample of the module's estimator; `ls` is the
/// light's sample from `x` with the 2D value `u`, which the sample from the exit reuses.
#[allow(clippy::too_many_arguments)]
pub fn in_scattered<E: InsideTransmittance>(
    ctx: &mut Context,
    object: usize,
    m: &Medium,
    x: Vec3,
    wo: Vec3,
    light: &Light,
    ls: &LightSample,
    u: Vec2,
    inside: &mut E,
) -> Rgb {
    let shape = ctx.scene.objects()[object].shape();
    let g = m.g();
    if let Target::Point(y) = target_of(x, ls) {
        if shape.contains(y) {
            // Reached through the medium alone, straight.
            return light_through_boundary(ctx, object, m, x, ls, inside) * hg(wo.dot(ls.wi), g);
        }
    }
    let b = RoughDielectric::of(m);
    let lobe = lobe_at(shape, x, b, light, ls);
    let uc = ctx.rng.next_f32();
    let ud = Vec2::new(ctx.rng.next_f32(), ctx.rng.next_f32());
    let w = match lobe {
        Some(l) if uc >= PHASE_SHARE => l.sample(ud),
        _ => sample_hg(wo, g, ud).0.normalize(),
    };
    let phase = hg(wo.dot(w), g);
    let q = match lobe {
        Some(l) => PHASE_SHARE * phase + (1.0 - PHASE_SHARE) * l.pdf(w),
        None => phase,
    };
    if q.is_nan() || q <= 0.0 {
        return Rgb::ZERO;
    }
    let Some(exit) = shape.intersect(&Ray::new(x, w), 0.0, f32::INFINITY) else {
        return Rgb::ZERO;
    };
    let xe = x + w * exit.t;
    let from = offset_origin(xe, exit.n, exit.n);
    // The exit's normal pointing in (the incident side of `w`), then outward for the BSDF.
    let e = -boundary_normal(w, -exit.n, -exit.ns, 1.0 / b.eta);
    let uc = ctx.rng.next_f32();
    let ub = Vec2::new(ctx.rng.next_f32(), ctx.rng.next_f32());
    let t_in = inside.estimate(ctx, m, shape.field_frame(), x, w, exit.t, 1.0);
    if t_in.max_element() <= 0.0 {
        return Rgb::ZERO;
    }
    let at_exit = at_exit(ctx, b, light, from, exit.n, e, -w, u, (uc, ub));
    at_exit * t_in * (phase / q)
}

/// The light of `light` that the rough boundary `b` transmits at the exit `from` (offset
/// outside; geometric outward normal `n`, the BSDF's outward normal `e`) toward `wo` (inside,
/// away from the surface), `int f_t L |cos| dw`: the light's sample (2D value `u`) and, for
/// area lights, one BSDF sample (`(uc, ub)`) that meets the light, by the balance heuristic
/// (Veach 1997, ch. 9). Light sampling alone sparkles where the BTDF lobe is narrower than the
/// light (roughness 0.1 under a large sphere light: 33 % noise in the image mean).
#[allow(clippy::too_many_arguments)]
fn at_exit(
    ctx: &mut Context,
    b: RoughDielectric,
    light: &Light,
    from: Vec3,
    n: Vec3,
    e: Vec3,
    wo: Vec3,
    u: Vec2,
    (uc, ub): (f32, Vec2),
) -> Rgb {
    let area = !light.is_delta();
    let mut sum = Rgb::ZERO;
    if let Some(ls) = light.sample(from, u) {
        if ls.wi.dot(n) > 0.0 {
            let (f, p_bsdf) = b.eval_pdf(wo, ls.wi, e);
            if f > 0.0 {
                let w = if area {
                    let p_light = light.pdf(from, ls.wi);
                    p_light / (p_light + p_bsdf)
                } else {
                    1.0
                };
                let v = transmittance_to(ctx, from, ls.wi, ls.dist);
                sum += ls.irradiance * v * (f * ls.wi.dot(e).abs() * w);
            }
        }
    }
    if !area {
        return sum;
    }
    let Some(s) = b.sample(wo, e, uc, ub) else {
        return sum;
    };
    if s.reflected || s.wi.dot(n) <= 0.0 {
        return sum;
    }
    let Some((t, radiance)) = light.hit(from, s.wi) else {
        return sum;
    };
    let p_bsdf = b.pdf(wo, s.wi, e);
    let p_light = light.pdf(from, s.wi);
    let w = p_bsdf / (p_bsdf + p_light);
    let v = transmittance_to(ctx, from, s.wi, t);
    sum + radiance * v * (s.weight * w)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::pcg::Pcg32;

    /// The vMF sample has the stated density: for wide and narrow lobes the share of samples
    /// within `1 - cos < t` is the density's mass there, `(1 - e^(-kappa t)) / (1 - e^(-2 kappa))`,
    /// the density integrates to 1 over the sphere, and the azimuth is uniform.
    #[test]
    fn the_lobe_sample_has_the_stated_density() {
        let mu = Vec3::new(0.3, -0.4, 0.866).normalize();
        let (a, _) = mu.any_orthonormal_pair();
        for kappa in [0.5_f32, 20.0, 1e4] {
            let l = Lobe { mu, kappa };
            let mut rng = Pcg32::new(1, 4);
            let n = 200_000;
            // Thresholds in t = 1 - cos, which ends at 2 (the opposite direction).
            let ts = [0.1 / kappa, 1.0 / kappa, 3.0 / kappa, 10.0 / kappa].map(|t: f32| t.min(2.0));
            let mut counts = [0u32; 4];
            let mut positive_side = 0u32;
            for _ in 0..n {
                let w = l.sample(Vec2::new(rng.next_f32(), rng.next_f32()));
                assert!((w.length() - 1.0).abs() < 1e-4);
                let t = 0.5 * (w - mu).length_squared();
                for (c, &tk) in counts.iter_mut().zip(&ts) {
                    *c += (t < tk) as u32;
                }
                positive_side += (w.dot(a) > 0.0) as u32;
            }
            for (c, &t) in counts.iter().zip(&ts) {
                let expected = (1.0 - (-kappa * t).exp()) / (1.0 - (-2.0 * kappa).exp());
                let share = *c as f32 / n as f32;
                assert!(
                    (share - expected).abs() < 0.005,
                    "kappa {kappa}, t {t}: {share} vs {expected}"
                );
            }
            let half = positive_side as f32 / n as f32;
            assert!((half - 0.5).abs() < 0.005, "kappa {kappa}: azimuth {half}");
            // The density's integral over the sphere, d omega = 2 pi dt in t = 1 - cos.
            let steps = 20_000;
            let (b, _) = mu.any_orthonormal_pair();
            let total: f32 = (0..steps)
                .map(|i| {
                    let t = 2.0 * (i as f32 + 0.5) / steps as f32;
                    let w = (mu * (1.0 - t) + b * (t * (2.0 - t)).sqrt()).normalize();
                    l.pdf(w) * 2.0 * PI * 2.0 / steps as f32
                })
                .sum();
            // The narrowest lobe: integrate over its own scale.
            let total = if kappa > 100.0 {
                (0..steps)
                    .map(|i| {
                        let t = 20.0 / kappa * (i as f32 + 0.5) / steps as f32;
                        let w = (mu * (1.0 - t) + b * (t * (2.0 - t)).sqrt()).normalize();
                        l.pdf(w) * 2.0 * PI * 20.0 / kappa / steps as f32
                    })
                    .sum()
            } else {
                total
            };
            assert!(
                (total - 1.0).abs() < 0.01,
                "kappa {kappa}: the density integrates to {total}"
            );
        }
    }
}

#[cfg(test)]
#[path = "rough_point_limit_tests.rs"]
mod point_limit_tests;
