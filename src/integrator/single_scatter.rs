//! Single scattering along a refracted view ray: the paper's shader, done physically.
//!
//! For a view segment entering a medium at `P` along the refracted direction `w_t` and
//! leaving after `length`, the single-scattered radiance toward `P` is (Jensen et al. 2001,
//! eq. 3 / pbrt-v4's single-scattering term)
//!
//! `L = integral_0^length T_v(s) sigma_s d(x) c(x) sum_lights p(-w_t, w_i) F_t(x_i) T_l(x) V E_l ds`
//!
//! with `T_v(s) = exp(-sigma_t integral_0^s d)` the view transmittance, `T_l(x) =
//! exp(-sigma_t integral d)` along the shadow ray from `x` to its exit `x_i` (scaled by the
//! Jensen `s'_i / s_i` factor when `light_path = "refracted"`), `F_t(x_i) = 1 - F_r` at the
//! exit for the light's incidence angle (measured from the exit's shading normal, see
//! [`super::shading::crossing_cos`]), `V` the transmittance through the rest of the scene
//! from `x_i` to the light (opaque occluders give 0) and `E_l` the light's irradiance at `x`
//! (point lights: `I / r^2` with the straight distance). The Fresnel factors at `P` are the
//! caller's, and so is the `1 / eta^2` of radiance leaving the medium toward the camera: light
//! from point and directional lights enters as irradiance `(1 - F_r) E`, which has no `eta^2`
//! gain, so the two boundary factors do not cancel (found by the Monte Carlo reference).
//!
//! The view integral is stratified with one jitter per stratum (the strata follow the view
//! transmittance, see `Strata`); the shadow marches use [`super::march`] (equal strata, one
//! offset per ray). The view transmittance between consecutive samples is integrated with the
//! trapezoid rule. What a light delivers to each scattering point is the shared light
//! connection ([`super::light_connection`]), here with the march's inside estimate. Each
//! light's part of `L` also goes to its light group ([`super::light_groups`]) when the sample
//! has them.

use glam::Vec3;

use super::context::Context;
use super::light_cache::LightCache;
use super::light_connection::{light_through_boundary, Marched};
use super::march::cutoff;
use crate::field::{ScalarField, VectorField};
use crate::medium::phase::hg;
use crate::medium::Medium;
use crate::scene::build::MAX_STEPS;
use crate::spectrum::{transmittance, Rgb};

/// One refracted view segment through one object's medium.
#[derive(Clone, Copy, Debug)]
pub struct ViewSegment {
    /// Index of the object.
    pub object: usize,
    /// World-space start (just inside the boundary).
    pub start: Vec3,
    /// Unit propagation direction inside (away from the camera).
    pub dir: Vec3,
    /// Segment length to the exit, scene units.
    pub length: f32,
}

/// What a view march returns.
#[derive(Clone, Copy, Debug)]
pub struct SingleScatter {
    /// Single-scattered radiance leaving toward the segment start (before entry Fresnel).
    pub radiance: Rgb,
    /// View transmittance over the whole segment.
    pub transmittance: Rgb,
}

/// Marches `seg` through medium `m` with concrete fields `density` and `colour`; `caches`
/// holds the object's light caches, one per light of the scene (`None` where a light is
/// marched).
pub fn single_scatter<D: ScalarField, C: VectorField>(
    ctx: &mut Context,
    m: &Medium,
    density: &D,
    colour: &C,
    seg: &ViewSegment,
    caches: &[Option<LightCache>],
) -> SingleScatter {
    let scene = ctx.scene;
    let settings = &scene.settings;
    let obj = &scene.objects()[seg.object];
    let frame = obj.shape().field_frame();
    // Light caches are world-axis grids about the object origin (they depend on placement).
    let origin = obj.shape().object_origin();
    let steps = settings.view.steps(seg.length, MAX_STEPS);
    let d_cut_view = cutoff(m.sigma_t().min_element(), settings.min_transmittance);
    let shadow_cut = d_cut_view;
    let wo = -seg.dir;

    // Pass 1: the view march. Each scattering point keeps its weight `T_v sigma_s(x) w`, where
    // `w` is the quadrature weight of its stratum.
    let mut points: Vec<(Vec3, Rgb)> = Vec::with_capacity(steps.min(4096) as usize);
    let mut s_prev = 0.0f32;
    let mut d_prev = density.eval(frame.point(seg.start));
    let strata = Strata::new(
        settings.view,
        0.5 * m.sigma_t().min_element() * m.density_bound(),
        seg.length,
        steps,
    );
    let mut d_view = 0.0f32;
    let mut density_evals = 1u64;
    let mut colour_evals = 0u64;
    for k in 0..steps {
        let (s, w) = strata.sample(k, ctx.rng.next_f32());
        let x = seg.start + seg.dir * s;
        let d = density.eval(frame.point(x));
        density_evals += 1;
        d_view += 0.5 * (d_prev + d) * (s - s_prev);
        s_prev = s;
        d_prev = d;
        if d_view > d_cut_view {
            break;
        }
        if d <= 0.0 {
            continue;
        }
        let c = colour.eval(frame.point(x));
        colour_evals += 1;
        points.push((x, transmittance(m.sigma_t() * d_view) * m.sigma_s() * c * (d * w)));
    }

    // Pass 2: the shadow marches, light by light. Consecutive points' shadow rays toward one
    // light are nearly parallel and a voxel or two apart, so marching them one after the other
    // keeps the grid bricks they read in cache (interleaving the lights triples the working
    // set; measured 1.5x slower with a baked cache).
    // A light cache, where there is one, replaces the whole connection by one lookup.
    let mut radiance = Rgb::ZERO;
    let mut inside = Marched {
        density,
        cut: shadow_cut,
        evals: 0,
    };
    let (mut lookups, mut exact) = (0u64, 0u64);
    let mut shadow_rng = ctx.rng.split();
    let shadows = &mut Context::new(scene, &mut shadow_rng, ctx.stats);
    for (i, light) in scene.lights.iter().enumerate() {
        let cache = caches.get(i).and_then(Option::as_ref);
        // This light's part, for its light group (the beauty's sum stays as it was).
        let mut of_light = Rgb::ZERO;
        for &(x, weight) in &points {
            let Some(ls) = light.sample(x) else { continue };
            let l = match cache {
                Some(c) => {
                    lookups += 1;
                    let (l, computed) = c.delivered(shadows, seg.object, m, origin, x, &ls, &mut inside);
                    exact += computed as u64;
                    l
                }
                None => light_through_boundary(shadows, seg.object, m, x, &ls, &mut inside),
            };
            let contribution = weight * l * hg(wo.dot(ls.wi), m.g());
            radiance += contribution;
            of_light += contribution;
        }
        if let Some(g) = ctx.groups.as_deref_mut() {
            g.add_light(i, of_light);
        }
    }
    // Close the view integral to the exit with the last density sample.
    d_view += d_prev * (seg.length - s_prev).max(0.0);
    ctx.stats.light_cache_lookups += lookups;
    ctx.stats.light_cache_exact += exact;
    ctx.stats.count_density(D::KIND, density_evals + inside.evals);
    ctx.stats.count(C::KIND, colour_evals);
    SingleScatter {
        radiance,
        transmittance: transmittance(m.sigma_t() * d_view),
    }
}

