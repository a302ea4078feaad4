//! The SH light cache of an area or environment light over one translucent object: per voxel,
//! the incident radiance `L_i(x, w)` projected onto real spherical harmonics to band
//! [`ShSettings::order`] per RGB channel, and the lookup that convolves it with the phase
//! function exactly for the stored bands. World-axis grids about the object origin, scene
//! units, coefficients in W/(sr scene unit^2).
//!
//! **What is stored.** `L_i(x, w)` is what arrives at `x` from direction `w`: the emitted
//! radiance `L` times the light connection of [`super::light_connection`] (the transmittance
//! through the medium to the exit, the exit's Fresnel transmission `F_t`, the transmittance
//! `V` through the rest of the scene). Its coefficients `L_lm(x) = int L_i(x, w) Y_lm(w) dw`
//! are estimated at each voxel from [`ShSettings::samples`] light samples
//! `w_k = Light::sample(x, u_k)`, each through the marched connection the fast path uses
//! (`light_through_boundary`, here as the delta cache's voxel value
//! [`super::light_cache::voxel_value`]: the same connection inside the object, its smooth
//! continuation along the sample's line at voxels just outside), which gives
//! `L_i(w_k) / pdf(w_k)`:
//! `L_lm ~ (1 / M) sum_k Y_lm(w_k) L_i(w_k) / pdf(w_k)`, unbiased for any light that samples
//! its own directions. The `u_k` are the first `M` points of an Owen-scrambled Sobol
//! (0, 2)-sequence (a third dimension gives each march its offset) seeded by the cache key and
//! the voxel, so a bake is identical for any thread count.
//!
//! **Relative to a reference depth.** `L_i` falls by `exp(-sigma_t D)` along each direction,
//! which trilinear interpolation follows poorly where a voxel is optically thick. So a voxel
//! stores, beside the coefficients, a reference density integral `D_ref` (the soft minimum of
//! its samples' `D_k` at the largest extinction, weighted by their unoccluded light: smooth,
//! and continuous across shadow edges), and the coefficients of `L_i exp(sigma_t D_ref)`; the
//! lookup interpolates both and multiplies by `exp(-sigma_t D_ref)` per channel, as the `(D, B)`
//! cache interpolates `D` and applies the exponential at the lookup.
//!
//! **The lookup** ([`ShLightCache::in_scattered`]): the trilinear coefficients at `x`, then
//! `int p(wo, wi) L_i(x, wi) dwi = sum_lm g^l L_lm Y_lm(-wo)` (Funk-Hecke with HG's Legendre
//! moments `g^l`, [`crate::medium::sh`]), clamped at 0 per channel. One view step contributes
//! `sigma_s c d` times it, with no shadow ray and no equiangular points.
//!
//! **Where it is used** ([`choose`]): truncation at a low band errs where both the source and
//! the phase lobe are narrow. The rule models the light, seen from the object, as a uniform
//! cap whose half-angle `theta` has the light's spread of directions (the irradiance-weighted
//! mean direction of its samples has length `(1 + cos theta) / 2` for a uniform cap), at the
//! object's bounding-box corners and centre, and computes the truncation error of that cap
//! under the medium's `g` ([`crate::medium::sh::cap_truncation_error`]: the worst view
//! direction's relative error). One cap misjudges a light whose energy sits in a small solid
//! angle inside a wide spread (a sun in a sky: the mean direction says "wide", the sun rings
//! like a compact source), so where the energy within [`COMPACT_HALF_ANGLE_DEG`] of the
//! densest sample direction is [`CONCENTRATION`] times denser than the whole cap's mean
//! ([`spread`]), that compact part and the rest are two caps and the prediction is also at
//! least their bound ([`crate::medium::sh::two_cap_truncation_error`]; measured in
//! `tests/integration/sh_light_cache.rs`: a sky at g = 0.5, predicted 3 % by one cap, renders
//! 12 to 15 % off and is marched). A light whose predicted error exceeds
//! [`ShSettings::max_error`] at any of those points is marched with `light_samples` stratified
//! shadow rays instead; `info` and the bake report say which.
//!
//! **Storage.** `3 (order + 1)^2 + 1` values per voxel: the coefficients channel-major
//! (`c (order + 1)^2 + i`), then `D_ref`; in `ceil((3 (order + 1)^2 + 1) / 4)` grids of four
//! f32 channels (the light cache's voxel type and file format, one file per grid, the part
//! index in the key).

