//! The delta light cache's voxel value at a boundary too rough for the lobe's share alone
//! (`roughness >` [`MAX_CACHED_ROUGHNESS`], [`super::exact_light_cache`], "A rough boundary"):
//! the rough connection's light integrated over its transmission lobe at each voxel by a
//! fixed quadrature (issue 22, "the light caches store what it computes"). World space;
//! depths in density units times length, as the cache stores them.
//!
//! A delta light reaches a point `x` inside through every exit `x_e` of a direction `w`, with
//! the inside radiance ([`super::rough_connection`]'s estimator without its phase function)
//!
//! `L(w) = exp(-sigma_t D(x, w)) f_t(-w, w_l) |cos_l| E_l(x_e) V(x_e, y)`,
//!
//! and the in-scattered light is `int p(wo, w) L(w) dw`. The voxel stores:
//! - `D = D_m`, the smooth Snell path's depth (as the exact cache), and per channel
//!   `B = int L(w) dw / (E_s exp(-sigma_t D_m))`, so that the lookup's `E_s exp(-sigma_t D) B` is
//!   the lobe's whole light at the voxel, the depths of its other exits included (they differ
//!   from the Snell path's by first order in the lobe's width through a dense medium: the error
//!   that bounds the share model `Q` at roughness 0.1);
//! - the lobe's mean direction `int L(w) w dw / |..|`, the phase function's argument at the
//!   lookup. What is left out: the phase function's curvature over the lobe's width (second
//!   order in it; the lobe is `2 alpha k` wide about the Snell direction, 0.02 to 0.09 radians
//!   at roughness 0.3, eta 1.3), measured with the rest in `rough_light_cache_tests.rs`.
//!
//! **The quadrature** ([`QUADRATURE`]): a fixed number of directions, the same (0, 2)-sequence points at every
//! voxel (so the bake is a smooth function of position and the same on every run), drawn from
//! two von Mises-Fisher lobes about the Snell direction: [`NARROW_POINTS`] from the rough
//! connection's own lobe ([`super::rough_connection::lobe_at`]) and the rest from one
//! several times wider, for the GGX tails; each direction weighted by the
//! deterministic mixture's density (the balance heuristic over the two, Veach 1997, ch. 9), so
//! the sum is unbiased over the points' randomisation. Each direction costs one march to its exit,
//! one BSDF evaluation and one shadow ray beyond: the bake is about as many times the smooth
//! exact cache's.

use glam::{Vec2, Vec3};

use super::context::Context;
use super::march::density_integral;
use super::refracted_path::RefractedPath;
use super::rough_connection::Lobe;
use super::shading::boundary_normal;
use super::visibility::transmittance_to;
use crate::field::ScalarField;
use crate::geometry::ray::offset_origin;
use crate::geometry::Ray;
use crate::light::{Light, LightSample};
use crate::medium::rough_dielectric::RoughDielectric;
use crate::medium::rough_transmission::MAX_CACHED_ROUGHNESS;
use crate::medium::Medium;
use crate::spectrum::Rgb;

/// The quadrature over the lobe (module docs): `points` directions per voxel and light, of
/// which `narrow` from the rough connection's lobe and the rest from one `wide` times wider.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LobeQuadrature {
    /// Directions per voxel and light.
    pub points: u32,
    /// Of those, the ones drawn from the BSDF's transmission lobe at the Snell exit.
    pub narrow: u32,
    /// The defensive lobe's angular width over the rough connection's lobe's.
    pub wide: f32,
}

/// The cache's quadrature.
pub const QUADRATURE: LobeQuadrature = LobeQuadrature {
    points: 64,
    narrow: 48,
    wide: 4.0,
};

/// The scrambling seed of the quadrature's (0, 2)-sequence.
const SEED: u32 = 0x10be;

