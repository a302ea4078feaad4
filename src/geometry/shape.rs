//! The closed set of shapes, dispatched once per intersection query.
//!
//! Every query works in world space and returns the geometric, outward-facing normal, so the
//! integrator decides entering/leaving from `dot(d, n)` alone, and a shading normal (smooth
//! mesh normals; the geometric one for spheres and planes) for Fresnel, Snell and BRDFs.

use std::sync::Arc;

use glam::Vec3;

use super::aabb::Aabb;
use super::cuboid::Cuboid;
use super::frame::FieldFrame;
use super::mesh::Mesh;
use super::plane::Plane;
use super::ray::Ray;
use super::sphere::Sphere;

/// A surface hit: ray parameter, outward geometric unit normal and shading normal.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceHit {
    /// Ray parameter of the hit.
    pub t: f32,
    /// Outward geometric unit normal at the hit (for a plane: its stated normal). Decides
    /// inside/outside and the side rays are offset to.
    pub n: Vec3,
    /// Unit shading normal, on the same side as `n` (`dot(ns, n) > 0`): interpolated vertex
    /// normals on smooth meshes, else equal to `n`. Used for Fresnel, refraction and BRDFs.
    pub ns: Vec3,
}

impl SurfaceHit {
    /// A hit whose shading normal is its geometric normal.
    #[inline]
    pub fn flat(t: f32, n: Vec3) -> Self {
        SurfaceHit { t, n, ns: n }
    }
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
    /// Axis-aligned box (closed): the boundary of a grid volume.
    Cuboid(Cuboid),
}

impl Shape {
    /// The closest hit with `t_min < t < t_max`.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<SurfaceHit> {
        match self {
            Shape::Sphere(s) => s
                .intersect(ray, t_min, t_max)
                .map(|t| SurfaceHit::flat(t, s.normal(ray.at(t)))),
            Shape::Plane(p) => p.intersect(ray, t_min, t_max).map(|t| SurfaceHit::flat(t, p.normal)),
            Shape::Mesh(m) => m.intersect(ray, t_min, t_max),
            Shape::Cuboid(c) => c.intersect(ray, t_min, t_max).map(|(t, n)| SurfaceHit::flat(t, n)),
        }
    }

    /// True for shapes that bound a volume and so can hold a medium.
    pub fn is_closed(&self) -> bool {
        match self {
            Shape::Sphere(_) => true,
            Shape::Plane(_) => false,
            Shape::Mesh(m) => m.is_closed(),
            Shape::Cuboid(_) => true,
        }
    }

    /// True when `p` is inside a closed shape.
    pub fn contains(&self, p: Vec3) -> bool {
        match self {
            Shape::Sphere(s) => s.contains(p),
            Shape::Plane(_) => false,
            Shape::Mesh(m) => m.contains(p),
            Shape::Cuboid(c) => c.contains(p),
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
            Shape::Cuboid(c) => Some(c.aabb()),
        }
    }

    /// Conservative overlap test of the solid shape with a world-space box: false only when
    /// no point of the shape lies in the box (used to allocate cache bricks).
    pub fn overlaps_box(&self, b: &Aabb) -> bool {
        match self {
            Shape::Sphere(s) => {
                let closest = s.centre.clamp(b.min, b.max);
                (closest - s.centre).length_squared() <= s.radius * s.radius
            }
            Shape::Plane(_) => true,
            Shape::Mesh(m) => m.overlaps_box(b),
            Shape::Cuboid(c) => c.overlaps(b),
        }
    }

    /// Bounds in the shape's field space ([`Self::field_frame`]).
    pub fn object_bounds(&self) -> Option<Aabb> {
        match self {
            Shape::Mesh(m) => Some(m.object_bounds()),
            _ => self.bounds().map(|b| b.translated(-self.object_origin())),
        }
    }

    /// World-axis bounds about [`Self::object_origin`] (world bounds minus the origin): the
    /// frame of light caches, which depend on the placement anyway.
    pub fn origin_bounds(&self) -> Option<Aabb> {
        self.bounds().map(|b| b.translated(-self.object_origin()))
    }

    /// The map from world space to the space the shape's density and colour fields live in.
    pub fn field_frame(&self) -> FieldFrame {
        match self {
            Shape::Mesh(m) => m.field_frame(),
            _ => FieldFrame::Translate(self.object_origin()),
        }
    }

    /// The object-space description of the shape that decides which cache bricks exist.
    pub fn key_params(&self) -> Vec<(&'static str, String)> {
        match self {
            Shape::Sphere(s) => vec![
                ("object.shape", "sphere".into()),
                ("object.radius", format!("{:?}", s.radius)),
            ],
            Shape::Plane(_) => vec![("object.shape", "plane".into())],
            Shape::Mesh(m) => vec![
                ("object.shape", "mesh".into()),
                ("object.mesh", format!("{:016x}", m.object_space_hash())),
            ],
            Shape::Cuboid(c) => vec![
                ("object.shape", "box".into()),
                ("object.min", format!("{:?}", (c.min - c.origin).to_array())),
                ("object.max", format!("{:?}", (c.max - c.origin).to_array())),
            ],
        }
    }

    /// The world position of the shape's object-space origin: a sphere's centre, a plane's
    /// point, a mesh's or volume's `translate` (the model file's origin after the transform).
    /// A mesh's fields also turn and scale with it: see [`Self::field_frame`].
    pub fn object_origin(&self) -> Vec3 {
        match self {
            Shape::Sphere(s) => s.centre,
            Shape::Plane(p) => p.point,
            Shape::Mesh(m) => m.origin(),
            Shape::Cuboid(c) => c.origin,
        }
    }
}
