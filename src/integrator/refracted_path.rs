//! The exact light path out of a refractive object: from a scattering point `x` inside, the
//! boundary points `x_e` at which the path `x -> x_e -> light` obeys Snell's law, and the
//! generalized geometry term of each such path. World space, scene units.
//!
//! **The problem.** A smooth dielectric boundary bends light, so a light at `y` (or in
//! direction `w`, at infinity) reaches `x` not along the straight shadow ray but along a
//! broken one whose kink `x_e` satisfies Snell's law; by Fermat's principle those `x_e` are
//! the stationary points of the optical path length `eta |x_e - x| + |y - x_e|`. This is the
//! specular-manifold problem of manifold next-event estimation (Hanika, Droske and Fascione,
//! "Manifold Next Event Estimation", CGF 34(4), 2015) with one specular vertex.
//!
//! **The unknown is the direction `d` leaving `x`.** The boundary point is where the ray
//! from `x` along `d` first meets the shape, so every candidate's inside segment stays inside
//! (non-convex shapes included) and one code serves spheres, boxes and meshes (whose
//! interpolated shading normals refract, [`super::shading::boundary_normal`], as the camera
//! side does). The map `d -> ` (where the refracted ray crosses the plane through `y` normal
//! to it) is solved for `y` by Newton's method with a central-difference Jacobian (or, for a
//! light at infinity, `d -> ` the refracted direction, solved for `w`).
//!
//! **Spheres: every solution.** A point may see a light through more than one boundary
//! point (near the caustic that a ball lens forms behind itself). On a sphere all solutions
//! lie in the plane through the centre, `x` and `y`, so they are the zeros of the derivative
//! of the optical path along one arc: sampled at [`SPHERE_SAMPLES`] angles with its own
//! derivative, every sign change, and every turn of it back across zero between two samples
//! (a pair of solutions at a caustic's fold), is refined by a safeguarded secant in f64 (the approach of Specular Manifold Sampling's "find all
//! solutions", Zeltner, Georgiev and Jakob 2020, made exhaustive by the symmetry). Other
//! shapes take the one solution that Newton's method reaches from the straight shadow ray;
//! what that leaves out is measured in docs/exact-light-connection.md.
//!
//! **The geometry term.** Each solution's weight is the ray-tube ratio of its refracted
//! path, from the Jacobian of the same map at the solution (étendue, `n^2 dA dω`, is
//! conserved across the boundary):
//! - a light point at distance `r` from `x` along the straight ray: the irradiance the light
//!   delivers through the path is `E_straight r^2 eta^2 / S`, `S = dA_perp(y) / dω_x`, which
//!   is `r^2` for `eta = 1` (the straight path), and `(a + eta b)^2` across a flat boundary
//!   at depth `a` with the light `b` above it (paraxial);
//! - a light at infinity: `E eta^2 / S` with `S = dω_out / dω_x`, `eta^2 cos_in / cos_out`
//!   across a flat boundary, so `E cos_out / cos_in`, flux conserved.
//!
//! Fresnel transmission, the medium's transmittance and the visibility beyond are the
//! caller's ([`super::light_connection`]).

use glam::{DVec3, Vec3};

use super::shading::boundary_normal;
use crate::geometry::{Ray, Shape, SurfaceHit};
use crate::medium::fresnel::refract;

/// Most solutions kept for one point and light (a sphere has at most three in practice).
pub const MAX_PATHS: usize = 4;
/// Angles at which a sphere's optical path derivative is sampled for sign changes.
pub const SPHERE_SAMPLES: usize = 12;
/// Newton iterations before a solve gives up.
const MAX_ITERATIONS: usize = 24;
/// The central-difference step of the Jacobian, radians of the direction at `x`.
const STEP: f32 = 1e-3;

/// Where the light is, as the solver needs it.
#[derive(Clone, Copy, Debug)]
pub enum Target {
    /// A point outside the object (a point light, a sampled point of an area light).
    Point(Vec3),
    /// A direction toward a light at infinity (directional, environment), unit.
    Direction(Vec3),
}

