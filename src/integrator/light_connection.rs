//! The light connection: what one light sample delivers to a scattering point `x` inside an
//! object's medium. One function serves both integrators ([`deliver`]); they differ only in
//! how the medium's transmittance along the inside part is estimated
//! ([`InsideTransmittance`]: the stratified march of the fast path, ratio tracking in the
//! Monte Carlo reference).
//!
//! **The exact connection** (`light_path = "exact"`, the default, at a refractive boundary:
//! `eta != 1`). The light reaches `x` along each refracted path `x -> x_e -> y` that obeys
//! Snell's law at `x_e` ([`super::refracted_path`]), and each delivers, along its own inside
//! direction `w_k` (the phase function's argument),
//!
//! `E_k = E_s (eta^2 / J_k) F_t(x_e) T_in(x, x_e) V(x_e, y)`
//!
//! where `E_s` is the straight sample's irradiance (`I / r^2`, or an area light's `L / p`),
//! `J_k` converts the light's sampling density into the density of `w_k` (for a light point
//! `y` at straight distance `r`: `J = S / (r^2 c)`, `S = dA_perp(y) / dω_x` the refracted
//! ray tube's spread and `c` the ratio of the light's emission cosines along the refracted
//! and the straight direction; for a light at infinity: `J = dω_out / dω_x`), `F_t = 1 -
//! F_r` at the inside cosine, `T_in` the medium's transmittance along the refracted segment
//! and `V` the rest of the scene's from the exit along the outgoing direction. `eta^2 / J`
//! is the irradiance ratio of the refracted ray tube to the straight one: flux is conserved
//! across the boundary, radiance scales by `eta^2`. A light inside the object is reached
//! through the medium alone, straight, as below. What the exact connection leaves out:
//! beyond the exit the path is straight (a path that re-enters the same object or another
//! one crosses them as a shadow ray does, [`super::visibility`]), and on shapes other than a
//! sphere only the solution nearest the straight ray is found.
//!
//! **The paper's connections** (`"straight"`, `"refracted"`, and every index-matched
//! boundary, where the exact path is the straight one):
//!
//! `L_i(x) = T_in(x, x_e) F_t(x_e) V(x_e, light) E`
//!
//! - `x_e`: where the straight shadow ray from `x` leaves the object (the paper's shadow ray;
//!   refraction of shadow rays is not followed), found by intersecting the object's shape.
//! - `T_in = exp(-sigma_t k integral_x^x_e d ds)`, where `k = s'_i / s_i` is the Jensen
//!   refracted-distance factor for `light_path = "refracted"` (1 for `"straight"`), from the
//!   exit cosine ([`crate::medium::light_path`]).
//! - `F_t = 1 - F_r(cos_e)`, the Fresnel transmission at the exit for the shadow ray's cosine
//!   measured from the exit's shading normal where it agrees with the geometric one
//!   ([`super::shading::crossing_cos`]).
//! - `V`: the transmittance through the rest of the scene from `x_e` to the light
//!   ([`super::visibility::transmittance_to`]: opaque objects block, translucent ones attenuate).
//!
//! Cases without an exit: a light inside the object (or on its boundary) reaches `x` through
//! the medium alone (`T_in` over the whole distance, no boundary). A shadow ray that finds no
//! exit although the light is outside (always the case for a directional light) starts on the
//! boundary to within rounding, which happens on shapes that are large or far from the
//! origin: it leaves at once (`T_in = 1`), and since the boundary normal is unknown there the
//! Fresnel factor is taken at normal incidence; `V` applies as for any exit. (The reference
//! once returned `E` unattenuated here, without Fresnel or `V`: the drift this module ended.)
//!
//! Random numbers are drawn in a fixed order, the inside estimate first, then `V` (path by
//! path for the exact connection).

use glam::{Vec2, Vec3};

use super::context::Context;
use super::march::density_integral_at;
use super::refracted_path::{refracted_paths, Target, MAX_PATHS};
use super::shading::crossing_cos;
use super::visibility::transmittance_to;
use crate::field::ScalarField;
use crate::geometry::ray::offset_origin;
use crate::geometry::FieldFrame;
use crate::geometry::{Ray, SurfaceHit};
use crate::light::{Light, LightSample};
use crate::medium::fresnel::fr_dielectric;
use crate::medium::light_path::LightPath;
use crate::medium::Medium;
use crate::spectrum::{transmittance, Rgb};

