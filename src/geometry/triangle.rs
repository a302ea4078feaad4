//! Watertight ray-triangle intersection (Woop, Benthin and Wald 2013, "Watertight
//! Ray/Triangle Intersection", JCGT 2(1)), in the form of pbrt-v4 (`shapes.cpp`,
//! `IntersectTriangle`). World space, scene units.
//!
//! The triangle is moved into a ray-aligned frame: translated so the ray origin is at 0,
//! permuted so the largest direction component is z, and sheared so the ray runs along +z.
//! The hit test then reduces to the signs of three 2D edge functions of the sheared vertices.
//! Each edge function depends only on the edge's two vertices and the ray, so two triangles
//! sharing an edge compute the same value (with opposite sign) for it: a ray through a shared
//! edge or vertex gets `e = 0` there and is accepted by at least one of the triangles, never
//! by none. Exact zeros are recomputed in f64 (pbrt-v4's fallback) so near-edge rays are not
//! decided by f32 cancellation. Finally `t` is required to exceed a conservative bound on its
//! own rounding error (pbrt-v4's `deltaT`, Pharr et al. 4th ed. section 6.8.4), so a ray
//! leaving a triangle never reports that triangle again at `t ~ 0`.

use glam::Vec3;

/// A ray prepared for triangle tests: the permutation and shear of Woop et al. section 3.
#[derive(Clone, Copy, Debug)]
pub struct RayTri {
    o: Vec3,
    k: [usize; 3],
    shear: Vec3,
}

/// A triangle hit: ray parameter and barycentric weights of the three vertices.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleHit {
    /// Ray parameter of the hit, `> 0`.
    pub t: f32,
    /// Barycentric weights of `p0`, `p1`, `p2` (non-negative, summing to 1).
    pub b: [f32; 3],
}

/// `gamma(n) = n eps / (1 - n eps)`, the relative error bound of n f32 operations
/// (Higham; pbrt-v4 `gamma`), with eps the unit roundoff.
#[inline]
fn gamma(n: i32) -> f32 {
    let e = f32::EPSILON * 0.5 * n as f32;
    e / (1.0 - e)
}

/// `a b - c d` with one rounding error (Kahan's algorithm via FMA, pbrt-v4
/// `DifferenceOfProducts`).
#[inline]
fn difference_of_products(a: f32, b: f32, c: f32, d: f32) -> f32 {
    let cd = c * d;
    let err = (-c).mul_add(d, cd);
    let dop = a.mul_add(b, -cd);
    dop + err
}

impl RayTri {
    /// Prepares the ray `o + t d` (`d` need not be unit length, but must be non-zero).
    #[inline]
    pub fn new(o: Vec3, d: Vec3) -> Self {
        let a = d.abs();
        let kz = if a.x > a.y && a.x > a.z {
            0
        } else if a.y > a.z {
            1
        } else {
            2
        };
        let kx = (kz + 1) % 3;
        let ky = (kx + 1) % 3;
        let dz = d[kz];
        RayTri {
            o,
            k: [kx, ky, kz],
            shear: Vec3::new(-d[kx] / dz, -d[ky] / dz, 1.0 / dz),
        }
    }

    #[inline]
    fn local(&self, p: Vec3) -> Vec3 {
        let q = p - self.o;
        let z = q[self.k[2]];
        Vec3::new(q[self.k[0]] + self.shear.x * z, q[self.k[1]] + self.shear.y * z, z)
    }

