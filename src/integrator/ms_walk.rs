//! The path the multiple-scattering cache's bake follows from a voxel ([`super::ms_cache`]):
//! the reference's random walk (pbrt-v4's `SimpleVolPathIntegrator` inside one medium), with
//! next-event estimation through the single-scattering light caches where the object has them.
//! World space, scene units; radiance in the medium.
//!
//! From `x` along `w` the path is followed with throughput `beta`:
//! - **Free flight** by delta tracking against the majorant `sigma_t[c] d_max` of the tracked
//!   channel; in a chromatic medium the path tracks one channel `c` chosen uniformly, with
//!   weight `3 e_c` (the reference's hero estimator, [`super::reference`]'s docs say why).
//! - **Boundary from inside**: Fresnel reflection with probability `F` (total internal
//!   reflection included), else the path leaves and ends: light that leaves the object is not
//!   the cache's (the reference's `"connect"` model). A rough refractive boundary samples its
//!   rough BSDF instead ([`super::rough_crossing`]), and its direct light is
//!   [`super::rough_connection`]'s estimate (no MIS; no light caches there).
//! - **Scattering**: `beta *= sigma_s c(y) / (mu P_real)` (the albedo), then the direct light
//!   in-scattered at `y` toward `-dir` for every light, added to that light's sum: through
//!   the object's light cache where it has one (a delta light's `(D, B)` grid, interpolated
//!   in every cell, [`super::light_cache::LightCache::interpolated`]: the cells whose error
//!   bound a view lookup would not trust light only the second and later events here; an
//!   area light's SH grid, phase-convolved), otherwise the shared connection itself, marched
//!   ([`super::light_connection::deliver`]; an area light by one light sample and one phase
//!   sample combined by the balance heuristic, as the reference does: under the exact
//!   connection light sampling alone has an unbounded weight near the boundary, whose rare
//!   large values a cache would freeze into its voxels). Then an HG
//!   direction (weight 1), and Russian roulette from the third event.
//!
//! The light caches' lookups carry their bounded interpolation error into the cache (a
//! second-order effect: they light the second and later events); with `--light-cache off`
//! every connection is computed, unbiased. At a rough boundary the rough connection's one
//! sample per vertex and light is unbiased but noisier than a cache lookup, and a voxel
//! freezes that noise: the fbm sphere of the tests needs about twice the default paths for
//! issue 28's bound there (docs/multiple-scattering-cache.md, "Rough boundaries").

use glam::{Vec2, Vec3};

use super::context::{light_u, Context};
use super::fast::CachedLight;
use super::light_connection::{deliver, Delivery, Marched};
use super::light_groups::LightGroups;
use super::reference::{phase_sampled_lights, PathState};
use super::rough_connection::{in_scattered, rough_for};
use super::rough_crossing::sample_crossing;
use super::shading::boundary_normal;
use crate::field::ScalarField;
use crate::geometry::ray::offset_origin;
use crate::geometry::Ray;
use crate::medium::fresnel::{fr_dielectric, reflect};
use crate::medium::phase::{hg, sample_hg};
use crate::medium::rough_dielectric::RoughDielectric;
use crate::medium::Medium;
use crate::spectrum::Rgb;

/// Scattering events before Russian roulette starts (as the reference's).
const RR_START: u32 = 3;
/// Events after which a path is abandoned (a bound on rounding loops; never reached by a
/// path of finite optical depth in practice).
const MAX_EVENTS: u32 = 100_000;

/// What one walk needs of its object: the medium and its concrete density field, the march
/// cut, the object's light caches (one entry per light, empty without caches) and origin.
pub struct Walk<'a, D> {
    /// Object index.
    pub object: usize,
    /// Its medium.
    pub m: &'a Medium,
    /// The medium's density field, concrete.
    pub density: &'a D,
    /// The march cut of computed connections.
    pub cut: f32,
    /// The object's light caches, per light (empty: none).
    pub caches: &'a [Option<CachedLight>],
}