/// One refracted light path from `x` to the light.
#[derive(Clone, Copy, Debug)]
pub struct RefractedPath {
    /// Unit direction from `x` to the exit: the phase function's light direction.
    pub wi: Vec3,
    /// The exit as a hit of the ray from `x` along `wi` (`t` is the inside length).
    pub exit: SurfaceHit,
    /// The exit point.
    pub exit_point: Vec3,
    /// Unit direction from the exit toward the light, outside.
    pub w_out: Vec3,
    /// Distance from the exit to the light point (infinite for a direction).
    pub dist_out: f32,
    /// Cosine of the inside direction with the normal the refraction used (Fresnel's).
    pub cos_exit: f32,
    /// The ray-tube spread `S` (module docs): `dA_perp / dω_x` for a point, `dω_out / dω_x`
    /// for a direction.
    pub spread: f32,
}

/// The solutions found for one point and light.
#[derive(Clone, Copy, Debug, Default)]
pub struct RefractedPaths {
    paths: [Option<RefractedPath>; MAX_PATHS],
    len: usize,
}

impl RefractedPaths {
    fn push(&mut self, p: RefractedPath) {
        // Two roots of one solution (a sign change sampled twice) are the same path.
        if self.iter().any(|q| q.wi.dot(p.wi) > 1.0 - 1e-9) {
            return;
        }
        if self.len < MAX_PATHS {
            self.paths[self.len] = Some(p);
            self.len += 1;
        }
    }

    /// The solutions.
    pub fn iter(&self) -> impl Iterator<Item = &RefractedPath> {
        self.paths[..self.len].iter().flatten()
    }

    /// How many were found.
    pub fn len(&self) -> usize {
        self.len
    }

    /// True when the light reaches `x` by no refracted path.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

/// Where the ray from `x` along unit `d` leaves the shape and where it goes after refracting
/// out (relative index `1 / eta` from inside): `(exit hit, exit point, outside direction,
/// Fresnel cosine)`, or `None` without an exit or under total internal reflection.
pub fn exit_along(shape: &Shape, x: Vec3, d: Vec3, eta: f32) -> Option<Exit> {
    let hit = shape.intersect(&Ray::new(x, d), 0.0, f32::INFINITY)?;
    if d.dot(hit.n) <= 0.0 {
        return None;
    }
    let e = boundary_normal(d, -hit.n, -hit.ns, 1.0 / eta);
    let w = refract(d, e, 1.0 / eta)?;
    Some((hit, x + d * hit.t, w, -d.dot(e)))
}

/// An exit: the hit, the exit point, the outside direction and the Fresnel cosine.
pub type Exit = (SurfaceHit, Vec3, Vec3, f32);

/// An orthonormal pair spanning the plane normal to unit `v`.
fn basis(v: Vec3) -> (Vec3, Vec3) {
    let (a, b) = v.any_orthonormal_pair();
    (a, b)
}

/// The map being solved, at direction `d`: the 2D residual in the frame `(b1, b2)` normal to
/// `w_ref`, and the path. For a point the residual is where the outgoing ray crosses the plane
/// through `y` normal to `w_ref`, relative to `y`; for a direction, the outgoing direction's
/// components normal to it.
struct Map<'s> {
    shape: &'s Shape,
    x: Vec3,
    eta: f32,
    target: Target,
    w_ref: Vec3,
    b1: Vec3,
    b2: Vec3,
}

impl Map<'_> {
    fn new<'s>(shape: &'s Shape, x: Vec3, eta: f32, target: Target, w_ref: Vec3) -> Map<'s> {
        let (b1, b2) = basis(w_ref);
        Map {
            shape,
            x,
            eta,
            target,
            w_ref,
            b1,
            b2,
        }
    }

    fn eval(&self, d: Vec3) -> Option<([f32; 2], Exit)> {
        let e = exit_along(self.shape, self.x, d, self.eta)?;
        let (_, xe, w, _) = e;
        let v = match self.target {
            Target::Point(y) => {
                let den = w.dot(self.w_ref);
                if den <= 1e-4 {
                    return None;
                }
                xe + w * ((y - xe).dot(self.w_ref) / den) - y
            }
            Target::Direction(t) => w - t,
        };
        Some(([v.dot(self.b1), v.dot(self.b2)], e))
    }

    /// The residual and its Jacobian with respect to the angles `(a1, a2)` about `d`.
    fn jacobian(&self, d: Vec3, a1: Vec3, a2: Vec3) -> Option<[[f32; 2]; 2]> {
        let at = |u: f32, v: f32| self.eval((d + a1 * u + a2 * v).normalize()).map(|r| r.0);
        let (p1, m1) = (at(STEP, 0.0)?, at(-STEP, 0.0)?);
        let (p2, m2) = (at(0.0, STEP)?, at(0.0, -STEP)?);
        let s = 0.5 / STEP;
        Some([
            [(p1[0] - m1[0]) * s, (p2[0] - m2[0]) * s],
            [(p1[1] - m1[1]) * s, (p2[1] - m2[1]) * s],
        ])
    }
}

