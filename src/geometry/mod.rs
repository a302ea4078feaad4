//! Geometry: rays, shapes and their intersection, all in world space, scene units.

pub mod aabb;
pub mod plane;
pub mod ray;
pub mod shape;
pub mod sphere;

pub use aabb::Aabb;
pub use ray::Ray;
pub use shape::{Shape, SurfaceHit};
