//! Grid transforms: OpenVDB's linear maps (`math/Maps.h`; format notes §4).
//!
//! A transform is a map type name followed by its payload, all `f64`. Index to world for the
//! scale maps is `world = ijk * scale + translation`; the affine and unitary maps store a 4x4
//! matrix row by row in OpenVDB's row-vector convention (`world = [i j k 1] M`, translation in
//! the last row), which is exactly glam's column-major layout of the column-vector matrix, so
//! `world_from_index = DMat4::from_cols_array(&m)`. Voxel `(i, j, k)` is centred on the integer
//! index point `(i, j, k)`.
//!
//! The scale maps also store derived vectors (voxel size |scale|, 1/scale, 1/scale², 1/(2 scale)); the
//! reader checks them against the scale (relative 1e-6), which catches most corruption in them,
//! and the writer fills them in. Non-linear frustum maps are refused with an error.

use glam::{DMat4, DVec3};

use super::bytes::{Cursor, PutLe, VdbError, VdbResult};

/// A linear index-to-world map, one variant per OpenVDB map type.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Transform {
    /// `UniformScaleMap`: the same scale on each axis.
    UniformScale {
        /// Voxel size (all three components equal).
        scale: DVec3,
    },
    /// `UniformScaleTranslateMap`.
    UniformScaleTranslate {
        /// Voxel size (all three components equal).
        scale: DVec3,
        /// World position of index (0, 0, 0).
        translation: DVec3,
    },
    /// `ScaleMap`: a scale per axis.
    Scale {
        /// Voxel size per axis.
        scale: DVec3,
    },
    /// `ScaleTranslateMap`.
    ScaleTranslate {
        /// Voxel size per axis.
        scale: DVec3,
        /// World position of index (0, 0, 0).
        translation: DVec3,
    },
    /// `TranslationMap`: unit voxels, shifted.
    Translation {
        /// World position of index (0, 0, 0).
        translation: DVec3,
    },
    /// `AffineMap`: any invertible linear map plus translation.
    Affine {
        /// Column-vector world-from-index matrix.
        world_from_index: DMat4,
    },
    /// `UnitaryMap`: a rotation (stored like an affine map).
    Unitary {
        /// Column-vector world-from-index matrix.
        world_from_index: DMat4,
    },
}

impl Transform {
    /// A uniform voxel size with the given world position of index (0, 0, 0).
    pub fn uniform(voxel_size: f64, translation: DVec3) -> Transform {
        let scale = DVec3::splat(voxel_size);
        if translation == DVec3::ZERO {
            Transform::UniformScale { scale }
        } else {
            Transform::UniformScaleTranslate { scale, translation }
        }
    }

