//! The world-from-index transform of a grid: `world = origin + axes * (voxel_size * ijk)`.
//! "World" here is the object space of the grid's object (scene units).
//!
//! Baked caches are axis-aligned (`axes` is `None`: OpenVDB's `ScaleTranslateMap`). Grids read
//! from OpenVDB files may rotate, shear or mirror their index axes (`AffineMap`,
//! `UnitaryMap`, negative scales); then `axes` holds the unit direction of each index axis in
//! object space (the columns of the linear part divided by their lengths, which are the voxel
//! sizes), not necessarily orthogonal. Any invertible linear map plus translation is one of
//! these. Lookups on axis-aligned grids keep their diagonal fast path.

use glam::{Mat3, Vec3};
use serde::{Deserialize, Serialize};

/// `world = origin + axes * (voxel_size * index)`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridTransform {
    /// Object-space position of index point (0, 0, 0).
    pub origin: [f32; 3],
    /// Voxel edge lengths, scene units, each > 0: the lengths of the index axes' steps.
    pub voxel_size: [f32; 3],
    /// Unit object-space directions of the index axes `i`, `j`, `k` (columns), when they
    /// are not the object's own axes; `None` for an axis-aligned grid.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axes: Option<[[f32; 3]; 3]>,
}

impl GridTransform {
    /// A uniform axis-aligned grid of voxel size `h` with index (0,0,0) at the object origin.
    pub fn uniform(h: f32) -> Self {
        GridTransform {
            origin: [0.0; 3],
            voxel_size: [h; 3],
            axes: None,
        }
    }

    /// An axis-aligned grid with index (0,0,0) at `origin`.
    pub fn scale_translate(origin: Vec3, voxel_size: Vec3) -> Self {
        GridTransform {
            origin: origin.to_array(),
            voxel_size: voxel_size.to_array(),
            axes: None,
        }
    }

    /// The linear part: object-space displacement per unit of index, as a matrix.
    pub fn linear(&self) -> Mat3 {
        let s = Mat3::from_diagonal(Vec3::from_array(self.voxel_size));
        match self.axes {
            None => s,
            Some(a) => Mat3::from_cols_array_2d(&a) * s,
        }
    }

    /// The inverse of [`Self::linear`]: index displacement per object-space unit.
    pub fn inverse_linear(&self) -> Mat3 {
        let inv_s = Mat3::from_diagonal(Vec3::ONE / Vec3::from_array(self.voxel_size));
        match self.axes {
            None => inv_s,
            Some(a) => inv_s * Mat3::from_cols_array_2d(&a).inverse(),
        }
    }

    /// Object-space position of index coordinates `ijk` (fractional allowed).
    #[inline]
    pub fn world_from_index(&self, ijk: Vec3) -> Vec3 {
        let v = Vec3::from_array(self.voxel_size) * ijk;
        let v = match self.axes {
            None => v,
            Some(a) => Mat3::from_cols_array_2d(&a) * v,
        };
        Vec3::from_array(self.origin) + v
    }

    /// Fractional index coordinates of object-space point `p`.
    #[inline]
    pub fn index_from_world(&self, p: Vec3) -> Vec3 {
        let v = p - Vec3::from_array(self.origin);
        let v = match self.axes {
            None => v,
            Some(a) => Mat3::from_cols_array_2d(&a).inverse() * v,
        };
        v / Vec3::from_array(self.voxel_size)
    }

    /// True when all entries are finite, voxel sizes positive and, for a grid with its own
    /// axes, those are unit vectors spanning space (`|det| > 1e-4`: not degenerate).
    pub fn is_valid(&self) -> bool {
        let finite =
            self.origin.iter().all(|v| v.is_finite()) && self.voxel_size.iter().all(|v| v.is_finite() && *v > 0.0);
        finite
            && match self.axes {
                None => true,
                Some(a) => {
                    let m = Mat3::from_cols_array_2d(&a);
                    a.iter().flatten().all(|v| v.is_finite())
                        && [m.x_axis, m.y_axis, m.z_axis]
                            .iter()
                            .all(|c| (c.length() - 1.0).abs() < 1e-4)
                        && m.determinant().abs() > 1e-4
                }
            }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn index_and_world_are_inverse() {
        let t = GridTransform::scale_translate(Vec3::new(1.0, -2.0, 0.5), Vec3::new(0.1, 0.2, 0.25));
        let p = Vec3::new(0.33, 1.7, -0.4);
        assert!((t.world_from_index(t.index_from_world(p)) - p).length() < 1e-6);
        assert_eq!(t.world_from_index(Vec3::ZERO), Vec3::new(1.0, -2.0, 0.5));
        assert!(t.is_valid());
    }

    #[test]
    fn rotated_sheared_and_mirrored_axes_map_both_ways() {
        let rot = Mat3::from_rotation_y(0.4) * Mat3::from_rotation_x(-1.1);
        let shear = Mat3::from_cols(Vec3::X, Vec3::new(0.6, 0.8, 0.0), Vec3::new(0.0, -0.6, 0.8));
        let mirror = Mat3::from_diagonal(Vec3::new(-1.0, 1.0, 1.0));
        for axes in [rot, shear, mirror, rot * mirror] {
            let t = GridTransform {
                origin: [0.5, -1.0, 2.0],
                voxel_size: [0.1, 0.05, 0.2],
                axes: Some(axes.to_cols_array_2d()),
            };
            assert!(t.is_valid());
            let ijk = Vec3::new(3.0, -7.5, 12.25);
            let p = t.world_from_index(ijk);
            let expect = Vec3::new(0.5, -1.0, 2.0) + axes * (Vec3::new(0.1, 0.05, 0.2) * ijk);
            assert!((p - expect).length() < 1e-5);
            assert!((t.index_from_world(p) - ijk).length() < 1e-4);
            assert!((t.linear() * t.inverse_linear() - Mat3::IDENTITY).abs_diff_eq(Mat3::ZERO, 1e-5));
        }
        // Degenerate (two equal axes) and non-unit axes are refused.
        let flat = Mat3::from_cols(Vec3::X, Vec3::X, Vec3::Z);
        let mut t = GridTransform::uniform(0.1);
        t.axes = Some(flat.to_cols_array_2d());
        assert!(!t.is_valid());
        t.axes = Some((Mat3::IDENTITY * 2.0).to_cols_array_2d());
        assert!(!t.is_valid());
    }
}