/// How an integrator estimates the medium's transmittance along the inside part of a light
/// path.
pub trait InsideTransmittance {
    /// An estimate of `exp(-sigma_t scale integral_0^length d(x + s w) ds)` per channel in
    /// medium `m` of the object whose fields live in `frame` (evaluated at `frame.point(x)`),
    /// from world-space point `x` along unit `w` (`length` in world units).
    #[allow(clippy::too_many_arguments)]
    fn estimate(
        &mut self,
        ctx: &mut Context,
        m: &Medium,
        frame: FieldFrame,
        x: Vec3,
        w: Vec3,
        length: f32,
        scale: f32,
    ) -> Rgb;
}

/// The fast path's estimate: the stratified march of [`super::march`] through the concrete
/// density field `D` (one random offset per ray), stopping at the optical depth `cut`;
/// counts the field evaluations it makes in `evals`.
pub struct Marched<'d, D> {
    /// The medium's density field, concrete.
    pub density: &'d D,
    /// Density integral beyond which the march stops ([`super::march::cutoff`]).
    pub cut: f32,
    /// Field evaluations made so far.
    pub evals: u64,
    /// The next march's offset where the sampler gives one (a Sobol value of
    /// [`crate::sampling::Dim::ShadowOffset`]), taken by that march; `None`: drawn from the
    /// context's generator.
    pub offset: Option<f32>,
}

impl<D: ScalarField> InsideTransmittance for Marched<'_, D> {
    #[inline]
    fn estimate(
        &mut self,
        ctx: &mut Context,
        m: &Medium,
        frame: FieldFrame,
        x: Vec3,
        w: Vec3,
        length: f32,
        scale: f32,
    ) -> Rgb {
        let steps = super::step_density::shadow_steps(ctx.scene.settings.shadow, m, length);
        // The sampler's offset where it gives one, else the generator's next value (what
        // `density_integral` draws).
        let u = self.offset.take().unwrap_or_else(|| ctx.rng.next_f32());
        let r = density_integral_at(
            self.density,
            frame.point(x),
            frame.vector(w),
            length,
            steps,
            self.cut,
            u,
        );
        ctx.stats.shadow_marches += 1;
        self.evals += r.evals as u64;
        transmittance(m.sigma_t() * (r.density_integral * scale))
    }
}

/// The geometry of a light path from `x` inside an object: how far it runs inside, the
/// Jensen distance scale of that part, and the exit it leaves by (with its Fresnel cosine),
/// if any (see the module docs for the cases).
#[derive(Clone, Copy, Debug)]
pub struct ExitPath {
    /// The straight shadow ray from `x` toward the light.
    pub shadow: Ray,
    /// Length of the inside part, scene units.
    pub inside_len: f32,
    /// `s'_i / s_i`: the optical depth of the inside part is scaled by this.
    pub scale: f32,
    /// The exit and the cosine its Fresnel factor uses; `None` when the light is inside.
    pub exit: Option<(SurfaceHit, f32)>,
}

impl ExitPath {
    /// The path from `x` inside object `object` (medium `m`) toward light sample `ls`.
    pub fn new(ctx: &Context, object: usize, m: &Medium, x: Vec3, ls: &LightSample) -> ExitPath {
        let scene = ctx.scene;
        let shape = scene.objects()[object].shape();
        let shadow = Ray::new(x, ls.wi);
        let exit = shape.intersect(&shadow, 0.0, f32::INFINITY);
        let (inside_len, exit_hit) = match exit {
            Some(e) if e.t < ls.dist => (e.t, Some(e)),
            // The light is inside the object (or on its boundary): no boundary between.
            Some(_) => (ls.dist, None),
            None if ls.dist.is_finite() && shape.contains(x + ls.wi * ls.dist) => (ls.dist, None),
            // No exit ahead yet the light is outside: x is on the boundary to within rounding.
            None => (0.0, Some(SurfaceHit::flat(0.0, ls.wi))),
        };
        let mut scale = 1.0;
        let exit = exit_hit.map(|e| {
            let cos_exit = crossing_cos(ls.wi, e.n, e.ns);
            let actual = scene.settings.light_path.distance(inside_len, cos_exit, m.eta());
            if inside_len > 0.0 {
                scale = actual / inside_len;
            }
            (e, cos_exit)
        });
        ExitPath {
            shadow,
            inside_len,
            scale,
            exit,
        }
    }

