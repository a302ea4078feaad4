//! Building a `type = "mesh"` object: resolve the OBJ path, read it, transform it to world
//! space and validate it (see [`crate::geometry::mesh`] for the checks and the fallbacks).
//!
//! Errors point at the object's key (`objects[2].path`, `objects[2].scale`) and name the file.
//! Documented fallbacks, not errors: zero-area triangles are dropped; a closed mesh wound
//! inward is flipped. A mesh that is not closed (some edge not shared by exactly two
//! consistently oriented triangles) may be opaque but is refused as translucent.

use std::path::Path;
use std::sync::Arc;

use super::build::{fail, finite3, BuildResult};
use super::desc::ScaleDesc;
use super::error::KeyPath;
use crate::geometry::mesh::Mesh;
use crate::geometry::obj::{load_obj, Transform};

/// Loads, transforms and validates the mesh of the object at key path `p`.
#[allow(clippy::too_many_arguments)]
pub(super) fn build_mesh(
    p: &KeyPath,
    path: &str,
    translate: [f32; 3],
    rotate: [f32; 3],
    scale: ScaleDesc,
    translucent: bool,
    base_dir: &Path,
) -> BuildResult<Arc<Mesh>> {
    let transform = Transform {
        translate: finite3(&p.key("translate"), translate)?,
        rotate_deg: finite3(&p.key("rotate"), rotate)?,
        scale: finite3(&p.key("scale"), scale.per_axis())?,
    };
    if transform.scale.abs().min_element() < 1e-12 {
        return fail(
            p.key("scale"),
            format!("must be non-zero on every axis, got {:?}", scale.per_axis()),
        );
    }
    if path.is_empty() {
        return fail(p.key("path"), "must name an OBJ file");
    }
    let file = Path::new(path);
    let file = if file.is_relative() {
        base_dir.join(file)
    } else {
        file.to_path_buf()
    };
    let name = file.display();
    let data = load_obj(&file).map_err(|e| (p.key("path"), format!("{name}: {e}")))?;
    let data = transform.apply(data);
    let (mesh, _report) = Mesh::new(data, transform.translate).map_err(|e| (p.key("path"), format!("{name}: {e}")))?;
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