use std::sync::Arc;

use glam::{Vec2, Vec3, Vec4, Vec4Swizzles};

use super::cell_error::CellFlags;
use super::context::Context;
use super::light_cache::voxel_value;
use crate::field::grid::sparse::trilinear;
use crate::field::grid::SparseGrid;
use crate::field::ScalarField;
use crate::light::Light;
use crate::medium::sh::{basis, cap_truncation_error, coeff_count, two_cap_truncation_error, MAX_COEFFS};
use crate::medium::Medium;
use crate::scene::Scene;
use crate::spectrum::{transmittance, Rgb};

/// The default [`ShSettings::max_voxel_optical_depth`]: the largest optical depth across one
/// voxel, `sigma_t,max h`, at which an SH cache is used ([`choose`]). The attenuated radiance
/// falls by `exp(-sigma_t s)` along each direction and varies fastest in the first mean free
/// path under the boundary; the reference depth (module docs) takes most of the exponential
/// out, but not all, so the lookup's error still grows with `sigma_t h`. Measured on a wide
/// sphere light over a homogeneous unit sphere at g = 0 (image mean against the marched path,
/// tests/integration/sh_light_cache.rs), with the reference depth / without it: 1.0 / 1.2 % at
/// 0.11 optical depths per voxel, 2.7 / 4.0 % at 0.23, 5.9 % / - at 0.45, 14 / 74 % at 0.94;
/// at 0.15 about 1.6 %. (The `(D, B)` cache of delta lights stores the density integral along
/// its one direction, linear, and needs no such bound.) Denser media are marched.
pub const MAX_VOXEL_OPTICAL_DEPTH: f32 = 0.15;

/// Most values per voxel: 16 coefficients x RGB and the reference depth `D_ref`.
pub const MAX_VALUES: usize = 3 * MAX_COEFFS + 1;

/// How SH light caches are made and when they are used.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShSettings {
    /// Highest band stored (2: 9 coefficients per channel; 3: 16).
    pub order: u32,
    /// Light samples per voxel in the bake.
    pub samples: u32,
    /// Largest predicted relative truncation error ([`choose`]) for which a light is cached.
    pub max_error: f32,
    /// Most voxels across the object: the grid is `render.light_cache_resolution` or this,
    /// whichever is coarser (a voxel costs `samples` light connections to bake).
    pub max_resolution: u32,
    /// Largest optical depth across one voxel of the SH grid at the medium's densest for which
    /// a light is cached ([`MAX_VOXEL_OPTICAL_DEPTH`] by default).
    pub max_voxel_optical_depth: f32,
    /// The estimated relative interpolation error of a cell ([`super::sh_cell_error`]) above
    /// which its lookups march the light ([`super::light_cache::CELL_ERROR_BOUND`] by default;
    /// infinite: never).
    pub max_cell_error: f32,
}

impl Default for ShSettings {
    /// Band 3, 64 samples per voxel, 5 %, at most 48 voxels across (docs/light-cache.md
    /// gives the measurements behind each).
    fn default() -> Self {
        ShSettings {
            order: 3,
            samples: 64,
            max_error: 0.05,
            max_resolution: 48,
            max_voxel_optical_depth: MAX_VOXEL_OPTICAL_DEPTH,
            max_cell_error: super::light_cache::CELL_ERROR_BOUND,
        }
    }
}

impl ShSettings {
    /// Values per voxel: `3 (order + 1)^2` coefficients and the reference depth `D_ref`.
    #[inline]
    pub fn values(&self) -> usize {
        values_for(self.order)
    }

    /// Grids of four channels that hold them.
    #[inline]
    pub fn grids(&self) -> usize {
        grids_for(self.order)
    }
}

