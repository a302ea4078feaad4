//! The brute-force Monte Carlo reference: a volumetric path tracer that checks the fast paths.
//!
//! In the spirit of pbrt-v4's `SimpleVolPathIntegrator`: simple rather than fast, so that it is
//! obviously correct. A camera path is followed through the scene with throughput `beta`:
//! - **Boundary.** At a translucent boundary the path reflects with probability `F` (Fresnel,
//!   [`fr_dielectric`]) and refracts otherwise, entering and leaving alike; the estimator
//!   weight `F / P` is 1. Fresnel, reflection and refraction use the shading normal where
//!   [`super::shading::boundary_normal`] allows it, and shadow rays' exit cosine
//!   [`super::shading::crossing_cos`], exactly as the fast path does on smooth meshes. Highlights and opaque surfaces use the fast path's
//!   [`super::surface`] functions, so the `surface` and `other` layers mean the same thing.
//!   A rough refractive boundary (`roughness > 0`, `eta != 1`) is crossed by its rough
//!   dielectric BSDF instead ([`super::rough_crossing`]): from outside the refraction (chosen
//!   with the smooth `1 - F`, which the weight divides out) goes through a sampled microfacet
//!   normal, from inside the whole BSDF is sampled; light reaches a scattering point behind it
//!   by [`super::rough_connection`] (no MIS with the phase-sampled half there).
//!   The camera ray, and the path reflected off a smooth boundary (roughness 0, which has no
//!   highlight), see the area lights they meet; after a rough boundary's reflection the
//!   highlight stands for them ([`super::surface::mirror_sees_area_lights`]).
//! - **Free flight** by delta tracking (Woodcock; pbrt-v4 `SampleT_maj`, eq. 14.3 of pbrt 4th
//!   ed.) against the majorant `mu = sigma_t[c] d_max` of the tracked channel `c` (see RGB).
//!   A tentative collision at density `d` is real with probability `d / d_max`, otherwise
//!   null. `d_max` is local by default: the density's majorant grid (a grid's per-cell bounds
//!   over the trilinear support, walked by a 3D DDA where its cells save enough collisions,
//!   else its global bound; one global bound for procedural fields), [`Tracking::MajorantGrid`]; [`Tracking::Global`] keeps the seed's one global
//!   `DensityField::max_value()`. Both live in [`super::tracking`], whose docs give them.
//! - **RGB.** Distances are sampled for one channel. In a medium whose `sigma_t` is grey that
//!   is every channel at once and `beta` stays RGB. Otherwise the path picks a *hero* channel
//!   `c` uniformly on first entering such a medium and continues as a scalar path of channel
//!   `c` with weight `3 e_c` (one-sample estimator of the three channels). The alternative of
//!   sampling with the max-channel majorant and weighting every channel by its null/real
//!   collision ratio is unbiased too, but its weights are products of ratios that grow without
//!   bound in chromatic media (ketchup's `sigma_t` spans a factor 6); the hero path's weight
//!   never exceeds 3.
//! - **Scattering.** At a real collision `beta *= sigma_s(x) / (mu P_real)` (= the albedo),
//!   next-event estimation to every light ([`light_at`], `"connect"` only), then a new direction
//!   from [`sample_hg`] with weight `p / pdf` (= 1). Russian roulette from the [`RR_START`]-th event.
//!
//! **Two light models** (`[render] reference_lights`, [`crate::scene::reference_lights`]).
//! `"hit"` makes no light connection from any medium: a scattered path refracts out and counts
//! the area or environment light it hits (`reference_hit.rs`, whose docs give the rules), so it
//! is exact through any boundary and checks the connection below. `"connect"`, the default:
//! next-event estimation is the single-scattering integrator's light
//! connection itself ([`super::light_connection`]): a straight shadow ray to the light, its
//! optical depth inside the medium (here by residual ratio tracking over the majorant grid,
//! [`ResidualRatioTracking`], or under [`Tracking::Global`] plain ratio tracking,
//! [`RatioTracking`]: unbiased both, instead of the stratified march), scaled by the `light_path` refracted-distance factor, Fresnel
//! transmittance `1 - F_r` at the exit, [`super::visibility::transmittance_to`] beyond the
//! exit, the light's irradiance (`I / r^2`) and HG. That is the renderer's
//! straight-shadow-ray light model, exact for `eta = 1`; the reference therefore checks the
//! march and the dipole, not a different light model. Radiance crossing a boundary is scaled
//! by `eta^2` entering and `1 / eta^2` leaving the medium (camera paths carry radiance; light
//! from delta sources enters as irradiance and has no such factor). In `"connect"` a path that
//! has scattered and refracts out of its medium ends: light enters media only through
//! next-event estimation (delta lights cannot be hit, and light scattered from one object into
//! another is outside the model).
//!
//! **Layers** (the same meaning as the fast path's, see `docs/layers.md`): highlights on
//! translucent boundaries and anything seen through a Fresnel reflection off one go to
//! `surface`; otherwise light after `1` scattering event goes to `single`, after `>= 2` to
//! `multiple`, and unscattered light (opaque surfaces' direct light, the background) to
//! `other`. **Light groups**: each term also goes to its light's group (or the unlit
//! background) with the throughput `beta` as the path weight ([`super::light_groups`]).
//! `max_scatter` limits scattering events (1: the single-scattering integrator's quantity):
//! in `"connect"` the path ends at its last event (after the event's light connection); in
//! `"hit"` it goes on from there without scattering, through the medium with the
//! transmittance to the boundary as weight ([`RatioTracking`]), by Fresnel choices at
//! boundaries, until it leaves and hits a light or ends. `settings.max_depth` limits boundary
//! events before the first scattering event, as in the fast path; after it, paths end by
//! roulette, by the transmittance's roulette or by leaving.
//!
//! **Estimators** ([`Tracking`]): [`trace`], [`walk_medium`] (through [`PathState::new`]) and
//! [`light_at`] use the default, the majorant grid; [`trace_with`], the `tracking` field of
//! [`PathState`] and [`light_at_with`] choose the seed's global majorant instead, which
//! `tests/integration/reference_tracking.rs` and `benches/reference.rs` compare against.
//! The hero-channel estimator is kept for chromatic media (issue 28's spectral MIS over
//! channels, Mitsuba 3's `volpathmis`, is not done).
//!
//! Sample values: the boundary choices, the hero channel, the HG directions and the roulette
//! take rows of the sampler's dimension table ([`crate::sampling::dimensions`]; a row's
//! k-th use in a path is its k-th stream); delta and ratio tracking draw a variable number of
//! values per flight and take them from the per-pixel [`crate::sampling::Pcg32`].

