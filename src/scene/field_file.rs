//! The density and colour fields that come from a file: a cache file (`type = "grid"`, from
//! `translucent bake`) or a grid of an OpenVDB file (`type = "vdb"`). Their keys and their
//! build are written once, generic over the field's kind ([`FieldKind`]: [`Density`] reads a
//! float grid, [`Colour`] a vec3s grid); [`super::field`] holds the field descriptions that
//! name them. Object space (a VDB file's world placed by `translate`, `rotate`, `scale`).

use std::marker::PhantomData;
use std::path::Path;
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::check::{coord3, finite3, length, BuildResult};
use super::desc::one;
use super::error::KeyPath;
use crate::field::grid::CacheResult;
use crate::field::vdb_import;
use crate::field::{ColourField, DensityField};

/// What differs between a density and a colour field where both come from a file: the
/// built field, the VDB grid read by default, and how a `.tcache` file or a VDB grid becomes
/// the field. The file-based keys and their build are written once, generic over it.
pub trait FieldKind: Clone + std::fmt::Debug {
    /// The built field.
    type Field;
    /// The VDB grid a `type = "vdb"` field reads when it names none.
    fn default_grid() -> String;
    /// A cache file (`translucent bake`) as the field.
    fn load_cache(path: &Path) -> CacheResult<Self::Field>;
    /// A VDB grid as the field, f16 voxels when `half`.
    fn load_vdb(
        path: &Path,
        grid: &str,
        placement: &vdb_import::Placement,
        half: bool,
    ) -> Result<Self::Field, vdb_import::LoadError>;
}

/// The density role: a float grid, default name `density`.
#[derive(Clone, Copy, Debug, Default)]
pub struct Density;

/// The colour role: a vec3s grid, default name `color`.
#[derive(Clone, Copy, Debug, Default)]
pub struct Colour;

impl FieldKind for Density {
    type Field = DensityField;
    fn default_grid() -> String {
        "density".into()
    }
    fn load_cache(path: &Path) -> CacheResult<DensityField> {
        crate::field::cache_file::load_density_grid(path)
    }
    fn load_vdb(
        path: &Path,
        grid: &str,
        placement: &vdb_import::Placement,
        half: bool,
    ) -> Result<DensityField, vdb_import::LoadError> {
        Ok(if half {
            DensityField::GridHalf(Arc::new(vdb_import::load_density::<half::f16>(path, grid, placement)?))
        } else {
            DensityField::Grid(Arc::new(vdb_import::load_density::<f32>(path, grid, placement)?))
        })
    }
}

impl FieldKind for Colour {
    type Field = ColourField;
    fn default_grid() -> String {
        "color".into()
    }
    fn load_cache(path: &Path) -> CacheResult<ColourField> {
        crate::field::cache_file::load_colour_grid(path)
    }
    fn load_vdb(
        path: &Path,
        grid: &str,
        placement: &vdb_import::Placement,
        half: bool,
    ) -> Result<ColourField, vdb_import::LoadError> {
        Ok(if half {
            ColourField::GridHalf(Arc::new(vdb_import::load_colour::<[half::f16; 3]>(
                path, grid, placement,
            )?))
        } else {
            ColourField::Grid(Arc::new(vdb_import::load_colour::<[f32; 3]>(path, grid, placement)?))
        })
    }
}

/// A grid of an OpenVDB file, converted at load into a sparse grid (`type = "vdb"`): a float
/// grid for a density, a vec3s grid for a colour.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, bound = "")]
pub struct VdbDesc<K: FieldKind> {
    /// Path of the `.vdb` file, relative to the scene file's folder.
    pub path: String,
    /// Name of the grid (default: `density` for a density, `color` for a colour).
    #[serde(default = "K::default_grid")]
    pub grid: String,
    /// Object-space offset of the file's world origin, scene units (after `rotate`).
    #[serde(default)]
    pub translate: [f32; 3],
    /// Rotation of the file's world about x, then y, then z, degrees (after `scale`).
    #[serde(default)]
    pub rotate: [f32; 3],
    /// Uniform scale of the file's world coordinates into object space, > 0.
    #[serde(default = "one")]
    pub scale: f32,
    /// Store the loaded grid's voxels as f16 instead of f32: half the memory, values
    /// rounded to 11 significant bits (relative error <= 2^-11, as f16 caches).
    #[serde(default)]
    pub half: bool,
    #[serde(skip)]
    kind: PhantomData<K>,
}

/// A cache file (`type = "grid"`) as a field of kind `K`, resolved against `base`.
pub(super) fn build_cache_file<K: FieldKind>(p: &KeyPath, path: &str, base: &Path) -> BuildResult<K::Field> {
    K::load_cache(&base.join(path)).map_err(|e| (p.key("path"), format!("{e:#}")))
}

/// A VDB grid (`type = "vdb"`) as a field of kind `K`: its placement checked, the file
/// resolved against `base`; a load error is on the key it names (`path` or `grid`).
pub(super) fn build_vdb<K: FieldKind>(p: &KeyPath, v: &VdbDesc<K>, base: &Path) -> BuildResult<K::Field> {
    let placement = vdb_import::Placement {
        translate: coord3(&p.key("translate"), v.translate)?,
        rotate_deg: finite3(&p.key("rotate"), v.rotate)?,
        scale: length(&p.key("scale"), v.scale)?,
    };
    K::load_vdb(&base.join(&v.path), &v.grid, &placement, v.half).map_err(|e| (p.key(e.0), e.1))
}
