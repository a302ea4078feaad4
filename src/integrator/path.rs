//! The camera-path driver of the single-scattering integrator.
//!
//! A camera ray that hits a translucent object splits deterministically at the boundary: the
//! Fresnel-reflected part (highlights from lights, plus the mirrored scene while depth allows;
//! on a smooth boundary the mirrored scene includes the area lights, which have no highlight
//! there: [`super::surface::mirror_sees_area_lights`])
//! and the transmitted part `1 - F`, which refracts (Snell) and is marched to its exact exit
//! ([`super::single_scatter`]). At the exit the unscattered remainder either reflects back
//! inside (total internal reflection, or with probability `F`) or refracts out and continues
//! through the scene, so objects behind a thin translucent object show through it. Choosing
//! between the two with probability `F` keeps one path per sample and is unbiased.
//!
//! At a rough refractive boundary (`roughness > 0`, `eta != 1`) the transmitted part refracts
//! about a sampled microfacet normal and the exit samples the whole rough BSDF
//! ([`super::rough_crossing`]); the reflected part keeps the smooth split.
//!
//! Where the material asks for the dipole, the entry point also emits the diffuse multiple
//! scattering `F_t(eta, w_o) / pi * M(x_o)` from the scene's irradiance cloud
//! ([`super::dipole_points`]) into the `multiple` layer; it consumes no random numbers.
//!
//! Fresnel, Snell, the mirror direction and the highlight use the hit's shading normal, or the
//! geometric one where the shading normal would send the event across the geometric surface
//! ([`super::shading::boundary_normal`]); entering/leaving and ray offsets use the geometric
//! normal only.
//!
//! Light groups ([`super::light_groups`]): every leaf term (background, direct light,
//! highlights, single scattering, the dipole) also goes to its light's group through the
//! context; the factors applied to a recursive call's result (Fresnel `F`, the exit factor,
//! the view transmittance, `eta^2`) scale the groups' path weight around that call.

use glam::Vec3;

use super::context::Context;
use super::fast::FastIntegrator;
use super::layers::Layers;
use super::rough_crossing::{camera_transmission, sample_crossing};
use super::shading::boundary_normal;
use super::single_scatter::{single_scatter, ViewSegment};
use super::surface::{boundary_highlights, lambert, mirror_sees_area_lights};
use crate::geometry::ray::offset_origin;
use crate::geometry::Ray;
use crate::light::nearest_emitter;
use crate::medium::fresnel::{fr_dielectric, reflect, refract};
use crate::medium::rough_dielectric::RoughDielectric;
use crate::medium::Material;
use crate::sampling::Dim;
use crate::spectrum::Rgb;
use crate::with_fields;

/// Radiance along the camera ray `ray` by layer. `depth` counts boundary events so far (0
/// for a camera ray, which sees the area lights it meets).
pub fn trace(ctx: &mut Context, fast: &FastIntegrator, ray: &Ray, depth: u32) -> Layers {
    trace_ray(ctx, fast, ray, depth, depth == 0)
}

/// [`trace`] with `sees_lights`: whether an area light (sphere, rectangle) that `ray` meets
/// before any object is seen. True for camera rays and for the mirrored rays of smooth
/// boundaries ([`mirror_sees_area_lights`]), whose Fresnel reflection is a delta lobe that
/// light sampling cannot find; false for the mirrored rays of rough boundaries (their GGX
/// highlight samples the light, and seeing it as well would count it twice) and for rays
/// leaving a medium (light reaches the inside through the light connection).
fn trace_ray(ctx: &mut Context, fast: &FastIntegrator, ray: &Ray, depth: u32, sees_lights: bool) -> Layers {
    let scene = ctx.scene;
    let hit = scene.intersect(ray, 0.0, f32::INFINITY);
    // An area light met before any object is seen (the `other` layer, the light's group;
    // through a mirror the caller moves it to `surface` with its Fresnel factor).
    if sees_lights {
        let t_max = hit.as_ref().map_or(f32::INFINITY, |h| h.surface.t);
        if let Some((i, _, l)) = nearest_emitter(&scene.lights, ray.o, ray.d, t_max) {
            ctx.add_light(i, l);
            return Layers {
                other: l,
                ..Default::default()
            };
        }
    }
    let Some(hit) = hit else {
        // The background, or the environment light seen (its `background` group): camera
        // rays, the boundary's mirrored rays and rays leaving a medium alike.
        let bg = scene.background(ray.d);
        ctx.add_unlit(bg);
        return Layers {
            other: bg,
            ..Default::default()
        };
    };
    let p = ray.at(hit.surface.t);
    let (n, ns) = (hit.surface.n, hit.surface.ns);
    let wo = -ray.d;
    let obj = &scene.objects()[hit.object];
    let Some(m) = obj.medium() else {
        let Material::Diffuse { albedo } = scene.material_of(hit.object) else {
            unreachable!("an object without a medium has an opaque material")
        };
        return Layers {
            other: lambert(ctx, p, n, ns, wo, *albedo),
            ..Default::default()
        };
    };
    if ray.d.dot(n) >= 0.0 {
        // Leaving a medium we did not enter (overlapping objects): pass through.
        if depth >= scene.settings.max_depth {
            return Layers::default();
        }
        return trace_ray(
            ctx,
            fast,
            &Ray::new(offset_origin(p, n, ray.d), ray.d),
            depth + 1,
            false,
        );
    }
    let e = boundary_normal(ray.d, n, ns, m.eta());
    let f = fr_dielectric(wo.dot(e), m.eta());
    let mut out = Layers {
        surface: boundary_highlights(ctx, p, n, e, wo, m.roughness(), m.eta()),
        ..Default::default()
    };
    // Diffuse multiple scattering leaving here: F_t(w_o) / pi * sum Rd E A (the dipole), or
    // the tabulated profile's measured exit distribution in place of F_t(w_o) / pi.
    if let Some(cloud) = fast.dipole(hit.object) {
        let cos_o = wo.dot(e);
        out.multiple = cloud.radiance(p, 1.0 - f, cos_o);
        cloud.add_light_groups(ctx, p, 1.0 - f, cos_o);
    }
    if depth >= scene.settings.max_depth {
        return out;
    }
    if f > 0.0 {
        let r = Ray::new(offset_origin(p, n, n), reflect(ray.d, e));
        let w = ctx.scale_weight(Rgb::splat(f));
        let sees_lights = mirror_sees_area_lights(m.roughness());
        out.surface += trace_ray(ctx, fast, &r, depth + 1, sees_lights).combined() * f;
        ctx.set_weight(w);
    }
    if let Some(wt) = refract(ray.d, e, m.eta()) {
        // Radiance leaving the medium toward the camera: Fresnel transmittance and the
        // 1 / eta^2 of radiance crossing into the lower index (pbrt-v4 `DielectricBxDF`
        // in radiance mode). Light from delta sources entered as irradiance, without the
        // eta^2 gain, so this factor does not cancel. A rough boundary refracts about a
        // sampled microfacet normal, weight `(1 - F(wo.h)) G / G1 / eta^2` instead
        // ([`super::rough_crossing`]).
        let rough = RoughDielectric::of(m);
        let (wt, exit_factor) = if rough.is_rough() {
            match camera_transmission(ctx, rough, ray.d, n, e) {
                Some(t) => t,
                None => return out,
            }
        } else {
            (wt, (1.0 - f) / (m.eta() * m.eta()))
        };
        let w = ctx.scale_weight(Rgb::splat(exit_factor));
        out += trace_inside(ctx, fast, hit.object, p, n, wt, depth + 1) * Rgb::splat(exit_factor);
        ctx.set_weight(w);
    }
    out
}