    /// What lies beyond the inside part, per channel: the exit's Fresnel transmission times the
    /// transmittance through the rest of the scene to the light, `F_t V` (1 for a light inside).
    pub fn beyond(&self, ctx: &mut Context, m: &Medium, ls: &LightSample) -> Rgb {
        let mut tr = Rgb::ONE;
        if let Some((e, cos_exit)) = self.exit {
            tr *= 1.0 - fr_dielectric(cos_exit, m.eta());
            let exit_p = offset_origin(self.shadow.at(e.t), e.n, ls.wi);
            if tr.max_element() > 0.0 {
                tr *= transmittance_to(ctx, exit_p, ls.wi, ls.dist - e.t);
            }
        }
        tr
    }
}

/// The irradiance that light sample `ls` delivers to point `x` inside object `object`, whose
/// medium is `m`, with the inside transmittance estimated by `inside` (see the module docs).
pub fn light_through_boundary<E: InsideTransmittance>(
    ctx: &mut Context,
    object: usize,
    m: &Medium,
    x: Vec3,
    ls: &LightSample,
    inside: &mut E,
) -> Rgb {
    let path = ExitPath::new(ctx, object, m, x, ls);
    let frame = ctx.scene.objects()[object].shape().field_frame();
    let t_inside = inside.estimate(ctx, m, frame, x, ls.wi, path.inside_len, path.scale);
    let mut tr = path.beyond(ctx, m, ls);
    tr *= t_inside;
    tr * ls.irradiance
}

/// What one light sample delivers to a point: one irradiance per light path, each with the
/// direction it arrives from (the straight connections have one path, along the sample's
/// `wi`; the exact one may have several, or none).
#[derive(Clone, Copy, Debug, Default)]
pub struct Delivery {
    paths: [(Vec3, Rgb, f32); MAX_PATHS],
    len: usize,
}

impl Delivery {
    /// One path along `wi` delivering `e` (the straight connections', a cached lookup's).
    pub fn one(wi: Vec3, e: Rgb) -> Self {
        let mut d = Delivery::default();
        d.paths[0] = (wi, e, 1.0);
        d.len = 1;
        d
    }

    /// Adds a path (finite ones, at most [`MAX_PATHS`]).
    fn push(&mut self, wi: Vec3, e: Rgb, j: f32) {
        if self.len < MAX_PATHS && e.is_finite() {
            self.paths[self.len] = (wi, e, j);
            self.len += 1;
        }
    }

    /// Each path's `(unit direction from the point toward the light's exit, irradiance,
    /// J)`: `J` is the factor from the light's solid-angle sampling density of the sample's
    /// `wi` to the density of this path's direction (1 for the straight connections): MIS
    /// weights take `p_light(wi) J`.
    pub fn iter(&self) -> impl Iterator<Item = (Vec3, Rgb, f32)> + '_ {
        self.paths[..self.len].iter().copied()
    }

    /// The sum of the paths' irradiance.
    pub fn total(&self) -> Rgb {
        self.iter().fold(Rgb::ZERO, |a, (_, e, _)| a + e)
    }
}

/// Whether object `object` (medium `m`) takes the exact connection: `light_path = "exact"`
/// and a refractive boundary (`eta != 1`; index-matched boundaries take the straight one,
/// which is exact there and renders as before to the bit), and not a mesh without shading
/// normals: across flat facets the Snell map jumps at every edge, where Newton's method from
/// the straight ray cannot follow it, and the faceted torus came out 30 % too dark against
/// Mitsuba (docs/exact-light-connection.md); such meshes keep the straight connection.
#[inline]
pub fn is_exact(ctx: &Context, object: usize, m: &Medium) -> bool {
    exact_for(ctx.scene, object, m)
}

/// [`is_exact`] from the scene alone (the prepare stage and `info` ask it too).
pub fn exact_for(scene: &crate::scene::Scene, object: usize, m: &Medium) -> bool {
    scene.settings.light_path == LightPath::Exact
        && m.eta() != 1.0
        && match scene.objects()[object].shape() {
            crate::geometry::Shape::Mesh(mesh) => mesh.has_shading_normals(),
            _ => true,
        }
}

