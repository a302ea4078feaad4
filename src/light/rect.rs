//! Rectangle lights: a rectangle of centre `c` and perpendicular edge vectors `e_u`, `e_v`
//! (scene units, world space) emitting radiance `L` (W/(sr scene unit^2) per channel)
//! uniformly from every point and in every direction of its emitting side(s).
//!
//! The rectangle spans `c + s e_u + t e_v` for `s, t` in [-1/2, 1/2]. Its normal is
//! `n = normalize(e_u x e_v)` (right-handed: looking against `n`, i.e. from the lit side,
//! `e_u` turns counter-clockwise onto `e_v`). One-sided lights emit into the half-space `n`
//! points into and are invisible from behind; two-sided ones emit on both sides.
//!
//! Power: a Lambertian emitter of radiance `L` has exitance `M = pi L` per emitting side, so
//! `Phi = pi A L` one-sided and `Phi = 2 pi A L` two-sided (`A = |e_u| |e_v|`). Far away
//! along `n` a one-sided light is the point light of intensity `I = L A = Phi / pi`.
//!
//! Sampling: directions uniform in the solid angle the rectangle subtends from the shading
//! point, by the area-preserving parametrization of spherical rectangles (Urena, Fajardo,
//! King 2013, "An Area-Preserving Parametrization for Spherical Rectangles", algorithm 1;
//! pbrt-v4 `SampleSphericalRectangle`), evaluated in f64 so that large and small rectangles
//! alike keep their precision. Fallback rule (a function of the shading point only, so
//! [`Rect::pdf`] knows which density [`Rect::sample`] used): where the solid angle is below
//! [`MIN_SOLID_ANGLE`] sr (far or nearly edge-on rectangles, where area sampling is close to
//! uniform in solid angle anyway, and cheaper: 1.9x a sphere light's sample against 6.6x) the point
//! is sampled uniformly by area, with solid-angle pdf `d^2 / (A |cos theta_l|)`. A point
//! within [`IN_PLANE`] times the rectangle's size of its plane sees it edge-on: no light.

use glam::{DVec3, Vec2, Vec3};
use std::f64::consts::TAU;
use thiserror::Error;

/// Below this solid angle (sr) the rectangle is sampled by area.
pub const MIN_SOLID_ANGLE: f64 = 1e-3;

/// Points closer to the rectangle's plane than this fraction of `|e_u| + |e_v|` see it
/// edge-on (zero solid angle): a few f32 ulps of the rectangle's own coordinates.
pub const IN_PLANE: f64 = 1e-6;

/// The largest `|cos|` of the angle between the edges that is taken as perpendicular
/// (within 0.11 degrees of 90: edges typed with three decimals, such as a rotated unit
/// frame, pass); `e_v` is then turned in their plane to be exactly perpendicular to `e_u`,
/// keeping its length.
pub const MAX_EDGE_COS: f32 = 2e-3;

/// Why a rectangle's edges are refused.
#[derive(Clone, Copy, Debug, Error, PartialEq)]
pub enum RectError {
    /// `edge_u` is the zero vector.
    #[error("edge_u is the zero vector: the rectangle has zero area")]
    ZeroEdgeU,
    /// `edge_v` is the zero vector.
    #[error("edge_v is the zero vector: the rectangle has zero area")]
    ZeroEdgeV,
    /// The edges are parallel.
    #[error("edge_u and edge_v are parallel: the rectangle has zero area")]
    Parallel,
    /// The edges are neither parallel nor perpendicular.
    #[error("edge_u and edge_v must be perpendicular (a rectangle), they are {0} degrees apart")]
    NotPerpendicular(f32),
}

/// A rectangle's placement, with its local frame precomputed (f64).
#[derive(Clone, Debug)]
pub struct Rect {
    centre: DVec3,
    /// Unit `e_u`, unit perpendicular `e_v`, and the normal `x x y`.
    x: DVec3,
    y: DVec3,
    n: DVec3,
    len_u: f64,
    len_v: f64,
    two_sided: bool,
}

/// A direction toward the rectangle from a point, and its density.
#[derive(Clone, Copy, Debug)]
pub struct RectSample {
    /// Unit direction from the point toward the sampled point of the rectangle.
    pub wi: Vec3,
    /// Distance to the sampled point.
    pub dist: f32,
    /// Solid-angle pdf of `wi` (> 0).
    pub pdf: f32,
}