fn det(j: [[f32; 2]; 2]) -> f32 {
    j[0][0] * j[1][1] - j[0][1] * j[1][0]
}

fn norm(r: [f32; 2]) -> f32 {
    (r[0] * r[0] + r[1] * r[1]).sqrt()
}

/// The path along the converged direction `d`, with its spread from the Jacobian in the
/// frame of its own outgoing direction; `None` where the residual is above `tol` or the
/// Jacobian is singular (a caustic point, where the weight would be infinite).
fn finish(shape: &Shape, x: Vec3, eta: f32, target: Target, d: Vec3, tol: f32) -> Option<RefractedPath> {
    let (hit, xe, w, cos) = exit_along(shape, x, d, eta)?;
    let (w_ref, dist_out) = match target {
        Target::Point(y) => {
            let v = y - xe;
            let len = v.length();
            (v / len, len)
        }
        Target::Direction(t) => (t, f32::INFINITY),
    };
    let map = Map::new(shape, x, eta, target, w_ref);
    let (r, _) = map.eval(d)?;
    if norm(r) > tol {
        return None;
    }
    let spread = match shape {
        // Flat faces: the closed form, free of the difference quotient's rounding.
        Shape::Cuboid(_) => analytic_spread(x.as_dvec3(), xe.as_dvec3(), hit.n.as_dvec3(), 0.0, eta as f64, target)?,
        _ => spread_of(&map, d)?,
    };
    Some(RefractedPath {
        wi: d,
        exit: hit,
        exit_point: xe,
        w_out: w,
        dist_out,
        cos_exit: cos,
        spread,
    })
}

/// The path on a sphere (centre `c`, radius `r`) through the exit point `xe` that the arc
/// search found, in f64: its direction, the refraction and the spread in closed form
/// ([`analytic_spread`]). `None` under total internal reflection or at a caustic point.
fn finish_sphere(c: Vec3, r: f32, x: Vec3, eta: f32, target: Target, xe: DVec3) -> Option<RefractedPath> {
    let (x64, eta64) = (x.as_dvec3(), eta as f64);
    let n = (xe - c.as_dvec3()) / r as f64;
    let v = xe - x64;
    let t = v.length();
    let d = v / t;
    let ci = d.dot(n);
    let ct2 = 1.0 - eta64 * eta64 * (1.0 - ci * ci);
    if ci <= 0.0 || ct2 <= 0.0 {
        return None;
    }
    let w = (d * eta64 + n * (ct2.sqrt() - eta64 * ci)).normalize();
    let dist_out = match target {
        Target::Point(y) => {
            let b = y.as_dvec3() - xe;
            // The search's root makes `w` point at the light; a stray root does not.
            if w.dot(b) < b.length() * (1.0 - 1e-6) {
                return None;
            }
            b.length() as f32
        }
        Target::Direction(to) => {
            if w.dot(to.as_dvec3()) < 1.0 - 1e-6 {
                return None;
            }
            f32::INFINITY
        }
    };
    let spread = analytic_spread(x64, xe, n, 1.0 / r as f64, eta64, target)?;
    Some(RefractedPath {
        wi: d.as_vec3(),
        exit: SurfaceHit::flat(t as f32, n.as_vec3()),
        exit_point: xe.as_vec3(),
        w_out: w.as_vec3(),
        dist_out,
        cos_exit: ci as f32,
        spread,
    })
}

