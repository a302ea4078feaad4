//! Direct lighting of surfaces: GGX highlights on translucent boundaries and Lambertian
//! opaque surfaces, both shadowed through [`super::visibility`], and the rule by which a
//! boundary's mirrored ray sees area lights instead of its highlight (smooth boundaries).
//!
//! A rough boundary's highlight of an area light (sphere, rectangle) combines two estimators
//! by multiple importance sampling (Veach 1997, ch. 9; the balance heuristic over sample
//! counts): the `N = light_samples` light samples, and one direction drawn from the GGX
//! lobe's visible normals ([`sample_ggx_reflection`]) that meets the light. Light sampling
//! alone sparkles where the lobe is narrower than the light (a soft box in a glossy boundary);
//! lobe sampling alone where the light is small. Delta lights keep light sampling, which is
//! exact for them; the environment is what the boundary's mirrored ray sees.
//!
//! Cosines and BRDFs use the shading normal `ns`; a light is seen only when it is also above
//! the geometric surface (normal `n`), so smooth normals never let light in from behind a
//! facet, and shadow rays leave from the geometric side.

use glam::Vec3;
use std::f32::consts::FRAC_1_PI;

use super::context::{facing_light_samples, Context};
use super::visibility::transmittance_to;
use crate::geometry::ray::offset_origin;
use crate::light::Light;
use crate::medium::microfacet::{ggx_reflection, ggx_reflection_pdf, sample_ggx_reflection};
use crate::sampling::Dim;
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
/// GGX `roughness` and relative index `eta`: point and directional lights by light sampling,
/// area lights by light and lobe sampling combined (see the module docs). The environment
/// light is left out: the boundary's mirrored ray sees it (it is the background), and both
/// would count it twice. 0 on a smooth boundary: its delta reflection of area lights is what
/// its mirrored ray sees ([`mirror_sees_area_lights`]), and point and directional lights have
/// no reflection there.
pub fn boundary_highlights(ctx: &mut Context, p: Vec3, n: Vec3, ns: Vec3, wo: Vec3, roughness: f32, eta: f32) -> Rgb {
    let b = Glossy {
        p,
        n,
        ns,
        wo,
        roughness,
        eta,
    };
    highlights(ctx, &b, HighlightSampling::Mis)
}

/// A point of a rough dielectric boundary seen from `wo`: position, geometric and shading
/// normals (outward, on `wo`'s side), GGX roughness and relative index.
#[derive(Clone, Copy, Debug)]
struct Glossy {
    p: Vec3,
    n: Vec3,
    ns: Vec3,
    wo: Vec3,
    roughness: f32,
    eta: f32,
}

/// How [`highlights`] estimates a rough boundary's reflection of area lights.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum HighlightSampling {
    /// Light samples only (what translucent did before the MIS; kept as the tests' baseline).
    #[cfg_attr(not(test), allow(dead_code))]
    LightOnly,
    /// Light samples and one lobe sample, balance-heuristic weighted.
    Mis,
}

/// Whether `light` has a surface a reflected ray can meet (sphere, rectangle).
fn is_area(light: &Light) -> bool {
    !light.is_delta() && light.environment().is_none()
}

/// [`boundary_highlights`] at `b` with the estimator for area lights chosen by `how`.
fn highlights(ctx: &mut Context, b: &Glossy, how: HighlightSampling) -> Rgb {
    let Glossy {
        p,
        n,
        ns,
        wo,
        roughness,
        eta,
    } = *b;
    if mirror_sees_area_lights(roughness) {
        return Rgb::ZERO;
    }
    let scene = ctx.scene;
    let mis = how == HighlightSampling::Mis;
    let mut sum = Rgb::ZERO;
    for (i, light) in scene.lights.iter().enumerate() {
        if light.environment().is_some() {
            continue;
        }
        let area = is_area(light);
        facing_light_samples(ctx, light, p, n, ns, |ctx, ls, cos, inv_n| {
            let fv = ggx_reflection(wo, ls.wi, ns, roughness, eta);
            if fv <= 0.0 {
                return;
            }
            // The balance heuristic over both estimators' sample counts: `N p_light` against
            // the one lobe sample's `p_lobe`.
            let w = if mis && area {
                let p_light = light.pdf(p, ls.wi) / inv_n;
                p_light / (p_light + ggx_reflection_pdf(wo, ls.wi, ns, roughness))
            } else {
                1.0
            };
            let v = transmittance_to(ctx, offset_origin(p, n, ls.wi), ls.wi, ls.dist);
            let l = ls.irradiance * v * (fv * cos * inv_n * w);
            sum += l;
            ctx.add_light(i, l);
        });
    }
    if mis && scene.lights.iter().any(is_area) {
        // Drawn only where an area light may be met, so scenes of point and directional
        // lights draw what they drew before.
        let u = ctx.get2d(Dim::Highlight);
        sum += lobe_sampled_lights(ctx, b, u);
    }
    sum
}

