//! Cache files (`.tcache`, [`super::grid::file`]) read as density and colour fields: the
//! voxel type named in the header picks the field variant (f32 or f16, scalar or RGB).

use std::fs::File;
use std::path::Path;
use std::sync::Arc;

use anyhow::{bail, Context};
use half::f16;

use super::grid::file::{read_grid, read_header};
use super::grid::CacheKey;
use super::{ColourField, DensityField};

fn voxel_name(path: &Path) -> anyhow::Result<String> {
    let mut f = File::open(path).with_context(|| format!("cannot open cache {}", path.display()))?;
    let len = f.metadata()?.len();
    Ok(read_header(path, &mut f, len)?.0.voxel)
}

/// Loads a density cache file (f32 or f16) as a density field.
pub fn load_density_grid(path: &Path) -> anyhow::Result<DensityField> {
    Ok(load_density_with_key(path)?.0)
}

/// A density cache file as a field, with the key stored in it.
pub fn load_density_with_key(path: &Path) -> anyhow::Result<(DensityField, CacheKey)> {
    match voxel_name(path)?.as_str() {
        "f32" => read_grid::<f32>(path).map(|(g, k)| (DensityField::Grid(Arc::new(g)), k)),
        "f16" => read_grid::<f16>(path).map(|(g, k)| (DensityField::GridHalf(Arc::new(g)), k)),
        other => bail!("{}: holds {other} voxels, not a density grid", path.display()),
    }
}

/// Loads a colour cache file (f32 or f16) as a colour field.
pub fn load_colour_grid(path: &Path) -> anyhow::Result<ColourField> {
    Ok(load_colour_with_key(path)?.0)
}

/// A colour cache file as a field, with the key stored in it.
pub fn load_colour_with_key(path: &Path) -> anyhow::Result<(ColourField, CacheKey)> {
    match voxel_name(path)?.as_str() {
        "rgb_f32" => read_grid::<[f32; 3]>(path).map(|(g, k)| (ColourField::Grid(Arc::new(g)), k)),
        "rgb_f16" => read_grid::<[f16; 3]>(path).map(|(g, k)| (ColourField::GridHalf(Arc::new(g)), k)),
        other => bail!("{}: holds {other} voxels, not a colour grid", path.display()),
    }
}