/// What light sample `ls` of `light` delivers to point `x` inside object `object`, whose
/// medium is `m`, with the inside transmittance estimated by `inside`: the exact connection
/// or the paper's, as the scene asks (module docs).
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn deliver<E: InsideTransmittance>(
    ctx: &mut Context,
    object: usize,
    m: &Medium,
    x: Vec3,
    light: &Light,
    ls: &LightSample,
    u: Vec2,
    inside: &mut E,
) -> Delivery {
    if is_exact(ctx, object, m) {
        if let Light::Sphere {
            centre,
            radius,
            radiance,
        } = *light
        {
            if let Some(d) = exact_sphere_light(ctx, object, m, x, (centre, radius, radiance), light, ls, u, inside) {
                return d;
            }
        }
        exact(ctx, object, m, x, light, ls, inside, None)
    } else {
        Delivery::one(ls.wi, light_through_boundary(ctx, object, m, x, ls, inside))
    }
}

/// Where a sphere light (centre, radius) is sampled from for the exact connection at `x`:
/// the exit of the refracted path from `x` to its centre, offset outside; `None` where there
/// is none (the centre inside the object, total internal reflection all round).
fn sphere_light_viewpoint(shape: &crate::geometry::Shape, x: Vec3, eta: f32, centre: Vec3) -> Option<Vec3> {
    if shape.contains(centre) {
        return None;
    }
    let main = refracted_paths(shape, x, eta, Target::Point(centre));
    let p = main.iter().next()?;
    Some(offset_origin(p.exit_point, p.exit.n, p.w_out))
}

/// The area density with which [`deliver`] samples the point `y` of sphere light `light`
/// for the exact connection at `x` (a uniform cone as seen from the exit toward the light's
/// centre, [`sphere_light_viewpoint`]); other area lights: [`Light::pdf_area`] from `x`.
pub fn exact_area_pdf(shape: &crate::geometry::Shape, x: Vec3, eta: f32, light: &Light, y: Vec3) -> f32 {
    if let Light::Sphere { centre, .. } = *light {
        return match sphere_light_viewpoint(shape, x, eta, centre) {
            Some(from) => light.pdf_area(from, y),
            None => light.pdf_area(x, y),
        };
    }
    light.pdf_area(x, y)
}

/// The exact connection to a sphere light, its point sampled as seen from the exit toward
/// its centre rather than from `x`: a straight sample from `x` weighs a point near the
/// light's limb (as `x` sees it) by `1 / cos` of the straight direction, while the refracted
/// path reaches it at another angle, so the estimator's weight `c_out / c_straight` had no
/// bound (fireflies, measured against Mitsuba); from the exit the two cosines nearly agree.
/// `E_k = L c_out eta^2 / (S_k p_A) F_t T_in V`. `None` where no viewpoint exists (the caller
/// falls back to the straight sample `ls`).
#[allow(clippy::too_many_arguments)]
fn exact_sphere_light<E: InsideTransmittance>(
    ctx: &mut Context,
    object: usize,
    m: &Medium,
    x: Vec3,
    (centre, radius, radiance): (Vec3, f32, Rgb),
    light: &Light,
    ls: &LightSample,
    u: Vec2,
    inside: &mut E,
) -> Option<Delivery> {
    let shape = ctx.scene.objects()[object].shape();
    let from = sphere_light_viewpoint(shape, x, m.eta(), centre)?;
    let s = crate::light::sphere::sample(centre, radius, from, u)?;
    let y = from + s.wi * s.dist;
    let p_area = light.pdf_area(from, y);
    // The straight sample's density of `ls.wi` from x, to which `J` is relative.
    let p_straight = light.pdf(x, ls.wi);
    if !(p_area > 0.0 && p_straight > 0.0) || shape.contains(y) {
        return None;
    }
    let frame = shape.field_frame();
    let eta2 = m.eta() * m.eta();
    let mut out = Delivery::default();
    for p in refracted_paths(shape, x, m.eta(), Target::Point(y)).iter() {
        let c_out = light.emitted_cos(y, -p.w_out);
        let ft = 1.0 - fr_dielectric(p.cos_exit, 1.0 / m.eta());
        if !(c_out > 0.0 && ft > 0.0) {
            continue;
        }
        let pdf_dir = p_area * p.spread / c_out;
        let e = radiance * (eta2 * ft / pdf_dir) * through(ctx, m, frame, x, p, inside);
        out.push(p.wi, e, pdf_dir / p_straight);
    }
    Some(out)
}