/// The lobe-sampled half of the MIS: one direction from the GGX lobe at `b` (2D sample `u`)
/// and every area light it meets, each shadowed as its light samples are (area lights do
/// not occlude one another, as in light sampling), weighted `p_lobe / (p_lobe + N p_light)`.
fn lobe_sampled_lights(ctx: &mut Context, b: &Glossy, u: glam::Vec2) -> Rgb {
    let Glossy {
        p,
        n,
        ns,
        wo,
        roughness,
        eta,
    } = *b;
    let Some(wi) = sample_ggx_reflection(wo, ns, roughness, u) else {
        return Rgb::ZERO;
    };
    let cos = wi.dot(ns);
    if cos <= 0.0 || wi.dot(n) <= 0.0 {
        return Rgb::ZERO;
    }
    let p_lobe = ggx_reflection_pdf(wo, wi, ns, roughness);
    let fv = ggx_reflection(wo, wi, ns, roughness, eta);
    if p_lobe <= 0.0 || fv <= 0.0 {
        return Rgb::ZERO;
    }
    let scene = ctx.scene;
    let n_light = scene.settings.light_samples as f32;
    let o = offset_origin(p, n, wi);
    let mut sum = Rgb::ZERO;
    for (i, light) in scene.lights.iter().enumerate() {
        if !is_area(light) {
            continue;
        }
        let Some((t, radiance)) = light.hit(o, wi) else {
            continue;
        };
        let w = p_lobe / (p_lobe + n_light * light.pdf(p, wi));
        let v = transmittance_to(ctx, o, wi, t);
        let l = radiance * v * (fv * cos / p_lobe * w);
        sum += l;
        ctx.add_light(i, l);
    }
    sum
}

/// Whether the mirrored ray of a boundary of GGX `roughness` sees the area lights (sphere,
/// rectangle) it meets: exactly where the boundary is smooth (`roughness <= 0`), whose
/// Fresnel reflection is a delta lobe, so it has no highlight ([`boundary_highlights`] is 0)
/// and the mirrored ray is the only way its reflection of an area light is found. A rough
/// boundary's highlight (light and lobe samples) stands for the area lights; its mirrored ray
/// leaves them out, so nothing is counted twice. Both integrators follow this rule.
pub fn mirror_sees_area_lights(roughness: f32) -> bool {
    roughness <= 0.0
}

