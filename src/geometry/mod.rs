//! Geometry: rays, shapes (spheres, planes, boxes, triangle meshes over a BVH) and their intersection,
//! all in world space, scene units.

pub mod aabb;
pub mod bvh;
pub mod cuboid;
pub mod mesh;
pub mod mesh_regions;
mod mesh_topology;
pub mod obj;
pub mod plane;
pub mod ply;
pub mod ray;
pub mod shading_normals;
pub mod shape;
pub mod sphere;
pub mod surface_points;
pub mod tessellate;
pub mod triangle;

pub use aabb::Aabb;
pub use mesh::Mesh;
pub use ray::Ray;
pub use shape::{Shape, SurfaceHit};