/// The exact connection (module docs), with the inside transmittance of a lone path given
/// as `lone` when the caller knows it (a light cache whose `D` interpolates where its `B`
/// does not, [`super::light_cache::LightCache::delivered`]); every other path's is estimated
/// by `inside`.
#[allow(clippy::too_many_arguments)]
pub fn exact<E: InsideTransmittance>(
    ctx: &mut Context,
    object: usize,
    m: &Medium,
    x: Vec3,
    light: &Light,
    ls: &LightSample,
    inside: &mut E,
    lone: Option<Rgb>,
) -> Delivery {
    let shape = ctx.scene.objects()[object].shape();
    let target = target_of(x, ls);
    if let Target::Point(y) = target {
        if shape.contains(y) {
            // Reached through the medium alone: the straight connection handles it.
            return Delivery::one(ls.wi, light_through_boundary(ctx, object, m, x, ls, inside));
        }
    }
    let paths = refracted_paths(shape, x, m.eta(), target);
    if paths.is_empty() && shape.intersect(&Ray::new(x, ls.wi), 0.0, ls.dist).is_none() {
        // No exit ahead of the straight ray either: x is on the boundary to within rounding.
        return Delivery::one(ls.wi, light_through_boundary(ctx, object, m, x, ls, inside));
    }
    let frame = shape.field_frame();
    let eta2 = m.eta() * m.eta();
    let lone = lone.filter(|_| paths.len() == 1);
    let mut out = Delivery::default();
    for p in paths.iter() {
        let Some((j, ft)) = path_weight(light, ls, target, p, m.eta()) else {
            continue;
        };
        let t = match lone {
            Some(t_in) => t_in * beyond(ctx, p),
            None => through(ctx, m, frame, x, p, inside),
        };
        out.push(p.wi, ls.irradiance * (eta2 / j * ft) * t, j);
    }
    out
}

/// The straight sample `ls` of `light` as the refracted-path solver's target: its point, or
/// its direction for a light at infinity.
pub fn target_of(x: Vec3, ls: &LightSample) -> Target {
    if ls.dist.is_finite() {
        Target::Point(x + ls.wi * ls.dist)
    } else {
        Target::Direction(ls.wi)
    }
}

/// The weight factors of refracted path `p` to `target` for the straight sample `ls` of
/// `light` (module docs): `J`, its sampling density relative to the sample's, and the Fresnel
/// transmission `F_t`; `None` where the path brings nothing (it reaches the back of the light,
/// a sphere light's far side; grazing or degenerate).
pub fn path_weight(
    light: &Light,
    ls: &LightSample,
    target: Target,
    p: &super::refracted_path::RefractedPath,
    eta: f32,
) -> Option<(f32, f32)> {
    let j = match target {
        Target::Point(y) => {
            // The emission cosines' ratio (1 for point lights).
            let c_out = light.emitted_cos(y, -p.w_out);
            let c_straight = light.emitted_cos(y, -ls.wi);
            if c_out <= 0.0 || c_straight <= 0.0 {
                return None;
            }
            p.spread / (ls.dist * ls.dist) * (c_straight / c_out)
        }
        Target::Direction(_) => p.spread,
    };
    let ft = 1.0 - fr_dielectric(p.cos_exit, 1.0 / eta);
    (ft > 0.0 && j > 0.0 && j.is_finite()).then_some((j, ft))
}

/// The transmittance along refracted path `p` from `x`: the medium's inside (estimated by
/// `inside`, drawn first) times the rest of the scene's from the exit to the light.
fn through<E: InsideTransmittance>(
    ctx: &mut Context,
    m: &Medium,
    frame: crate::geometry::FieldFrame,
    x: Vec3,
    p: &super::refracted_path::RefractedPath,
    inside: &mut E,
) -> Rgb {
    let t_in = inside.estimate(ctx, m, frame, x, p.wi, p.exit.t, 1.0);
    t_in * beyond(ctx, p)
}