/// The rectangle in the frame of a shading point `p`: `p` at the origin, axes `x`, `y` and
/// `z` (the normal, flipped when needed so that the rectangle lies at `z = z0 < 0`).
struct Local {
    x0: f64,
    y0: f64,
    z0: f64,
    x1: f64,
    y1: f64,
    z: DVec3,
}

/// What the spherical-rectangle sampler needs from a [`Local`].
struct Spherical {
    solid_angle: f64,
    g2_g3: f64,
    b0: f64,
    b1: f64,
}

/// The sum of the angles `arg a + arg b` in (0, 2 pi) of two complex numbers `(re, im)` with
/// `im > 0`, from one `atan2` of their product. Near 0 both lie in the first quadrant and near
/// 2 pi both in the second, so the product's imaginary part is a sum of two terms of one sign
/// there: its sign is exact where the branch cut would make it matter.
fn arg_sum(a: (f64, f64), b: (f64, f64)) -> f64 {
    let (re, im) = (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0);
    let t = im.atan2(re);
    if t < 0.0 {
        t + TAU
    } else {
        t
    }
}

impl Rect {
    /// The rectangle of centre `centre` and edges `edge_u`, `edge_v` (finite, checked by the
    /// caller). Refuses zero, parallel and non-perpendicular edges.
    pub fn new(centre: Vec3, edge_u: Vec3, edge_v: Vec3, two_sided: bool) -> Result<Rect, RectError> {
        let (u, v) = (edge_u.as_dvec3(), edge_v.as_dvec3());
        let (len_u, len_v) = (u.length(), v.length());
        if len_u == 0.0 || !len_u.is_normal() {
            return Err(RectError::ZeroEdgeU);
        }
        if len_v == 0.0 || !len_v.is_normal() {
            return Err(RectError::ZeroEdgeV);
        }
        let (x, y) = (u / len_u, v / len_v);
        let cos = x.dot(y);
        if 1.0 - cos.abs() < 1e-9 {
            return Err(RectError::Parallel);
        }
        if cos.abs() > MAX_EDGE_COS as f64 {
            return Err(RectError::NotPerpendicular(cos.acos().to_degrees() as f32));
        }
        let y = (y - x * cos).normalize();
        Ok(Rect {
            centre: centre.as_dvec3(),
            x,
            y,
            n: x.cross(y),
            len_u,
            len_v,
            two_sided,
        })
    }

    /// Centre, world space.
    pub fn centre(&self) -> Vec3 {
        self.centre.as_vec3()
    }

    /// The first edge vector.
    pub fn edge_u(&self) -> Vec3 {
        (self.x * self.len_u).as_vec3()
    }

    /// The second edge vector (perpendicular to the first).
    pub fn edge_v(&self) -> Vec3 {
        (self.y * self.len_v).as_vec3()
    }

    /// Unit normal `normalize(e_u x e_v)`: the emitting side of a one-sided light.
    pub fn normal(&self) -> Vec3 {
        self.n.as_vec3()
    }

    /// Area, scene units^2.
    pub fn area(&self) -> f32 {
        (self.len_u * self.len_v) as f32
    }

    /// Whether both sides emit.
    pub fn two_sided(&self) -> bool {
        self.two_sided
    }

    /// The rectangle seen from `p`, or `None` where `p` sees no emitting side (behind a
    /// one-sided light, or in its plane).
    fn local(&self, p: Vec3) -> Option<Local> {
        let corner = self.centre - self.x * (0.5 * self.len_u) - self.y * (0.5 * self.len_v);
        let d = corner - p.as_dvec3();
        let mut z0 = d.dot(self.n);
        let mut z = self.n;
        if z0.abs() <= IN_PLANE * (self.len_u + self.len_v) {
            return None;
        }
        if z0 > 0.0 {
            // p is behind the normal.
            if !self.two_sided {
                return None;
            }
            z0 = -z0;
            z = -z;
        }
        let (x0, y0) = (d.dot(self.x), d.dot(self.y));
        Some(Local {
            x0,
            y0,
            z0,
            x1: x0 + self.len_u,
            y1: y0 + self.len_v,
            z,
        })
    }