/// Where the view march puts its samples.
///
/// With a step *length* the strata are equal. With a step *count* (the paper's "100 sample
/// points") equal strata waste samples in optically thick media: a 2 cm chord through skin
/// holds 20 mean free paths but almost all single scattering comes from the first 3. So the
/// strata are made equal in the CDF of `p(s) ~ exp(-sigma s)` (stratified importance sampling
/// of the view transmittance), each sample weighted by `1 / (N p(s))`: unbiased for any
/// density. `sigma` is half the least extinction at the field's largest density (a property
/// of the material, not of the sample, so a baked and a procedural field place their samples
/// alike), so the samples reach twice as deep as a homogeneous medium's view transmittance
/// needs: a colour channel that goes deeper keeps a bounded weight in the tail.
/// Samples stay in increasing order, as the trapezoid view transmittance needs.
struct Strata {
    uniform: bool,
    n: f32,
    length: f32,
    sigma: f32,
    /// `1 - exp(-sigma length)`.
    mass: f32,
}

impl Strata {
    fn new(rule: crate::scene::StepRule, sigma: f32, length: f32, steps: u32) -> Self {
        let tau = sigma * length;
        let uniform = matches!(rule, crate::scene::StepRule::Length(_)) || tau.is_nan() || tau <= 1e-3;
        Strata {
            uniform,
            n: steps as f32,
            length,
            sigma,
            mass: -(-tau).exp_m1(),
        }
    }

    /// Position and weight of stratum `k` for the jitter `u` in [0, 1).
    #[inline]
    fn sample(&self, k: u32, u: f32) -> (f32, f32) {
        let v = (k as f32 + u) / self.n;
        if self.uniform {
            return (v * self.length, self.length / self.n);
        }
        // 1 - v * mass, computed so that it stays positive.
        let rest = (1.0 - v * self.mass).max(f32::MIN_POSITIVE);
        let s = (-rest.ln() / self.sigma).min(self.length);
        (s, self.mass / (self.n * self.sigma * rest))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::Pcg32;
    use crate::scene::StepRule;

    #[test]
    fn importance_strata_integrate_exactly_and_stay_ordered() {
        // integral_0^L f(s) ds for f = exp(-a s): exact for a = sigma, unbiased otherwise.
        let (len, n) = (5.0f32, 64);
        for (sigma, a) in [(2.0f32, 2.0f32), (2.0, 0.5), (0.5, 3.0)] {
            let strata = Strata::new(StepRule::Count(n), sigma, len, n);
            let exact = (1.0 - (-a * len).exp()) / a;
            let mut rng = Pcg32::new(4, 4);
            let trials = 4000;
            let (mut mean, mut sq) = (0.0f64, 0.0f64);
            for _ in 0..trials {
                let mut prev = -1.0;
                let mut sum = 0.0f64;
                for k in 0..n {
                    let (s, w) = strata.sample(k, rng.next_f32());
                    assert!(s > prev && s <= len);
                    prev = s;
                    sum += (w * (-a * s).exp()) as f64;
                }
                if sigma == a {
                    assert!((sum / exact as f64 - 1.0).abs() < 1e-4, "{sum} vs {exact}");
                }
                mean += sum / trials as f64;
                sq += sum * sum / trials as f64;
            }
            let se = ((sq - mean * mean).max(0.0) / trials as f64).sqrt();
            let err = (mean - exact as f64).abs();
            assert!(
                err <= 4.0 * se + 1e-6 * exact as f64,
                "sigma {sigma} a {a}: {mean} vs {exact} (se {se})"
            );
        }
    }
}
