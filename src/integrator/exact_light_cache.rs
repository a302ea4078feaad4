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
use crate::medium::Medium;
use crate::spectrum::Rgb;

/// The two voxel values of light sample `ls` (of `light`, taken at `x`) at world point `x`
/// (inside object `object` or within a voxel of it), with the density field `density` (the
/// medium's, concrete) and the march cut `cut`: `(D, B)` and the weighted direction (module
/// docs). `None` where the straight line to the light misses the object (the straight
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
    let mut paths: [(Vec3, f32, Rgb); super::refracted_path::MAX_PATHS] = Default::default();
    let mut n = 0;
    for p in refracted_paths(shape, start, m.eta(), target).iter() {
        let Some((j, ft)) = path_weight(light, ls, target, p, m.eta()) else {
            continue;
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
        let d = integral - d_start * (x - start).dot(p.wi);
        let from = offset_origin(p.exit_point, p.exit.n, p.w_out);
        let b = transmittance_to(ctx, from, p.w_out, p.dist_out) * (eta2 / j * ft);
        paths[n] = (p.wi, d, b);
        n += 1;
    }
    let paths = &paths[..n];
    let lum = |d: f32, b: Rgb| (b * crate::spectrum::transmittance(sigma * d)).dot(Rgb::splat(1.0 / 3.0));
    let Some(&(_, d_main, _)) = paths.iter().max_by(|a, b| lum(a.1, a.2).total_cmp(&lum(b.1, b.2))) else {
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
        return Some((Vec4::new(d, 0.0, 0.0, 0.0), ls.wi.extend(0.0)));
    };
    let mut b = Rgb::ZERO;
    let mut w = Vec3::ZERO;
    for &(wi, d, bk) in paths {
        b += bk * crate::spectrum::transmittance(sigma * (d - d_main));
        w += wi * lum(d, bk).max(1e-30);
    }
    Some((Vec4::new(d_main, b.x, b.y, b.z), w.normalize_or(ls.wi).extend(0.0)))
}
