//! The delta light cache under the exact connection (`light_path = "exact"` at a refractive
//! boundary): what a voxel stores and how a lookup reads it. Object space for the grids,
//! world space for points; the quantities of [`super::light_connection`].
//!
//! A point `x` receives a delta light along each refracted path `k`
//! ([`super::refracted_path`]) as `E_s exp(-sigma_t D_k) B_k`, with `D_k` the density
//! integral along the path's inside segment and `B_k = F_t V eta^2 / J_k` (Fresnel, the rest
//! of the scene, the ray tube's irradiance ratio), arriving from the direction `w_k`. A
//! voxel stores, in two four-channel grids:
//! - `(D, B_r, B_g, B_b)`: `D = D_m` of the main path `m` (the brightest), and per channel
//!   `B = sum_k B_k exp(-sigma_t (D_k - D_m))`, so that the lookup's `exp(-sigma_t D) B` is
//!   the sum over paths exactly per channel at the voxel, as for the straight cache (the
//!   smooth `D` interpolated, the exponential applied at the lookup);
//! - `(w_x, w_y, w_z, 0)`: the paths' directions weighted by their light, whose normalised
//!   interpolation is the phase function's argument at the lookup. Where several paths meet
//!   (near a caustic) their light is summed at one direction: the approximation this cache
//!   makes beside interpolation.
//!
//! **A rough boundary** (`roughness > 0`, [`super::rough_connection`]) spreads each path's
//! light over a transmission lobe about its Snell direction. Its cache is this one with each
//! path's Fresnel transmission `F_t` taken times the lobe's share `Q(cos_l)` of it
//! ([`crate::medium::rough_transmission`], from the path's outside cosine at its exit): the
//! light of the whole lobe, at the Snell path's depth and direction. The lobe's width is left
//! out (second order in it; measured against the rough connection's own estimator in
//! `rough_light_cache_tests.rs`), and cells whose lookups compute take the rough connection
//! itself ([`super::light_cache::LightCache::trusted`]), as do cells with a corner that no Snell
//! path reaches ([`NO_PATH`]), where the lobe's tails alone bring light.
//!
//! Outside the medium a voxel continues the inside function, as the straight cache does
//! (its module docs): from the boundary point `x'` where the straight line toward the light
//! leaves (or enters) the object, `D(x) = D_k(x') - d(x') (x - x') . w_k`, linear along the
//! path, and `B`, `w` of `x'`. Lookups in cells whose estimated interpolation error exceeds
//! the bound ([`super::cell_error`]; on meshes, whose corners straddle an edge of `B` or a jump
//! of `D`) compute the exact connection instead
//! ([`super::light_cache::LightCache::delivered`]).

use glam::{Vec3, Vec4};

use super::context::Context;
use super::light_connection::{path_weight, target_of};
use super::march::density_integral;
use super::refracted_path::refracted_paths;
use super::visibility::transmittance_to;
use crate::field::ScalarField;
use crate::geometry::ray::offset_origin;
use crate::geometry::Ray;
use crate::light::{Light, LightSample};
use crate::medium::rough_dielectric::RoughDielectric;
use crate::medium::rough_transmission::{RoughTransmission, GRAZING_COS};
use crate::medium::Medium;
use crate::spectrum::Rgb;

/// How a rough boundary's delta-light cache holds the transmission lobe (module docs, "A rough
/// boundary").
#[derive(Clone, Debug, PartialEq)]
pub enum RoughCache {
    /// Each Snell path's Fresnel transmission times the lobe's share `Q` (up to
    /// [`crate::medium::rough_transmission::MAX_CACHED_ROUGHNESS`]).
    Share(RoughTransmission),
    /// The lobe integrated at each voxel ([`super::rough_lobe_cache`]; rougher boundaries),
    /// with this quadrature.
    Lobe(super::rough_lobe_cache::LobeQuadrature),
}

impl RoughCache {
    /// The model for boundary `b`; `None` for a smooth one.
    pub fn of(b: RoughDielectric) -> Option<RoughCache> {
        if !b.is_rough() {
            None
        } else if super::rough_lobe_cache::integrates_the_lobe(b) {
            Some(RoughCache::Lobe(super::rough_lobe_cache::QUADRATURE))
        } else {
            Some(RoughCache::Share(RoughTransmission::new(b)))
        }
    }
}

/// One Snell path's part of a voxel: the path, its `D` at the voxel (continued outside), its
/// `B`, and its density integral from the path's start.
#[derive(Clone, Copy, Debug)]
struct Voxel {
    path: super::refracted_path::RefractedPath,
    d: f32,
    b: Rgb,
    integral: f32,
}

/// The fourth channel of a rough boundary's direction voxel where no Snell path reaches the
/// light, or the brightest one leaves at an outside cosine below
/// [`crate::medium::rough_transmission::GRAZING_COS`], or several do (0 elsewhere): there the
/// light is the transmission lobe's tails, a lobe cut by the horizon, or a caustic's fold,
/// whose gain the smooth paths hold and the lobe blurs (a point behind an eta 1.5 sphere read 5x
/// the rough connection's light), none of which the cache's `Q` holds, so a lookup with such a corner takes the rough connection
/// ([`super::light_cache::LightCache::trusted`]).
pub const NO_PATH: f32 = 1.0;

