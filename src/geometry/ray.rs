//! Rays in world space (scene units) and the offset that keeps a ray leaving a surface from
//! hitting that surface again.

use glam::Vec3;

/// A ray `o + t d`; `d` is unit length everywhere in the renderer.
#[derive(Clone, Copy, Debug)]
pub struct Ray {
    /// Origin, world space.
    pub o: Vec3,
    /// Unit direction, world space.
    pub d: Vec3,
}

impl Ray {
    /// A ray from `o` along the unit vector `d`.
    #[inline]
    pub fn new(o: Vec3, d: Vec3) -> Self {
        Ray { o, d }
    }

    /// The point at parameter `t`.
    #[inline]
    pub fn at(&self, t: f32) -> Vec3 {
        self.o + self.d * t
    }
}

/// Relative epsilon for moving a point off a surface: scaled by the point's magnitude so that
/// it stays above f32 rounding for scenes far from the origin (pbrt-v4 `OffsetRayOrigin` uses
/// an error bound; a relative bound is enough for spheres and planes).
pub const SURFACE_EPSILON: f32 = 1e-4;

/// Moves `p` off the surface with geometric normal `n`, to the side that `d` points into.
#[inline]
pub fn offset_origin(p: Vec3, n: Vec3, d: Vec3) -> Vec3 {
    let scale = SURFACE_EPSILON * (1.0 + p.abs().max_element());
    if d.dot(n) >= 0.0 {
        p + n * scale
    } else {
        p - n * scale
    }
}