use glam::Vec3;

use super::context::{light_u, Context};
use super::layers::Layers;
use super::light_connection::{deliver, exact_area_pdf, is_exact, light_through_boundary, InsideTransmittance};
use super::reference_hit::light_side;
use super::refracted_path::{exit_along, spread_at, Target};
use super::rough_connection::{in_scattered, rough_for};
use super::rough_crossing::{camera_transmission, sample_crossing};
use super::shading::boundary_normal;
use super::surface::{boundary_highlights, lambert, mirror_sees_area_lights};
use super::tracking::{delta_tracking, majorants_of};
pub use super::tracking::{RatioTracking, ResidualRatioTracking, Tracking};
use super::visibility::transmittance_to;
use crate::geometry::ray::offset_origin;
use crate::geometry::Ray;
use crate::light::{nearest_emitter, LightSample};
use crate::medium::fresnel::{fr_dielectric, reflect, refract};
use crate::medium::phase::{hg, sample_hg};
use crate::medium::rough_dielectric::RoughDielectric;
use crate::medium::{Material, Medium};
use crate::sampling::Dim;
use crate::scene::ReferenceLights;
use crate::spectrum::Rgb;

/// Scattering events before Russian roulette starts.
pub const RR_START: u32 = 3;
/// Hard cap on events (collisions and boundary hits) of one path in one medium visit: a guard
/// against endless loops (a path trapped by total internal reflection in a non-scattering
/// medium), far beyond any path that roulette and absorption leave alive.
const MAX_EVENTS: u32 = 1_000_000;

