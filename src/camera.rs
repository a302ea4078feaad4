//! Pinhole camera: pixel coordinates to world-space primary rays.
//!
//! Raster space has (0, 0) at the top-left corner of the image and pixel (x, y) covers
//! [x, x+1) x [y, y+1). The vertical field of view spans the image height. The matrices an EXR
//! header carries (`worldToCamera`, `worldToNDC`) are Imath's row-vector matrices.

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

    /// World space to camera space (camera at the origin looking down -Z, +Y up, +X right) as
    /// an Imath matrix: row vectors (`p' = p M`), row by row, translation in the last row
    /// (OpenEXR's `worldToCamera`).
    pub fn world_to_camera(&self) -> [f32; 16] {
        let axes = [self.right, self.up, -self.forward];
        let mut m = [0.0; 16];
        for (c, a) in axes.iter().enumerate() {
            for r in 0..3 {
                m[r * 4 + c] = a[r];
            }
            m[12 + c] = -a.dot(self.origin);
        }
        m[15] = 1.0;
        m
    }

    /// World space to normalised device coordinates as an Imath matrix (OpenEXR's
    /// `worldToNDC`): after the divide by w, x is -1 at the image's left edge and +1 at its
    /// right, y is -1 at the bottom and +1 at the top (the NDC of [`Camera::ray`]), and z is
    /// 1 / depth along the view axis.
    pub fn world_to_ndc(&self) -> [f32; 16] {
        let aspect = self.width as f32 / self.height as f32;
        // Camera space to clip space, row vectors: x' = x / (t a), y' = y / t, z' = 1, w' = -z.
        let mut p = [0.0f32; 16];
        p[0] = 1.0 / (self.tan_half_fov * aspect);
        p[5] = 1.0 / self.tan_half_fov;
        p[2 * 4 + 3] = -1.0;
        p[3 * 4 + 2] = 1.0;
        let v = self.world_to_camera();
        let mut m = [0.0f32; 16];
        for r in 0..4 {
            for c in 0..4 {
                m[r * 4 + c] = (0..4).map(|k| v[r * 4 + k] * p[k * 4 + c]).sum();
            }
        }
        m
    }
}

/// `p` (a point, w = 1) times the Imath row-vector matrix `m`, divided by w.
pub fn transform_point_row(m: &[f32; 16], p: Vec3) -> Vec3 {
    let v = [p.x, p.y, p.z, 1.0];
    let out: [f32; 4] = std::array::from_fn(|c| (0..4).map(|k| v[k] * m[k * 4 + c]).sum());
    Vec3::new(out[0], out[1], out[2]) / out[3]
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

    #[test]
    fn exr_matrices_follow_openexr_conventions() {
        let c = Camera::new(
            Vec3::new(1.0, 2.0, 5.0),
            Vec3::new(0.0, 0.5, 0.0),
            Vec3::Y,
            40.0,
            64,
            32,
        );
        let v = c.world_to_camera();
        // The eye goes to the origin, the view direction to -Z.
        assert!(transform_point_row(&v, c.origin()).length() < 1e-5);
        let ahead = transform_point_row(&v, c.origin() + c.forward * 3.0);
        assert!((ahead - Vec3::new(0.0, 0.0, -3.0)).length() < 1e-5, "{ahead}");
        // A point along the ray through pixel (x, y) lands at that pixel's NDC, z = 1 / depth.
        let n = c.world_to_ndc();
        for (x, y) in [(0u32, 0u32), (63, 31), (10, 20)] {
            let r = c.ray(x, y, Vec2::splat(0.5));
            let p = r.o + r.d * 4.0;
            let ndc = transform_point_row(&n, p);
            let want_x = (x as f32 + 0.5) / 64.0 * 2.0 - 1.0;
            let want_y = 1.0 - (y as f32 + 0.5) / 32.0 * 2.0;
            let depth = r.d.dot(c.forward) * 4.0;
            assert!((ndc.x - want_x).abs() < 1e-4 && (ndc.y - want_y).abs() < 1e-4, "{ndc}");
            assert!((ndc.z - 1.0 / depth).abs() < 1e-5, "{ndc}");
        }
    }
}
