//! Baked field caches written as OpenVDB files for other tools (`translucent bake --format
//! vdb`): one file per object, its grids named `density` and `color`, through
//! [`crate::field::vdb_export`].
//!
//! A file holds what lies inside its object, in world space (issue 16): a voxel is active
//! when its index point is inside the object's shape and its value differs from the
//! background; every voxel outside is the background, inactive (a baked cache covers whole
//! bricks over the object's bounds, which reach beyond its surface). The grids' transform is
//! the cache's (index to object space) followed by the object's placement (object to world:
//! a translation, or an `AffineMap` for a rotated or scaled mesh), so in Houdini or Blender the
//! volume sits where the object sits in the scene. Files are written atomically and replace
//! only a regular file or nothing ([`crate::image::atomic_file`]).

use super::field_cache::{FieldReport, FieldRole};
use crate::field::grid::{SparseGrid, Voxel};
use crate::field::vdb_export::{colour_grid_placed, density_grid_placed};
use crate::field::{ColourField, DensityField};
use crate::geometry::{FieldFrame, Shape};
use crate::scene::Scene;
use glam::{Affine3A, IVec3};

/// The object-to-world map of a field frame.
fn world_from_object(frame: FieldFrame) -> Affine3A {
    match frame {
        FieldFrame::Translate(o) => Affine3A::from_translation(o),
        FieldFrame::Affine { world_from_object, .. } => world_from_object,
    }
}

/// True when voxel `ijk` of `g` (in `shape`'s field space) has its index point inside `shape`.
fn inside<S: Voxel>(shape: &Shape, frame: FieldFrame, g: &SparseGrid<S>, ijk: IVec3) -> bool {
    shape.contains(frame.world_point(g.transform().world_from_index(ijk.as_vec3())))
}

/// Writes one `.vdb` file per object that has baked fields (`reports`, from
/// [`super::prepare`] on `scene`) into `dir`: `<material>-object<i>.vdb` with grids
/// `density` and `color`. Returns the paths written.
pub fn write_object_files(
    scene: &Scene,
    reports: &[FieldReport],
    dir: &std::path::Path,
) -> super::PrepareResult<Vec<std::path::PathBuf>> {
    let mut written = Vec::new();
    let mut objects: Vec<usize> = reports.iter().map(|r| r.object).collect();
    objects.dedup();
    std::fs::create_dir_all(dir).map_err(|source| super::PrepareError::CreateDir {
        path: dir.to_path_buf(),
        source,
    })?;
    for i in objects {
        let Some(m) = scene.objects()[i].medium() else {
            continue;
        };
        let shape = scene.objects()[i].shape();
        let frame = shape.field_frame();
        let place = world_from_object(frame);
        let mut grids = Vec::new();
        for r in reports.iter().filter(|r| r.object == i) {
            match (r.role, m.density(), m.colour()) {
                (FieldRole::Density, DensityField::Grid(g), _) => {
                    let keep = |ijk| inside(shape, frame, g.as_ref(), ijk);
                    grids.push(density_grid_placed("density", g.as_ref(), place, &keep))
                }
                (FieldRole::Density, DensityField::GridHalf(g), _) => {
                    let keep = |ijk| inside(shape, frame, g.as_ref(), ijk);
                    grids.push(density_grid_placed("density", g.as_ref(), place, &keep))
                }
                (FieldRole::Colour, _, ColourField::Grid(g)) => {
                    let keep = |ijk| inside(shape, frame, g.as_ref(), ijk);
                    grids.push(colour_grid_placed("color", g.as_ref(), place, &keep))
                }
                (FieldRole::Colour, _, ColourField::GridHalf(g)) => {
                    let keep = |ijk| inside(shape, frame, g.as_ref(), ijk);
                    grids.push(colour_grid_placed("color", g.as_ref(), place, &keep))
                }
                _ => {}
            }
        }
        if grids.is_empty() {
            continue;
        }
        let name = &scene.material_names[scene.objects()[i].material()];
        let path = dir.join(format!("{name}-object{i}.vdb"));
        // Encoded by the vdb crate, written by the renderer's one rule for outputs: atomically,
        // and replacing only a regular file or nothing (`image::atomic_file`).
        let bytes = crate::vdb::VdbFile::new(grids)
            .to_bytes()
            .map_err(|source| crate::vdb::FileError::Format {
                path: path.clone(),
                source,
            })?;
        crate::image::atomic_file::write_atomically(&path, &bytes).map_err(|source| crate::vdb::FileError::Io {
            path: path.clone(),
            source,
        })?;
        written.push(path);
    }
    Ok(written)
}