/// The state of one camera path.
#[derive(Clone, Debug)]
pub struct PathState {
    /// Throughput per channel.
    pub beta: Rgb,
    /// The tracked channel once the path has entered a medium with chromatic `sigma_t`.
    pub hero: Option<usize>,
    /// Scattering events so far.
    pub scatters: u32,
    /// Boundary events before the first scattering event.
    pub depth: u32,
    /// True once the path has reflected off a translucent boundary from outside.
    pub reflected: bool,
    /// Scattering events allowed: the path ends after this many (`"connect"`), or goes on
    /// without scattering again (`"hit"`).
    pub max_scatter: u32,
    /// Boundary events outside media after the first scattering event (hit mode).
    pub light_side_events: u32,
    /// Accumulated radiance.
    pub out: Layers,
    /// The free-flight and transmittance estimators ([`Tracking`]; [`PathState::new`] takes
    /// the default, the majorant grid).
    pub tracking: Tracking,
}

impl PathState {
    /// A fresh path with unit throughput.
    pub fn new(max_scatter: u32) -> Self {
        PathState {
            beta: Rgb::ONE,
            hero: None,
            scatters: 0,
            depth: 0,
            reflected: false,
            max_scatter,
            light_side_events: 0,
            out: Layers::default(),
            tracking: Tracking::default(),
        }
    }

    /// Adds highlight radiance `l` (throughput already applied): always `surface`.
    fn add_surface(&mut self, l: Rgb) {
        self.out.surface += l;
    }

    /// Adds radiance `l` (throughput already applied) to its layer.
    pub(super) fn add(&mut self, l: Rgb) {
        if self.reflected {
            self.out.surface += l;
        } else {
            match self.scatters {
                0 => self.out.other += l,
                1 => self.out.single += l,
                _ => self.out.multiple += l,
            }
        }
    }
}

/// Radiance along the camera ray `ray` by layer, with at most `max_scatter` scattering events.
pub fn trace(ctx: &mut Context, ray: &Ray, max_scatter: u32) -> Layers {
    trace_with(ctx, ray, max_scatter, Tracking::default())
}