impl<D: ScalarField> Walk<'_, D> {
    /// Follows one path from `x` along unit `w` and adds each light's scattered radiance
    /// arriving at `x` from `w` to `sums[light]` (the estimate of `L_ind(x, w)` per light).
    pub fn trace(&self, ctx: &mut Context, x: Vec3, w: Vec3, sums: &mut [Rgb]) {
        let scene = ctx.scene;
        let m = self.m;
        let shape = scene.objects()[self.object].shape();
        let frame = shape.field_frame();
        let origin = shape.object_origin();
        let sigma_t = m.sigma_t();
        let mut beta = Rgb::ONE;
        let mut track = 0;
        if !(sigma_t.x == sigma_t.y && sigma_t.y == sigma_t.z) {
            track = ((ctx.rng.next_f32() * 3.0) as usize).min(2);
            let mut b = Rgb::ZERO;
            b[track] = 3.0;
            beta = b;
        }
        let d_max = m.density().max_value();
        let mu = sigma_t[track] * d_max;
        if mu <= 0.0 {
            return;
        }
        let (mut start, mut dir) = (offset_origin(x, w, w), w);
        let mut scatters = 0u32;
        let mut reflections = 0u32;
        for _ in 0..MAX_EVENTS {
            let ray = Ray::new(start, dir);
            let Some(exit) = shape.intersect(&ray, 0.0, f32::INFINITY) else {
                return;
            };
            // Delta tracking to the first real collision before the boundary.
            let mut t = 0.0f32;
            let collision = loop {
                t -= (1.0 - ctx.rng.next_f32()).ln() / mu;
                if t >= exit.t {
                    break None;
                }
                let y = ray.at(t);
                let d = self.density.eval(frame.point(y));
                if ctx.rng.next_f32() * d_max < d {
                    break Some(y);
                }
            };
            let Some(y) = collision else {
                // At the boundary from inside: reflect by Fresnel, or leave and end.
                let (q, n_out) = (ray.at(exit.t), exit.n.normalize());
                if scatters == 0 {
                    reflections += 1;
                    if reflections > scene.settings.max_depth {
                        return;
                    }
                }
                let rough = RoughDielectric::of(m);
                if rough.is_rough() {
                    // The rough BSDF's reflection, or the path leaves (`rough_crossing`).
                    let uc = ctx.rng.next_f32();
                    match sample_crossing(ctx, rough, dir, n_out, exit.ns.normalize(), uc) {
                        Some((w, weight, true)) => {
                            beta *= weight;
                            dir = w.normalize();
                            start = offset_origin(q, n_out, dir);
                            continue;
                        }
                        _ => return,
                    }
                }
                let e = boundary_normal(dir, -n_out, -exit.ns.normalize(), 1.0 / m.eta());
                if ctx.rng.next_f32() >= fr_dielectric(-dir.dot(e), 1.0 / m.eta()) {
                    return;
                }
                dir = reflect(dir, e).normalize();
                start = offset_origin(q, n_out, dir);
                continue;
            };
            // A real collision: the collision estimator's weight sigma_s c / sigma_t is the
            // albedo (per channel, for the tracked channel's free flight).
            scatters += 1;
            let sigma_s = m.sigma_s() * m.colour().eval(frame.point(y));
            beta *= sigma_s / sigma_t[track];
            let wo = -dir;
            let mut marched_area = false;
            for (i, sum) in sums.iter_mut().enumerate() {
                *sum += beta * self.direct(ctx, i, y, wo, origin);
                marched_area |= !scene.lights[i].is_delta() && self.cache(i).is_none();
            }
            if marched_area {
                self.phase_sampled(ctx, y, wo, beta, sums);
            }
            if scatters >= RR_START {
                let q = beta.max_element().min(1.0);
                if ctx.rng.next_f32() >= q {
                    return;
                }
                beta /= q;
            }
            let (wi, pdf) = sample_hg(wo, m.g(), ctx.rng.next_vec2());
            if pdf <= 0.0 {
                return;
            }
            beta *= hg(wo.dot(wi), m.g()) / pdf;
            (start, dir) = (y, wi.normalize());
        }
    }

    /// The cache of light `light` over the walk's object, if any.
    fn cache(&self, light: usize) -> Option<&CachedLight> {
        self.caches.get(light).and_then(Option::as_ref)
    }

    /// The phase-sampled half of the MIS for the marched area lights at `y` (the reference's
    /// [`super::reference::phase_sampled_lights`], exact through the boundary), each light's part
    /// added to `sums` times `beta`; the cached lights' parts are dropped (their caches hold
    /// their whole in-scattered light).
    fn phase_sampled(&self, ctx: &mut Context, y: Vec3, wo: Vec3, beta: Rgb, sums: &mut [Rgb]) {
        let scene = ctx.scene;
        let (wi, pdf) = sample_hg(wo, self.m.g(), ctx.rng.next_vec2());
        if pdf <= 0.0 {
            return;
        }
        let mut groups = LightGroups::new(sums.len());
        let mut st = PathState::new(u32::MAX);
        {
            let mut c = Context::new(scene, ctx.rng, ctx.stats);
            c.groups = Some(&mut groups);
            let weight = Rgb::splat(hg(wo.dot(wi), self.m.g()) / pdf);
            phase_sampled_lights(&mut c, self.object, self.m, y, wi.normalize(), pdf, weight, &mut st);
        }
        for (i, sum) in sums.iter_mut().enumerate() {
            if !scene.lights[i].is_delta() && self.cache(i).is_none() {
                *sum += beta * groups.lights[i];
            }
        }
    }

    /// Light `light`'s direct radiance in-scattered at `y` toward `wo`, `int p L_d`: its cache
    /// where there is one, else the computed connection (module docs); a marched area light's
    /// light samples take the balance heuristic's weight against [`Self::phase_sampled`].
    fn direct(&self, ctx: &mut Context, light: usize, y: Vec3, wo: Vec3, origin: Vec3) -> Rgb {
        let m = self.m;
        let l = &ctx.scene.lights[light];
        let mut inside = Marched {
            density: self.density,
            cut: self.cut,
            evals: 0,
            offset: None,
        };
        let phase = |d: Delivery| {
            d.iter()
                .map(|(wi, e, _)| e * hg(wo.dot(wi), m.g()))
                .fold(Rgb::ZERO, |a, b| a + b)
        };
        match self.caches.get(light).and_then(Option::as_ref) {
            Some(CachedLight::Sh(sh)) => sh.in_scattered(y - origin, wo, m.g(), m.sigma_t()),
            Some(CachedLight::Delta(c)) => {
                let Some(ls) = l.sample(y, Vec2::ZERO) else {
                    return Rgb::ZERO;
                };
                phase(c.interpolated(m, origin, y, &ls))
            }
            None => {
                let u = light_u(ctx, l);
                let Some(ls) = l.sample(y, u) else {
                    return Rgb::ZERO;
                };
                if rough_for(ctx.scene, self.object, m) {
                    // The rough connection, phase included, no MIS (module docs).
                    return in_scattered(ctx, self.object, m, y, wo, l, &ls, u, &mut inside);
                }
                let d = deliver(ctx, self.object, m, y, l, &ls, u, &mut inside);
                if l.is_delta() {
                    return phase(d);
                }
                // Each path weighted by its own density `p J` against the phase's.
                let p_light = l.pdf(y, ls.wi);
                d.iter()
                    .map(|(wi, e, j)| {
                        let ph = hg(wo.dot(wi), m.g());
                        e * (ph * (p_light * j / (p_light * j + ph)))
                    })
                    .fold(Rgb::ZERO, |a, b| a + b)
            }
        }
    }
}