/// Lambertian reflection at `p` (geometric normal `n`, shading normal `ns`); both are flipped
/// to the side of `wo` by the geometric normal (surfaces are two-sided).
pub fn lambert(ctx: &mut Context, p: Vec3, n: Vec3, ns: Vec3, wo: Vec3, albedo: Rgb) -> Rgb {
    let (n, ns) = if n.dot(wo) < 0.0 { (-n, -ns) } else { (n, ns) };
    direct(ctx, p, n, ns, true, |_| albedo * FRAC_1_PI)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::pcg::Pcg32;
    use crate::scene::parse_scene;
    use crate::stats::Stats;

    /// A glossy sphere under a soft box (rectangle), a small sphere light and a point light,
    /// with `light_samples` light samples.
    fn scene(roughness: f32, light_samples: u32) -> crate::scene::Scene {
        let src = format!(
            "[camera]\nposition = [0, 0, 6]\n[render]\nlight_samples = {light_samples}\n\
             [materials.m]\ntype = \"translucent\"\nsigma_a = [0.1, 0.1, 0.1]\nsigma_s = [1, 1, 1]\n\
             roughness = {roughness}\neta = 1.5\n\
             [[objects]]\ntype = \"sphere\"\ncentre = [0, 0, 0]\nradius = 1.0\nmaterial = \"m\"\n\
             [[lights]]\ntype = \"rect\"\nposition = [0, 2.5, 2.5]\nedge_u = [1.5, 0, 0]\n\
             edge_v = [0, -1.06, 1.06]\nradiance = [4, 4, 4]\n\
             [[lights]]\ntype = \"sphere\"\nposition = [2.5, 0.5, 2.0]\nradius = 0.15\nradiance = [30, 20, 10]\n\
             [[lights]]\ntype = \"point\"\nposition = [-3, 1, 2]\nintensity = [2, 2, 2]\n"
        );
        parse_scene("highlight", &src).unwrap_or_else(|e| panic!("{e}")).scene
    }

    /// Mean and standard error of `samples` independent estimates at one point.
    fn estimate(
        s: &crate::scene::Scene,
        how: HighlightSampling,
        p: Vec3,
        wo: Vec3,
        roughness: f32,
        samples: u32,
    ) -> (Rgb, Rgb) {
        let mut rng = Pcg32::new(11, if how == HighlightSampling::Mis { 1 } else { 2 });
        let mut stats = Stats::default();
        let (mut sum, mut sum2) = (Rgb::ZERO, Rgb::ZERO);
        for _ in 0..samples {
            let ctx = &mut Context::new(s, &mut rng, &mut stats);
            let b = Glossy {
                p,
                n: p,
                ns: p,
                wo,
                roughness,
                eta: 1.5,
            };
            let l = highlights(ctx, &b, how);
            sum += l;
            sum2 += l * l;
        }
        let k = samples as f32;
        let mean = sum / k;
        let var = (sum2 / k - mean * mean) * (k / (k - 1.0));
        (
            mean,
            Rgb::new(var.x.max(0.0).sqrt(), var.y.max(0.0).sqrt(), var.z.max(0.0).sqrt()) / k.sqrt(),
        )
    }

    /// Light and lobe samples combined estimate what light samples alone estimate (within 3
    /// standard errors of the difference, per channel, at points where the soft box's and the
    /// sphere light's reflections fall and where they do not), and where the lobe is narrower
    /// than the soft box, with lower variance.
    #[test]
    fn the_combined_highlight_is_unbiased_and_less_noisy_on_a_soft_box() {
        let samples = 40_000;
        let (mut ratio_sum, mut ratio_n) = (0.0, 0);
        for roughness in [0.08_f32, 0.3] {
            for light_samples in [1, 4] {
                let s = scene(roughness, light_samples);
                // Points on the sphere and views: the soft box's mirror direction, the sphere
                // light's, and a grazing view away from both.
                let rect_c = Vec3::new(0.0, 2.5, 2.5);
                let cases = [
                    (Vec3::new(0.0, 0.45, 0.89).normalize(), Some(rect_c)),
                    (Vec3::new(0.35, 0.1, 0.93).normalize(), Some(Vec3::new(2.5, 0.5, 2.0))),
                    (Vec3::new(-0.6, -0.3, 0.74).normalize(), None),
                ];
                for (p, towards) in cases {
                    let n = p;
                    let wo = match towards {
                        // The view whose mirror direction is the light's centre.
                        Some(c) => {
                            let l = (c - p).normalize();
                            (2.0 * l.dot(n) * n - l).normalize()
                        }
                        None => Vec3::new(0.2, 0.1, 1.0).normalize(),
                    };
                    let (m_mis, se_mis) = estimate(&s, HighlightSampling::Mis, p, wo, roughness, samples);
                    let (m_light, se_light) = estimate(&s, HighlightSampling::LightOnly, p, wo, roughness, samples);
                    for c in 0..3 {
                        let se = (se_mis[c] * se_mis[c] + se_light[c] * se_light[c]).sqrt();
                        assert!(
                            (m_mis[c] - m_light[c]).abs() <= 3.0 * se + 1e-6 * m_light[c].abs(),
                            "roughness {roughness}, N {light_samples}, p {p}: channel {c}: MIS {} +- {}, light only {} +- {}",
                            m_mis[c],
                            se_mis[c],
                            m_light[c],
                            se_light[c]
                        );
                    }
                    if towards == Some(rect_c) && roughness < 0.1 {
                        assert!(m_light.x > 0.01, "the soft box's reflection is seen: {m_light:?}");
                        ratio_sum += se_mis.x / se_light.x;
                        ratio_n += 1;
                    }
                }
            }
        }
        // A lobe narrower than the soft box: the combined estimate is the less noisy one
        // (measured: 0.029 of light sampling's standard error at roughness 0.08).
        let ratio = ratio_sum / ratio_n as f32;
        assert!(ratio < 0.5, "standard error of MIS over light sampling alone: {ratio}");
    }

    /// Without area lights nothing is drawn for the lobe: a scene of delta lights draws the
    /// values it drew before.
    #[test]
    fn delta_lights_alone_draw_no_lobe_sample() {
        let src = "[camera]\nposition = [0, 0, 6]\n[materials.m]\ntype = \"translucent\"\n\
                   sigma_a = [0.1, 0.1, 0.1]\nsigma_s = [1, 1, 1]\nroughness = 0.3\n\
                   [[objects]]\ntype = \"sphere\"\ncentre = [0, 0, 0]\nradius = 1.0\nmaterial = \"m\"\n\
                   [[lights]]\ntype = \"point\"\nposition = [-3, 1, 2]\nintensity = [2, 2, 2]\n";
        let s = parse_scene("delta", src).unwrap().scene;
        let (mut a, mut b) = (Pcg32::new(5, 5), Pcg32::new(5, 5));
        let p = Vec3::Z;
        let run = |rng: &mut Pcg32, how| {
            let mut stats = Stats::default();
            let b = Glossy {
                p,
                n: p,
                ns: p,
                wo: Vec3::Z,
                roughness: 0.3,
                eta: 1.5,
            };
            highlights(&mut Context::new(&s, rng, &mut stats), &b, how)
        };
        let l = run(&mut a, HighlightSampling::Mis);
        let k = run(&mut b, HighlightSampling::LightOnly);
        assert_eq!(l, k);
        assert!(l.max_element() > 0.0);
        assert_eq!(a.next_u32(), b.next_u32());
    }
}
