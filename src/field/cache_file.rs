//! Cache files (`.tcache`, [`super::grid::file`]) read as density and colour fields: the
//! voxel type named in the header picks the field variant (f32 or f16, scalar or RGB).
//! Values are checked for their role on load: densities in `[0, MAX_DENSITY]`, colours in
//! `[0, 1]` (plus rounding, [`MAX_COLOUR`]) (a checksum-valid file from a buggy writer is refused, not rendered).

use std::fs::File;
use std::path::Path;
use std::sync::Arc;

use half::f16;

use super::grid::error::{invalid, CacheResult, IoContext};
use super::grid::file::{read_grid_within, read_header};
use super::grid::CacheKey;
use super::{ColourField, DensityField};

/// Largest density multiplier accepted in a cache: any finite non-negative f32 (f16 caches
/// top out at 65504); the role bound is `>= 0`.
pub const MAX_DENSITY: f32 = f32::MAX;

/// Largest colour channel accepted in a cache: 1 plus a few ulps, the rounding of a blend
/// `a + (b - a) t` between two colours in `[0, 1]`.
pub const MAX_COLOUR: f32 = 1.0 + 4.0 * f32::EPSILON;

fn voxel_name(path: &Path) -> CacheResult<String> {
    let mut f = File::open(path).at(|| format!("cannot open cache {}", path.display()))?;
    let len = f
        .metadata()
        .at(|| format!("cannot stat cache {}", path.display()))?
        .len();
    Ok(read_header(path, &mut f, len)?.0.voxel)
}

/// Loads a density cache file (f32 or f16) as a density field.
pub fn load_density_grid(path: &Path) -> CacheResult<DensityField> {
    Ok(load_density_with_key(path)?.0)
}

/// A density cache file as a field, with the key stored in it.
pub fn load_density_with_key(path: &Path) -> CacheResult<(DensityField, CacheKey)> {
    match voxel_name(path)?.as_str() {
        "f32" => read_grid_within::<f32>(path, 0.0, MAX_DENSITY).map(|(g, k)| (DensityField::Grid(Arc::new(g)), k)),
        "f16" => read_grid_within::<f16>(path, 0.0, MAX_DENSITY).map(|(g, k)| (DensityField::GridHalf(Arc::new(g)), k)),
        other => invalid!("{}: holds {other} voxels, not a density grid", path.display()),
    }
}

/// Loads a colour cache file (f32 or f16) as a colour field.
pub fn load_colour_grid(path: &Path) -> CacheResult<ColourField> {
    Ok(load_colour_with_key(path)?.0)
}

/// A colour cache file as a field, with the key stored in it.
pub fn load_colour_with_key(path: &Path) -> CacheResult<(ColourField, CacheKey)> {
    match voxel_name(path)?.as_str() {
        "rgb_f32" => {
            read_grid_within::<[f32; 3]>(path, 0.0, MAX_COLOUR).map(|(g, k)| (ColourField::Grid(Arc::new(g)), k))
        }
        "rgb_f16" => {
            read_grid_within::<[f16; 3]>(path, 0.0, MAX_COLOUR).map(|(g, k)| (ColourField::GridHalf(Arc::new(g)), k))
        }
        other => invalid!("{}: holds {other} voxels, not a colour grid", path.display()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::grid::file::write_grid;
    use crate::field::grid::{GridTransform, SparseGrid, BRICK_VOXELS};
    use glam::{IVec3, UVec3};

    /// One allocated brick with every voxel `v`, its range exact, its checksum valid.
    fn one_brick<S: crate::field::grid::Voxel>(v: S, range: f32) -> SparseGrid<S> {
        SparseGrid::new(
            GridTransform::uniform(0.5),
            IVec3::ZERO,
            UVec3::ONE,
            vec![0],
            vec![v],
            vec![v; BRICK_VOXELS],
            vec![range; 2 * S::CHANNELS],
        )
        .unwrap()
    }

    /// Issue 12, item 2: a checksum-valid density cache with every voxel at -5 (a buggy
    /// writer) rendered 150 % off; it is refused on load, as is a colour of 1.5.
    #[test]
    fn densities_below_zero_and_colours_above_one_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("d.tcache");
        write_grid(&path, &one_brick(-5.0f32, -5.0), &CacheKey::default()).unwrap();
        let e = format!("{:#}", load_density_grid(&path).unwrap_err());
        assert!(e.contains("impossible values") && e.contains("-5"), "{e}");
        write_grid(&path, &one_brick(0.5f32, 0.5), &CacheKey::default()).unwrap();
        assert!(load_density_grid(&path).is_ok());

        // The range check comes first; give the brick its true ranges.
        let g = one_brick([1.5f32, 0.5, 0.5], 0.0).with_ranges(vec![1.5, 0.5, 0.5, 1.5, 0.5, 0.5]);
        write_grid(&path, &g, &CacheKey::default()).unwrap();
        let e = format!("{:#}", load_colour_grid(&path).unwrap_err());
        assert!(e.contains("impossible values") && e.contains("1.5"), "{e}");
        let g = one_brick([1.0f32, 0.5, 0.0], 0.0).with_ranges(vec![1.0, 0.5, 0.0, 1.0, 0.5, 0.0]);
        write_grid(&path, &g, &CacheKey::default()).unwrap();
        assert!(load_colour_grid(&path).is_ok());
    }
}
