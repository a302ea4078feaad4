//! The closed set of shapes, dispatched once per intersection query.
//!
//! Every query works in world space and returns the geometric, outward-facing normal, so the
//! integrator decides entering/leaving from `dot(d, n)` alone.

use std::sync::Arc;

use glam::Vec3;

use super::aabb::Aabb;
use super::mesh::Mesh;
use super::plane::Plane;
use super::ray::Ray;
use super::sphere::Sphere;

/// A surface hit: ray parameter and outward geometric unit normal.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceHit {
    /// Ray parameter of the hit.
    pub t: f32,
    /// Outward unit normal at the hit (for a plane: its stated normal).
    pub n: Vec3,
}

/// A shape in the scene.
#[derive(Clone, Debug)]
pub enum Shape {
    /// Analytic sphere (closed: may hold a medium).
    Sphere(Sphere),
    /// Infinite plane (open: opaque materials only).
    Plane(Plane),
    /// Triangle mesh (closed or not; only a closed one may hold a medium). Shared, so cloning
    /// a scene does not copy triangles.
    Mesh(Arc<Mesh>),
}

impl Shape {
    /// The closest hit with `t_min < t < t_max`.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<SurfaceHit> {
        match self {
            Shape::Sphere(s) => s.intersect(ray, t_min, t_max).map(|t| SurfaceHit {
                t,
                n: s.normal(ray.at(t)),
            }),
            Shape::Plane(p) => p.intersect(ray, t_min, t_max).map(|t| SurfaceHit { t, n: p.normal }),
            Shape::Mesh(m) => m.intersect(ray, t_min, t_max),
        }
    }

    /// True for shapes that bound a volume and so can hold a medium.
    pub fn is_closed(&self) -> bool {
        match self {
            Shape::Sphere(_) => true,
            Shape::Plane(_) => false,
            Shape::Mesh(m) => m.is_closed(),
        }
    }

    /// True when `p` is inside a closed shape.
    pub fn contains(&self, p: Vec3) -> bool {
        match self {
            Shape::Sphere(s) => s.contains(p),
            Shape::Plane(_) => false,
            Shape::Mesh(m) => m.contains(p),
        }
    }

    /// World-space bounds of a bounded shape (spheres and meshes).
    pub fn bounds(&self) -> Option<Aabb> {
        match self {
            Shape::Sphere(s) => Some(Aabb::new(
                s.centre - Vec3::splat(s.radius),
                s.centre + Vec3::splat(s.radius),
            )),
            Shape::Plane(_) => None,
            Shape::Mesh(m) => Some(m.bounds()),
        }
    }

    /// The origin of the shape's object space, where its density and colour fields live: a
    /// sphere's centre, a plane's point, a mesh's `translate` (the model file's origin after
    /// the transform; object space is not rotated or scaled with the model).
    pub fn object_origin(&self) -> Vec3 {
        match self {
            Shape::Sphere(s) => s.centre,
            Shape::Plane(p) => p.point,
            Shape::Mesh(m) => m.origin(),
        }
    }
}
