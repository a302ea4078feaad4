//! Infinite plane, used for floors and walls of opaque diffuse material. World space.

use glam::Vec3;

use super::ray::Ray;

/// The plane through `point` with unit normal `normal`.
#[derive(Clone, Copy, Debug)]
pub struct Plane {
    /// A point on the plane, world space.
    pub point: Vec3,
    /// Unit normal; the plane is two-sided for shading.
    pub normal: Vec3,
}

impl Plane {
    /// The intersection with `t_min < t < t_max`.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<f32> {
        let denom = self.normal.dot(ray.d);
        if denom.abs() < 1e-12 {
            return None;
        }
        let t = (self.point - ray.o).dot(self.normal) / denom;
        (t > t_min && t < t_max).then_some(t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hits_from_both_sides_and_misses_parallel() {
        let p = Plane {
            point: Vec3::new(0.0, -1.0, 0.0),
            normal: Vec3::Y,
        };
        let down = Ray::new(Vec3::ZERO, Vec3::NEG_Y);
        assert!((p.intersect(&down, 0.0, f32::INFINITY).unwrap() - 1.0).abs() < 1e-6);
        let up = Ray::new(Vec3::new(0.0, -3.0, 0.0), Vec3::Y);
        assert!((p.intersect(&up, 0.0, f32::INFINITY).unwrap() - 2.0).abs() < 1e-6);
        assert!(p
            .intersect(&Ray::new(Vec3::ZERO, Vec3::X), 0.0, f32::INFINITY)
            .is_none());
    }
}