/// [`trace`] with the estimators `tracking` (the old ones, [`Tracking::Global`], for checks
/// and benchmarks).
pub fn trace_with(ctx: &mut Context, ray: &Ray, max_scatter: u32, tracking: Tracking) -> Layers {
    let scene = ctx.scene;
    let mut st = PathState::new(max_scatter);
    st.tracking = tracking;
    let mut ray = *ray;
    // Whether the ray sees the area lights it meets, as in the fast path (`path.rs`): the
    // camera ray and a smooth boundary's mirrored ray do; after a rough boundary's reflection
    // its GGX highlight stands for them ([`mirror_sees_area_lights`]), and other boundary
    // events end seeing them.
    let mut sees_lights = true;
    loop {
        // The light groups' path weight is the throughput.
        ctx.set_weight(st.beta);
        let hit = scene.intersect(&ray, 0.0, f32::INFINITY);
        // An area light met before any object is seen (`surface` once reflected).
        if sees_lights {
            let t_max = hit.as_ref().map_or(f32::INFINITY, |h| h.surface.t);
            if let Some((i, _, l)) = nearest_emitter(&scene.lights, ray.o, ray.d, t_max) {
                ctx.add_light(i, l);
                st.add(st.beta * l);
                return st.out;
            }
        }
        let Some(hit) = hit else {
            // The background, or the environment light seen (its `background` group).
            let bg = scene.background(ray.d);
            ctx.add_unlit(bg);
            st.add(st.beta * bg);
            return st.out;
        };
        let (p, n, wo) = (ray.at(hit.surface.t), hit.surface.n, -ray.d);
        let Some(m) = scene.objects()[hit.object].medium() else {
            let Material::Diffuse { albedo } = scene.material_of(hit.object) else {
                unreachable!("an object without a medium has an opaque material")
            };
            st.add(st.beta * lambert(ctx, p, n, hit.surface.ns, wo, *albedo));
            return st.out;
        };
        let entering = ray.d.dot(n) < 0.0;
        if entering {
            let highlights = boundary_highlights(ctx, p, n, hit.surface.ns, wo, m.roughness(), m.eta());
            st.add_surface(st.beta * highlights);
        }
        if st.depth >= scene.settings.max_depth {
            return st.out;
        }
        st.depth += 1;
        sees_lights = false;
        if !entering {
            // Leaving a medium we did not enter (overlapping objects): pass through.
            ray = Ray::new(offset_origin(p, n, ray.d), ray.d);
            continue;
        }
        // Fresnel, reflection and refraction about the shading normal where it is safe, as
        // in the fast path (`shading::boundary_normal`); offsets use the geometric normal.
        let e = boundary_normal(ray.d, n, hit.surface.ns, m.eta());
        let wt = refract(ray.d, e, m.eta());
        if wt.is_none() || ctx.get1d(Dim::Boundary) < fr_dielectric(wo.dot(e), m.eta()) {
            st.reflected = true;
            sees_lights = mirror_sees_area_lights(m.roughness());
            let r = reflect(ray.d, e);
            ray = Ray::new(offset_origin(p, n, r), r);
            continue;
        }
        let mut wt = wt.expect("checked above");
        let rough = RoughDielectric::of(m);
        if rough.is_rough() {
            // The rough BTDF's transmission, chosen with the smooth `1 - F` (its `1 / eta^2` is
            // in the weight, `rough_crossing`).
            let f_s = fr_dielectric(wo.dot(e), m.eta());
            let Some((w, weight)) = camera_transmission(ctx, rough, ray.d, n, e) else {
                return st.out;
            };
            wt = w;
            st.beta *= weight / (1.0 - f_s);
        } else {
            // Radiance leaving the medium toward the camera loses 1 / eta^2 (see `path.rs`).
            st.beta /= m.eta() * m.eta();
        }
        match walk_medium(ctx, hit.object, m, p, n, wt, &mut st) {
            Some(out) if st.scatters == 0 => ray = out,
            Some(out) if scene.settings.reference_lights == ReferenceLights::Hit => {
                light_side(ctx, out, &mut st);
                return st.out;
            }
            _ => return st.out,
        }
    }
}

