//! The light side of the Monte Carlo reference in hit mode (`[render] reference_lights =
//! "hit"`, [`crate::scene::reference_lights`]): what a path does after its first scattering
//! event, once it has refracted out of the medium. World space.
//!
//! In hit mode no scattering point connects to a light (no next-event estimation from any
//! medium, whatever its `eta`: a straight connection would be exact at `eta = 1`, but one rule
//! keeps the mode a check of the connection everywhere, and the index-matched case a check of
//! the mode). The path goes on by HG phase sampling in [`super::reference::walk_medium`]
//! (past `max_scatter` events without scattering, weighted by the ratio-tracked
//! transmittance), meets the boundary, reflects with probability `F` or refracts out with the
//! radiance scaling `eta^2`, and here, outside:
//! - a ray that meets an area light (sphere, rectangle: [`nearest_emitter`]) before any
//!   object adds `beta L` to the layer of the path's scattering count and to that light's
//!   group, and ends;
//! - a ray that leaves the scene adds the environment light's `beta L(d)` to the environment's
//!   group, if the scene has one, and ends; `[render] background` lights nothing (as in
//!   `"connect"`, where it is no light either);
//! - an opaque object ends the path (in `"connect"` it blocks the shadow ray; light that
//!   opaque surfaces reflect into a medium is outside both modes);
//! - a translucent boundary is crossed as on the camera side: Fresnel reflection or
//!   refraction into the object, whose medium [`super::reference::walk_medium`] follows (it
//!   may scatter there again, up to `max_scatter`; this is how a path re-enters a non-convex
//!   object such as a torus).
//!
//! Light that reaches a scattering point after reflecting inside the boundary is counted too
//! (the path reflects with probability `F` and may leave later); a connection through one
//! boundary point (straight or by Snell's law) leaves it out. In a sphere a reflection keeps
//! the angle of incidence, so only paths below the critical angle `theta_c` ever leave, and
//! they cross a chord of at least `2 R cos(theta_c)` first (1.28 R at `eta = 1.3`): in the
//! tests' medium (`sigma_t = 4`, `R = 1`) that part is below `e^-5 = 0.6 %` of the light; in
//! thin media, and in shapes that do not keep the angle, it grows.
//!
//! Delta lights (point, directional) are never hit, so they light no medium in this mode;
//! surfaces and highlights, which do not look through a boundary, keep their own light
//! sampling in both modes (the `surface` and `other` layers are the same in both).
//!
//! Light groups: each term is added to its light's group with the throughput as the path
//! weight, where it is added to its layer, so the groups still sum to the beauty.

use super::context::Context;
use super::reference::{walk_medium, PathState};
use super::rough_crossing::sample_crossing;
use super::shading::boundary_normal;
use crate::geometry::ray::offset_origin;
use crate::geometry::Ray;
use crate::light::nearest_emitter;
use crate::medium::fresnel::{fr_dielectric, reflect, refract};
use crate::medium::rough_dielectric::RoughDielectric;
use crate::sampling::Dim;

/// Most boundary events outside media after the first scattering event: a guard against
/// endless loops only (each event keeps at most the path's weight, and every path that meets
/// an object leaves it with probability at least `1 - F`).
const MAX_LIGHT_SIDE_EVENTS: u32 = 1024;

/// Follows the scattered path `st` from `ray` (just out of a medium) until it hits a light,
/// leaves the scene or ends (see the module docs).
pub(super) fn light_side(ctx: &mut Context, mut ray: Ray, st: &mut PathState) {
    let scene = ctx.scene;
    while st.light_side_events < MAX_LIGHT_SIDE_EVENTS {
        ctx.set_weight(st.beta);
        let hit = scene.intersect(&ray, 0.0, f32::INFINITY);
        let t_max = hit.as_ref().map_or(f32::INFINITY, |h| h.surface.t);
        if let Some((i, _, l)) = nearest_emitter(&scene.lights, ray.o, ray.d, t_max) {
            add_light(ctx, st, i, l);
            return;
        }
        let Some(hit) = hit else {
            if let Some(i) = scene.lights.iter().position(|l| l.environment().is_some()) {
                let l = scene.lights[i].environment().expect("found above").radiance(ray.d);
                add_light(ctx, st, i, l);
            }
            return;
        };
        let Some(m) = scene.objects()[hit.object].medium() else {
            return;
        };
        st.light_side_events += 1;
        let (p, n) = (ray.at(hit.surface.t), hit.surface.n);
        if ray.d.dot(n) >= 0.0 {
            // Leaving a medium we did not enter (overlapping objects): pass through.
            ray = Ray::new(offset_origin(p, n, ray.d), ray.d);
            continue;
        }
        let rough = RoughDielectric::of(m);
        if rough.is_rough() {
            // The rough BSDF in place of Fresnel and Snell (`rough_crossing`); its weight
            // holds the 1 / eta^2 of entering.
            let uc = ctx.get1d(Dim::Boundary);
            let Some((w, weight, reflected)) = sample_crossing(ctx, rough, ray.d, n, hit.surface.ns, uc) else {
                return;
            };
            st.beta *= weight;
            if reflected {
                ray = Ray::new(offset_origin(p, n, w), w);
                continue;
            }
            match walk_medium(ctx, hit.object, m, p, n, w, st) {
                Some(out) => ray = out,
                None => return,
            }
            continue;
        }
        let e = boundary_normal(ray.d, n, hit.surface.ns, m.eta());
        let wt = refract(ray.d, e, m.eta());
        if wt.is_none() || ctx.get1d(Dim::Boundary) < fr_dielectric(-ray.d.dot(e), m.eta()) {
            let r = reflect(ray.d, e);
            ray = Ray::new(offset_origin(p, n, r), r);
            continue;
        }
        st.beta /= m.eta() * m.eta();
        match walk_medium(ctx, hit.object, m, p, n, wt.expect("checked above"), st) {
            Some(out) => ray = out,
            None => return,
        }
    }
}

/// Adds light `i`'s radiance `l`, hit by the path, times the throughput, to the path's layer
/// and the light's group.
fn add_light(ctx: &mut Context, st: &mut PathState, i: usize, l: crate::spectrum::Rgb) {
    ctx.set_weight(st.beta);
    ctx.add_light(i, l);
    st.add(st.beta * l);
}
