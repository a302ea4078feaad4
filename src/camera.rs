//! Pinhole camera: pixel coordinates to world-space primary rays.
//!
//! Raster space has (0, 0) at the top-left corner of the image and pixel (x, y) covers
//! [x, x+1) x [y, y+1). The vertical field of view spans the image height.

use glam::{Vec2, Vec3};

use crate::geometry::Ray;

/// A pinhole camera.
#[derive(Clone, Debug)]
pub struct Camera {
    origin: Vec3,
    forward: Vec3,
    right: Vec3,
    up: Vec3,
    tan_half_fov: f32,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
}

impl Camera {
    /// A camera at `origin` looking at `look_at`; `up` need only be non-parallel to the view
    /// direction. `fov_deg` is the vertical field of view.
    pub fn new(origin: Vec3, look_at: Vec3, up: Vec3, fov_deg: f32, width: u32, height: u32) -> Self {
        let forward = (look_at - origin).normalize();
        let right = forward.cross(up).normalize();
        let up = right.cross(forward);
        Camera {
            origin,
            forward,
            right,
            up,
            tan_half_fov: (fov_deg.to_radians() * 0.5).tan(),
            width,
            height,
        }
    }

    /// Eye position.
    pub fn origin(&self) -> Vec3 {
        self.origin
    }

    /// Unit view axis (camera space -z), world space: camera-space depth is `dot(p - origin,
    /// forward)`.
    pub fn forward(&self) -> Vec3 {
        self.forward
    }

    /// The primary ray through raster position `(x + u.x, y + u.y)`.
    #[inline]
    pub fn ray(&self, x: u32, y: u32, u: Vec2) -> Ray {
        let aspect = self.width as f32 / self.height as f32;
        let ndc_x = ((x as f32 + u.x) / self.width as f32) * 2.0 - 1.0;
        let ndc_y = 1.0 - ((y as f32 + u.y) / self.height as f32) * 2.0;
        let d =
            self.forward + self.right * (ndc_x * self.tan_half_fov * aspect) + self.up * (ndc_y * self.tan_half_fov);
        Ray::new(self.origin, d.normalize())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centre_pixel_looks_forward_and_top_edge_spans_half_fov() {
        let c = Camera::new(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y, 60.0, 100, 100);
        let r = c.ray(50, 50, Vec2::ZERO);
        assert!((r.d - Vec3::NEG_Z).length() < 1e-6);
        let top = c.ray(50, 0, Vec2::ZERO);
        let angle = top.d.dot(Vec3::NEG_Z).acos().to_degrees();
        assert!((angle - 30.0).abs() < 1e-3, "{angle}");
        assert!(top.d.y > 0.0);
    }
}
