//! Analytic sphere: ray intersection (both roots) and the inside test. World space.
//!
//! The quadratic is solved in the numerically stable form of pbrt-v4 (`shapes.h`,
//! `Sphere::BasicIntersect`): the discriminant is computed as `r^2 - |o - (o.d) d|^2`, which
//! does not cancel for rays starting far away, and the second root comes from `c / q`.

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
        let oc = ray.o - self.centre;
        let b = oc.dot(ray.d);
        // |oc - b d|^2 is the squared distance from the centre to the line.
        let perp = oc - ray.d * b;
        let disc = self.radius * self.radius - perp.length_squared();
        if disc < 0.0 {
            return None;
        }
        let root = disc.sqrt();
        let q = if b > 0.0 { -b - root } else { -b + root };
        let c = oc.length_squared() - self.radius * self.radius;
        let (mut t0, mut t1) = if q != 0.0 { (c / q, q) } else { (-root, root) };
        if t0 > t1 {
            std::mem::swap(&mut t0, &mut t1);
        }
        Some((t0, t1))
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
        (p - self.centre).length_squared() < self.radius * self.radius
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
}