    /// The spherical rectangle's constants (Urena et al. 2013, section 3.1), `None` where
    /// its solid angle is below [`MIN_SOLID_ANGLE`] (area sampling).
    fn spherical(l: &Local) -> Option<Spherical> {
        let (x0, y0, z0, x1, y1) = (l.x0, l.y0, l.z0, l.x1, l.y1);
        // The interior angle gamma_i at each corner is the angle between -n_i and n_i+1, the
        // normals of the planes through p and the edges meeting there (n0 = (0, z0, -y0) /
        // |.|, n1 = (-z0, 0, x1) / |.|, n2 = (0, -z0, y1) / |.|, n3 = (z0, 0, -x0) / |.|). In
        // closed form, with the normalisations cancelling: gamma = atan2(|z0| |v|, c) for
        // the corner v and c = y0 x1, -x1 y1, x0 y1, -x0 y0. Pairs are summed by `arg_sum`
        // (two atan2 for four angles).
        let az = -z0;
        let z2 = z0 * z0;
        let g0 = (y0 * x1, az * (x1 * x1 + y0 * y0 + z2).sqrt());
        let g1 = (-x1 * y1, az * (x1 * x1 + y1 * y1 + z2).sqrt());
        let g2 = (x0 * y1, az * (x0 * x0 + y1 * y1 + z2).sqrt());
        let g3 = (-x0 * y0, az * (x0 * x0 + y0 * y0 + z2).sqrt());
        let g2_g3 = arg_sum(g2, g3);
        let solid_angle = arg_sum(g0, g1) + g2_g3 - TAU;
        // NaN (degenerate frames) falls back to area sampling too.
        if solid_angle.is_nan() || solid_angle < MIN_SOLID_ANGLE {
            return None;
        }
        Some(Spherical {
            solid_angle,
            g2_g3,
            // n0.z and n2.z.
            b0: -y0 / (z2 + y0 * y0).sqrt(),
            b1: y1 / (z2 + y1 * y1).sqrt(),
        })
    }

    /// The solid angle (sr) the emitting side subtends from `p`: exact where it is at least
    /// [`MIN_SOLID_ANGLE`], otherwise the first-order `A |cos theta_l| / d^2` from the centre.
    pub fn solid_angle(&self, p: Vec3) -> f32 {
        let Some(l) = self.local(p) else { return 0.0 };
        match Self::spherical(&l) {
            Some(s) => s.solid_angle as f32,
            None => {
                let d = self.centre - p.as_dvec3();
                (self.len_u * self.len_v * d.dot(self.n).abs() / d.length().powi(3)) as f32
            }
        }
    }

    /// A direction toward the rectangle from `p` with `u` in [0, 1)^2 (see the module doc
    /// for the density), or `None` where `p` sees no emitting side.
    pub fn sample(&self, p: Vec3, u: Vec2) -> Option<RectSample> {
        let l = self.local(p)?;
        let (ux, uy) = (u.x as f64, u.y as f64);
        let (q, pdf) = match Self::spherical(&l) {
            Some(s) => {
                // Algorithm 1 of Urena et al.: the x coordinate from the sub-rectangle of
                // solid angle u.x S, then y uniform in the arc's height h.
                let au = ux * s.solid_angle + TAU - s.g2_g3;
                let (sin_au, cos_au) = au.sin_cos();
                let fu = (cos_au * s.b0 - s.b1) / sin_au;
                let cu = (1.0 / (fu * fu + s.b0 * s.b0).sqrt())
                    .copysign(fu)
                    .clamp(-1.0 + 1e-15, 1.0 - 1e-15);
                let mut xu = -(cu * l.z0) / (1.0 - cu * cu).max(0.0).sqrt();
                if !xu.is_finite() {
                    xu = 0.0;
                }
                let xu = xu.clamp(l.x0, l.x1);
                let dd = (xu * xu + l.z0 * l.z0).sqrt();
                let h0 = l.y0 / (dd * dd + l.y0 * l.y0).sqrt();
                let h1 = l.y1 / (dd * dd + l.y1 * l.y1).sqrt();
                let hv = h0 + uy * (h1 - h0);
                let hv2 = hv * hv;
                let yv = if hv2 < 1.0 - 1e-15 {
                    (hv * dd / (1.0 - hv2).sqrt()).clamp(l.y0, l.y1)
                } else {
                    l.y1
                };
                (DVec3::new(xu, yv, l.z0), 1.0 / s.solid_angle)
            }
            None => {
                let q = DVec3::new(l.x0 + ux * self.len_u, l.y0 + uy * self.len_v, l.z0);
                let d2 = q.length_squared();
                (q, d2 * q.length() / (self.len_u * self.len_v * -l.z0))
            }
        };
        let v = self.x * q.x + self.y * q.y + l.z * q.z;
        let dist = v.length();
        let pdf = pdf as f32;
        if dist.is_nan() || dist <= 0.0 || pdf.is_nan() || pdf <= 0.0 || !pdf.is_finite() {
            return None;
        }
        Some(RectSample {
            wi: (v / dist).as_vec3(),
            dist: dist as f32,
            pdf,
        })
    }