    /// The OpenVDB map type name.
    pub fn map_type(&self) -> &'static str {
        match self {
            Transform::UniformScale { .. } => "UniformScaleMap",
            Transform::UniformScaleTranslate { .. } => "UniformScaleTranslateMap",
            Transform::Scale { .. } => "ScaleMap",
            Transform::ScaleTranslate { .. } => "ScaleTranslateMap",
            Transform::Translation { .. } => "TranslationMap",
            Transform::Affine { .. } => "AffineMap",
            Transform::Unitary { .. } => "UnitaryMap",
        }
    }

    /// A one-line description: map type and parameters (matrix rows for affine maps).
    pub fn describe(&self) -> String {
        match *self {
            Transform::UniformScale { scale } => format!("UniformScaleMap, scale {}", scale.x),
            Transform::UniformScaleTranslate { scale, translation } => {
                format!("UniformScaleTranslateMap, scale {}, translation {translation}", scale.x)
            }
            Transform::Scale { scale } => format!("ScaleMap, scale {scale}"),
            Transform::ScaleTranslate { scale, translation } => {
                format!("ScaleTranslateMap, scale {scale}, translation {translation}")
            }
            Transform::Translation { translation } => format!("TranslationMap, translation {translation}"),
            Transform::Affine { world_from_index: m } | Transform::Unitary { world_from_index: m } => {
                let r = |i: usize| m.row(i);
                format!("{}, world from index rows {} {} {}", self.map_type(), r(0), r(1), r(2))
            }
        }
    }

    /// The column-vector world-from-index matrix.
    pub fn world_from_index(&self) -> DMat4 {
        match *self {
            Transform::UniformScale { scale } | Transform::Scale { scale } => DMat4::from_scale(scale),
            Transform::UniformScaleTranslate { scale, translation }
            | Transform::ScaleTranslate { scale, translation } => {
                DMat4::from_translation(translation) * DMat4::from_scale(scale)
            }
            Transform::Translation { translation } => DMat4::from_translation(translation),
            Transform::Affine { world_from_index } | Transform::Unitary { world_from_index } => world_from_index,
        }
    }

    /// The world position of index point `ijk`.
    pub fn index_to_world(&self, ijk: DVec3) -> DVec3 {
        self.world_from_index().transform_point3(ijk)
    }

    /// World length of one voxel step along each index axis (OpenVDB `voxelSize`).
    pub fn voxel_size(&self) -> DVec3 {
        let m = self.world_from_index();
        DVec3::new(
            m.x_axis.truncate().length(),
            m.y_axis.truncate().length(),
            m.z_axis.truncate().length(),
        )
    }

    /// Reads a transform (map type name and payload).
    pub fn read(c: &mut Cursor) -> VdbResult<Transform> {
        let start = c.pos();
        let map_type = c.string("transform map type")?;
        let bad = |msg: String| VdbError {
            offset: start as u64,
            message: msg,
        };
        let t = match map_type.as_str() {
            "UniformScaleMap" | "ScaleMap" => {
                let scale = read_scale_payload(c)?;
                if map_type == "UniformScaleMap" {
                    check_uniform(scale).map_err(bad)?;
                    Transform::UniformScale { scale }
                } else {
                    Transform::Scale { scale }
                }
            }
            "UniformScaleTranslateMap" | "ScaleTranslateMap" => {
                let translation = c.vec3d("transform translation")?;
                let scale = read_scale_payload(c)?;
                check_finite(translation, "translation").map_err(bad)?;
                if map_type == "UniformScaleTranslateMap" {
                    check_uniform(scale).map_err(bad)?;
                    Transform::UniformScaleTranslate { scale, translation }
                } else {
                    Transform::ScaleTranslate { scale, translation }
                }
            }
            "TranslationMap" => {
                let translation = c.vec3d("transform translation")?;
                check_finite(translation, "translation").map_err(bad)?;
                Transform::Translation { translation }
            }
            "AffineMap" | "UnitaryMap" => {
                let mut m = [0f64; 16];
                for v in &mut m {
                    *v = c.f64("transform matrix")?;
                }
                let world_from_index = DMat4::from_cols_array(&m);
                check_matrix(&m).map_err(bad)?;
                if map_type == "AffineMap" {
                    Transform::Affine { world_from_index }
                } else {
                    Transform::Unitary { world_from_index }
                }
            }
            "NonlinearFrustumMap" => return Err(bad("non-linear frustum transforms are not supported".into())),
            other => return Err(bad(format!("unknown transform map type {other:?}"))),
        };
        Ok(t)
    }

    /// Writes the transform in the layout [`Transform::read`] reads.
    pub fn write(&self, out: &mut Vec<u8>) {
        out.put_str(self.map_type());
        let put = |out: &mut Vec<u8>, v: DVec3| v.to_array().iter().for_each(|c| out.put_f64(*c));
        let put_scale = |out: &mut Vec<u8>, s: DVec3| {
            put(out, s);
            put(out, s.abs());
            put(out, 1.0 / s);
            put(out, 1.0 / (s * s));
            put(out, 0.5 / s);
        };
        match *self {
            Transform::UniformScale { scale } | Transform::Scale { scale } => put_scale(out, scale),
            Transform::UniformScaleTranslate { scale, translation }
            | Transform::ScaleTranslate { scale, translation } => {
                put(out, translation);
                put_scale(out, scale);
            }
            Transform::Translation { translation } => put(out, translation),
            Transform::Affine { world_from_index } | Transform::Unitary { world_from_index } => {
                world_from_index.to_cols_array().iter().for_each(|v| out.put_f64(*v))
            }
        }
    }
}