/// The transmittance of the rest of the scene along refracted path `p`, from its exit to the
/// light.
fn beyond(ctx: &mut Context, p: &super::refracted_path::RefractedPath) -> Rgb {
    let from = offset_origin(p.exit_point, p.exit.n, p.w_out);
    transmittance_to(ctx, from, p.w_out, p.dist_out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::ConstantDensity;
    use crate::integrator::reference::RatioTracking;
    use crate::sampling::Pcg32;
    use crate::scene::{parse_scene, Scene};
    use crate::stats::Stats;

    fn scene(extra_objects: &str) -> Scene {
        let src = format!(
            "[camera]\nposition = [0, 0, 5]\n[render]\nshadow_steps = 8\n\
             [[lights]]\ntype = \"directional\"\ndirection = [0, 0, -1]\nirradiance = [2, 2, 2]\n\
             [materials.m]\ntype = \"translucent\"\nsigma_a = [0.5, 0.5, 0.5]\nsigma_s = [1, 1, 1]\neta = 1.3\n\
             [materials.white]\ntype = \"diffuse\"\nalbedo = [1, 1, 1]\n\
             [[objects]]\ntype = \"sphere\"\nradius = 1\nmaterial = \"m\"\n{extra_objects}"
        );
        parse_scene("test.toml", &src).unwrap_or_else(|e| panic!("{e}")).scene
    }

    /// Both integrators' estimates of what the light delivers at `x`.
    fn both(s: &Scene, x: Vec3) -> (Rgb, Rgb) {
        let m = s.objects()[0].medium().unwrap();
        let ls = s.lights[0].sample(x, glam::Vec2::ZERO).unwrap();
        let (mut rng, mut stats) = (Pcg32::new(1, 1), Stats::default());
        let ctx = &mut Context::new(s, &mut rng, &mut stats);
        let mut marched = Marched {
            density: &ConstantDensity { value: 1.0 },
            cut: f32::INFINITY,
            evals: 0,
            offset: None,
        };
        let fast = light_through_boundary(ctx, 0, m, x, &ls, &mut marched);
        let reference = light_through_boundary(ctx, 0, m, x, &ls, &mut RatioTracking);
        (fast, reference)
    }

    /// A shadow ray that finds no exit although the light is outside (a directional light,
    /// from a point on the boundary to within rounding) leaves at once through a boundary of
    /// unknown normal: Fresnel at normal incidence, then the rest of the scene. The fast path
    /// and the reference agree on it (the reference used to return `E` unattenuated).
    #[test]
    fn no_exit_to_a_directional_light_crosses_the_boundary_at_normal_incidence() {
        // Just outside the pole: the ray toward the light (+z) meets no boundary ahead.
        let x = Vec3::new(0.0, 0.0, 1.0 + 1e-3);
        let s = scene("");
        let expected = Rgb::splat(2.0 * (1.0 - fr_dielectric(1.0, 1.3)));
        let (fast, reference) = both(&s, x);
        assert!((fast - expected).abs().max_element() < 1e-6, "{fast} vs {expected}");
        assert_eq!(fast, reference);
        // An opaque occluder between it and the light: V = 0 for both.
        let blocked = scene("[[objects]]\ntype = \"sphere\"\ncentre = [0, 0, 3]\nradius = 0.5\nmaterial = \"white\"");
        assert_eq!(both(&blocked, x), (Rgb::ZERO, Rgb::ZERO));
    }

    /// Inside a homogeneous sphere the two estimates agree in the mean: the march is exact for
    /// a constant density, ratio tracking unbiased (within 4 standard errors over many draws).
    #[test]
    fn march_and_ratio_tracking_agree_inside() {
        let s = scene("");
        let m = s.objects()[0].medium().unwrap();
        let x = Vec3::new(0.2, -0.1, 0.3);
        let ls = s.lights[0].sample(x, glam::Vec2::ZERO).unwrap();
        let (mut rng, mut stats) = (Pcg32::new(3, 1), Stats::default());
        let ctx = &mut Context::new(&s, &mut rng, &mut stats);
        let mut marched = Marched {
            density: &ConstantDensity { value: 1.0 },
            cut: f32::INFINITY,
            evals: 0,
            offset: None,
        };
        let exact = light_through_boundary(ctx, 0, m, x, &ls, &mut marched).x as f64;
        let n = 20_000;
        let (mut sum, mut sq) = (0.0f64, 0.0f64);
        for _ in 0..n {
            let v = light_through_boundary(ctx, 0, m, x, &ls, &mut RatioTracking).x as f64;
            sum += v;
            sq += v * v;
        }
        let mean = sum / n as f64;
        let se = ((sq / n as f64 - mean * mean).max(0.0) / n as f64).sqrt();
        assert!((mean - exact).abs() < 4.0 * se + 1e-6, "{mean} vs {exact} (se {se})");
    }
}
