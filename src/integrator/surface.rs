//! Direct lighting of surfaces: GGX highlights on translucent boundaries and Lambertian
//! opaque surfaces, both shadowed through [`super::visibility`].
//!
//! Cosines and BRDFs use the shading normal `ns`; a light is seen only when it is also above
//! the geometric surface (normal `n`), so smooth normals never let light in from behind a
//! facet, and shadow rays leave from the geometric side.

use glam::Vec3;
use std::f32::consts::FRAC_1_PI;

use super::visibility::transmittance_to;
use crate::geometry::ray::offset_origin;
use crate::medium::microfacet::ggx_reflection;
use crate::sampling::Pcg32;
use crate::scene::Scene;
use crate::spectrum::Rgb;
use crate::stats::Stats;

/// Sum over lights of `f(wo, wi) E cos(theta_i) V` for a BRDF `f`, at `p` with geometric
/// normal `n` facing `wo` and shading normal `ns` on its side (`theta_i` is measured from `ns`).
#[allow(clippy::too_many_arguments)]
fn direct(
    scene: &Scene,
    p: Vec3,
    n: Vec3,
    ns: Vec3,
    rng: &mut Pcg32,
    stats: &mut Stats,
    f: impl Fn(Vec3) -> Rgb,
) -> Rgb {
    let mut sum = Rgb::ZERO;
    for light in &scene.lights {
        let Some(ls) = light.sample(p) else { continue };
        let cos = ls.wi.dot(ns);
        if cos <= 0.0 || ls.wi.dot(n) <= 0.0 {
            continue;
        }
        let fv = f(ls.wi);
        if fv.max_element() <= 0.0 {
            continue;
        }
        let v = transmittance_to(scene, offset_origin(p, n, ls.wi), ls.wi, ls.dist, rng, stats);
        sum += fv * ls.irradiance * v * cos;
    }
    sum
}

/// Highlights of a rough dielectric boundary at `p` (outward geometric normal `n`, shading
/// normal `ns` from [`super::shading::boundary_normal`]) seen from `wo`.
#[allow(clippy::too_many_arguments)]
pub fn boundary_highlights(
    scene: &Scene,
    p: Vec3,
    n: Vec3,
    ns: Vec3,
    wo: Vec3,
    roughness: f32,
    eta: f32,
    rng: &mut Pcg32,
    stats: &mut Stats,
) -> Rgb {
    if roughness <= 0.0 {
        return Rgb::ZERO;
    }
    direct(scene, p, n, ns, rng, stats, |wi| {
        Rgb::splat(ggx_reflection(wo, wi, ns, roughness, eta))
    })
}

/// Lambertian reflection at `p` (geometric normal `n`, shading normal `ns`); both are flipped
/// to the side of `wo` by the geometric normal (surfaces are two-sided).
#[allow(clippy::too_many_arguments)]
pub fn lambert(
    scene: &Scene,
    p: Vec3,
    n: Vec3,
    ns: Vec3,
    wo: Vec3,
    albedo: Rgb,
    rng: &mut Pcg32,
    stats: &mut Stats,
) -> Rgb {
    let (n, ns) = if n.dot(wo) < 0.0 { (-n, -ns) } else { (n, ns) };
    direct(scene, p, n, ns, rng, stats, |_| albedo * FRAC_1_PI)
}