/// The spread `S` of the path from `x` through the exit `p` (outward unit normal `n`, normal
/// curvature `curvature`: `1 / R` for a sphere, 0 for a flat face) in closed form, by ray
/// differentials (Igehy, "Tracing Ray Differentials", SIGGRAPH 1999) in f64: a change `a` of
/// the direction at `x` (normal to it) moves the exit within the tangent plane by
/// `dp = t (a - d (a.n) / (d.n))`, turns the normal by `dn = curvature dp`, and the refracted
/// direction `w = eta d + (c_t - eta c_i) n` by `dw = eta a + (eta^2 c_i / c_t - eta) dc_i n +
/// (c_t - eta c_i) dn` with `dc_i = a.n + d.dn`; the spread is `|det|` of the map from `a` to
/// the change where the outgoing ray crosses the plane normal to `w` at the light point
/// (`dp + s dw` projected; for a direction, `dw` projected). At `eta = 1` with no curvature it
/// is `r^2`; across a flat boundary `(a + eta b)^2` on the normal.
fn analytic_spread(x: DVec3, p: DVec3, n: DVec3, curvature: f64, eta: f64, target: Target) -> Option<f32> {
    let v = p - x;
    let t = v.length();
    let d = v / t;
    let ci = d.dot(n);
    let ct2 = 1.0 - eta * eta * (1.0 - ci * ci);
    if ci <= 0.0 || ct2 <= 0.0 {
        return None;
    }
    let ct = ct2.sqrt();
    let w = (d * eta + n * (ct - eta * ci)).normalize();
    let s = match target {
        Target::Point(y) => (y.as_dvec3() - p).length(),
        Target::Direction(_) => 0.0,
    };
    let (a1, a2) = d.any_orthonormal_pair();
    let (b1, b2) = w.any_orthonormal_pair();
    let column = |a: DVec3| -> (f64, f64) {
        let dp = (a - d * (a.dot(n) / ci)) * t;
        let dn = dp * curvature;
        let dci = a.dot(n) + d.dot(dn);
        let dw = a * eta + n * ((eta * eta * ci / ct - eta) * dci) + dn * (ct - eta * ci);
        let q = match target {
            Target::Point(_) => dp + dw * s,
            Target::Direction(_) => dw,
        };
        (q.dot(b1), q.dot(b2))
    };
    let (c1, c2) = (column(a1), column(a2));
    let spread = (c1.0 * c2.1 - c2.0 * c1.1).abs() as f32;
    (spread > 0.0 && spread.is_finite()).then_some(spread)
}

/// `|det J|` of `map` at `d`, where positive and finite.
fn spread_of(map: &Map, d: Vec3) -> Option<f32> {
    let (a1, a2) = basis(d);
    let spread = det(map.jacobian(d, a1, a2)?).abs();
    (spread > 0.0 && spread.is_finite()).then_some(spread)
}

/// The spread `S` (module docs) of the path that leaves `x` along unit `d` and, refracted
/// out, reaches `target` (the caller knows it does: a path traced to a light), or `None`
/// without an exit, under total internal reflection or at a caustic point.
pub fn spread_at(shape: &Shape, x: Vec3, eta: f32, target: Target, d: Vec3) -> Option<f32> {
    let (hit, xe, w, _) = exit_along(shape, x, d, eta)?;
    let curvature = match shape {
        Shape::Sphere(s) => Some(1.0 / s.radius as f64),
        Shape::Cuboid(_) => Some(0.0),
        _ => None,
    };
    if let Some(k) = curvature {
        return analytic_spread(x.as_dvec3(), xe.as_dvec3(), hit.n.as_dvec3(), k, eta as f64, target);
    }
    let w_ref = match target {
        Target::Point(y) => (y - xe).normalize_or(w),
        Target::Direction(t) => t,
    };
    spread_of(&Map::new(shape, x, eta, target, w_ref), d)
}

/// The residual tolerance of a solve: a point's is relative to its distance.
fn tolerance(x: Vec3, target: Target) -> f32 {
    match target {
        Target::Point(y) => 2e-5 * (1.0 + (y - x).length() + x.abs().max_element()),
        Target::Direction(_) => 2e-5,
    }
}

/// Every refracted path from `x` (inside `shape`, relative index `eta` inside over outside)
/// to `target`: all of them on a sphere, the one Newton's method reaches from the straight
/// shadow ray on other shapes (module docs). A light point must be outside the shape.
pub fn refracted_paths(shape: &Shape, x: Vec3, eta: f32, target: Target) -> RefractedPaths {
    let mut out = RefractedPaths::default();
    let tol = tolerance(x, target);
    match shape {
        Shape::Sphere(s) => {
            for xe in sphere_directions(s.centre, s.radius, x, eta, target, SPHERE_SAMPLES)
                .into_iter()
                .flatten()
            {
                if let Some(p) = finish_sphere(s.centre, s.radius, x, eta, target, xe) {
                    out.push(p);
                }
            }
        }
        _ => {
            if let Some(d) = newton(shape, x, eta, target, tol) {
                if let Some(p) = finish(shape, x, eta, target, d, tol) {
                    out.push(p);
                }
            }
        }
    }
    out
}

