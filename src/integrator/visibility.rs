//! Shadow rays between a point and a light through the rest of the scene.
//!
//! Opaque objects block. Translucent objects attenuate per channel: Fresnel transmittance
//! where the straight ray enters and leaves (both evaluated with the outside cosine, the
//! straight-ray model of the paper) times `exp(-sigma_t integral d ds)` along each inside
//! segment, so light through a red wax sphere casts a red, soft shadow. The ray is straight:
//! refraction of shadow rays is not followed (that would need caustics). The Fresnel cosines
//! come from the shading normal where it agrees with the geometric one on the crossing
//! direction ([`super::shading::crossing_cos`]); the geometric normal decides entering and
//! leaving and offsets the ray.

use glam::Vec3;

use super::context::Context;
use super::march::{cutoff, density_integral};
use super::shading::crossing_cos;
use crate::geometry::ray::offset_origin;
use crate::geometry::{FieldFrame, Ray};
use crate::medium::fresnel::fr_dielectric;
use crate::medium::Medium;
use crate::spectrum::{transmittance, Rgb};
use crate::with_density;

/// Most boundary crossings followed by one shadow ray; past that the light is taken as blocked.
const MAX_CROSSINGS: u32 = 64;

/// Transmittance from `p` along unit `wi` over distance `dist` (infinite for directional
/// lights). `p` must already be offset off its surface.
pub fn transmittance_to(ctx: &mut Context, p: Vec3, wi: Vec3, dist: f32) -> Rgb {
    let scene = ctx.scene;
    let mut tr = Rgb::ONE;
    let mut origin = p;
    let mut remaining = dist;
    for _ in 0..MAX_CROSSINGS {
        let ray = Ray::new(origin, wi);
        let Some(hit) = scene.intersect(&ray, 0.0, remaining) else {
            return tr;
        };
        let obj = &scene.objects()[hit.object];
        let Some(m) = obj.medium() else {
            return Rgb::ZERO;
        };
        let n = hit.surface.n;
        let entry = ray.at(hit.surface.t);
        remaining -= hit.surface.t;
        let cos = crossing_cos(wi, n, hit.surface.ns);
        tr *= 1.0 - fr_dielectric(cos, m.eta());
        if wi.dot(n) > 0.0 {
            // Leaving a medium we were not marching (overlapping objects): boundary only.
            origin = offset_origin(entry, n, wi);
            continue;
        }
        let inside = Ray::new(offset_origin(entry, n, wi), wi);
        let exit = obj.shape().intersect(&inside, 0.0, f32::INFINITY);
        let (seg, exit_hit) = match exit {
            Some(e) if e.t < remaining => (e.t, Some(e)),
            _ => (remaining.min(1e30), None),
        };
        tr *= medium_transmittance(ctx, m, obj.shape().field_frame(), inside.o, wi, seg);
        let Some(exit_hit) = exit_hit else {
            // The light is inside this medium.
            return tr;
        };
        let exit_n = exit_hit.n;
        tr *= 1.0 - fr_dielectric(crossing_cos(wi, exit_n, exit_hit.ns), m.eta());
        if tr.max_element() <= 0.0 {
            return Rgb::ZERO;
        }
        let exit_p = inside.at(seg);
        remaining -= seg;
        origin = offset_origin(exit_p, exit_n, wi);
    }
    Rgb::ZERO
}

/// `exp(-sigma_t integral d ds)` along a segment inside medium `m` (world-space start `p`).
pub fn medium_transmittance(ctx: &mut Context, m: &Medium, frame: FieldFrame, p: Vec3, dir: Vec3, length: f32) -> Rgb {
    let settings = &ctx.scene.settings;
    let steps = super::step_density::shadow_steps(settings.shadow, m, length);
    let d_cut = cutoff(m.sigma_t().min_element(), settings.min_transmittance);
    let local = frame.point(p);
    let r = with_density!(m.density(), |d| {
        let r = density_integral(d, local, frame.vector(dir), length, steps, d_cut, ctx.rng);
        ctx.stats.count_density(kind_of(d), r.evals as u64);
        r
    });
    ctx.stats.shadow_marches += 1;
    transmittance(m.sigma_t() * r.density_integral)
}

/// The evaluation kind of a concrete field value.
#[inline]
pub fn kind_of<F: crate::field::ScalarField>(_f: &F) -> crate::field::EvalKind {
    F::KIND
}
