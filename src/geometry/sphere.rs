//! Analytic sphere: ray intersection (both roots) and the inside test. World space.
//!
//! The quadratic is solved in the numerically stable form of pbrt-v4 (`shapes.h`,
//! `Sphere::BasicIntersect`): the discriminant is computed as `r^2 - |o - (o.d) d|^2`, which
//! does not cancel for rays starting far away, and the second root comes from `c / q`.
//!
//! The roots and the inside test are computed in f64. In f32, `o - centre` and `|o - c|^2 -
//! r^2` are rounded at the scale of the sphere (for a radius-1e4 sphere, ~1e-3 in position),
//! which is far coarser than the surface offset of rays leaving a hit (relative to the hit
//! point's own magnitude, see [`super::ray::offset_origin`]): a ray started just inside a large
//! sphere, or one far from the origin, would be found outside and re-hit the surface it left
//! (black view segments, shadow acne). In f64 the only error left is the f32 representation
//! of the points themselves, which the offset covers.

use glam::Vec3;

use super::ray::Ray;

/// A sphere of `radius` around `centre`.
#[derive(Clone, Copy, Debug)]
pub struct Sphere {
    /// Centre, world space.
    pub centre: Vec3,
    /// Radius, scene units (> 0).
    pub radius: f32,
}

impl Sphere {
    /// Both ray parameters where the ray's line meets the sphere, `t0 <= t1`, or `None`.
    #[inline]
    pub fn roots(&self, ray: &Ray) -> Option<(f32, f32)> {
        let oc = ray.o.as_dvec3() - self.centre.as_dvec3();
        let d = ray.d.as_dvec3();
        let r = self.radius as f64;
        let b = oc.dot(d);
        // |oc - b d|^2 is the squared distance from the centre to the line.
        let perp = oc - d * b;
        let disc = r * r - perp.length_squared();
        if disc < 0.0 {
            return None;
        }
        let root = disc.sqrt();
        let q = if b > 0.0 { -b - root } else { -b + root };
        let c = oc.length_squared() - r * r;
        let (mut t0, mut t1) = if q != 0.0 { (c / q, q) } else { (-root, root) };
        if t0 > t1 {
            std::mem::swap(&mut t0, &mut t1);
        }
        Some((t0 as f32, t1 as f32))
    }

    /// The first intersection with `t_min < t < t_max`.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<f32> {
        let (t0, t1) = self.roots(ray)?;
        if t0 > t_min && t0 < t_max {
            Some(t0)
        } else if t1 > t_min && t1 < t_max {
            Some(t1)
        } else {
            None
        }
    }

    /// Outward unit normal at a point on the surface.
    #[inline]
    pub fn normal(&self, p: Vec3) -> Vec3 {
        (p - self.centre) / self.radius
    }

    /// True when `p` is strictly inside.
    #[inline]
    pub fn contains(&self, p: Vec3) -> bool {
        let r = self.radius as f64;
        (p.as_dvec3() - self.centre.as_dvec3()).length_squared() < r * r
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ray_through_centre_hits_both_sides() {
        let s = Sphere {
            centre: Vec3::ZERO,
            radius: 2.0,
        };
        let r = Ray::new(Vec3::new(0.0, 0.0, 10.0), Vec3::NEG_Z);
        let (t0, t1) = s.roots(&r).unwrap();
        assert!((t0 - 8.0).abs() < 1e-5 && (t1 - 12.0).abs() < 1e-5);
    }

    #[test]
    fn ray_from_inside_exits_once_and_grazing_ray_misses_outside() {
        let s = Sphere {
            centre: Vec3::ZERO,
            radius: 1.0,
        };
        let r = Ray::new(Vec3::new(0.3, 0.1, 0.0), Vec3::X);
        let t = s.intersect(&r, 0.0, f32::INFINITY).unwrap();
        assert!((r.at(t).length() - 1.0).abs() < 1e-6);
        let miss = Ray::new(Vec3::new(0.0, 1.0001, 5.0), Vec3::NEG_Z);
        assert!(s.intersect(&miss, 0.0, f32::INFINITY).is_none());
    }

    #[test]
    fn far_away_ray_is_accurate() {
        let s = Sphere {
            centre: Vec3::ZERO,
            radius: 1.0,
        };
        let r = Ray::new(Vec3::new(0.0, 0.5, 1.0e5), Vec3::NEG_Z);
        let t = s.intersect(&r, 0.0, f32::INFINITY).unwrap();
        let p = r.at(t);
        assert!((p.z - 0.75f32.sqrt()).abs() < 2e-2, "{p}");
    }

    #[test]
    fn a_ray_just_inside_a_large_distant_sphere_finds_the_far_side() {
        // Radius 1e4, touching the origin from below: 1e-4 inside is far below f32 rounding
        // of |o - c|^2 - r^2 at this scale, but not of the points themselves.
        let s = Sphere {
            centre: Vec3::new(0.0, -1.0e4, 0.0),
            radius: 1.0e4,
        };
        let d = Vec3::new(0.6, -0.8, 0.0);
        let inside = Ray::new(Vec3::new(0.0, -1.0e-4, 0.0), d);
        let t = s.intersect(&inside, 0.0, f32::INFINITY).unwrap();
        assert!((t - 1.6e4).abs() < 1.0, "{t}");
        assert!(s.contains(inside.o));
        let outside = Ray::new(Vec3::new(0.0, 1.0e-4, 0.0), -d);
        assert!(s.intersect(&outside, 0.0, f32::INFINITY).is_none());
        assert!(!s.contains(outside.o));
    }
}