    /// The solid-angle pdf of [`Rect::sample`] from `p` for direction `wi` (0 where `wi`
    /// misses the emitting side).
    pub fn pdf(&self, p: Vec3, wi: Vec3) -> f32 {
        let Some(l) = self.local(p) else { return 0.0 };
        let Some(t) = Self::hit_local(&l, self, wi) else {
            return 0.0;
        };
        let pdf = match Self::spherical(&l) {
            Some(s) => 1.0 / s.solid_angle,
            None => {
                let w = wi.as_dvec3().normalize();
                t * t / (self.len_u * self.len_v * w.dot(l.z).abs())
            }
        };
        pdf as f32
    }

    /// Distance along `w` from the local frame's origin to the rectangle, if it hits it.
    fn hit_local(l: &Local, r: &Rect, w: Vec3) -> Option<f64> {
        let w = w.as_dvec3();
        let wz = w.dot(l.z);
        if wz.is_nan() || wz >= 0.0 {
            return None;
        }
        let t = l.z0 / wz;
        let (hx, hy) = (t * w.dot(r.x), t * w.dot(r.y));
        (hx >= l.x0 && hx <= l.x1 && hy >= l.y0 && hy <= l.y1).then_some(t)
    }

    /// Distance along the ray (`o`, unit `d`) to an emitting side of the rectangle, if the
    /// ray meets one (a one-sided light's back: `None`).
    pub fn intersect(&self, o: Vec3, d: Vec3) -> Option<f32> {
        let l = self.local(o)?;
        Self::hit_local(&l, self, d).map(|t| t as f32)
    }