/// Reads the five vectors of a scale map and checks the derived ones against the scale.
fn read_scale_payload(c: &mut Cursor) -> VdbResult<DVec3> {
    let start = c.pos();
    let mut v = [DVec3::ZERO; 5];
    for x in &mut v {
        *x = c.vec3d("transform scale")?;
    }
    let s = v[0];
    let err = |m: String| VdbError {
        offset: start as u64,
        message: m,
    };
    check_finite(s, "scale").map_err(err)?;
    if s.cmpeq(DVec3::ZERO).any() {
        return Err(err(format!("transform scale {s} has a zero component")));
    }
    let expected = [s, s.abs(), 1.0 / s, 1.0 / (s * s), 0.5 / s];
    let names = [
        "scale",
        "voxel size",
        "inverse scale",
        "inverse squared scale",
        "inverse twice scale",
    ];
    for ((got, want), name) in v.iter().zip(expected).zip(names) {
        let tol = want.abs() * 1e-6;
        if !((*got - want).abs().cmple(tol)).all() {
            return Err(err(format!(
                "transform {name} {got} is inconsistent with scale {s} (corrupt file?)"
            )));
        }
    }
    Ok(s)
}

fn check_finite(v: DVec3, what: &str) -> Result<(), String> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(format!("transform {what} {v} is not finite"))
    }
}

fn check_uniform(s: DVec3) -> Result<(), String> {
    if s.x == s.y && s.y == s.z {
        Ok(())
    } else {
        Err(format!("uniform scale map has unequal scale {s}"))
    }
}

/// The row-vector matrix must be finite, affine (last column 0 0 0 1) and invertible, as
/// OpenVDB's `AffineMap` requires when it computes its inverse on load.
fn check_matrix(m: &[f64; 16]) -> Result<(), String> {
    if !m.iter().all(|v| v.is_finite()) {
        return Err("transform matrix is not finite".into());
    }
    if m[3] != 0.0 || m[7] != 0.0 || m[11] != 0.0 || m[15] != 1.0 {
        return Err("transform matrix is not affine (last column must be 0 0 0 1)".into());
    }
    let det = DMat4::from_cols_array(m).determinant();
    let scale = m[..12].iter().fold(0f64, |a, v| a.max(v.abs()));
    if det.abs() <= 1e-12 * scale.powi(3) {
        return Err(format!("transform matrix is singular (determinant {det})"));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn round_trip(t: Transform) -> Transform {
        let mut out = Vec::new();
        t.write(&mut out);
        Transform::read(&mut Cursor::new(&out)).unwrap()
    }

    #[test]
    fn every_map_round_trips_and_maps_index_points() {
        let tr = DVec3::new(1.0, -2.0, 3.5);
        let rot = DMat4::from_translation(tr) * DMat4::from_rotation_z(0.3) * DMat4::from_scale(DVec3::splat(0.5));
        let maps = [
            Transform::UniformScale {
                scale: DVec3::splat(0.25),
            },
            Transform::UniformScaleTranslate {
                scale: DVec3::splat(0.25),
                translation: tr,
            },
            Transform::Scale {
                scale: DVec3::new(1.0, 2.0, 3.0),
            },
            Transform::ScaleTranslate {
                scale: DVec3::new(1.0, 2.0, 3.0),
                translation: tr,
            },
            Transform::Translation { translation: tr },
            Transform::Affine { world_from_index: rot },
            Transform::Unitary {
                world_from_index: DMat4::from_rotation_x(1.0),
            },
        ];
        for t in maps {
            assert_eq!(round_trip(t), t);
        }
        let st = Transform::ScaleTranslate {
            scale: DVec3::new(1.0, 2.0, 3.0),
            translation: tr,
        };
        assert_eq!(st.index_to_world(DVec3::new(1.0, 1.0, 1.0)), DVec3::new(2.0, 0.0, 6.5));
        assert_eq!(st.voxel_size(), DVec3::new(1.0, 2.0, 3.0));
    }

    #[test]
    fn singular_and_inconsistent_maps_are_errors() {
        let mut out = Vec::new();
        Transform::Affine {
            world_from_index: DMat4::from_scale(DVec3::new(1.0, 0.0, 1.0)),
        }
        .write(&mut out);
        assert!(Transform::read(&mut Cursor::new(&out)).is_err());
        let mut out = Vec::new();
        Transform::Scale { scale: DVec3::ONE }.write(&mut out);
        let n = out.len();
        out[n - 1] ^= 0x40; // corrupt 1/(2 scale).z
        assert!(Transform::read(&mut Cursor::new(&out)).is_err());
    }
}
