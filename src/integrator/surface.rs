//! Direct lighting of surfaces: GGX highlights on translucent boundaries and Lambertian
//! opaque surfaces, both shadowed through [`super::visibility`], and the rule by which a
//! boundary's mirrored ray sees area lights instead of its highlight (smooth boundaries).
//!
//! Cosines and BRDFs use the shading normal `ns`; a light is seen only when it is also above
//! the geometric surface (normal `n`), so smooth normals never let light in from behind a
//! facet, and shadow rays leave from the geometric side.

use glam::Vec3;
use std::f32::consts::FRAC_1_PI;

use super::context::{facing_light_samples, Context};
use super::visibility::transmittance_to;
use crate::geometry::ray::offset_origin;
use crate::medium::microfacet::ggx_reflection;
use crate::spectrum::Rgb;

/// Sum over lights of `f(wo, wi) E cos(theta_i) V` for a BRDF `f`, at `p` with geometric
/// normal `n` facing `wo` and shading normal `ns` on its side (`theta_i` is measured from `ns`).
/// Each light's term also goes to its light group ([`Context::add_light`]). Without
/// `environment` the environment light is left out.
fn direct(ctx: &mut Context, p: Vec3, n: Vec3, ns: Vec3, environment: bool, f: impl Fn(Vec3) -> Rgb) -> Rgb {
    let scene = ctx.scene;
    let mut sum = Rgb::ZERO;
    for (i, light) in scene.lights.iter().enumerate() {
        if !environment && light.environment().is_some() {
            continue;
        }
        // `light_samples` stratified shadow rays toward an area light, each weighted 1 / N.
        facing_light_samples(ctx, light, p, n, ns, |ctx, ls, cos, inv_n| {
            let fv = f(ls.wi);
            if fv.max_element() <= 0.0 {
                return;
            }
            let v = transmittance_to(ctx, offset_origin(p, n, ls.wi), ls.wi, ls.dist);
            let l = fv * ls.irradiance * v * (cos * inv_n);
            sum += l;
            ctx.add_light(i, l);
        });
    }
    sum
}

/// Highlights of a rough dielectric boundary at `p` (outward geometric normal `n`, shading
/// normal `ns` from [`super::shading::boundary_normal`]) seen from `wo`, for a boundary of
/// GGX `roughness` and relative index `eta`. The environment light is left out: the
/// boundary's mirrored ray sees it (it is the background), and both would count it twice.
/// 0 on a smooth boundary: its delta reflection of area lights is what its mirrored ray sees
/// ([`mirror_sees_area_lights`]), and point and directional lights have no reflection there.
pub fn boundary_highlights(ctx: &mut Context, p: Vec3, n: Vec3, ns: Vec3, wo: Vec3, roughness: f32, eta: f32) -> Rgb {
    if mirror_sees_area_lights(roughness) {
        return Rgb::ZERO;
    }
    direct(ctx, p, n, ns, false, |wi| {
        Rgb::splat(ggx_reflection(wo, wi, ns, roughness, eta))
    })
}

/// Whether the mirrored ray of a boundary of GGX `roughness` sees the area lights (sphere,
/// rectangle) it meets: exactly where the boundary is smooth (`roughness <= 0`), whose
/// Fresnel reflection is a delta lobe, so it has no highlight ([`boundary_highlights`] is 0)
/// and the mirrored ray is the only way its reflection of an area light is found. A rough
/// boundary's highlight light-samples its GGX lobe and stands for the area lights; its mirrored
/// ray leaves them out, so nothing is counted twice. Both integrators follow this rule.
pub fn mirror_sees_area_lights(roughness: f32) -> bool {
    roughness <= 0.0
}

/// Lambertian reflection at `p` (geometric normal `n`, shading normal `ns`); both are flipped
/// to the side of `wo` by the geometric normal (surfaces are two-sided).
pub fn lambert(ctx: &mut Context, p: Vec3, n: Vec3, ns: Vec3, wo: Vec3, albedo: Rgb) -> Rgb {
    let (n, ns) = if n.dot(wo) < 0.0 { (-n, -ns) } else { (n, ns) };
    direct(ctx, p, n, ns, true, |_| albedo * FRAC_1_PI)
}