/// Newton's method on the direction from `x`, from the straight shadow ray, with a halving
/// line search; the converged direction, or `None`.
pub fn newton(shape: &Shape, x: Vec3, eta: f32, target: Target, tol: f32) -> Option<Vec3> {
    let straight = match target {
        Target::Point(y) => (y - x).normalize(),
        Target::Direction(t) => t,
    };
    let mut map = Map::new(shape, x, eta, target, straight);
    // The seed: the straight shadow ray, or where that is totally reflected at its exit,
    // directions turned toward the exit's normal (nearer normal incidence).
    let n0 = shape.intersect(&Ray::new(x, straight), 0.0, f32::INFINITY)?.n;
    let (mut d, mut r) = [straight, (straight + n0).normalize(), n0]
        .into_iter()
        .find_map(|d| map.eval(d).map(|(r, _)| (d, r)))?;
    for _ in 0..MAX_ITERATIONS {
        if norm(r) <= tol {
            return Some(d);
        }
        let (a1, a2) = basis(d);
        let j = map.jacobian(d, a1, a2)?;
        let dt = det(j);
        if dt == 0.0 || !dt.is_finite() {
            return None;
        }
        // delta = -J^-1 r
        let mut u = -(j[1][1] * r[0] - j[0][1] * r[1]) / dt;
        let mut v = -(-j[1][0] * r[0] + j[0][0] * r[1]) / dt;
        // Steps of more than ~15 degrees leave the region where the linear model holds.
        let len = (u * u + v * v).sqrt();
        if len > 0.25 {
            u *= 0.25 / len;
            v *= 0.25 / len;
        }
        let mut accepted = false;
        for _ in 0..8 {
            let cand = (d + a1 * u + a2 * v).normalize();
            if let Some((rc, _)) = map.eval(cand) {
                if norm(rc) < norm(r) {
                    d = cand;
                    r = rc;
                    accepted = true;
                    break;
                }
            }
            u *= 0.5;
            v *= 0.5;
        }
        if !accepted {
            return None;
        }
        // Re-aim the residual's frame at the current outgoing direction's target, so that it
        // stays well conditioned when the path turns far from the straight ray.
        if let (Target::Point(y), Some((_, (_, xe, _, _)))) = (target, map.eval(d)) {
            let w = (y - xe).normalize();
            if w.dot(map.w_ref) < 0.999 {
                map = Map::new(shape, x, eta, target, w);
                r = map.eval(d)?.0;
            }
        }
    }
    (norm(r) <= tol).then_some(d)
}