    /// The hit with `0 < t < t_max` on the triangle `(p0, p1, p2)`, either winding.
    #[inline]
    pub fn intersect(&self, p0: Vec3, p1: Vec3, p2: Vec3, t_max: f32) -> Option<TriangleHit> {
        let (mut a, mut b, mut c) = (self.local(p0), self.local(p1), self.local(p2));
        let mut e0 = difference_of_products(b.x, c.y, b.y, c.x);
        let mut e1 = difference_of_products(c.x, a.y, c.y, a.x);
        let mut e2 = difference_of_products(a.x, b.y, a.y, b.x);
        if e0 == 0.0 || e1 == 0.0 || e2 == 0.0 {
            let f = |px: f32, py: f32, qx: f32, qy: f32| (px as f64 * qy as f64 - py as f64 * qx as f64) as f32;
            e0 = f(b.x, b.y, c.x, c.y);
            e1 = f(c.x, c.y, a.x, a.y);
            e2 = f(a.x, a.y, b.x, b.y);
        }
        if (e0 < 0.0 || e1 < 0.0 || e2 < 0.0) && (e0 > 0.0 || e1 > 0.0 || e2 > 0.0) {
            return None;
        }
        let det = e0 + e1 + e2;
        if det == 0.0 {
            return None;
        }
        a.z *= self.shear.z;
        b.z *= self.shear.z;
        c.z *= self.shear.z;
        let t_scaled = e0 * a.z + e1 * b.z + e2 * c.z;
        if det < 0.0 && (t_scaled >= 0.0 || t_scaled < t_max * det) {
            return None;
        }
        if det > 0.0 && (t_scaled <= 0.0 || t_scaled > t_max * det) {
            return None;
        }
        let inv_det = 1.0 / det;
        let t = t_scaled * inv_det;
        // Conservative bound on the rounding error of t (pbrt-v4 eqs. 6.28-6.31).
        let max_z = a.z.abs().max(b.z.abs()).max(c.z.abs());
        let max_x = a.x.abs().max(b.x.abs()).max(c.x.abs());
        let max_y = a.y.abs().max(b.y.abs()).max(c.y.abs());
        let delta_z = gamma(3) * max_z;
        let delta_x = gamma(5) * (max_x + max_z);
        let delta_y = gamma(5) * (max_y + max_z);
        let delta_e = 2.0 * (gamma(2) * max_x * max_y + delta_y * max_x + delta_x * max_y);
        let max_e = e0.abs().max(e1.abs()).max(e2.abs());
        let delta_t = 3.0 * (gamma(3) * max_e * max_z + delta_e * max_z + delta_z * max_e) * inv_det.abs();
        if t <= delta_t || !t.is_finite() {
            return None;
        }
        Some(TriangleHit {
            t,
            b: [e0 * inv_det, e1 * inv_det, e2 * inv_det],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::ray::offset_origin;
    use crate::sampling::Pcg32;

    const P0: Vec3 = Vec3::new(0.0, 0.0, 0.0);
    const P1: Vec3 = Vec3::new(1.0, 0.0, 0.0);
    const P2: Vec3 = Vec3::new(0.0, 1.0, 0.0);

    #[test]
    fn hits_inside_with_correct_t_and_barycentrics() {
        let r = RayTri::new(Vec3::new(0.25, 0.5, 2.0), Vec3::NEG_Z);
        let h = r.intersect(P0, P1, P2, f32::INFINITY).unwrap();
        assert!((h.t - 2.0).abs() < 1e-6);
        // p = b0 p0 + b1 p1 + b2 p2 = (b1, b2).
        assert!((h.b[1] - 0.25).abs() < 1e-6 && (h.b[2] - 0.5).abs() < 1e-6);
        assert!((h.b.iter().sum::<f32>() - 1.0).abs() < 1e-6);
        // Either winding, either side.
        assert!(r.intersect(P0, P2, P1, f32::INFINITY).is_some());
        let up = RayTri::new(Vec3::new(0.25, 0.5, -2.0), Vec3::Z);
        assert!((up.intersect(P0, P1, P2, f32::INFINITY).unwrap().t - 2.0).abs() < 1e-6);
    }

    #[test]
    fn misses_outside_behind_beyond_t_max_and_parallel() {
        let r = RayTri::new(Vec3::new(0.8, 0.8, 2.0), Vec3::NEG_Z);
        assert!(r.intersect(P0, P1, P2, f32::INFINITY).is_none());
        let behind = RayTri::new(Vec3::new(0.2, 0.2, 2.0), Vec3::Z);
        assert!(behind.intersect(P0, P1, P2, f32::INFINITY).is_none());
        let short = RayTri::new(Vec3::new(0.2, 0.2, 2.0), Vec3::NEG_Z);
        assert!(short.intersect(P0, P1, P2, 1.5).is_none());
        let parallel = RayTri::new(Vec3::new(-1.0, 0.2, 0.0), Vec3::X);
        assert!(parallel.intersect(P0, P1, P2, f32::INFINITY).is_none());
    }

    #[test]
    fn edges_and_vertices_are_hit() {
        for p in [Vec3::new(0.5, 0.0, 0.0), Vec3::new(0.5, 0.5, 0.0), P0, P1, P2] {
            let r = RayTri::new(p + Vec3::new(0.0, 0.0, 3.0), Vec3::NEG_Z);
            let h = r.intersect(P0, P1, P2, f32::INFINITY);
            assert!(h.is_some_and(|h| (h.t - 3.0).abs() < 1e-6), "{p}");
        }
    }

    /// Watertightness: rays through points on the shared diagonal of a quad, at random
    /// directions, hit at least one of its two triangles, never none.
    #[test]
    fn shared_edge_is_watertight() {
        let mut rng = Pcg32::new(3, 7);
        let q = [
            Vec3::new(-0.3, 0.1, 0.2),
            Vec3::new(1.7, -0.2, 0.4),
            Vec3::new(1.9, 1.3, -0.3),
            Vec3::new(0.1, 1.1, 0.1),
        ];
        let n_a = (q[1] - q[0]).cross(q[2] - q[0]);
        let n_b = (q[2] - q[0]).cross(q[3] - q[0]);
        for _ in 0..20_000 {
            let s = rng.next_f32();
            let on_edge = q[0].lerp(q[2], s);
            let d = Vec3::new(rng.next_f32() - 0.5, rng.next_f32() - 0.5, rng.next_f32() + 0.1).normalize();
            // The ray must cross the fold, not graze it: both planes face it the same way.
            // (Seen edge-on, a point a rounding error off the edge is rightly missed.)
            if n_a.dot(d).signum() != n_b.dot(d).signum() {
                continue;
            }
            let o = on_edge - d * (1.0 + 3.0 * rng.next_f32());
            let r = RayTri::new(o, d);
            let a = r.intersect(q[0], q[1], q[2], f32::INFINITY);
            let b = r.intersect(q[0], q[2], q[3], f32::INFINITY);
            assert!(a.is_some() || b.is_some(), "leak at {on_edge} along {d}");
        }
    }

    /// A ray leaving a triangle from an origin moved off it by [`offset_origin`], at any angle
    /// down to grazing, never reports that triangle again.
    #[test]
    fn offset_leaving_ray_does_not_rehit_its_triangle() {
        let mut rng = Pcg32::new(9, 1);
        let (p0, p1, p2) = (
            Vec3::new(10.0, 3.0, -2.0),
            Vec3::new(13.0, 4.0, -1.0),
            Vec3::new(11.0, 7.0, 1.0),
        );
        let n = (p1 - p0).cross(p2 - p0).normalize();
        for i in 0..5_000 {
            let (u, v) = (rng.next_f32(), rng.next_f32());
            let (u, v) = if u + v > 1.0 { (1.0 - u, 1.0 - v) } else { (u, v) };
            let p = p0 + (p1 - p0) * u + (p2 - p0) * v;
            let mut d = Vec3::new(rng.next_f32() - 0.5, rng.next_f32() - 0.5, rng.next_f32() - 0.5);
            // Every fourth ray grazes: cos to the plane down to 1e-4.
            if i % 4 == 0 {
                d = (d - n * d.dot(n)).normalize() + n * (1e-4 * d.dot(n).signum());
            }
            let d = d.normalize();
            let o = offset_origin(p, n, d);
            assert!(
                RayTri::new(o, d).intersect(p0, p1, p2, f32::INFINITY).is_none(),
                "{p} {d}"
            );
        }
    }
}
