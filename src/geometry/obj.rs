//! Wavefront OBJ import (via the `tobj` crate) and the object transform of a mesh.
//!
//! All groups and objects of the file become one triangle soup; polygons are triangulated
//! (fans) by tobj; points and lines are ignored; materials (`mtllib`) are not read. Vertices
//! with bit-identical positions are welded across groups, so a closed model split into groups
//! stays closed for the topology check of [`super::mesh::Mesh`]. Shading normals (`vn`) and
//! texture coordinates (`vt`, `u v`; a third `w` is ignored) are kept per triangle corner when
//! every face has them; since positions are welded and UVs are per corner, a UV seam (one
//! position with a UV on each side) stays closed and keeps both sides' coordinates.
//!
//! The transform maps file coordinates to world space: `world = T(translate) Rz Ry Rx S p`,
//! i.e. scale first, then rotate about x, then y, then z (degrees, right-handed), then
//! translate. Normals use the inverse transpose. A mirroring scale (negative determinant)
//! reverses the winding, which [`super::mesh::Mesh`] detects and repairs for closed meshes.

use std::collections::HashMap;
use std::io::BufReader;
use std::path::Path;

use glam::{Affine3A, Mat3, Quat, Vec2, Vec3};

use super::mesh::{MeshData, MeshError};

/// Scale, rotation (degrees about x, y, z, applied in that order) and translation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    /// Translation, world units.
    pub translate: Vec3,
    /// Rotation angles about x, y and z, degrees, applied x first.
    pub rotate_deg: Vec3,
    /// Per-axis scale, applied before the rotation.
    pub scale: Vec3,
}

impl Default for Transform {
    fn default() -> Self {
        Transform {
            translate: Vec3::ZERO,
            rotate_deg: Vec3::ZERO,
            scale: Vec3::ONE,
        }
    }
}

impl Transform {
    /// The affine map `T Rz Ry Rx S`.
    pub fn world_from_object(&self) -> Affine3A {
        let r = self.rotate_deg * (std::f32::consts::PI / 180.0);
        let rot = Quat::from_rotation_z(r.z) * Quat::from_rotation_y(r.y) * Quat::from_rotation_x(r.x);
        Affine3A::from_scale_rotation_translation(self.scale, rot, self.translate)
    }

    /// Applies the transform to a soup: positions by the affine map, normals by its inverse
    /// transpose (renormalised).
    pub fn apply(&self, mut data: MeshData) -> MeshData {
        let m = self.world_from_object();
        for p in &mut data.positions {
            *p = m.transform_point3(*p);
        }
        if let Some(ns) = data.normals.as_mut() {
            let nm: Mat3 = Mat3::from(m.matrix3).inverse().transpose();
            for corner in ns.iter_mut().flatten() {
                *corner = (nm * *corner).normalize_or_zero();
            }
        }
        data
    }
}

/// Reads an OBJ file into a soup in file coordinates. Errors name what is wrong (the caller
/// adds the file name).
pub fn load_obj(path: &Path) -> Result<MeshData, MeshError> {
    let file = std::fs::File::open(path).map_err(|e| format!("cannot open: {e}"))?;
    let opts = tobj::LoadOptions {
        triangulate: true,
        single_index: false,
        ignore_points: true,
        ignore_lines: true,
    };
    let mut reader = BufReader::new(file);
    // tobj reports bad input as errors; the unwind guard turns any panic it might still have
    // on a hostile file into an error too, since scene loading must never abort.
    let loaded = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        tobj::load_obj_buf(&mut reader, &opts, |_| Err(tobj::LoadError::GenericFailure))
    }))
    .map_err(|_| "the OBJ parser failed on this file".to_string())?;
    let (models, _materials) = loaded.map_err(|e| format!("not a valid OBJ file: {e}"))?;
    Ok(from_models(&models)?)
}

