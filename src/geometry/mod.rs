//! Geometry: rays, shapes (spheres, planes, boxes, triangle meshes over a BVH) and their intersection,
//! all in world space, scene units.

pub mod aabb;
pub mod bvh;
pub mod closest_point;
pub(crate) mod cuboid;
pub mod frame;
pub mod mesh;
pub(crate) mod mesh_regions;
mod mesh_topology;
pub mod obj;
pub(crate) mod plane;
pub mod ply;
pub mod ray;
pub(crate) mod shading_normals;
pub(crate) mod shape;
pub mod sphere;
pub(crate) mod surface_points;
pub mod tessellate;
pub(crate) mod triangle;

/// Largest accepted `|coordinate|` and length anywhere in a scene, scene units (positions,
/// translations, radii, scales, mesh vertices after their transform, grid extents). Sums and
/// products of a few such values (ray-sphere discriminants are fourth powers: 1e24) stay far
/// from f32 overflow, so the BVH build and the intersection code never meet an infinity.
pub const MAX_COORD: f32 = 1e6;
/// Largest accepted top fbm frequency (`frequency * lacunarity^(octaves - 1)`), cycles per
/// scene unit: times `2 * MAX_COORD` it stays far below the noise crate's `isize` conversion
/// of lattice coordinates (9.2e18), which panics above it.
pub const MAX_FREQUENCY: f32 = 1e9;

pub use aabb::Aabb;
pub use frame::FieldFrame;
pub use mesh::Mesh;
pub use ray::Ray;
pub use shape::{Shape, SurfaceHit};