/// Follows a path that has just refracted into object `object` (medium `m`) at boundary point
/// `p` (outward normal `n`) along `dir`, until it leaves or ends. Returns the ray that leaves
/// (scattered or not: the caller decides); `None` when the path ended inside.
pub fn walk_medium(
    ctx: &mut Context,
    object: usize,
    m: &Medium,
    p: Vec3,
    n: Vec3,
    dir: Vec3,
    st: &mut PathState,
) -> Option<Ray> {
    let scene = ctx.scene;
    let sigma_t = m.sigma_t();
    let grey = sigma_t.x == sigma_t.y && sigma_t.y == sigma_t.z;
    if st.hero.is_none() && !grey {
        let c = ((ctx.get1d(Dim::Hero) * 3.0) as usize).min(2);
        let mut b = Rgb::ZERO;
        b[c] = 3.0 * st.beta[c];
        st.beta = b;
        st.hero = Some(c);
    }
    let sigma_track = sigma_t[st.hero.unwrap_or(0)];
    let majorants = majorants_of(m, st.tracking, sigma_track);
    let shape = scene.objects()[object].shape();
    let frame = shape.field_frame();
    let (mut start, mut dir) = (offset_origin(p, n, dir), dir);
    ctx.stats.shaded_points += 1;
    let hit_mode = scene.settings.reference_lights == ReferenceLights::Hit;
    for _ in 0..MAX_EVENTS {
        let ray = Ray::new(start, dir);
        let exit = shape.intersect(&ray, 0.0, f32::INFINITY)?;
        let collision = if st.scatters >= st.max_scatter {
            // Hit mode past its last scattering event: through the medium without scattering,
            // weighted by the transmittance to the boundary (ratio tracking, unbiased).
            st.beta *= inside_transmittance(ctx, st.tracking, m, frame, start, dir, exit.t);
            if st.beta.max_element() <= 0.0 {
                return None;
            }
            None
        } else {
            delta_tracking(ctx, m, frame, &ray, exit.t, sigma_track, majorants.as_deref())
        };
        let Some((x, inv_pdf)) = collision else {
            // At the boundary from inside.
            // Long paths renormalise directions: a rounding error in a unit vector compounds
            // over hundreds of bounces and moves exit points off the surface.
            let (q, n_out) = (ray.at(exit.t), exit.n.normalize());
            if st.scatters == 0 {
                if st.depth >= scene.settings.max_depth {
                    return None;
                }
                st.depth += 1;
            }
            let rough = RoughDielectric::of(m);
            if rough.is_rough() {
                let uc = ctx.get1d(Dim::Boundary);
                let (w, weight, reflected) = sample_crossing(ctx, rough, dir, n_out, exit.ns.normalize(), uc)?;
                st.beta *= weight;
                if reflected {
                    dir = w.normalize();
                    start = offset_origin(q, n_out, dir);
                    continue;
                }
                // The weight holds the eta^2 of radiance entering the medium from the scene.
                return Some(Ray::new(offset_origin(q, n_out, w), w));
            }
            // The incident side is the inside: normals pointing in.
            let e = boundary_normal(dir, -n_out, -exit.ns.normalize(), 1.0 / m.eta());
            if ctx.get1d(Dim::Boundary) < fr_dielectric(-dir.dot(e), 1.0 / m.eta()) {
                dir = reflect(dir, e).normalize();
                start = offset_origin(q, n_out, dir);
                continue;
            }
            let w = refract(dir, e, 1.0 / m.eta())?;
            // Radiance entering the medium from the scene gains eta^2.
            st.beta *= m.eta() * m.eta();
            return Some(Ray::new(offset_origin(q, n_out, w), w));
        };
        // Real collision: the estimator sigma_s(x) / (mu P_real) per channel.
        st.scatters += 1;
        let sigma_s = m.sigma_s() * m.colour().eval(frame.point(x));
        st.beta *= sigma_s * inv_pdf;
        ctx.set_weight(st.beta);
        let wo = -dir;
        // Area lights: light sampling here, MIS-weighted against the phase-sampled direction
        // below (also drawn at the last event, where only its light hits count). In hit mode
        // no light is sampled here: the path finds lights by hitting them.
        let area = !hit_mode && scene.lights.iter().any(|l| !l.is_delta());
        if !hit_mode {
            let l = light_at_with(ctx, object, m, x, wo, area, st.tracking);
            st.add(st.beta * l);
        }
        if st.scatters >= st.max_scatter && !hit_mode {
            if area {
                let (wi, pdf) = sample_hg(wo, m.g(), ctx.get2d(Dim::Direction));
                if pdf > 0.0 {
                    let beta = st.beta * (hg(wo.dot(wi), m.g()) / pdf);
                    phase_sampled_lights(ctx, object, m, x, wi.normalize(), pdf, beta, st);
                }
            }
            return None;
        }
        if st.scatters >= RR_START && st.scatters < st.max_scatter {
            let q = st.beta.max_element().min(1.0);
            if ctx.get1d(Dim::Roulette) >= q {
                return None;
            }
            st.beta /= q;
        }
        let (wi, pdf) = sample_hg(wo, m.g(), ctx.get2d(Dim::Direction));
        if pdf <= 0.0 {
            return None;
        }
        st.beta *= hg(wo.dot(wi), m.g()) / pdf;
        if area {
            let beta = st.beta;
            phase_sampled_lights(ctx, object, m, x, wi.normalize(), pdf, beta, st);
        }
        // wi points toward where the light comes from: the path continues along it.
        (start, dir) = (x, wi.normalize());
    }
    None
}

