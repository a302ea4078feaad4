//! Building a `type = "volume"` object: a grid medium standing alone, bounded by an
//! axis-aligned box around the support of its density grid (what artists expect of a cloud;
//! for a rotated grid, the box around the rotated support).
//!
//! The support is the index box of the voxels whose value differs from the grid's background
//! (for a fog volume: the active voxels); trilinear interpolation reaches one voxel beyond
//! it, so the box spans index `[lo - 1, hi + 1]`, mapped to object space by the grid's
//! transform and moved to world space by `translate`. Outside the box the medium ends: a grid
//! whose background is not 0 is cut off there. The boundary is meant to be invisible, so the
//! medium's index of refraction is 1 unless the material gives `eta` (then that is used,
//! e.g. for a cloud in a glass box); the material, shared with other objects, keeps its own
//! index for them (the volume's index is its medium's). The dipole needs a surface to sample, so `multiple_scattering = "dipole"` is refused.

use glam::Vec3;

use super::check::{coord3, fail, BuildResult};
use super::desc::{MaterialDesc, SceneDesc};
use super::error::KeyPath;
use super::Object;
use crate::field::grid::{SparseGrid, Voxel};
use crate::field::vdb_import::support;
use crate::field::DensityField;
use crate::geometry::cuboid::Cuboid;
use crate::geometry::Shape;
use crate::geometry::MAX_COORD;
use crate::medium::Medium;

/// Object-space bounds of the non-background region of `g`, one voxel beyond it: the box
/// around the 8 mapped corners of that index box (for a rotated grid, the box around the
/// rotated index box).
fn grid_box<S: Voxel>(g: &SparseGrid<S>) -> Option<(Vec3, Vec3)> {
    let (lo, hi) = support(g)?;
    let (lo, hi) = ((lo - 1).as_vec3(), (hi + 1).as_vec3());
    let mut b = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for c in 0..8 {
        let ijk = Vec3::select(glam::BVec3::new(c & 1 != 0, c & 2 != 0, c & 4 != 0), hi, lo);
        let p = g.transform().world_from_index(ijk);
        b = (b.0.min(p), b.1.max(p));
    }
    Some(b)
}

/// Builds the volume object at key path `p` with material `material`; its medium is the
/// material's with index of refraction 1 unless the material gives `eta`.
pub(super) fn build_volume(
    p: &KeyPath,
    translate: [f32; 3],
    material: usize,
    desc: &SceneDesc,
    names: &[String],
    media: &[Option<Medium>],
) -> BuildResult<Object> {
    let origin = coord3(&p.key("translate"), translate)?;
    let name = &names[material];
    let Some(m) = &media[material] else {
        return fail(
            p.key("material"),
            format!(
                "material \"{name}\" is not translucent; a volume needs a translucent material with a grid density"
            ),
        );
    };
    if m.multiple().uses_points() {
        return fail(
            p.key("material"),
            format!(
                "material \"{name}\" asks for a diffusion profile (multiple_scattering = \"{}\"), which needs a sphere or mesh surface; a volume has none",
                m.multiple().key()
            ),
        );
    }
    let bounds = match m.density() {
        DensityField::Grid(g) => grid_box(g.as_ref()),
        DensityField::GridHalf(g) => grid_box(g.as_ref()),
        DensityField::Constant(_) | DensityField::Fbm(_) | DensityField::Texture(_) => {
            return fail(
                p.key("material"),
                format!(
                    "material \"{name}\" has no grid density; a volume is bounded by its density grid \
                     (density = {{ type = \"vdb\", ... }} or {{ type = \"grid\", ... }})"
                ),
            )
        }
    };
    let Some((lo, hi)) = bounds else {
        return fail(
            p.key("material"),
            format!("the density grid of material \"{name}\" is empty (every voxel is the background)"),
        );
    };
    let reach = (lo + origin).abs().max((hi + origin).abs()).max_element();
    if reach.is_nan() || reach > MAX_COORD {
        return fail(
            p.key("translate"),
            format!(
                "the volume's grid spans {} to {} in the scene, outside ±{MAX_COORD:e} scene units (the documented coordinate bound)",
                lo + origin,
                hi + origin
            ),
        );
    }
    let eta_given = matches!(desc.materials.get(name), Some(MaterialDesc::Translucent(t)) if t.eta.is_some());
    let medium = if eta_given {
        m.clone()
    } else {
        m.with_material(m.material().with_eta(1.0))
    };
    Ok(Object::new(
        Shape::Cuboid(Cuboid {
            min: lo + origin,
            max: hi + origin,
            origin,
        }),
        material,
        Some(medium),
    ))
}