/// The directions from `x` to every refraction point on the sphere (centre `c`, radius
/// `radius`) that sends light from `target` to `x`: the zeros of the derivative of the
/// optical path along the arc of the plane through `c`, `x` and the target that the target
/// sees (module docs). In f64: the derivative's zeros near a caustic are close together.
fn sphere_directions(
    c: Vec3,
    radius: f32,
    x: Vec3,
    eta: f32,
    target: Target,
    samples: usize,
) -> [Option<DVec3>; MAX_PATHS] {
    let mut found = [None; MAX_PATHS];
    let (c, x, r, eta) = (c.as_dvec3(), x.as_dvec3(), radius as f64, eta as f64);
    let (e1, phi_max) = match target {
        Target::Point(y) => {
            let v = y.as_dvec3() - c;
            let l = v.length();
            if l <= r {
                return found;
            }
            (v / l, (r / l).acos())
        }
        Target::Direction(w) => (w.as_dvec3().normalize(), std::f64::consts::FRAC_PI_2),
    };
    let xr = x - c;
    let mut e2 = xr - e1 * xr.dot(e1);
    if e2.length_squared() < 1e-24 {
        // x on the axis: any plane through it holds the on-axis path.
        e2 = e1.any_orthonormal_vector();
    }
    let e2 = e2.normalize();
    let point = |phi: f64| c + (e1 * phi.cos() + e2 * phi.sin()) * r;
    // The optical path's first and second derivatives in phi, in closed form: with
    // `a = x_e - x = A u`, `b = y - x_e = B v`, `t = dx_e/dphi`, `t' = -(x_e - c)`:
    // `f' = eta u.t - v.t` and `f'' = eta ((t.t - (u.t)^2) / A + u.t') + (t.t - (v.t)^2) / B
    // - v.t'` (for a direction `v = e1` and its `1 / B` term vanishes).
    let derivatives_at = |sin: f64, cos: f64| -> (f64, f64) {
        let radial = e1 * cos + e2 * sin;
        let xe = c + radial * r;
        let t = (e2 * cos - e1 * sin) * r;
        let t2 = -radial * r;
        let a = xe - x;
        let big_a = a.length().max(1e-300);
        let u = a / big_a;
        let (ut, tt) = (u.dot(t), t.dot(t));
        let inside = eta * ut;
        let inside2 = eta * ((tt - ut * ut) / big_a + u.dot(t2));
        match target {
            Target::Point(y) => {
                let b = y.as_dvec3() - xe;
                let big_b = b.length().max(1e-300);
                let v = b / big_b;
                let vt = v.dot(t);
                (inside - vt, inside2 + (tt - vt * vt) / big_b - v.dot(t2))
            }
            Target::Direction(_) => (inside - e1.dot(t), inside2 - e1.dot(t2)),
        }
    };
    let derivatives = |phi: f64| {
        let (sin, cos) = phi.sin_cos();
        derivatives_at(sin, cos)
    };
    let derivative = |phi: f64| derivatives(phi).0;
    let second = |phi: f64| derivatives(phi).1;
    // The open arc the target sees; its ends are grazing exits, whose transmission is zero.
    let lim = phi_max * (1.0 - 1e-6);
    let n = samples;
    let at = |i: usize| -lim + 2.0 * lim * (i as f64) / (n as f64);
    let mut k = 0;
    let mut keep = |root: f64| {
        if k < MAX_PATHS {
            found[k] = Some(point(root));
            k += 1;
        }
    };
    // The samples' sines and cosines by rotation (one sin_cos for the step): the search is
    // most of the exact connection's cost.
    let (step_sin, step_cos) = (2.0 * lim / n as f64).sin_cos();
    let (mut sin, mut cos) = (-lim).sin_cos();
    let (mut a, (mut fa, mut sa)) = (at(0), derivatives_at(sin, cos));
    for i in 1..=n {
        let b = at(i);
        (sin, cos) = (sin * step_cos + cos * step_sin, cos * step_cos - sin * step_sin);
        let (fb, sb) = derivatives_at(sin, cos);
        if fa == 0.0 || fa * fb < 0.0 {
            keep(newton_root(&derivatives, a, b, fa, fb));
        } else if sa * sb < 0.0 {
            // f' turns inside the interval without changing sign at its ends: where it turns
            // back across zero there are two roots, a pair at a caustic's fold (one sample
            // interval holds at most one turn at this sampling).
            let e = secant_root(&second, a, b, sa, sb);
            let fe = derivative(e);
            if fe * fa < 0.0 {
                keep(newton_root(&derivatives, a, e, fa, fe));
                keep(newton_root(&derivatives, e, b, fe, fb));
            }
        }
        (a, fa, sa) = (b, fb, sb);
    }
    found
}

/// A root of `f` in `[a, b]`, where `f(a) = fa` and `f(b) = fb` differ in sign (or `fa` is
/// 0), with `fd(x) = (f(x), f'(x))`: Newton's method kept inside the bracket, which it
/// shrinks at every step (a step that would leave it bisects instead). From the secant
/// point of the bracket it reaches f64 precision in three or four steps where the Illinois
/// method ([`secant_root`]) takes about ten: this search is most of the exact connection's
/// cost.
fn newton_root(fd: &impl Fn(f64) -> (f64, f64), a: f64, b: f64, fa: f64, fb: f64) -> f64 {
    if fa == 0.0 {
        return a;
    }
    if fb == 0.0 {
        return b;
    }
    // Oriented so that f(lo) < 0 < f(hi).
    let (mut lo, mut hi) = if fa < 0.0 { (a, b) } else { (b, a) };
    let mut x = (a * fb - b * fa) / (fb - fa);
    for _ in 0..40 {
        let (f, d) = fd(x);
        if f == 0.0 {
            return x;
        }
        if f < 0.0 {
            lo = x;
        } else {
            hi = x;
        }
        let newton = x - f / d;
        let next = if newton.is_finite() && (newton - lo) * (newton - hi) < 0.0 {
            newton
        } else {
            0.5 * (lo + hi)
        };
        if (next - x).abs() <= 1e-12 * (1.0 + x.abs()) || (hi - lo).abs() < 1e-13 {
            return next;
        }
        x = next;
    }
    x
}