/// Values per voxel of an SH grid set at band `order`: `3 (order + 1)^2` coefficients
/// (channel-major) and the reference depth `D_ref`.
#[inline]
pub fn values_for(order: u32) -> usize {
    3 * coeff_count(order) + 1
}

/// Four-channel grids that hold [`values_for`]`(order)` values.
#[inline]
pub fn grids_for(order: u32) -> usize {
    values_for(order).div_ceil(4)
}

/// The SH cache of one area light over one object.
#[derive(Clone, Debug)]
pub struct ShLightCache {
    grids: Vec<Arc<SparseGrid<[f32; 4]>>>,
    order: u32,
    /// The cells whose estimated interpolation error exceeds the bound
    /// ([`super::sh_cell_error`]): lookups there march the light instead. Empty (none
    /// flagged) unless [`ShLightCache::with_flags`] gave them.
    flags: CellFlags,
}

impl ShLightCache {
    /// A cache of band `order` from its grids (`ShSettings::grids` of them, in part order).
    pub fn new(grids: Vec<Arc<SparseGrid<[f32; 4]>>>, order: u32) -> Self {
        debug_assert_eq!(grids.len(), (3 * coeff_count(order) + 1).div_ceil(4));
        ShLightCache {
            grids,
            order,
            flags: CellFlags::default(),
        }
    }

    /// The cache with the flags of the cells whose lookups march the light instead.
    pub fn with_flags(mut self, flags: CellFlags) -> Self {
        self.flags = flags;
        self
    }

    /// The flags of the cells whose lookups march the light.
    pub fn flags(&self) -> &CellFlags {
        &self.flags
    }

    /// Whether a lookup at object-relative point `p` falls in a flagged cell, where the light
    /// is marched instead of interpolated.
    #[inline]
    pub fn flagged(&self, p: Vec3) -> bool {
        match self.grids.first() {
            Some(g) if self.flags.count() > 0 => self.flags.get(g.cell_of(p)),
            _ => false,
        }
    }

    /// The grids, in part order.
    pub fn grids(&self) -> &[Arc<SparseGrid<[f32; 4]>>] {
        &self.grids
    }

    /// The highest stored band.
    pub fn order(&self) -> u32 {
        self.order
    }

    /// The interpolated values at object-relative point `p` (`x - origin`), channel-major.
    #[inline]
    pub fn values_at(&self, p: Vec3) -> [f32; MAX_VALUES] {
        let mut v = [0.0f32; MAX_VALUES];
        for (k, g) in self.grids.iter().enumerate() {
            let (c, t) = g.corners(p);
            let x: Vec4 = trilinear(c, t);
            let n = (MAX_VALUES - 4 * k).min(4);
            v[4 * k..4 * k + n].copy_from_slice(&x.to_array()[..n]);
        }
        v
    }

    /// `int p(wo, wi) L_i(x, wi) dwi` per channel for HG `g`, at object-relative point `p`,
    /// clamped at 0, in a medium of extinction `sigma_t` (see the module docs: the stored
    /// coefficients are relative to `exp(-sigma_t D_ref)`).
    #[inline]
    pub fn in_scattered(&self, p: Vec3, wo: Vec3, g: f32, sigma_t: Rgb) -> Rgb {
        let n = coeff_count(self.order);
        let v = self.values_at(p);
        let back = transmittance(sigma_t * v[3 * n]);
        // The zonal factors g^l times Y_lm(-wo), once for the three channels.
        let y = basis(-wo);
        let mut w = [0.0f32; MAX_COEFFS];
        let mut gl = 1.0;
        for l in 0..=self.order as usize {
            for i in l * l..(l + 1) * (l + 1) {
                w[i] = gl * y[i];
            }
            gl *= g;
        }
        let channel = |c: usize| {
            v[c * n..(c + 1) * n]
                .iter()
                .zip(&w[..n])
                .map(|(a, b)| a * b)
                .sum::<f32>()
                .max(0.0)
        };
        Rgb::new(channel(0), channel(1), channel(2)) * back
    }
}

