//! The top level of the scene's two-level acceleration structure: a BVH over the bounds of
//! the scene's bounded objects (spheres, meshes, volumes), above each mesh's own BVH over its
//! triangles (`geometry::bvh`), as in pbrt-v4's and Embree's instance/primitive split.
//! Unbounded objects (planes) are tested on their own. World space.
//!
//! Two levels rather than one BVH over every triangle: analytic spheres and volume boxes are
//! not triangles, a mesh keeps its own tree (built and validated when it is loaded), and the
//! top level stays small. The closest hit is the same as testing every object in turn; a
//! test checks it.

use crate::geometry::bvh::Bvh;
use crate::geometry::{Ray, SurfaceHit};

use super::{Hit, Object};

/// The object hierarchy of a scene.
#[derive(Debug)]
pub struct TopLevel {
    bvh: Bvh,
    /// Primitive `k` of `bvh` is object `bounded[k]`.
    bounded: Vec<usize>,
    /// Objects without bounds, tested one by one.
    unbounded: Vec<usize>,
}

impl TopLevel {
    /// Builds the hierarchy over `objects`.
    pub fn build(objects: &[Object]) -> TopLevel {
        let (mut boxes, mut bounded, mut unbounded) = (Vec::new(), Vec::new(), Vec::new());
        for (i, o) in objects.iter().enumerate() {
            match o.shape.bounds() {
                Some(b) => {
                    boxes.push(b);
                    bounded.push(i);
                }
                None => unbounded.push(i),
            }
        }
        TopLevel {
            bvh: Bvh::build(&boxes),
            bounded,
            unbounded,
        }
    }

    /// The closest hit with `t_min < t < t_max`.
    pub fn intersect(&self, objects: &[Object], ray: &Ray, t_min: f32, t_max: f32) -> Option<Hit> {
        let mut best: Option<Hit> = None;
        let mut t_best = t_max;
        for &i in &self.unbounded {
            if let Some(h) = objects[i].shape.intersect(ray, t_min, t_best) {
                t_best = h.t;
                best = Some(Hit { surface: h, object: i });
            }
        }
        let mut found: Option<(usize, SurfaceHit)> = None;
        self.bvh.closest(ray.o, ray.d, t_best, |k, t_cur| {
            let i = self.bounded[k];
            let h = objects[i].shape.intersect(ray, t_min, t_cur.min(t_best))?;
            found = Some((i, h));
            Some(h.t)
        });
        if let Some((i, h)) = found.filter(|(_, h)| h.t < t_best) {
            best = Some(Hit { surface: h, object: i });
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use crate::geometry::Ray;
    use crate::sampling::Pcg32;
    use crate::scene::parse_scene;
    use glam::Vec3;

    #[test]
    fn closest_hit_equals_testing_every_object() {
        // 40 spheres of random sizes, a plane and a mesh-free box of space: random rays.
        let mut rng = Pcg32::new(8, 8);
        let mut src = String::from(
            "[camera]\nposition = [0, 0, 30]\n[materials.d]\ntype = \"diffuse\"\nalbedo = [0.5, 0.5, 0.5]\n\n[[objects]]\ntype = \"plane\"\npoint = [0, -6, 0]\nnormal = [0, 1, 0]\nmaterial = \"d\"\n",
        );
        for _ in 0..40 {
            let c = (Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) - 0.5) * 10.0;
            let r = 0.2 + rng.next_f32();
            src += &format!(
                "\n[[objects]]\ntype = \"sphere\"\ncentre = [{}, {}, {}]\nradius = {r}\nmaterial = \"d\"\n",
                c.x, c.y, c.z
            );
        }
        let scene = parse_scene("many.toml", &src).unwrap().scene;
        let mut hits = 0;
        for _ in 0..20_000 {
            let o = (Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) - 0.5) * 30.0;
            let d = (Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) - 0.5).normalize();
            let ray = Ray::new(o, d);
            let a = scene.intersect(&ray, 0.0, f32::INFINITY);
            let b = scene.intersect_each(&ray, 0.0, f32::INFINITY);
            match (a, b) {
                (None, None) => {}
                (Some(a), Some(b)) => {
                    hits += 1;
                    assert_eq!(a.object, b.object);
                    assert_eq!(a.surface.t, b.surface.t);
                }
                (a, b) => panic!("hierarchy {a:?} vs every object {b:?}"),
            }
            // A bounded query agrees too.
            let (a, b) = (scene.intersect(&ray, 0.0, 5.0), scene.intersect_each(&ray, 0.0, 5.0));
            assert_eq!(a.map(|h| h.object), b.map(|h| h.object));
        }
        assert!(hits > 5_000, "{hits}");
    }
}

#[cfg(test)]
mod small_tests {
    use crate::geometry::Ray;
    use crate::scene::parse_scene;
    use glam::Vec3;

    #[test]
    fn two_spheres_along_an_axis() {
        let src = "[camera]\nposition = [0, 0, 30]\n[materials.d]\ntype = \"diffuse\"\nalbedo = [0.5, 0.5, 0.5]\n[[objects]]\ntype = \"sphere\"\nradius = 1\nmaterial = \"d\"\n[[objects]]\ntype = \"sphere\"\ncentre = [0, 0, 3]\nradius = 0.5\nmaterial = \"d\"\n";
        let scene = parse_scene("two.toml", src).unwrap().scene;
        // Axis-aligned directions, with positive and negative zero components.
        for d in [Vec3::Z, Vec3::new(-0.0, -0.0, 1.0), Vec3::new(0.0, -0.0, 1.0)] {
            let ray = Ray::new(Vec3::new(0.0, 0.0, 1.0001), d);
            let a = scene
                .intersect(&ray, 0.0, f32::INFINITY)
                .map(|h| (h.object, h.surface.t));
            let b = scene
                .intersect_each(&ray, 0.0, f32::INFINITY)
                .map(|h| (h.object, h.surface.t));
            assert_eq!(a, b, "{d:?}");
            assert_eq!(a.map(|h| h.0), Some(1));
        }
    }
}
