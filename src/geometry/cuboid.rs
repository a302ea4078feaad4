//! An axis-aligned box, world space: the closed boundary of a `type = "volume"` object (a
//! grid medium bounded by the grid's support), with its own object-space origin.
//!
//! Intersection is the slab method (Kay and Kajiya 1986): per axis the ray parameters of the
//! two planes, entering at the largest near parameter and leaving at the smallest far one.
//! The normal is the outward normal of the face the ray crosses.

use glam::Vec3;

use super::aabb::Aabb;
use super::ray::Ray;

/// A box `[min, max]` (world space) whose fields live in object space around `origin`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cuboid {
    /// Lower corner, world space.
    pub min: Vec3,
    /// Upper corner, world space.
    pub max: Vec3,
    /// World position of the object-space origin.
    pub origin: Vec3,
}

impl Cuboid {
    /// The first crossing of the surface with `t_min < t < t_max` and the outward normal there.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<(f32, Vec3)> {
        let inv = ray.d.recip();
        let t0 = (self.min - ray.o) * inv;
        let t1 = (self.max - ray.o) * inv;
        let (near, far) = (t0.min(t1), t0.max(t1));
        // NaN parameters (a ray in a face plane) fail the range tests below.
        let (t_in, t_out) = (near.max_element(), far.min_element());
        if t_in > t_out {
            return None;
        }
        let axis_normal = |t: Vec3, at: f32, sign: f32| {
            let a = if t.x == at {
                Vec3::X
            } else if t.y == at {
                Vec3::Y
            } else {
                Vec3::Z
            };
            a * (ray.d * a).element_sum().signum() * sign
        };
        if t_in > t_min && t_in < t_max {
            Some((t_in, axis_normal(near, t_in, -1.0)))
        } else if t_out > t_min && t_out < t_max {
            Some((t_out, axis_normal(far, t_out, 1.0)))
        } else {
            None
        }
    }

    /// True when `p` is strictly inside.
    #[inline]
    pub fn contains(&self, p: Vec3) -> bool {
        p.cmpgt(self.min).all() && p.cmplt(self.max).all()
    }

    /// The box as bounds.
    pub fn aabb(&self) -> Aabb {
        Aabb::new(self.min, self.max)
    }

    /// True when the box and `b` share a point.
    pub fn overlaps(&self, b: &Aabb) -> bool {
        self.min.cmple(b.max).all() && b.min.cmple(self.max).all()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rays_enter_and_leave_through_the_faces_they_cross() {
        let c = Cuboid {
            min: Vec3::new(-1.0, -2.0, -0.5),
            max: Vec3::new(1.0, 2.0, 0.5),
            origin: Vec3::ZERO,
        };
        let ray = Ray::new(Vec3::new(-5.0, 0.0, 0.0), Vec3::X);
        assert_eq!(c.intersect(&ray, 0.0, f32::MAX), Some((4.0, -Vec3::X)));
        assert_eq!(c.intersect(&ray, 4.0, f32::MAX), Some((6.0, Vec3::X)));
        let down = Ray::new(Vec3::new(0.2, 0.0, 3.0), -Vec3::Z);
        assert_eq!(c.intersect(&down, 0.0, f32::MAX), Some((2.5, Vec3::Z)));
        let miss = Ray::new(Vec3::new(0.0, 3.0, 3.0), -Vec3::Z);
        assert_eq!(c.intersect(&miss, 0.0, f32::MAX), None);
        assert!(c.contains(Vec3::new(0.9, -1.9, 0.0)) && !c.contains(Vec3::new(1.1, 0.0, 0.0)));
    }
}
