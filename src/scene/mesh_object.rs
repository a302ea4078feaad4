//! Building a `type = "mesh"` object: resolve the model path, read it (Wavefront OBJ, or
//! Stanford PLY for a `.ply` extension), transform it to world space and validate it (see [`crate::geometry::mesh`] for the checks and the fallbacks).
//!
//! Errors point at the object's key (`objects[2].path`, `objects[2].scale`) and name the file.
//! Documented fallbacks, not errors: zero-area triangles are dropped; a closed mesh wound
//! inward is flipped. A mesh that is not closed (some edge not shared by exactly two
//! consistently oriented triangles) may be opaque but is refused as translucent.
//!
//! Shading normals follow the `smooth` key ([`ShadingNormals`]); they never change the
//! geometry, the closedness check or the cache key (which depends on the inside test only).

use std::path::Path;
use std::sync::Arc;

use super::check::{coord3, fail, finite3, BuildResult};
use super::desc::ScaleDesc;
use super::error::KeyPath;
use crate::geometry::mesh::Mesh;
use crate::geometry::mesh_regions::hash_mesh_data;
use crate::geometry::obj::{load_obj, Transform};
use crate::geometry::ply::load_ply;
use crate::geometry::MAX_COORD;

/// The transform keys of a mesh object, as written.
#[derive(Clone, Copy, Debug)]
pub(super) struct MeshTransform {
    /// `translate`.
    pub translate: [f32; 3],
    /// `rotate`, degrees.
    pub rotate: [f32; 3],
    /// `scale`.
    pub scale: ScaleDesc,
}

/// Loads, transforms and validates the mesh of the object at key path `p`; `smooth` is the
/// object's `smooth` key (see [`ShadingNormals`]).
pub(super) fn build_mesh(
    p: &KeyPath,
    path: &str,
    transform: MeshTransform,
    smooth: Option<bool>,
    translucent: bool,
    base: &Path,
) -> BuildResult<Arc<Mesh>> {
    let MeshTransform {
        translate,
        rotate,
        scale,
    } = transform;
    let transform = Transform {
        translate: coord3(&p.key("translate"), translate)?,
        rotate_deg: finite3(&p.key("rotate"), rotate)?,
        scale: finite3(&p.key("scale"), scale.per_axis())?,
    };
    if transform.scale.abs().max_element() > MAX_COORD {
        return fail(
            p.key("scale"),
            format!(
                "must be at most {MAX_COORD:e} on every axis, got {:?}",
                scale.per_axis()
            ),
        );
    }
    if transform.scale.abs().min_element() < 1e-12 {
        return fail(
            p.key("scale"),
            format!("must be non-zero on every axis, got {:?}", scale.per_axis()),
        );
    }
    if path.is_empty() {
        return fail(p.key("path"), "must name an OBJ file or a PLY file");
    }
    let file = Path::new(path);
    let file = if file.is_relative() {
        base.join(file)
    } else {
        file.to_path_buf()
    };
    let name = file.display();
    let is_ply = file
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("ply"));
    let data = if is_ply { load_ply(&file) } else { load_obj(&file) };
    let data = data.map_err(|e| (p.key("path"), format!("{name}: {e}")))?;
    // The cache key covers what shapes the object in its own space: the file's geometry, not
    // the placement, which the fields follow (`FieldFrame`). (The identity rotation and scale
    // are hashed too, so keys of unplaced meshes are what they were.)
    let key = hash_mesh_data(&data, &[[0.0; 3], [1.0; 3]].concat());
    let file_bounds = data.positions.iter().fold(
        crate::geometry::Aabb::new(glam::Vec3::INFINITY, glam::Vec3::NEG_INFINITY),
        |b, &p| crate::geometry::Aabb::new(b.min.min(p), b.max.max(p)),
    );
    let data = transform.apply(data);
    // Bound every vertex after the transform (a vertex at 3e38 in the file, or a large scale
    // or translation, would overflow the BVH build's arithmetic).
    // (Non-finite vertices are Mesh::new's to report.)
    if let Some(i) = data
        .positions
        .iter()
        .position(|v| v.is_finite() && v.abs().max_element() > MAX_COORD)
    {
        return fail(
            p.key("path"),
            format!(
                "{name}: vertex {} lies at {} after the object's transform, outside ±{MAX_COORD:e} scene units (the documented coordinate bound)",
                i + 1,
                data.positions[i]
            ),
        );
    }
    let (mut mesh, _report) =
        Mesh::new(data, transform.translate).map_err(|e| (p.key("path"), format!("{name}: {e}")))?;
    mesh.set_object_key(key);
    mesh.set_field_frame(crate::geometry::FieldFrame::of_transform(&transform), file_bounds);
    match ShadingNormals::from_key(smooth) {
        ShadingNormals::FileOrFlat => {}
        ShadingNormals::FileOrComputed if !mesh.has_shading_normals() => mesh.smooth_normals(),
        ShadingNormals::FileOrComputed => {}
        ShadingNormals::Flat => mesh.flat_normals(),
    }
    if translucent {
        if let Some(problem) = mesh.topology_problem() {
            return fail(
                p.key("path"),
                format!("{name}: a translucent mesh must be closed, but the {problem}"),
            );
        }
    }
    Ok(Arc::new(mesh))
}

/// Where a mesh's shading normals come from, by its `smooth` key.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum ShadingNormals {
    /// Key absent: the file's `vn` normals when every face has them, else flat shading.
    FileOrFlat,
    /// `smooth = true`: the file's normals, else area-weighted vertex normals (in world space,
    /// after the transform; creases are rounded, so meant for curved models).
    FileOrComputed,
    /// `smooth = false`: geometric normals everywhere, even where the file has `vn`.
    Flat,
}

impl ShadingNormals {
    fn from_key(smooth: Option<bool>) -> Self {
        match smooth {
            None => ShadingNormals::FileOrFlat,
            Some(true) => ShadingNormals::FileOrComputed,
            Some(false) => ShadingNormals::Flat,
        }
    }
}

#[cfg(test)]
#[path = "mesh_object_tests.rs"]
mod tests;
