//! Where a surface point reads its texture. Object space (the field space of the shape),
//! scene units; UV space as in [`super::mip`].
//!
//! - `uv`: the mesh's own texture coordinates (OBJ `vt`, PLY `u v`), interpolated by the
//!   point's barycentrics; on a sphere, its lat-long coordinates (a sphere's natural UVs).
//! - `triplanar`: for meshes without UVs, three planar projections along the object axes,
//!   `(z, y)`, `(x, z)` and `(x, y)` times `tiling`, blended by the surface normal's
//!   components to the power [`TRIPLANAR_SHARPNESS`] (normalised), so each projection is
//!   used where the surface faces its axis and no face reads a texture stretched along it.
//! - `latlong`: the equirectangular map of the direction from the object's origin to the
//!   point: `u = 0.5 + atan2(x, -z) / (2 pi)` (as the environment light's map, so `u = 0.5`
//!   faces -Z), `v = 1 - acos(y) / pi` (`v = 1` the +Y pole, the image's top row). The seam
//!   at `u = 0 = 1` reads continuously under `wrap = "repeat"`; `v` is always clamped (the
//!   poles are the image's edges: repeating v would blend the north pole's row with the
//!   south's). A sphere's `uv` mapping is this one.

use std::f32::consts::PI;

use glam::{Vec2, Vec3};
use serde::{Deserialize, Serialize};

/// Exponent of the triplanar blend weights `|n_i|^k`.
pub const TRIPLANAR_SHARPNESS: i32 = 4;

/// How a surface point finds its texture coordinates.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Mapping {
    /// The shape's UVs (a mesh's file coordinates; a sphere's lat-long).
    #[default]
    Uv,
    /// Three planar projections blended by the normal.
    Triplanar,
    /// Lat-long of the direction from the object's origin.
    Latlong,
}

impl Mapping {
    /// The name the scene file uses.
    pub fn name(self) -> &'static str {
        match self {
            Mapping::Uv => "uv",
            Mapping::Triplanar => "triplanar",
            Mapping::Latlong => "latlong",
        }
    }
}

/// The lat-long coordinates of unit direction `d` (see the module doc).
#[inline]
pub fn latlong_uv(d: Vec3) -> Vec2 {
    let mut u = 0.5 + d.x.atan2(-d.z) * (0.5 / PI);
    if u >= 1.0 {
        u -= 1.0;
    }
    // atan2 rather than acos(y): acos loses the angle's digits near the poles.
    let theta = Vec2::new(d.x, d.z).length().atan2(d.y);
    Vec2::new(u, 1.0 - theta / PI)
}

/// The three triplanar projections of `p` times `tiling`, with their weights for unit normal
/// `n` (summing to 1).
#[inline]
pub fn triplanar(p: Vec3, n: Vec3, tiling: f32) -> [(Vec2, f32); 3] {
    let w = n.abs().powf(TRIPLANAR_SHARPNESS as f32);
    let w = w / w.element_sum().max(f32::MIN_POSITIVE);
    let q = p * tiling;
    [
        (Vec2::new(q.z, q.y), w.x),
        (Vec2::new(q.x, q.z), w.y),
        (Vec2::new(q.x, q.y), w.z),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn latlong_axes_and_poles() {
        let close = |a: Vec2, b: Vec2| (a - b).length() < 1e-6;
        assert!(close(latlong_uv(Vec3::NEG_Z), Vec2::new(0.5, 0.5)));
        assert!(close(latlong_uv(Vec3::X), Vec2::new(0.75, 0.5)));
        // At a pole u is any angle; v is the image's top or bottom edge.
        assert!((latlong_uv(Vec3::Y).y - 1.0).abs() < 1e-6);
        assert!(latlong_uv(Vec3::NEG_Y).y.abs() < 1e-6);
        // Either side of the seam (+Z) reads u near 0 and near 1.
        let a = latlong_uv(Vec3::new(1e-4, 0.0, 1.0).normalize()).x;
        let b = latlong_uv(Vec3::new(-1e-4, 0.0, 1.0).normalize()).x;
        assert!(a > 0.999 && b < 0.001, "{a} {b}");
    }

    #[test]
    fn triplanar_weights_sum_to_one_and_follow_the_normal() {
        let [x, y, z] = triplanar(Vec3::new(1.0, 2.0, 3.0), Vec3::Y, 2.0);
        assert_eq!((x.1, y.1, z.1), (0.0, 1.0, 0.0));
        assert_eq!(y.0, Vec2::new(2.0, 6.0));
        let w = triplanar(Vec3::ZERO, Vec3::new(1.0, 1.0, 1.0).normalize(), 1.0);
        assert!((w.iter().map(|p| p.1).sum::<f32>() - 1.0).abs() < 1e-6);
    }
}
