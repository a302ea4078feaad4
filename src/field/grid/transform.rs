//! The world-from-index transform of a grid: axis-aligned scale and translation (OpenVDB's
//! `ScaleTranslateMap`), `world = origin + voxel_size * ijk`. "World" here is the object space
//! of the grid's object (scene units).

use glam::Vec3;
use serde::{Deserialize, Serialize};

/// `world = origin + voxel_size * index`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct GridTransform {
    /// Object-space position of index point (0, 0, 0).
    pub origin: [f32; 3],
    /// Voxel edge lengths, scene units, each > 0.
    pub voxel_size: [f32; 3],
}

impl GridTransform {
    /// A uniform grid of voxel size `h` with index (0,0,0) at the object origin.
    pub fn uniform(h: f32) -> Self {
        GridTransform {
            origin: [0.0; 3],
            voxel_size: [h; 3],
        }
    }

    /// Object-space position of index coordinates `ijk` (fractional allowed).
    #[inline]
    pub fn world_from_index(&self, ijk: Vec3) -> Vec3 {
        Vec3::from_array(self.origin) + Vec3::from_array(self.voxel_size) * ijk
    }

    /// Fractional index coordinates of object-space point `p`.
    #[inline]
    pub fn index_from_world(&self, p: Vec3) -> Vec3 {
        (p - Vec3::from_array(self.origin)) / Vec3::from_array(self.voxel_size)
    }

    /// True when all entries are finite and voxel sizes positive.
    pub fn is_valid(&self) -> bool {
        self.origin.iter().all(|v| v.is_finite()) && self.voxel_size.iter().all(|v| v.is_finite() && *v > 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn index_and_world_are_inverse() {
        let t = GridTransform {
            origin: [1.0, -2.0, 0.5],
            voxel_size: [0.1, 0.2, 0.25],
        };
        let p = Vec3::new(0.33, 1.7, -0.4);
        assert!((t.world_from_index(t.index_from_world(p)) - p).length() < 1e-6);
        assert_eq!(t.world_from_index(Vec3::ZERO), Vec3::new(1.0, -2.0, 0.5));
    }
}