/// The bake's evaluation of one voxel at world point `x`: the `3 (order + 1)^2` projected
/// coefficients of the light `light`'s incident radiance through object `object` (medium `m`,
/// its concrete density `density`, march cut `cut`), from `settings.samples` light samples of
/// the Sobol sequence under `seed` (see the module docs).
#[allow(clippy::too_many_arguments)]
pub fn project<D: ScalarField>(
    ctx: &mut Context,
    object: usize,
    m: &Medium,
    density: &D,
    cut: f32,
    x: Vec3,
    light: &Light,
    settings: &ShSettings,
    seed: u32,
) -> Vec<f32> {
    let n = coeff_count(settings.order);
    // The delta cache's `(D, B)` of each sample's direction: inside the object the marched
    // connection, outside it the inside function continued along the sample's line, so
    // lookups next to the boundary interpolate a smooth function.
    let mut samples = Vec::with_capacity(settings.samples as usize);
    for k in 0..settings.samples {
        let u = Vec2::new(sobol_burley::sample(k, 0, seed), sobol_burley::sample(k, 1, seed));
        let Some(ls) = light.sample(x, u) else { continue };
        let v = voxel_value(ctx, object, m, density, cut, x, &ls);
        samples.push((ls, v));
    }
    let d_ref = reference_depth(&samples, m.sigma_t().max_element());
    let mut acc = vec![0.0f64; 3 * n];
    for (ls, v) in &samples {
        // Relative to exp(-sigma_t D_ref): exp(-sigma_t (D - D_ref)) B L / pdf.
        let l = transmittance(m.sigma_t() * (v.x - d_ref)) * v.yzw() * ls.irradiance;
        if l.max_element().partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) || !l.is_finite() {
            continue;
        }
        let y = basis(ls.wi);
        for c in 0..3 {
            for i in 0..n {
                acc[c * n + i] += (l[c] * y[i]) as f64;
            }
        }
    }
    let inv = 1.0 / settings.samples.max(1) as f64;
    let mut out: Vec<f32> = acc.into_iter().map(|a| (a * inv) as f32).collect();
    out.push(d_ref);
    out
}

/// The reference depth `D_ref` of a voxel's samples `(light sample, (D, B))`: the density
/// integral of their effective transmittance at extinction `sigma` (the medium's largest),
/// `-ln(sum_k w_k exp(-sigma D_k) / sum_k w_k) / sigma`, weighted by the unoccluded light
/// `w_k = lum(L / pdf)` (so it does not jump at an occluder's shadow edge, where `B` does).
/// A soft minimum of the `D_k`: every sample's factor `exp(-sigma_c (D_k - D_ref))` in the
/// stored coefficients is at most `sum w / w_k` for the largest channel. 0 without samples.
fn reference_depth(samples: &[(crate::light::LightSample, Vec4)], sigma: f32) -> f32 {
    let w = |ls: &crate::light::LightSample| ls.irradiance.dot(Rgb::splat(1.0 / 3.0)) as f64;
    let d_min = samples.iter().map(|(_, v)| v.x).fold(f32::INFINITY, f32::min);
    let total: f64 = samples.iter().map(|(ls, _)| w(ls)).sum();
    if total.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) || !d_min.is_finite() || sigma <= 0.0 {
        return 0.0;
    }
    let s = sigma as f64;
    let mean: f64 = samples
        .iter()
        .map(|(ls, v)| w(ls) * (-s * (v.x - d_min) as f64).exp())
        .sum::<f64>()
        / total;
    (d_min as f64 - mean.ln() / s) as f32
}

/// Whether light `light` over object `object` gets an SH cache, and why ([`choose`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShChoice {
    /// The light's narrowest angular half-width from the object, radians (the cap model).
    pub theta: f32,
    /// The medium's HG asymmetry.
    pub g: f32,
    /// The predicted relative truncation error at the settings' band.
    pub predicted_error: f32,
    /// The optical depth across one voxel of the SH grid at the medium's densest,
    /// `max(sigma_t) max(d) h` (see [`MAX_VOXEL_OPTICAL_DEPTH`]).
    pub voxel_optical_depth: f32,
    /// The largest share of the light's energy in a compact part ([`spread`]; 0 where none is
    /// modelled apart), whose error the prediction also bounds.
    pub compact_fraction: f32,
    /// Cached (`predicted_error <= max_error` and `voxel_optical_depth <=
    /// max_voxel_optical_depth`) or marched.
    pub cached: bool,
}