/// A root of `f` in `[a, b]`, where `f(a) = fa` and `f(b) = fb` differ in sign (or `fa`
/// is 0): the Illinois variant of regula falsi, a handful of steps to f64 precision where
/// bisection takes fifty.
fn secant_root(f: &impl Fn(f64) -> f64, a: f64, b: f64, fa: f64, fb: f64) -> f64 {
    if fa == 0.0 {
        return a;
    }
    let (mut lo, mut hi, mut flo, mut fhi) = (a, b, fa, fb);
    let mut root = 0.5 * (a + b);
    let mut side = 0;
    for _ in 0..40 {
        if (hi - lo).abs() < 1e-11 {
            break;
        }
        root = (lo * fhi - hi * flo) / (fhi - flo);
        let fr = f(root);
        if fr == 0.0 {
            break;
        }
        if (fr < 0.0) == (flo < 0.0) {
            (lo, flo) = (root, fr);
            if side == -1 {
                fhi *= 0.5;
            }
            side = -1;
        } else {
            (hi, fhi) = (root, fr);
            if side == 1 {
                flo *= 0.5;
            }
            side = 1;
        }
    }
    root
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::cuboid::Cuboid;
    use crate::geometry::sphere::Sphere;

    fn sphere() -> Shape {
        Shape::Sphere(Sphere {
            centre: Vec3::ZERO,
            radius: 1.0,
        })
    }

    /// Snell's law holds at every solution: the tangential components of `eta w_in` and
    /// `w_out` agree, and the outgoing ray passes through the light.
    #[test]
    fn solutions_obey_snell_and_reach_the_light() {
        let s = sphere();
        let y = Vec3::new(2.0, 3.0, -1.0);
        for x in [
            Vec3::new(0.3, -0.2, 0.5),
            Vec3::new(-0.7, -0.5, 0.2),
            Vec3::new(0.0, 0.9, 0.1),
        ] {
            let paths = refracted_paths(&s, x, 1.4, Target::Point(y));
            assert!(!paths.is_empty(), "{x}");
            for p in paths.iter() {
                let n = p.exit_point.normalize();
                let tin = p.wi * 1.4 - n * (p.wi * 1.4).dot(n);
                let tout = p.w_out - n * p.w_out.dot(n);
                assert!((tin - tout).length() < 1e-4, "{tin} {tout}");
                let miss = (y - p.exit_point).cross(p.w_out).length();
                assert!(miss < 1e-3, "{miss}");
            }
        }
    }

    /// At eta = 1 the one path is the straight shadow ray and the spread is `r^2`.
    #[test]
    fn index_matched_path_is_straight() {
        let s = sphere();
        let x = Vec3::new(0.2, 0.1, -0.3);
        let y = Vec3::new(1.0, 4.0, 2.0);
        let paths = refracted_paths(&s, x, 1.0, Target::Point(y));
        assert_eq!(paths.len(), 1);
        let p = paths.iter().next().unwrap();
        assert!((p.wi - (y - x).normalize()).length() < 1e-4);
        let r2 = (y - x).length_squared();
        assert!((p.spread / r2 - 1.0).abs() < 2e-3, "{} vs {r2}", p.spread);
    }

    /// A flat boundary (the top face of a box, solved by Newton's method): the paraxial
    /// spread `(a + eta b)^2` for a light on the normal, and `eta^2 cos_in / cos_out` for a
    /// direction.
    #[test]
    fn flat_boundary_spread_matches_closed_form() {
        let slab = Shape::Cuboid(Cuboid {
            min: Vec3::new(-50.0, -50.0, -50.0),
            max: Vec3::new(50.0, 0.0, 50.0),
            origin: Vec3::ZERO,
        });
        let (a, b, eta) = (0.5f32, 2.0f32, 1.3f32);
        let x = Vec3::new(0.0, -a, 0.0);
        let p = refracted_paths(&slab, x, eta, Target::Point(Vec3::new(0.0, b, 0.0)));
        let p = p.iter().next().expect("a path");
        let expect = (a + eta * b).powi(2);
        assert!((p.spread / expect - 1.0).abs() < 2e-3, "{} vs {expect}", p.spread);
        // Directions 0 to 70 degrees from the normal, and a light point off the normal,
        // where Snell's law fixes the exit.
        for deg in [0.0f32, 20.0, 40.0, 70.0] {
            let w = Vec3::new(deg.to_radians().sin(), deg.to_radians().cos(), 0.0);
            let p = refracted_paths(&slab, x, eta, Target::Direction(w));
            let p = p.iter().next().expect("a path");
            let (cos_out, cos_in) = (w.y, p.wi.y);
            let expect = eta * eta * cos_in / cos_out;
            assert!(
                (p.spread / expect - 1.0).abs() < 2e-3,
                "{deg}: {} vs {expect}",
                p.spread
            );
            assert!((p.wi.x * eta - w.x).abs() < 1e-5, "Snell at {deg}");
        }
    }

    /// The closed-form spread of a sphere's path (ray differentials in f64) agrees with the
    /// difference quotient of the map the solver inverts (the meshes' spread), for a light
    /// point and a direction.
    #[test]
    fn the_closed_form_spread_agrees_with_the_difference_quotient() {
        let s = sphere();
        let x = Vec3::new(0.2, -0.3, 0.1);
        for target in [
            Target::Point(Vec3::new(2.0, 2.5, 1.0)),
            Target::Direction(Vec3::new(-0.3, 0.8, 0.5).normalize()),
        ] {
            let p = refracted_paths(&s, x, 1.4, target);
            let p = p.iter().next().expect("a path");
            let fd = finish(&s, x, 1.4, target, p.wi, 1e-3).expect("the same path").spread;
            assert!((fd / p.spread - 1.0).abs() < 2e-3, "{fd} vs {}", p.spread);
        }
    }

    /// Newton's method (the path of meshes and boxes) finds the sphere's principal solution.
    #[test]
    fn newton_agrees_with_the_sphere_search() {
        let s = sphere();
        let y = Vec3::new(-3.0, 1.0, 2.5);
        for x in [
            Vec3::new(0.3, -0.2, 0.5),
            Vec3::new(-0.4, 0.6, -0.2),
            Vec3::new(0.1, 0.0, 0.0),
        ] {
            let tol = tolerance(x, Target::Point(y));
            let d = newton(&s, x, 1.5, Target::Point(y), tol).expect("converges");
            let all = refracted_paths(&s, x, 1.5, Target::Point(y));
            assert!(all.iter().any(|p| p.wi.dot(d) > 1.0 - 1e-6), "{x}");
        }
    }

    /// What the sphere search's [`SPHERE_SAMPLES`] angles miss against a dense search (1024
    /// angles): the light, weighted as the renderer weighs it (`F_t eta^2 r^2 / S` times the
    /// transmittance of an extinction 4), summed over points throughout a unit sphere and
    /// lights around it at eta 1.3 and 1.5, differs by at most 0.02 %. (Missed pairs of
    /// solutions lie at a caustic's fold, where they are close and their sum small.)
    #[test]
    fn the_sphere_search_finds_the_light_of_a_dense_search() {
        let mut rng = crate::sampling::Pcg32::new(7, 1);
        for eta in [1.3f32, 1.5] {
            let (mut sparse, mut dense) = (0.0f64, 0.0f64);
            for _ in 0..2000 {
                let mut x;
                loop {
                    x = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 2.0 - 1.0;
                    if x.length() < 0.999 {
                        break;
                    }
                }
                let dir = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 2.0 - 1.0;
                let y = dir.normalize_or(Vec3::Y) * (1.5 + 4.0 * rng.next_f32());
                let target = Target::Point(y);
                let r2 = (y - x).length_squared();
                let light = |n: usize| -> f64 {
                    sphere_directions(Vec3::ZERO, 1.0, x, eta, target, n)
                        .into_iter()
                        .flatten()
                        .filter_map(|xe| finish_sphere(Vec3::ZERO, 1.0, x, eta, target, xe))
                        .map(|p| {
                            let ft = 1.0 - crate::medium::fresnel::fr_dielectric(p.cos_exit, 1.0 / eta);
                            (ft * eta * eta * r2 / p.spread * (-4.0 * p.exit.t).exp()) as f64
                        })
                        .sum()
                };
                let (a, b) = (light(SPHERE_SAMPLES), light(1024));
                sparse += a;
                dense += b;
            }
            assert!((sparse / dense - 1.0).abs() < 2e-4, "eta {eta}: {sparse} vs {dense}");
        }
    }

    /// Behind a ball lens the light arrives by several paths (its caustic): from a point near
    /// the far pole, the on-axis path and a symmetric pair.
    #[test]
    fn several_paths_near_the_caustic() {
        let s = sphere();
        let x = Vec3::new(0.0, -0.95, 0.02);
        let paths = refracted_paths(&s, x, 1.5, Target::Direction(Vec3::Y));
        assert!(paths.len() >= 2, "{}", paths.len());
    }
}