/// Merges tobj models into one welded soup.
fn from_models(models: &[tobj::Model]) -> Result<MeshData, String> {
    let mut positions: Vec<Vec3> = Vec::new();
    let mut weld: HashMap<[u32; 3], u32> = HashMap::new();
    let mut triangles = Vec::new();
    let has_normals = !models.is_empty() && models.iter().all(|m| !m.mesh.normal_indices.is_empty());
    let mut normals = Vec::new();
    let has_uvs = !models.is_empty() && models.iter().all(|m| !m.mesh.texcoord_indices.is_empty());
    let mut uvs = Vec::new();
    for model in models {
        let mesh = &model.mesh;
        if mesh.positions.len() % 3 != 0 || mesh.indices.len() % 3 != 0 {
            return Err(format!("group \"{}\" has malformed vertex or face data", model.name));
        }
        let local: Vec<u32> = mesh
            .positions
            .chunks_exact(3)
            .map(|c| {
                let p = Vec3::new(c[0], c[1], c[2]);
                let key = [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()];
                *weld.entry(key).or_insert_with(|| {
                    positions.push(p);
                    positions.len() as u32 - 1
                })
            })
            .collect();
        let vn: Vec<Vec3> = mesh
            .normals
            .chunks_exact(3)
            .map(|c| Vec3::new(c[0], c[1], c[2]))
            .collect();
        for (k, f) in mesh.indices.chunks_exact(3).enumerate() {
            let mut tri = [0u32; 3];
            for (slot, &i) in tri.iter_mut().zip(f) {
                *slot = *local.get(i as usize).ok_or_else(|| {
                    format!(
                        "a face of group \"{}\" uses vertex {} but the group has {} vertices",
                        model.name,
                        i as u64 + 1,
                        local.len()
                    )
                })?;
            }
            triangles.push(tri);
            if has_normals {
                let mut corner = [Vec3::ZERO; 3];
                for (c, j) in corner.iter_mut().zip(k * 3..k * 3 + 3) {
                    let ni = mesh.normal_indices.get(j).copied().unwrap_or(u32::MAX) as usize;
                    *c = vn.get(ni).copied().filter(|n| n.is_finite()).unwrap_or(Vec3::ZERO);
                }
                normals.push(corner);
            }
            if has_uvs {
                let mut corner = [Vec2::ZERO; 3];
                for (c, j) in corner.iter_mut().zip(k * 3..k * 3 + 3) {
                    let ti = mesh.texcoord_indices.get(j).copied().unwrap_or(u32::MAX) as usize;
                    let uv = mesh.texcoords.get(2 * ti..2 * ti + 2).ok_or_else(|| {
                        format!(
                            "a face of group \"{}\" uses texture coordinate {} but the group has {}",
                            model.name,
                            ti as u64 + 1,
                            mesh.texcoords.len() / 2
                        )
                    })?;
                    *c = Vec2::new(uv[0], uv[1]);
                }
                uvs.push(corner);
            }
        }
    }
    if triangles.is_empty() {
        return Err("the file has no faces".into());
    }
    Ok(MeshData {
        positions,
        triangles,
        normals: has_normals.then_some(normals),
        uvs: has_uvs.then_some(uvs),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transform_order_is_scale_then_x_y_z_then_translate() {
        let t = Transform {
            translate: Vec3::new(1.0, 2.0, 3.0),
            rotate_deg: Vec3::new(90.0, 0.0, 90.0),
            scale: Vec3::new(2.0, 1.0, 1.0),
        };
        // x: scaled to (2,0,0), Rx keeps it, Rz(90) takes +x to +y.
        let p = t.world_from_object().transform_point3(Vec3::X);
        assert!((p - Vec3::new(1.0, 4.0, 3.0)).length() < 1e-5, "{p}");
        // y: Rx(90) takes +y to +z, Rz keeps z.
        let q = t.world_from_object().transform_point3(Vec3::Y);
        assert!((q - Vec3::new(1.0, 2.0, 4.0)).length() < 1e-5, "{q}");
    }

    #[test]
    fn normals_follow_the_inverse_transpose() {
        let t = Transform {
            scale: Vec3::new(4.0, 1.0, 1.0),
            ..Default::default()
        };
        // The plane x + y = 0 has normal (1,1,0)/sqrt2; scaled by 4 in x it becomes x/4 + y = 0.
        let n = Vec3::new(1.0, 1.0, 0.0).normalize();
        let data = MeshData {
            positions: vec![Vec3::ZERO, Vec3::new(1.0, -1.0, 0.0), Vec3::Z],
            triangles: vec![[0, 1, 2]],
            normals: Some(vec![[n; 3]]),
            uvs: None,
        };
        let out = t.apply(data);
        let m = out.normals.unwrap()[0][0];
        let edge = out.positions[1] - out.positions[0];
        assert!(m.dot(edge).abs() < 1e-6 && (m.length() - 1.0).abs() < 1e-6);
    }

    #[test]
    fn reads_groups_welds_them_and_keeps_normals() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("quad.obj");
        // Two groups, each one triangle of a quad, repeating the shared vertices.
        let text = "vn 0 0 1\ng a\nv 0 0 0\nv 1 0 0\nv 1 1 0\nf 1//1 2//1 3//1\n\
                    g b\nv 0 0 0\nv 1 1 0\nv 0 1 0\nf 4//1 5//1 6//1\n";
        std::fs::write(&path, text).unwrap();
        let data = load_obj(&path).unwrap();
        assert_eq!(data.triangles.len(), 2);
        assert_eq!(data.positions.len(), 4, "shared vertices are welded");
        assert_eq!(data.normals.unwrap()[1], [Vec3::Z; 3]);
        // Polygons are triangulated.
        std::fs::write(&path, "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n").unwrap();
        let data = load_obj(&path).unwrap();
        assert_eq!(data.triangles.len(), 2);
        assert!(data.normals.is_none() && data.uvs.is_none());
    }

    /// `vt` coordinates are kept per corner; a seam (one position, a UV on each side) is
    /// welded in position and keeps both UVs.
    #[test]
    fn reads_texture_coordinates_per_corner_across_a_seam() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("seam.obj");
        let text = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0.25 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 0 0\n\
                    f 1/1 2/2 3/3\nf 1/5 3/3 4/4\n";
        std::fs::write(&path, text).unwrap();
        let data = load_obj(&path).unwrap();
        assert_eq!(data.positions.len(), 4);
        let uvs = data.uvs.unwrap();
        assert_eq!(uvs[0], [Vec2::new(0.25, 0.0), Vec2::X, Vec2::ONE]);
        assert_eq!(uvs[1], [Vec2::ZERO, Vec2::ONE, Vec2::Y]);
        std::fs::write(&path, "v 0 0 0\nv 1 0 0\nv 1 1 0\nvt 0 0\nf 1/1 2/1 3/9\n").unwrap();
        assert!(load_obj(&path).is_err());
    }
}
