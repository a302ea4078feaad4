//! Crossings of a rough refractive boundary (`roughness > 0`, `eta != 1`) by the paths of both
//! integrators: the rough dielectric BSDF ([`crate::medium::rough_dielectric`]) sampled in
//! place of the smooth Fresnel choice and Snell refraction. World space.
//!
//! - [`camera_transmission`]: the transmitted half of a boundary met from outside by a camera
//!   path (the fast path's deterministic split, the reference's refraction choice). Both
//!   integrators keep the smooth Fresnel split for the reflected part (the mirrored ray and the
//!   GGX highlight, as before), so the `surface` layer is unchanged; the transmitted part is
//!   the rough BTDF's, weight `(1 - F(wo.h)) G / G1 / eta^2` for a visible normal `h`.
//! - [`sample_crossing`]: the whole BSDF (reflection with probability `F(wo.h)`, else
//!   refraction about `h`; weight `G / G1`, over `eta'^2` when transmitted), where a path meets
//!   the boundary from inside (the reference's walk, the fast path's exit of the unscattered
//!   view ray) or a scattered path meets it from outside (the reference's hit mode).
//!
//! The normal is the shading normal where [`super::shading::boundary_normal`] allows it, the
//! geometric one otherwise; a sampled direction on the wrong geometric side ends the path (as
//! a direction on the wrong side of the microfacet model's own normal does). Each crossing
//! draws one [`Dim::Microfacet`] value (and, for [`sample_crossing`], the caller's 1D choice).

use glam::Vec3;

use super::context::Context;
use super::shading::boundary_normal;
use crate::medium::rough_dielectric::RoughDielectric;
use crate::sampling::Dim;

/// The transmitted direction and its weight (module docs) for a camera path of direction `d`
/// meeting a rough boundary `b` from outside at geometric outward normal `n` with the event's
/// normal `e` (outward, [`boundary_normal`]'s choice); `None` where the sampled direction
/// does not enter.
pub fn camera_transmission(ctx: &mut Context, b: RoughDielectric, d: Vec3, n: Vec3, e: Vec3) -> Option<(Vec3, f32)> {
    let u = ctx.get2d(Dim::Microfacet);
    let (wt, w) = b.sample_transmission(-d, e, u)?;
    (wt.dot(n) < 0.0).then_some((wt, w))
}

/// One sample of the whole BSDF of rough boundary `b` for a path of direction `d` meeting it
/// at geometric outward normal `n`, shading outward normal `ns`, with the 1D choice `uc`:
/// the new direction, its weight `f |cos| / pdf` and whether it reflected; `None` where the
/// sample is lost (module docs).
pub fn sample_crossing(
    ctx: &mut Context,
    b: RoughDielectric,
    d: Vec3,
    n: Vec3,
    ns: Vec3,
    uc: f32,
) -> Option<(Vec3, f32, bool)> {
    // The incident side's normals and relative index.
    let from_outside = d.dot(n) < 0.0;
    let (n_inc, ns_inc, eta) = if from_outside {
        (n, ns, b.eta)
    } else {
        (-n, -ns, 1.0 / b.eta)
    };
    let e = boundary_normal(d, n_inc, ns_inc, eta);
    // The BSDF takes the outward normal (its `eta` is the inside's over the outside's).
    let e_out = if from_outside { e } else { -e };
    let u = ctx.get2d(Dim::Microfacet);
    let s = b.sample(-d, e_out, uc, u)?;
    let stays = s.wi.dot(n_inc) > 0.0;
    (stays == s.reflected).then_some((s.wi, s.weight, s.reflected))
}