/// The phase-sampled half of the MIS for area lights at `x`: the light connection along the
/// sampled `wi` (pdf `pdf`) to every area light (sphere, rectangle) it meets and to the
/// environment (which every direction meets, at infinity, past whatever the connection's
/// visibility finds in the way), with the balance-heuristic weight `p_phase / (p_phase +
/// p_light)`, times the throughput `beta` (phase / pdf applied). Area lights do not occlude
/// one another, as in light sampling.
#[allow(clippy::too_many_arguments)]
pub(crate) fn phase_sampled_lights(
    ctx: &mut Context,
    object: usize,
    m: &Medium,
    x: Vec3,
    wi: Vec3,
    pdf: f32,
    beta: Rgb,
    st: &mut PathState,
) {
    let scene = ctx.scene;
    if rough_for(scene, object, m) {
        // The rough connection covers area lights alone (`super::rough_connection`).
        return;
    }
    ctx.set_weight(beta);
    if is_exact(ctx, object, m) {
        phase_sampled_lights_exact(ctx, object, m, x, wi, pdf, beta, st);
        ctx.set_weight(st.beta);
        return;
    }
    for (i, light) in scene.lights.iter().enumerate() {
        let Some((t, radiance)) = light.hit(x, wi) else {
            continue;
        };
        let w = pdf / (pdf + light.pdf(x, wi));
        let ls = LightSample {
            wi,
            dist: t,
            irradiance: radiance,
        };
        let l = match st.tracking {
            Tracking::Global => light_through_boundary(ctx, object, m, x, &ls, &mut RatioTracking),
            Tracking::MajorantGrid => light_through_boundary(ctx, object, m, x, &ls, &mut ResidualRatioTracking),
        } * w;
        ctx.add_light(i, l);
        st.add(beta * l);
    }
    ctx.set_weight(st.beta);
}

/// [`phase_sampled_lights`] through a refractive boundary under the exact connection: the
/// sampled direction is followed to its exit, refracts out (nothing under total internal
/// reflection) and meets the area lights and the environment along the outgoing direction;
/// radiance entering gains `eta^2` and `F_t`. The balance heuristic weighs it against the
/// light sample that the exact connection forms for the same path, whose density in `wi`
/// is `p_A(y) S / cos_y` for a light point `y` (`p_A` the area density of sampling `y` from
/// `x`, `S` the path's spread, [`super::refracted_path`]) and `p(w_out) S` for the
/// environment.
#[allow(clippy::too_many_arguments)]
fn phase_sampled_lights_exact(
    ctx: &mut Context,
    object: usize,
    m: &Medium,
    x: Vec3,
    wi: Vec3,
    pdf: f32,
    beta: Rgb,
    st: &mut PathState,
) {
    let scene = ctx.scene;
    let shape = scene.objects()[object].shape();
    let Some((hit, xe, w_out, cos)) = exit_along(shape, x, wi, m.eta()) else {
        return;
    };
    let ft = 1.0 - fr_dielectric(cos, 1.0 / m.eta());
    if ft <= 0.0 {
        return;
    }
    let from = offset_origin(xe, hit.n, w_out);
    let mut t_in = None;
    for (i, light) in scene.lights.iter().enumerate() {
        let Some((t, radiance)) = light.hit(from, w_out) else {
            continue;
        };
        let (target, p_light) = if t.is_finite() {
            let y = from + w_out * t;
            let c = light.emitted_cos(y, -w_out);
            (
                Target::Point(y),
                if c > 0.0 {
                    exact_area_pdf(shape, x, m.eta(), light, y) / c
                } else {
                    0.0
                },
            )
        } else {
            (Target::Direction(w_out), light.pdf(x, w_out))
        };
        let p_light = if p_light > 0.0 {
            spread_at(shape, x, m.eta(), target, wi).map_or(0.0, |s| p_light * s)
        } else {
            0.0
        };
        let w = pdf / (pdf + p_light);
        let t_in =
            *t_in.get_or_insert_with(|| inside_transmittance(ctx, st.tracking, m, shape.field_frame(), x, wi, hit.t));
        let v = transmittance_to(ctx, from, w_out, t);
        let l = radiance * (m.eta() * m.eta() * ft * w) * t_in * v;
        ctx.add_light(i, l);
        st.add(beta * l);
    }
}