impl ShChoice {
    /// Why the light is marched, in words (empty when it is cached).
    pub fn why_marched(&self, settings: &ShSettings) -> String {
        let mut why = Vec::new();
        if self.predicted_error > settings.max_error {
            why.push(format!(
                "predicted SH truncation error {:.1} % is above the bound {:.0} %",
                100.0 * self.predicted_error,
                100.0 * settings.max_error
            ));
        }
        if self.voxel_optical_depth > settings.max_voxel_optical_depth {
            why.push(format!(
                "an SH voxel is {:.2} optical depths across at the densest, above {} \
                 (the interpolated attenuated radiance would band)",
                self.voxel_optical_depth, settings.max_voxel_optical_depth
            ));
        }
        why.join("; ")
    }
}

/// The rule of the module docs for non-delta light `light` over translucent object `object`.
/// `None` for delta lights, opaque objects and unbounded shapes.
pub fn choose(scene: &Scene, object: usize, light: usize, settings: &ShSettings) -> Option<ShChoice> {
    let l = &scene.lights[light];
    let o = &scene.objects()[object];
    let m = o.medium()?;
    if l.is_delta() {
        return None;
    }
    let b = o.shape().origin_bounds()?.translated(o.shape().object_origin());
    // The box's corners and centre: the light is narrowest (farthest) at one of them for a
    // compact source, and an environment's spread is the same everywhere.
    let (lo, hi) = (b.min, b.max);
    let points = (0..8)
        .map(|i| {
            Vec3::new(
                if i & 1 == 0 { lo.x } else { hi.x },
                if i & 2 == 0 { lo.y } else { hi.y },
                if i & 4 == 0 { lo.z } else { hi.z },
            )
        })
        .chain(std::iter::once(0.5 * (lo + hi)));
    let g = m.g();
    let (mut cos_theta, mut predicted_error, mut compact_fraction) = (-1.0f32, 0.0f32, 0.0f32);
    for p in points {
        let s = spread(l, p);
        cos_theta = cos_theta.max(s.cos_all);
        predicted_error = predicted_error.max(cap_truncation_error(s.cos_all, g, settings.order));
        if let Some(c) = s.concentrated {
            compact_fraction = compact_fraction.max(c.fraction);
            predicted_error = predicted_error.max(two_cap_truncation_error(
                c.fraction,
                c.cos_compact,
                c.cos_rest,
                g,
                settings.order,
            ));
        }
    }
    // The SH grid's voxel: as `prepare::light_cache::voxel_size` at the capped resolution.
    let res = scene
        .settings
        .light_cache_resolution
        .min(settings.max_resolution)
        .max(1);
    let h = b.extent().max_element() / res as f32;
    let voxel_optical_depth = m.sigma_t().max_element() * m.density().max_value() * h;
    Some(ShChoice {
        theta: cos_theta.clamp(-1.0, 1.0).acos(),
        g,
        predicted_error,
        voxel_optical_depth,
        compact_fraction,
        cached: predicted_error <= settings.max_error && voxel_optical_depth <= settings.max_voxel_optical_depth,
    })
}

/// Half-angle of the cone about a light's densest direction that [`spread`] calls its compact
/// part: a sun texel of a 32 x 16 map with its bilinear spread fits in it.
pub const COMPACT_HALF_ANGLE_DEG: f32 = 15.0;

/// How much denser than the light's mean over its cap the compact part must be to be modelled
/// apart: a uniform cap (a sphere light) is at most 1, a rectangle seen obliquely near it.
pub const CONCENTRATION: f32 = 2.0;

