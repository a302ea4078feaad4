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
//! **The view estimator.** The integral is split per light, `L = sum_l integral f_l(s) ds`,
//! and each light's term is estimated from two sets of points (Veach's multi-sample MIS):
//! - the *view strata*: `N` points, one jitter per stratum, following the view transmittance
//!   (see `Strata`), shared by all lights; their sample density is `N p_T(s)`;
//! - the *equiangular points* of each point light ([`super::equiangular`]; Kulla and Fajardo
//!   2012): `n_e = ceil(N / 2)` points in equal strata of the angle under which the light sees
//!   the segment, density `n_e p_E,l(s)`, proportional to the light's `1 / r^2`, so a light
//!   close to the surface no longer makes the integrand a spike between two strata.
//!
//! A point of either set contributes `f_l(s) / (N p_T(s) + n_e p_E,l(s))` to light `l`: the
//! balance heuristic. Balance rather than power: the two sets are stratified and both pdfs are
//! smooth, so neither technique is near-perfect where the other is poor (the case the power
//! heuristic gains on), and the balance weights are provably within a factor of the best
//! combination (Veach 1997, theorem 9.2); they also need no square of a pdf that spans orders
//! of magnitude near a light. The weights sum to one for every `s`, and each set is unbiased
//! for its own density (stratified samples included), so the sum is unbiased. Equiangular
//! points serve only their own light; directional lights, lights on the segment's line and
//! `view_sampling = "transmittance"` keep the strata alone (weight 1). `f_l` needs `T_v` at
//! an equiangular point: the trapezoid integral from the last view sample before it with the
//! density at the point (`density_integral_to`), exact for a constant density. Points where
//! `T_v` is below the cut-off are dropped, as the strata stop there.
//!
//! The shadow marches use [`super::march`] (equal strata, one offset per ray). The view
//! transmittance between consecutive samples is integrated with the trapezoid rule. What a
//! light delivers to each scattering point, of either set, is the shared light connection
//! ([`super::light_connection`]), here with the march's inside estimate, or the light cache
//! looked up at that point; behind a rough refractive boundary it is
//! [`super::rough_connection`]'s estimate (phase included), never a cache. An area light with an SH light cache ([`super::sh_light_cache`])
//! instead adds, at each stratum point, the stratum's weight times the cache's
//! phase-convolved incident radiance `int p L_i dw`: no shadow ray and no equiangular points
//! (its strata weights are then the plain ones). Each light's part of `L` also goes to its light group
//! ([`super::light_groups`]) when the sample has them.
//!
//! **Area lights.** A marched area light takes `N = [render] light_samples` shadow rays per
//! scattering point (either set), each a light sample with its own stratified 2D value
//! ([`crate::sampling::light_net`]) and shadow offset, weighted `1 / N`: the mean of `N`
//! unbiased one-sample estimates of the point's in-scattered light, so the sum stays
//! unbiased and its light-sampling variance falls as `1 / N` or faster (measured in
//! `tests/integration/light_samples.rs`). Delta lights take one.
//!
//! **Sample values** (rows of [`crate::sampling::dimensions`]): the stratum jitters are
//! [`Dim::ViewJitter`] padded by stratum, the equiangular jitters [`Dim::Equiangular`] padded
//! by light and stratum, the shadow offsets [`Dim::ShadowOffset`] padded by light and point
//! (strata points first, then the light's equiangular points), an area light's 2D values
//! [`Dim::LightPosition`] padded alike (`N` per pad). Under the independent sampler
//! the jitters come from the pixel's generator in stratum order, the equiangular ones from a
//! generator split off it after the view march, the shadow offsets from another split off
//! after that, so `view_sampling = "transmittance"` draws exactly what it drew before either
//! existed.

use glam::{Vec2, Vec3};

use super::context::Context;
use super::equiangular::Equiangular;
use super::fast::CachedLight;
use super::light_connection::{deliver, Marched};
use super::march::cutoff;
use super::ms_cache::MsCache;
use super::rough_connection::{in_scattered, rough_for};
use crate::field::{ScalarField, VectorField};
use crate::medium::phase::hg;
use crate::medium::Medium;
use crate::sampling::light_net::{light_value, net1d};
use crate::sampling::{draw1d, Dim, ViewSampling};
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
    /// Radiance scattered twice or more, from the multiple-scattering cache (zero without).
    pub multiple: Rgb,
    /// View transmittance over the whole segment.
    pub transmittance: Rgb,
}

/// Equiangular samples per point light and view segment, for `steps` view strata: half as
/// many (a light's equiangular point costs one connection, a stratum's point one per light;
/// the strata still carry the transmittance and the directional lights).
#[inline]
pub fn equiangular_samples(steps: u32) -> u32 {
    steps.div_ceil(2)
}