/// Whether a rough boundary `b`'s delta-light cache integrates the lobe per voxel (this module)
/// rather than scaling the Snell path by the lobe's share `Q`
/// ([`crate::medium::rough_transmission`]).
#[inline]
pub fn integrates_the_lobe(b: RoughDielectric) -> bool {
    b.is_rough() && b.roughness > MAX_CACHED_ROUGHNESS
}

/// The lobe's light at the point `start` (inside object `object`, medium `m`, the density field
/// `density` (concrete) with the march cut `cut`) from delta light `light`, whose sample at
/// the voxel is `ls`: per channel `int L(w) dw / (E_s exp(-sigma_t d_main))` (module docs), with
/// `d_main` the density integral from `start` along `main`, the Snell path the lobe is about,
/// and the lobe's mean direction. `None` where no direction of the quadrature reaches the light.
#[allow(clippy::too_many_arguments)]
pub fn lobe_light<F: ScalarField>(
    ctx: &mut Context,
    object: usize,
    m: &Medium,
    density: &F,
    cut: f32,
    start: Vec3,
    light: &Light,
    ls: &LightSample,
    main: &RefractedPath,
    d_main: f32,
    quad: LobeQuadrature,
) -> Option<(Rgb, Vec3)> {
    let scene = ctx.scene;
    let shape = scene.objects()[object].shape();
    let frame = shape.field_frame();
    let b = RoughDielectric::of(m);
    let sigma = m.sigma_t();
    let e_s = ls.irradiance.max_element();
    if e_s <= 0.0 {
        return None;
    }
    // The BSDF's own transmission lobe at the Snell path's exit (its normal as the BSDF takes
    // it, outward), and the defensive wide lobe about the Snell direction.
    let e_main = -boundary_normal(main.wi, -main.exit.n, -main.exit.ns, 1.0 / b.eta);
    let wide = Lobe::of_delta(main.wi, main.cos_exit, b).widened(quad.wide);
    let share = quad.narrow as f32 / quad.points as f32;
    let (mut sum, mut dir) = (Rgb::ZERO, Vec3::ZERO);
    for k in 0..quad.points {
        let u = Vec2::new(sobol_burley::sample(k, 0, SEED), sobol_burley::sample(k, 1, SEED));
        let w = if k < quad.narrow {
            match b.sample_transmission(main.w_out, e_main, u) {
                Some((wt, _)) => -wt,
                None => continue,
            }
        } else {
            wide.sample(u)
        };
        let q = share * b.pdf_transmission(main.w_out, -w, e_main) + (1.0 - share) * wide.pdf(w);
        if q.is_nan() || q <= 0.0 {
            continue;
        }
        let Some(exit) = shape.intersect(&Ray::new(start, w), 0.0, f32::INFINITY) else {
            continue;
        };
        let from = offset_origin(start + w * exit.t, exit.n, exit.n);
        let Some(le) = light.sample(from, Vec2::ZERO) else {
            continue;
        };
        if le.wi.dot(exit.n) <= 0.0 {
            continue;
        }
        // The exit's normal pointing in (the incident side of `w`), then outward for the BSDF.
        let e = -boundary_normal(w, -exit.n, -exit.ns, 1.0 / b.eta);
        let f = b.eval(-w, le.wi, e);
        if f <= 0.0 {
            continue;
        }
        let steps = super::step_density::shadow_steps(scene.settings.shadow, m, exit.t);
        let d = density_integral(
            density,
            frame.point(start),
            frame.vector(w),
            exit.t,
            steps,
            cut,
            ctx.rng,
        )
        .density_integral;
        let v = transmittance_to(ctx, from, le.wi, le.dist);
        let l = crate::spectrum::transmittance(sigma * (d - d_main))
            * v
            * (f * le.wi.dot(e).abs() * le.irradiance.max_element() / e_s / q);
        sum += l;
        dir += w * l.dot(Rgb::splat(1.0 / 3.0));
    }
    let n = quad.points as f32;
    (sum.max_element() > 0.0).then(|| (sum / n, dir.normalize_or(main.wi)))
}