/// A light's spread of directions seen from a point ([`spread`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spread {
    /// The cosine of the uniform cap with the whole light's spread ([`spread_cos`]).
    pub cos_all: f32,
    /// Where much of the light comes from a small solid angle (a sun in a sky): that part and
    /// the rest, each as its own cap.
    pub concentrated: Option<Concentrated>,
}

/// The compact part of a concentrated light ([`Spread`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Concentrated {
    /// Its share of the light's energy.
    pub fraction: f32,
    /// The cosine of its own cap (its samples' spread).
    pub cos_compact: f32,
    /// The cosine of the cap of the rest.
    pub cos_rest: f32,
}

/// The cosine of the half-angle of the uniform cap with the same spread of directions as
/// `light` seen from `p`: `2 |mean w| - 1`, the mean weighted by the samples' luminance, over
/// a 16 x 16 stratified grid of light samples. 1 for a point-like light, -1 for a uniform
/// sphere of directions.
pub fn spread_cos(light: &Light, p: Vec3) -> f32 {
    spread(light, p).cos_all
}

/// `light`'s spread seen from `p` from a 16 x 16 stratified grid of its samples (weights their
/// luminance over pdf): the whole light's cap ([`spread_cos`]) and, where the energy within
/// [`COMPACT_HALF_ANGLE_DEG`] of the sample direction that has the most of it is more than
/// [`CONCENTRATION`] times denser than the whole cap's mean, that part's share and spread
/// and the rest's.
pub fn spread(light: &Light, p: Vec3) -> Spread {
    // An unassessable light (a sample whose irradiance overflowed) is given the widest spread,
    // so the rule marches it: dropping such samples would drop the brightest part (a sun) and
    // make a sky look narrow enough to cache.
    let widest = Spread {
        cos_all: -1.0,
        concentrated: None,
    };
    let mut samples = Vec::with_capacity(256);
    for i in 0..16 {
        for j in 0..16 {
            let u = Vec2::new((i as f32 + 0.5) / 16.0, (j as f32 + 0.5) / 16.0);
            if let Some(ls) = light.sample(p, u) {
                // Weights and sums in f64: 256 weights near the f32 range must not overflow.
                let w = ls.irradiance.to_array().iter().map(|&c| c as f64).sum::<f64>() / 3.0;
                if !w.is_finite() || !ls.wi.is_finite() {
                    return widest;
                }
                if w > 0.0 {
                    samples.push((ls.wi, w));
                }
            }
        }
    }
    let cap = |s: &mut dyn Iterator<Item = &(Vec3, f64)>| {
        let (mut mean, mut total) = (glam::DVec3::ZERO, 0.0f64);
        for (wi, w) in s {
            mean += wi.as_dvec3() * *w;
            total += w;
        }
        if total <= 0.0 {
            (1.0, 0.0)
        } else {
            ((2.0 * (mean / total).length() - 1.0).clamp(-1.0, 1.0) as f32, total)
        }
    };
    let (cos_all, total) = cap(&mut samples.iter());
    if total <= 0.0 {
        return Spread {
            cos_all,
            concentrated: None,
        };
    }
    let cos_delta = COMPACT_HALF_ANGLE_DEG.to_radians().cos();
    let near = |a: Vec3| samples.iter().filter(move |(b, _)| a.dot(*b) >= cos_delta);
    let (axis, inside) = samples
        .iter()
        .map(|(a, _)| (*a, near(*a).map(|x| x.1).sum::<f64>()))
        .fold((Vec3::ZERO, 0.0f64), |best, x| if x.1 > best.1 { x } else { best });
    let fraction = (inside / total) as f32;
    // Energy per solid angle of the cone against the whole cap's (solid angles 2 pi (1 - cos)).
    let density = (fraction / (1.0 - cos_delta)) * (1.0 - cos_all).max(1e-6);
    let concentrated = (density >= CONCENTRATION).then(|| Concentrated {
        fraction,
        cos_compact: cap(&mut near(axis)).0,
        cos_rest: cap(&mut samples.iter().filter(|(b, _)| axis.dot(*b) < cos_delta)).0,
    });
    Spread { cos_all, concentrated }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::light::environment::Environment;

    #[test]
    fn a_uniform_cap_has_its_own_spread() {
        // A sphere of radius r at distance d is a uniform cap of sin(theta) = r / d.
        for (r, d) in [(0.5f32, 1.0f32), (0.2, 3.0), (0.9, 1.0)] {
            let light = Light::Sphere {
                centre: Vec3::new(0.0, 0.0, d),
                radius: r,
                radiance: Rgb::ONE,
            };
            let want = (1.0 - (r / d).powi(2)).sqrt();
            let got = spread_cos(&light, Vec3::ZERO);
            assert!((got - want).abs() < 2e-3, "r {r} d {d}: {got} vs {want}");
        }
    }

    #[test]
    fn a_sun_in_a_sky_is_modelled_apart_and_uniform_sources_are_not() {
        // A uniform cap (a sphere light) and a constant environment: no compact part.
        let sphere = Light::Sphere {
            centre: Vec3::new(0.0, 0.0, 2.0),
            radius: 1.5,
            radiance: Rgb::ONE,
        };
        let constant = Light::Environment(Arc::new(Environment::constant(Rgb::ONE)));
        for light in [&sphere, &constant] {
            assert_eq!(spread(light, Vec3::ZERO).concentrated, None, "{light:?}");
        }
        // A dim sky with one texel of a 32 x 16 map 1,000 times brighter: the texel holds most
        // of the light, in a cap narrower than the compact cone, the rest is wide.
        let (w, h) = (32, 16);
        let texels = (0..w * h)
            .map(|k| {
                if k == 4 * w + 20 {
                    Rgb::splat(1000.0)
                } else {
                    Rgb::splat(0.5)
                }
            })
            .collect();
        let sky = Light::Environment(Arc::new(Environment::map(w, h, texels, 1.0, 0.0)));
        let s = spread(&sky, Vec3::ZERO);
        let c = s.concentrated.expect("a compact part");
        assert!(c.fraction > 0.5 && c.fraction < 1.0, "{c:?}");
        assert!(
            c.cos_compact > COMPACT_HALF_ANGLE_DEG.to_radians().cos().min(0.97),
            "{c:?}"
        );
        assert!(c.cos_rest < 0.0 && s.cos_all < c.cos_compact, "{s:?}");
    }

    /// Issue 25, item 10: the spread is a ratio of weights, so it must not change with the
    /// light's brightness; at radiances near the f32 range the sums overflowed (and samples
    /// whose irradiance overflowed were dropped, the sun's first), so a sun sky looked narrow
    /// enough to cache. Now the figures are the same, or the widest spread (marched), never a
    /// narrower one.
    #[test]
    fn the_spread_of_a_sun_sky_does_not_narrow_with_its_brightness() {
        let (w, h) = (32, 16);
        let sky = |scale: f32| {
            let texels = (0..w * h)
                .map(|k| {
                    if k == 4 * w + 20 {
                        Rgb::splat(1000.0)
                    } else {
                        Rgb::splat(0.5)
                    }
                })
                .collect();
            Light::Environment(Arc::new(Environment::map(w, h, texels, scale, 0.0)))
        };
        let base = spread(&sky(1.0), Vec3::ZERO);
        for scale in [1e10f32, 1e30, 1e33, 1e34, 1e35, 3e35] {
            let s = spread(&sky(scale), Vec3::ZERO);
            let same =
                (s.cos_all - base.cos_all).abs() < 1e-4 && s.concentrated.is_some() == base.concentrated.is_some();
            assert!(
                same || (s.cos_all == -1.0 && s.concentrated.is_none()),
                "scale {scale:e}: {s:?} vs {base:?}"
            );
        }
    }

    #[test]
    fn settings_count_their_values_and_grids() {
        let s = ShSettings::default();
        assert_eq!((s.values(), s.grids()), (49, 13));
        let s2 = ShSettings { order: 2, ..s };
        assert_eq!((s2.values(), s2.grids()), (28, 7));
    }
}