/// The optical-depth record at one view sample: where it is, the density there and the
/// trapezoid density integral up to it. Equiangular points read the view transmittance from
/// these.
#[derive(Clone, Copy, Debug)]
struct Knot {
    s: f32,
    d: f32,
    d_view: f32,
}

/// The trapezoid density integral to `t` (density `d_t` there) from the last knot before it:
/// the same quadrature as the view march's, exact for a constant density.
#[inline]
fn density_integral_to(knots: &[Knot], t: f32, d_t: f32) -> f32 {
    let k = knots[knots.partition_point(|k| k.s <= t).saturating_sub(1)];
    k.d_view + 0.5 * (k.d + d_t) * (t - k.s).max(0.0)
}

/// Marches `seg` through medium `m` with concrete fields `density` and `colour`; `caches`
/// holds the object's light caches, one per light of the scene (`None` where a light is
/// marched): a delta light's `(D, B)` grid or an area light's SH grid.
pub fn single_scatter<D: ScalarField, C: VectorField>(
    ctx: &mut Context,
    m: &Medium,
    density: &D,
    colour: &C,
    seg: &ViewSegment,
    caches: &[Option<CachedLight>],
    ms: Option<&MsCache>,
) -> SingleScatter {
    let scene = ctx.scene;
    let settings = &scene.settings;
    let obj = &scene.objects()[seg.object];
    let frame = obj.shape().field_frame();
    // Light caches are world-axis grids about the object origin (they depend on placement).
    let origin = obj.shape().object_origin();
    let steps = super::step_density::view_steps(settings.view, m, seg.length);
    let d_cut_view = cutoff(m.sigma_t().min_element(), settings.min_transmittance);
    let shadow_cut = d_cut_view;
    let wo = -seg.dir;
    // The equiangular technique of each light (none for directional lights, degenerate
    // geometry, or `view_sampling = "transmittance"`).
    let equiangular: Vec<Option<Equiangular>> = match settings.view_sampling {
        ViewSampling::Transmittance => Vec::new(),
        ViewSampling::Mis => scene
            .lights
            .iter()
            .enumerate()
            .map(|(i, light)| {
                // An SH-cached light has no shadow rays and no equiangular points.
                if matches!(caches.get(i), Some(Some(CachedLight::Sh(_)))) {
                    return None;
                }
                Equiangular::new(seg.start, seg.dir, seg.length, light.equiangular_centre()?)
            })
            .collect(),
    };
    let any_equiangular = equiangular.iter().any(Option::is_some);

    // Pass 1: the view march. Each scattering point keeps its weight `T_v sigma_s(x) w`, where
    // `w` is the quadrature weight of its stratum, and its distance `s` (for the MIS weights).
    let mut points: Vec<(Vec3, Rgb, f32)> = Vec::with_capacity(steps.min(4096) as usize);
    let mut knots: Vec<Knot> = Vec::new();
    let mut s_prev = 0.0f32;
    let mut d_prev = density.eval(frame.point(seg.start));
    let strata = Strata::new(
        settings.view,
        0.5 * m.sigma_t().min_element() * m.density_bound(),
        seg.length,
        steps,
    );
    if any_equiangular {
        knots.reserve(steps.min(4096) as usize + 1);
        knots.push(Knot {
            s: 0.0,
            d: d_prev,
            d_view: 0.0,
        });
    }
    let jitter = ctx.stream(Dim::ViewJitter);
    let mut d_view = 0.0f32;
    let mut density_evals = 1u64;
    let mut colour_evals = 0u64;
    for k in 0..steps {
        let (s, w) = strata.sample(k, draw1d(jitter.as_ref(), k as u64, ctx.rng));
        let x = seg.start + seg.dir * s;
        let d = density.eval(frame.point(x));
        density_evals += 1;
        d_view += 0.5 * (d_prev + d) * (s - s_prev);
        s_prev = s;
        d_prev = d;
        if any_equiangular {
            knots.push(Knot { s, d, d_view });
        }
        if d_view > d_cut_view {
            break;
        }
        if d <= 0.0 {
            continue;
        }
        let c = colour.eval(frame.point(x));
        colour_evals += 1;
        points.push((x, transmittance(m.sigma_t() * d_view) * m.sigma_s() * c * (d * w), s));
    }

    // Pass 1b: equiangular points toward each point light, `n_e` per light in equal strata of
    // the angle. A point's weight is `T_v sigma_s(x) / (N p_T + n_e p_E)`: the balance
    // heuristic (module docs). Where `T_v` falls below the cut the point is dropped, as the
    // strata stop there.
    let n_e = equiangular_samples(steps);
    let mut eq_points: Vec<(Vec3, Rgb)> = Vec::new();
    let mut eq_ranges: Vec<std::ops::Range<usize>> = Vec::new();
    if any_equiangular {
        let eq_stream = ctx.stream(Dim::Equiangular);
        let mut eq_rng = ctx.rng.split();
        for (i, e) in equiangular.iter().enumerate() {
            let first = eq_points.len();
            if let Some(e) = e {
                for j in 0..n_e {
                    let pad = (i as u64) << 32 | j as u64;
                    let u = (j as f32 + draw1d(eq_stream.as_ref(), pad, &mut eq_rng)) / n_e as f32;
                    let t = e.sample(u).clamp(0.0, seg.length);
                    let x = seg.start + seg.dir * t;
                    let d = density.eval(frame.point(x));
                    density_evals += 1;
                    if d <= 0.0 {
                        continue;
                    }
                    let d_t = density_integral_to(&knots, t, d);
                    if d_t > d_cut_view {
                        continue;
                    }
                    let c = colour.eval(frame.point(x));
                    colour_evals += 1;
                    let f = transmittance(m.sigma_t() * d_t) * m.sigma_s() * c * d;
                    let sum_pdf = strata.density(t) + n_e as f32 * e.pdf(t);
                    eq_points.push((x, f * (1.0 / sum_pdf)));
                }
            }
            eq_ranges.push(first..eq_points.len());
        }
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
        offset: None,
    };
    let (mut lookups, mut exact) = (0u64, 0u64);
    let offsets = ctx.stream(Dim::ShadowOffset);
    let light_positions = ctx.stream(Dim::LightPosition);
    let mut shadow_rng = ctx.rng.split();
    let shadows = &mut Context::new(scene, &mut shadow_rng, ctx.stats);
    // A rough refractive boundary: its area lights are marched (no cache), its delta lights'
    // caches are read where they vouch for the lookup.
    let rough = rough_for(scene, seg.object, m);
    for (i, light) in scene.lights.iter().enumerate() {
        // This light's part, for its light group (the beauty's sum stays as it was).
        let mut of_light = Rgb::ZERO;
        let cache = match caches.get(i).and_then(Option::as_ref) {
            Some(CachedLight::Sh(sh)) => {
                // The phase-convolved incident radiance from one lookup per view step; in a cell
                // whose estimated interpolation error exceeds the bound (`sh_cell_error`) the
                // light is marched there instead, as a marched area light is (its
                // `light_samples` stratified shadow rays; no equiangular points, so the strata's
                // weights are whole).
                let n_light = settings.light_samples;
                let inv_n = 1.0 / n_light as f32;
                for (k, &(x, weight, _)) in points.iter().enumerate() {
                    let contribution = if sh.flagged(x - origin) {
                        exact += 1;
                        let pad = (i as u64) << 32 | k as u64;
                        let mut sum = Rgb::ZERO;
                        for j in 0..n_light {
                            let u = light_value(light_positions.as_ref(), pad, j, n_light, shadows.rng);
                            let Some(ls) = light.sample(x, u) else { continue };
                            inside.offset = offsets.map(|o| net1d(&o, pad, j, n_light));
                            let delivery = deliver(shadows, seg.object, m, x, light, &ls, u, &mut inside);
                            for (wi, l, _) in delivery.iter() {
                                sum += l * hg(wo.dot(wi), m.g());
                            }
                        }
                        weight * inv_n * sum
                    } else {
                        weight * sh.in_scattered(x - origin, wo, m.g(), m.sigma_t())
                    };
                    radiance += contribution;
                    of_light += contribution;
                }
                lookups += points.len() as u64;
                if let Some(g) = ctx.groups.as_deref_mut() {
                    g.add_light(i, of_light);
                }
                continue;
            }
            Some(CachedLight::Delta(c)) => Some(c),
            None => None,
        };
        let eq = equiangular.get(i).copied().flatten();
        let eq_range = eq_ranges.get(i).cloned().unwrap_or(0..0);
        let strata_points = points.iter().map(|&(x, weight, s)| {
            // The strata's balance-heuristic weight N p_T / (N p_T + n_e p_E) for this light.
            let weight = match eq {
                Some(e) => {
                    let n_pt = strata.density(s);
                    weight * (n_pt / (n_pt + n_e as f32 * e.pdf(s)))
                }
                None => weight,
            };
            (x, weight)
        });
        // A marched area light takes `light_samples` stratified shadow rays per point, each
        // weighted 1 / N; a delta light has one direction and takes one.
        let n_light = if light.is_delta() { 1 } else { settings.light_samples };
        let inv_n = 1.0 / n_light as f32;
        for (k, (x, weight)) in strata_points.chain(eq_points[eq_range].iter().copied()).enumerate() {
            let pad = (i as u64) << 32 | k as u64;
            let weight = weight * inv_n;
            for j in 0..n_light {
                let u = if light.is_delta() {
                    Vec2::ZERO
                } else {
                    light_value(light_positions.as_ref(), pad, j, n_light, shadows.rng)
                };
                let Some(ls) = light.sample(x, u) else { continue };
                inside.offset = offsets.map(|o| net1d(&o, pad, j, n_light));
                if rough {
                    // A delta light's cache where it vouches for the lookup (the exact paths
                    // with the lobe's share of their transmission, `exact_light_cache`), else
                    // the rough boundary's own estimator (`rough_connection`), phase included.
                    if let Some(c) = cache {
                        lookups += 1;
                        if let Some(d) = c.trusted(m, origin, x, &ls) {
                            for (wi, l, _) in d.iter() {
                                let contribution = weight * l * hg(wo.dot(wi), m.g());
                                radiance += contribution;
                                of_light += contribution;
                            }
                            continue;
                        }
                        exact += 1;
                    }
                    let l = in_scattered(shadows, seg.object, m, x, wo, light, &ls, u, &mut inside);
                    let contribution = weight * l;
                    radiance += contribution;
                    of_light += contribution;
                    continue;
                }
                let delivery = match cache {
                    Some(c) => {
                        lookups += 1;
                        let (delivery, computed) =
                            c.delivered(shadows, seg.object, m, origin, x, light, &ls, &mut inside);
                        exact += computed as u64;
                        delivery
                    }
                    None => deliver(shadows, seg.object, m, x, light, &ls, u, &mut inside),
                };
                // Each light path along its own direction (one for the straight connections,
                // along `ls.wi`).
                for (wi, l, _) in delivery.iter() {
                    let contribution = weight * l * hg(wo.dot(wi), m.g());
                    radiance += contribution;
                    of_light += contribution;
                }
            }
        }
        if let Some(g) = ctx.groups.as_deref_mut() {
            g.add_light(i, of_light);
        }
    }
    // Light scattered twice or more, from the multiple-scattering cache at the strata points
    // (plain weights: the cache has no equiangular points), light by light for the groups.
    let mut multiple = Rgb::ZERO;
    if let Some(ms) = ms {
        match ctx.groups.as_deref_mut() {
            None => {
                for &(x, weight, _) in &points {
                    multiple += weight * ms.in_scattered(x - origin, wo, m.g());
                }
            }
            Some(g) => {
                for i in 0..scene.lights.len() {
                    let mut of_light = Rgb::ZERO;
                    for &(x, weight, _) in &points {
                        of_light += weight * ms.in_scattered_of(i, x - origin, wo, m.g());
                    }
                    multiple += of_light;
                    g.add_light(i, of_light);
                }
            }
        }
        ctx.stats.light_cache_lookups += points.len() as u64;
    }
    // Close the view integral to the exit with the last density sample.
    d_view += d_prev * (seg.length - s_prev).max(0.0);
    ctx.stats.light_cache_lookups += lookups;
    ctx.stats.light_cache_exact += exact;
    ctx.stats.count_density(D::KIND, density_evals + inside.evals);
    ctx.stats.count(C::KIND, colour_evals);
    SingleScatter {
        radiance,
        multiple,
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

    /// The density of the strata's samples at `s` in `[0, length]`: `N p_T(s)`, the reciprocal
    /// of the weight [`Strata::sample`] gives a sample there.
    #[inline]
    fn density(&self, s: f32) -> f32 {
        if self.uniform {
            self.n / self.length
        } else {
            self.n * self.sigma * (-self.sigma * s).exp() / self.mass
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

    /// The MIS weights need the strata's sample density anywhere on the segment: it is the
    /// reciprocal of the weight of a sample there, for both kinds of strata.
    #[test]
    fn strata_density_is_the_reciprocal_of_the_sample_weight() {
        for rule in [StepRule::Count(16), StepRule::Length(0.1)] {
            let strata = Strata::new(rule, 1.5, 3.0, 16);
            for k in 0..16 {
                let (s, w) = strata.sample(k, 0.37);
                let rel = (strata.density(s) * w - 1.0).abs();
                assert!(rel < 1e-4, "{rule:?} k {k}: {rel}");
            }
        }
    }

    /// The trapezoid to an equiangular point from the last knot before it, exact for a
    /// constant density, and zero before the first sample.
    #[test]
    fn density_integral_to_a_point_continues_the_trapezoid() {
        let knots = [
            Knot {
                s: 0.0,
                d: 2.0,
                d_view: 0.0,
            },
            Knot {
                s: 1.0,
                d: 2.0,
                d_view: 2.0,
            },
            Knot {
                s: 2.0,
                d: 2.0,
                d_view: 4.0,
            },
        ];
        for t in [0.0f32, 0.3, 1.0, 1.7, 2.5] {
            assert!((density_integral_to(&knots, t, 2.0) - 2.0 * t).abs() < 1e-6, "{t}");
        }
    }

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