/// Radiance toward the boundary point `p` (geometric normal `n`, either orientation: it only
/// offsets the start) from inside object `object`, along the inside direction `wt`.
fn trace_inside(
    ctx: &mut Context,
    fast: &FastIntegrator,
    object: usize,
    p: Vec3,
    n: Vec3,
    wt: Vec3,
    depth: u32,
) -> Layers {
    let scene = ctx.scene;
    let obj = &scene.objects()[object];
    let Some(m) = obj.medium() else {
        return Layers::default();
    };
    let start = offset_origin(p, n, wt);
    let inside = Ray::new(start, wt);
    let Some(exit) = obj.shape().intersect(&inside, 0.0, f32::INFINITY) else {
        return Layers::default();
    };
    ctx.stats.shaded_points += 1;
    let seg = ViewSegment {
        object,
        start,
        dir: wt,
        length: exit.t,
    };
    let caches = fast.light_caches(object);
    let ms = fast.ms_cache(object);
    let ss = with_fields!(m.density(), m.colour(), |d, c| single_scatter(
        ctx, m, d, c, &seg, caches, ms
    ));
    let mut out = Layers {
        single: ss.radiance,
        multiple: ss.multiple,
        ..Default::default()
    };
    let t = ss.transmittance;
    if depth >= scene.settings.max_depth || t.max_element() < scene.settings.min_transmittance {
        return out;
    }
    let q = inside.at(exit.t);
    let n_out = exit.n;
    // The incident side of the exit is the inside: normals pointing in.
    let e = boundary_normal(wt, -n_out, -exit.ns, 1.0 / m.eta());
    let f = fr_dielectric(-wt.dot(e), 1.0 / m.eta());
    let w = ctx.scale_weight(t);
    let rough = RoughDielectric::of(m);
    let continued = if rough.is_rough() {
        // The rough BSDF's reflection or transmission (its weight holds the eta^2 gain).
        let uc = ctx.get1d(Dim::ExitChoice);
        match sample_crossing(ctx, rough, wt, n_out, exit.ns, uc) {
            Some((w, weight, reflected)) => {
                let before = ctx.scale_weight(Rgb::splat(weight));
                let l = if reflected {
                    trace_inside(ctx, fast, object, q, -n_out, w, depth + 1)
                } else {
                    trace(ctx, fast, &Ray::new(offset_origin(q, n_out, w), w), depth + 1)
                };
                ctx.set_weight(before);
                l * Rgb::splat(weight)
            }
            None => Layers::default(),
        }
    } else if ctx.get1d(Dim::ExitChoice) < f {
        trace_inside(ctx, fast, object, q, -n_out, reflect(wt, e), depth + 1)
    } else {
        match refract(wt, e, 1.0 / m.eta()) {
            // Radiance from the scene behind enters the medium: it gains eta^2.
            Some(w) => {
                let gain = m.eta() * m.eta();
                let before = ctx.scale_weight(Rgb::splat(gain));
                let l = trace(ctx, fast, &Ray::new(offset_origin(q, n_out, w), w), depth + 1) * Rgb::splat(gain);
                ctx.set_weight(before);
                l
            }
            None => Layers::default(),
        }
    };
    ctx.set_weight(w);
    out += continued * t;
    out
}