/// The two voxel values of light sample `ls` (of `light`, taken at `x`) at world point `x`
/// (inside object `object` or within a voxel of it), with the density field `density` (the
/// medium's, concrete) and the march cut `cut`: `(D, B)` and the weighted direction (module
/// docs). At a rough boundary `rough` holds its transmission table, and each path's Fresnel
/// transmission is taken times the lobe's share `Q` at its exit (module docs, "A rough
/// boundary"). `None` where the straight line to the light misses the object (the straight
/// cache's value serves: no boundary on it).
#[allow(clippy::too_many_arguments)]
pub fn exact_voxel_value<F: ScalarField>(
    ctx: &mut Context,
    object: usize,
    m: &Medium,
    density: &F,
    cut: f32,
    x: Vec3,
    light: &Light,
    ls: &LightSample,
    rough: Option<&RoughCache>,
) -> Option<(Vec4, Vec4)> {
    let scene = ctx.scene;
    let shape = scene.objects()[object].shape();
    let frame = shape.field_frame();
    let nudge = 1e-4 * (1.0 + x.abs().max_element());
    // Where the paths start: x itself inside, else the boundary point of its straight line.
    let start = if shape.contains(x) {
        x
    } else if let Some(back) = shape
        .intersect(&Ray::new(x, -ls.wi), 0.0, f32::INFINITY)
        .filter(|h| h.n.dot(ls.wi) > 0.0)
    {
        x - ls.wi * (back.t + nudge)
    } else if let Some(entry) = shape
        .intersect(&Ray::new(x, ls.wi), 0.0, ls.dist)
        .filter(|h| h.n.dot(ls.wi) < 0.0)
    {
        x + ls.wi * (entry.t + nudge)
    } else {
        return None;
    };
    let target = target_of(x, ls);
    let d_start = density.eval(frame.point(start));
    let eta2 = m.eta() * m.eta();
    let sigma = m.sigma_t();
    let mut paths: Vec<Voxel> = Vec::with_capacity(super::refracted_path::MAX_PATHS);
    for p in refracted_paths(shape, start, m.eta(), target).iter() {
        let Some((j, ft)) = path_weight(light, ls, target, p, m.eta()) else {
            continue;
        };
        let ft = match rough {
            Some(RoughCache::Share(q)) => ft * q.at_inside(p.cos_exit, m.eta()),
            _ => ft,
        };
        let len = p.exit.t;
        let steps = super::step_density::shadow_steps(scene.settings.shadow, m, len);
        let integral = density_integral(
            density,
            frame.point(start),
            frame.vector(p.wi),
            len,
            steps,
            cut,
            ctx.rng,
        )
        .density_integral;
        let from = offset_origin(p.exit_point, p.exit.n, p.w_out);
        let b = transmittance_to(ctx, from, p.w_out, p.dist_out) * (eta2 / j * ft);
        paths.push(Voxel {
            path: *p,
            d: integral - d_start * (x - start).dot(p.wi),
            b,
            integral,
        });
    }
    let lum = |v: &Voxel| (v.b * crate::spectrum::transmittance(sigma * v.d)).dot(Rgb::splat(1.0 / 3.0));
    let Some(main) = paths.iter().copied().max_by(|a, b| lum(a).total_cmp(&lum(b))) else {
        // No path reaches the light (total internal reflection all round, or the light
        // behind the object's own limb): nothing; D from the straight line, to stay smooth.
        let steps = super::step_density::shadow_steps(scene.settings.shadow, m, ls.dist.min(1e3));
        let exit = shape
            .intersect(&Ray::new(start, ls.wi), 0.0, f32::INFINITY)
            .map_or(0.0, |h| h.t);
        let d = density_integral(
            density,
            frame.point(start),
            frame.vector(ls.wi),
            exit,
            steps.max(1),
            cut,
            ctx.rng,
        )
        .density_integral;
        // At a rough boundary the lobe's tails still bring light here (beyond the critical
        // angle's shadow): marked, so lookups near it take the rough connection.
        let mark = if rough.is_some() { NO_PATH } else { 0.0 };
        return Some((Vec4::new(d, 0.0, 0.0, 0.0), ls.wi.extend(mark)));
    };
    let d_main = main.d;
    let mut b = Rgb::ZERO;
    let mut w = Vec3::ZERO;
    for v in &paths {
        b += v.b * crate::spectrum::transmittance(sigma * (v.d - d_main));
        w += v.path.wi * lum(v).max(1e-30);
    }
    let cos_l = (1.0 - m.eta() * m.eta() * (1.0 - main.path.cos_exit * main.path.cos_exit))
        .max(0.0)
        .sqrt();
    // A rough boundary's main path near grazing (the lobe is cut by the horizon there), or
    // several paths (inside a caustic's fold, whose gain the lobe blurs).
    let mark = if rough.is_some() && (cos_l < GRAZING_COS || paths.len() > 1) {
        NO_PATH
    } else {
        0.0
    };
    let mut w = w.normalize_or(ls.wi);
    if let Some(&RoughCache::Lobe(quad)) = rough {
        // The whole lobe's light and mean direction in place of the Snell paths' (several
        // paths are marked: the lobe is centred on the main one alone).
        (b, w) = super::rough_lobe_cache::lobe_light(
            ctx,
            object,
            m,
            density,
            cut,
            start,
            light,
            ls,
            &main.path,
            main.integral,
            quad,
        )
        .unwrap_or((Rgb::ZERO, w));
    }
    Some((Vec4::new(d_main, b.x, b.y, b.z), w.extend(mark)))
}

#[cfg(test)]
#[path = "rough_light_cache_tests.rs"]
mod rough_tests;