/// In-scattered direct light at `x` inside object `object` toward `wo`: the shared light
/// connection ([`super::light_connection`]) with ratio tracking inside, `sum p(wo, wi) L_i`.
/// With `mis`, an area light's sample takes the balance-heuristic weight
/// `p_light / (p_light + p_phase)` (the caller adds the phase-sampled half); delta lights
/// always take weight 1 (phase sampling never hits them). The transmittance inside is
/// [`Tracking::default`]'s ([`ResidualRatioTracking`]).
pub fn light_at(ctx: &mut Context, object: usize, m: &Medium, x: Vec3, wo: Vec3, mis: bool) -> Rgb {
    light_at_with(ctx, object, m, x, wo, mis, Tracking::default())
}

/// [`light_at`] with the transmittance estimator of `tracking`.
pub fn light_at_with(
    ctx: &mut Context,
    object: usize,
    m: &Medium,
    x: Vec3,
    wo: Vec3,
    mis: bool,
    tracking: Tracking,
) -> Rgb {
    let scene = ctx.scene;
    let mut sum = Rgb::ZERO;
    for (i, light) in scene.lights.iter().enumerate() {
        let u = light_u(ctx, light);
        let Some(ls) = light.sample(x, u) else { continue };
        let p_light = if mis && !light.is_delta() {
            light.pdf(x, ls.wi)
        } else {
            0.0
        };
        if rough_for(scene, object, m) {
            // A rough boundary: its own estimator, no MIS (`phase_sampled_lights` adds nothing).
            let l = match tracking {
                Tracking::Global => in_scattered(ctx, object, m, x, wo, light, &ls, u, &mut RatioTracking),
                Tracking::MajorantGrid => {
                    in_scattered(ctx, object, m, x, wo, light, &ls, u, &mut ResidualRatioTracking)
                }
            };
            sum += l;
            ctx.add_light(i, l);
            continue;
        }
        // Each light path along its own direction, MIS-weighted by its own density `p J`.
        let delivery = match tracking {
            Tracking::Global => deliver(ctx, object, m, x, light, &ls, u, &mut RatioTracking),
            Tracking::MajorantGrid => deliver(ctx, object, m, x, light, &ls, u, &mut ResidualRatioTracking),
        };
        for (wi, e, j) in delivery.iter() {
            let phase = hg(wo.dot(wi), m.g());
            let w = if mis && !light.is_delta() {
                let p = p_light * j;
                p / (p + phase)
            } else {
                1.0
            };
            let l = e * (phase * w);
            sum += l;
            ctx.add_light(i, l);
        }
    }
    sum
}

/// The transmittance inside `m` from `x` along `w` over `length` by `tracking`'s estimator.
fn inside_transmittance(
    ctx: &mut Context,
    tracking: Tracking,
    m: &Medium,
    frame: crate::geometry::FieldFrame,
    x: Vec3,
    w: Vec3,
    length: f32,
) -> Rgb {
    match tracking {
        Tracking::Global => RatioTracking.estimate(ctx, m, frame, x, w, length, 1.0),
        Tracking::MajorantGrid => ResidualRatioTracking.estimate(ctx, m, frame, x, w, length, 1.0),
    }
}