    /// Whether the rectangle meets the box [`min`, `max`] (separating-axis test over the
    /// box's axes, the normal and the edge-axis cross products; touching counts).
    pub fn overlaps_box(&self, min: Vec3, max: Vec3) -> bool {
        let (min, max) = (min.as_dvec3(), max.as_dvec3());
        let (bc, e) = ((min + max) * 0.5, (max - min) * 0.5);
        let (a, b) = (self.x * (0.5 * self.len_u), self.y * (0.5 * self.len_v));
        let c = self.centre - bc;
        let mut axes = vec![DVec3::X, DVec3::Y, DVec3::Z, self.n];
        for edge in [self.x, self.y] {
            for w in [DVec3::X, DVec3::Y, DVec3::Z] {
                let ax = edge.cross(w);
                if ax.length_squared() > 1e-12 {
                    axes.push(ax);
                }
            }
        }
        axes.iter().all(|&ax| {
            let r = a.dot(ax).abs() + b.dot(ax).abs() + e.dot(ax.abs());
            c.dot(ax).abs() <= r
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::Pcg32;

    fn rect(two_sided: bool) -> Rect {
        Rect::new(
            Vec3::new(0.2, 1.0, -0.1),
            Vec3::new(1.2, 0.0, 0.3),
            Vec3::new(-0.15, 0.0, 0.6),
            two_sided,
        )
        .unwrap()
    }

    /// Points in front of the light (its normal is -y): far, near, beside it and nearly
    /// edge-on (the last two sample by area).
    fn points() -> Vec<Vec3> {
        vec![
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(0.3, 0.95, 0.0),
            Vec3::new(2.5, 0.7, 1.0),
            Vec3::new(-3.0, 0.98, 0.2),
            Vec3::new(0.5, -40.0, 3.0),
        ]
    }

    #[test]
    fn samples_hit_the_rectangle_and_agree_with_pdf_and_intersect() {
        let r = rect(false);
        let mut rng = Pcg32::new(7, 1);
        // Also a point hovering 1e-4 in front of the light (solid angle near 2 pi).
        for p in points().into_iter().chain([Vec3::new(0.2, 1.0 - 1e-4, -0.1)]) {
            assert!(r.sample(p, Vec2::ZERO).is_some());
            for _ in 0..2000 {
                let s = r.sample(p, rng.next_vec2()).unwrap_or_else(|| panic!("{p}"));
                let t = r.intersect(p, s.wi).unwrap_or_else(|| panic!("{p} {:?}", s));
                assert!((t - s.dist).abs() <= 1e-4 * s.dist.max(1.0), "{p}: {t} vs {}", s.dist);
                let pdf = r.pdf(p, s.wi);
                assert!((pdf - s.pdf).abs() <= 1e-3 * s.pdf, "{p}: {pdf} vs {}", s.pdf);
            }
        }
    }

    #[test]
    fn pdf_integrates_to_one_over_the_solid_angle() {
        // Area sampling of the rectangle: E[pdf(wi) * A cos_l / d^2] = integral of pdf dw = 1.
        let r = rect(true);
        let mut rng = Pcg32::new(3, 5);
        let n = 200_000;
        // Two-sided: a point behind counts too.
        for p in points().into_iter().chain([Vec3::new(0.1, 2.0, 0.3)]) {
            let (mut sum, mut sum2) = (0.0f64, 0.0f64);
            for _ in 0..n {
                let u = rng.next_vec2();
                let q = r.centre() + r.edge_u() * (u.x - 0.5) + r.edge_v() * (u.y - 0.5);
                let v = (q - p).as_dvec3();
                let d = v.length();
                let cos_l = (v / d).dot(r.n).abs();
                let x = r.pdf(p, (v / d).as_vec3()) as f64 * r.area() as f64 * cos_l / (d * d);
                sum += x;
                sum2 += x * x;
            }
            let mean = sum / n as f64;
            let se = ((sum2 / n as f64 - mean * mean).max(0.0) / n as f64).sqrt();
            assert!((mean - 1.0).abs() <= 4.0 * se + 1e-4, "{p}: {mean} +- {se}");
        }
    }

    #[test]
    fn one_sided_lights_are_dark_behind_and_two_sided_are_not() {
        let (one, two) = (rect(false), rect(true));
        let behind = Vec3::new(0.2, 2.0, -0.1);
        assert!(one.sample(behind, Vec2::splat(0.5)).is_none());
        assert_eq!(one.pdf(behind, -Vec3::Y), 0.0);
        assert!(one.intersect(behind, -Vec3::Y).is_none());
        assert!(two.sample(behind, Vec2::splat(0.5)).is_some());
        assert!(two.intersect(behind, -Vec3::Y).is_some());
        // In front, one-sided: the normal e_u x e_v points to -y here.
        assert!(one.normal().y < 0.0);
        assert!(one.intersect(Vec3::new(0.2, 0.0, -0.1), Vec3::Y).is_some());
        // A ray past the edge misses.
        assert!(one.intersect(Vec3::new(3.0, 0.0, 0.0), Vec3::Y).is_none());
    }

    /// The constants as the paper computes them, from the normalised edge-plane normals and
    /// one angle each: the simple reference for `Rect::spherical`'s closed form.
    fn spherical_by_normals(l: &Local) -> (f64, f64, f64, f64) {
        let angle = |a: DVec3, b: DVec3| a.cross(b).length().atan2(a.dot(b));
        let (x0, y0, z0, x1, y1) = (l.x0, l.y0, l.z0, l.x1, l.y1);
        let n0 = DVec3::new(0.0, z0, -y0).normalize();
        let n1 = DVec3::new(-z0, 0.0, x1).normalize();
        let n2 = DVec3::new(0.0, -z0, y1).normalize();
        let n3 = DVec3::new(z0, 0.0, -x0).normalize();
        let g = [angle(-n0, n1), angle(-n1, n2), angle(-n2, n3), angle(-n3, n0)];
        (g.iter().sum::<f64>() - TAU, g[2] + g[3], n0.z, n2.z)
    }

    #[test]
    fn closed_form_constants_match_the_papers() {
        let r = rect(true);
        let mut rng = Pcg32::new(9, 9);
        let mut checked = 0;
        for k in 0..4000 {
            let scale = [0.01f32, 0.3, 3.0, 30.0][k % 4];
            let p = r.centre() + (Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 2.0 - Vec3::ONE) * scale;
            let Some(l) = r.local(p) else { continue };
            let want = spherical_by_normals(&l);
            let Some(s) = Rect::spherical(&l) else {
                assert!(want.0 < MIN_SOLID_ANGLE + 1e-9, "{p}: {want:?}");
                continue;
            };
            let got = (s.solid_angle, s.g2_g3, s.b0, s.b1);
            for (a, b) in [(got.0, want.0), (got.1, want.1), (got.2, want.2), (got.3, want.3)] {
                assert!((a - b).abs() <= 1e-9 * (1.0 + b.abs()), "{p}: {got:?} vs {want:?}");
            }
            checked += 1;
        }
        assert!(checked > 1000, "{checked}");
    }

    #[test]
    fn solid_angle_of_a_square_seen_from_its_axis() {
        // A square of side 2a at distance d on its axis: 4 asin(a^2 / (a^2 + d^2)).
        let r = Rect::new(Vec3::ZERO, Vec3::X * 2.0, Vec3::Y * 2.0, false).unwrap();
        for d in [0.05f32, 1.0, 4.0] {
            let want = 4.0 * (1.0 / (1.0 + d * d)).asin();
            let got = r.solid_angle(Vec3::new(0.0, 0.0, d));
            assert!((got - want).abs() < 1e-5 * want, "{d}: {got} vs {want}");
        }
    }

    #[test]
    fn samples_are_finite_at_awkward_points() {
        // In the plane beside an edge, on the lines through edges and corners, just off a
        // corner, far away, and for a huge and a tiny rectangle.
        let mut rng = Pcg32::new(5, 5);
        for r in [
            rect(true),
            Rect::new(Vec3::ZERO, Vec3::X * 1e5, Vec3::Z * 2e5, true).unwrap(),
            Rect::new(Vec3::ONE, Vec3::X * 1e-4, Vec3::Y * 1e-4, true).unwrap(),
        ] {
            let (c, u, v, n) = (r.centre(), r.edge_u() * 0.5, r.edge_v() * 0.5, r.normal());
            let size = u.length() + v.length();
            let pts = [
                c + u * 3.0,
                c + u + v * 4.0,
                c + u + v + n * size * 1e-5,
                c + u * 1.000_01 + n * size * 1e-3,
                c + n * size * 1e-5,
                c + u + v + (u + v + n) * 1e-6 * size,
                c + n * size * 1e4,
                c + (u + n) * size * 1e3,
            ];
            for p in pts {
                for _ in 0..200 {
                    let uv = rng.next_vec2();
                    if let Some(s) = r.sample(p, uv) {
                        assert!(
                            s.wi.is_finite() && s.dist.is_finite() && s.pdf.is_finite() && s.pdf > 0.0,
                            "{p} {s:?}"
                        );
                        assert!((s.wi.length() - 1.0).abs() < 1e-5);
                        let pdf = r.pdf(p, s.wi);
                        assert!(pdf.is_finite() && pdf >= 0.0, "{p} {pdf}");
                    }
                }
                let a = r.solid_angle(p);
                assert!(a.is_finite() && (0.0..=std::f32::consts::TAU).contains(&a), "{p} {a}");
            }
        }
    }

    #[test]
    fn bad_edges_are_refused() {
        let c = Vec3::ZERO;
        assert_eq!(
            Rect::new(c, Vec3::ZERO, Vec3::Y, false).unwrap_err(),
            RectError::ZeroEdgeU
        );
        assert_eq!(
            Rect::new(c, Vec3::X, Vec3::ZERO, false).unwrap_err(),
            RectError::ZeroEdgeV
        );
        assert_eq!(
            Rect::new(c, Vec3::X, Vec3::X * -2.0, false).unwrap_err(),
            RectError::Parallel
        );
        assert!(matches!(
            Rect::new(c, Vec3::X, Vec3::new(1.0, 1.0, 0.0), false),
            Err(RectError::NotPerpendicular(_))
        ));
    }

    #[test]
    fn box_overlap_is_exact_for_a_tilted_rectangle() {
        // A unit square in the plane x + z = 0 (tilted 45 degrees about y). The third box
        // meets the square's bounding box (|x|, |z| <= 0.35) but not the square, whose points
        // with x >= 0.2 all have z <= -0.2.
        let r = Rect::new(Vec3::ZERO, Vec3::new(1.0, 0.0, -1.0) / 2f32.sqrt(), Vec3::Y, false).unwrap();
        assert!(!r.overlaps_box(Vec3::splat(1.0), Vec3::splat(2.0)));
        assert!(r.overlaps_box(Vec3::new(-1.0, -1.0, -0.1), Vec3::new(1.0, 1.0, 0.1)));
        assert!(!r.overlaps_box(Vec3::new(0.2, -1.0, 0.2), Vec3::new(1.0, 1.0, 1.0)));
        assert!(r.overlaps_box(Vec3::new(0.2, -1.0, -0.3), Vec3::new(1.0, 1.0, 1.0)));
    }
}
