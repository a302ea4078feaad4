//! A translucent material's `density` and `colour` fields: their descriptions (constant,
//! fbm noise, a baked cache file, an OpenVDB grid) and their build into the
//! [`DensityField`] and [`ColourField`] the medium samples, in object space (a mesh's: its
//! model file's coordinates).

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::check::{coord3, fail, finite, finite3, in_range, length, unit3, BuildResult};
use super::desc::one;
use super::error::KeyPath;
use crate::field::fbm::FbmParams;
use crate::field::vdb_import;
use crate::field::{BlendColour, ColourField, ConstantColour, ConstantDensity, DensityField, FbmDensity};
use crate::geometry::MAX_FREQUENCY;

/// A density field.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum DensityDesc {
    /// Homogeneous.
    Constant {
        /// The density, >= 0.
        #[serde(default = "one")]
        value: f32,
    },
    /// `clamp(offset + scale * fbm(p), min, max)`.
    Fbm {
        /// fbm octaves, 1 to 16.
        #[serde(default = "crate::field::fbm::default_octaves")]
        octaves: u32,
        /// fbm base frequency, cycles per object-space unit (a mesh's: per model-file unit), > 0.
        #[serde(default = "crate::field::fbm::default_frequency")]
        frequency: f32,
        /// fbm frequency multiplier between octaves, > 0.
        #[serde(default = "crate::field::fbm::default_lacunarity")]
        lacunarity: f32,
        /// fbm amplitude multiplier between octaves, (0, 1].
        #[serde(default = "crate::field::fbm::default_persistence")]
        persistence: f32,
        /// Noise seed.
        #[serde(default)]
        seed: u32,
        /// Added after scaling.
        #[serde(default = "half")]
        offset: f32,
        /// Multiplies the raw fbm value (about [-1, 1]).
        #[serde(default = "half")]
        scale: f32,
        /// Lower clamp, >= 0.
        #[serde(default)]
        min: f32,
        /// Upper clamp, >= min.
        #[serde(default = "one")]
        max: f32,
        /// A baked cache file to render from; it must have been baked from exactly these
        /// parameters (its key is checked). Relative to the scene file's folder.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        cache: Option<String>,
    },
    /// A cache file (`translucent bake`) used as the field itself, without a key check.
    Grid {
        /// Path of the `.tcache` file, relative to the scene file's folder.
        path: String,
    },
    /// A float grid of an OpenVDB file, converted at load into a sparse grid.
    Vdb {
        /// Path of the `.vdb` file, relative to the scene file's folder.
        path: String,
        /// Name of the float grid.
        #[serde(default = "density_grid_name")]
        grid: String,
        /// Object-space offset of the file's world origin, scene units (after `rotate`).
        #[serde(default)]
        translate: [f32; 3],
        /// Rotation of the file's world about x, then y, then z, degrees (after `scale`).
        #[serde(default)]
        rotate: [f32; 3],
        /// Uniform scale of the file's world coordinates into object space, > 0.
        #[serde(default = "one")]
        scale: f32,
        /// Store the loaded grid's voxels as f16 instead of f32: half the memory, values
        /// rounded to 11 significant bits (relative error <= 2^-11, as f16 caches).
        #[serde(default)]
        half: bool,
    },
}

/// The noise parameters of an fbm-driven field, gathered from its flat keys.
macro_rules! fbm_params {
    ($octaves:expr, $frequency:expr, $lacunarity:expr, $persistence:expr, $seed:expr) => {
        FbmParams {
            octaves: *$octaves,
            frequency: *$frequency,
            lacunarity: *$lacunarity,
            persistence: *$persistence,
            seed: *$seed,
        }
    };
}

impl DensityDesc {
    /// The fbm parameters, for an fbm density.
    pub fn fbm_params(&self) -> Option<FbmParams> {
        match self {
            DensityDesc::Fbm {
                octaves,
                frequency,
                lacunarity,
                persistence,
                seed,
                ..
            } => Some(fbm_params!(octaves, frequency, lacunarity, persistence, seed)),
            _ => None,
        }
    }
}

impl ColourDesc {
    /// The fbm parameters, for an fbm blend.
    pub fn fbm_params(&self) -> Option<FbmParams> {
        match self {
            ColourDesc::FbmBlend {
                octaves,
                frequency,
                lacunarity,
                persistence,
                seed,
                ..
            } => Some(fbm_params!(octaves, frequency, lacunarity, persistence, seed)),
            _ => None,
        }
    }
}

impl Default for DensityDesc {
    fn default() -> Self {
        DensityDesc::Constant { value: 1.0 }
    }
}

/// A colour field.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum ColourDesc {
    /// One colour.
    Constant {
        /// The colour, [0, 1] per channel.
        #[serde(default = "white")]
        value: [f32; 3],
    },
    /// `lerp(a, b, clamp(offset + scale * fbm(p), 0, 1))`.
    FbmBlend {
        /// Colour at t = 0.
        a: [f32; 3],
        /// Colour at t = 1.
        b: [f32; 3],
        /// fbm octaves, 1 to 16.
        #[serde(default = "crate::field::fbm::default_octaves")]
        octaves: u32,
        /// fbm base frequency, cycles per object-space unit (a mesh's: per model-file unit), > 0.
        #[serde(default = "crate::field::fbm::default_frequency")]
        frequency: f32,
        /// fbm frequency multiplier between octaves, > 0.
        #[serde(default = "crate::field::fbm::default_lacunarity")]
        lacunarity: f32,
        /// fbm amplitude multiplier between octaves, (0, 1].
        #[serde(default = "crate::field::fbm::default_persistence")]
        persistence: f32,
        /// Noise seed.
        #[serde(default)]
        seed: u32,
        /// Added after scaling.
        #[serde(default = "half")]
        offset: f32,
        /// Multiplies the raw fbm value.
        #[serde(default = "half")]
        scale: f32,
        /// A baked cache file to render from (key checked), relative to the scene's folder.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        cache: Option<String>,
    },
    /// A cache file (`translucent bake`) used as the field itself, without a key check.
    Grid {
        /// Path of the `.tcache` file, relative to the scene file's folder.
        path: String,
    },
    /// A vec3s grid of an OpenVDB file, converted at load into a sparse grid.
    Vdb {
        /// Path of the `.vdb` file, relative to the scene file's folder.
        path: String,
        /// Name of the vec3s grid.
        #[serde(default = "colour_grid_name")]
        grid: String,
        /// Object-space offset of the file's world origin, scene units (after `rotate`).
        #[serde(default)]
        translate: [f32; 3],
        /// Rotation of the file's world about x, then y, then z, degrees (after `scale`).
        #[serde(default)]
        rotate: [f32; 3],
        /// Uniform scale of the file's world coordinates into object space, > 0.
        #[serde(default = "one")]
        scale: f32,
        /// Store the loaded grid's voxels as f16 instead of f32: half the memory, values
        /// rounded to 11 significant bits (relative error <= 2^-11, as f16 caches).
        #[serde(default)]
        half: bool,
    },
}

impl Default for ColourDesc {
    fn default() -> Self {
        ColourDesc::Constant { value: white() }
    }
}

fn density_grid_name() -> String {
    "density".into()
}
fn colour_grid_name() -> String {
    "color".into()
}
fn half() -> f32 {
    0.5
}
fn white() -> [f32; 3] {
    [1.0; 3]
}

/// The fbm keys shared by density and colour.
fn check_noise(p: &KeyPath, octaves: u32, frequency: f32, lacunarity: f32, persistence: f32) -> BuildResult<()> {
    if !(1..=16).contains(&octaves) {
        return fail(p.key("octaves"), format!("must be in [1, 16], got {octaves}"));
    }
    if finite(&p.key("frequency"), frequency)? <= 0.0 {
        return fail(p.key("frequency"), format!("must be > 0, got {frequency}"));
    }
    if finite(&p.key("lacunarity"), lacunarity)? <= 0.0 {
        return fail(p.key("lacunarity"), format!("must be > 0, got {lacunarity}"));
    }
    // The noise crate converts lattice coordinates to isize and panics beyond its range.
    let top = frequency as f64 * (lacunarity as f64).max(1.0).powi(octaves as i32 - 1);
    if frequency > MAX_FREQUENCY || top > MAX_FREQUENCY as f64 {
        let key = if frequency > MAX_FREQUENCY {
            "frequency"
        } else {
            "lacunarity"
        };
        return fail(
            p.key(key),
            format!(
                "the top octave's frequency (frequency * lacunarity^(octaves - 1) = {top:e}) must be at most {MAX_FREQUENCY:e} cycles per scene unit"
            ),
        );
    }
    in_range(&p.key("persistence"), persistence, f32::MIN_POSITIVE, 1.0, "in (0, 1]")?;
    Ok(())
}

/// The density field of key path `p`, files resolved against `base`.
pub(super) fn build_density(p: &KeyPath, d: &DensityDesc, base: &Path) -> BuildResult<DensityField> {
    Ok(match d {
        DensityDesc::Constant { value } => {
            let v = finite(&p.key("value"), *value)?;
            if v < 0.0 {
                return fail(p.key("value"), format!("must be >= 0, got {v}"));
            }
            DensityField::Constant(ConstantDensity { value: v })
        }
        DensityDesc::Grid { path } => crate::field::cache_file::load_density_grid(&base.join(path))
            .map_err(|e| (p.key("path"), format!("{e:#}")))?,
        DensityDesc::Vdb {
            path,
            grid,
            translate,
            rotate,
            scale,
            half,
        } => {
            let placement = placement(p, *translate, *rotate, *scale)?;
            let path = base.join(path);
            if *half {
                let g = vdb_import::load_density::<half::f16>(&path, grid, &placement).map_err(|e| vdb_fail(p, e))?;
                DensityField::GridHalf(std::sync::Arc::new(g))
            } else {
                let g = vdb_import::load_density::<f32>(&path, grid, &placement).map_err(|e| vdb_fail(p, e))?;
                DensityField::Grid(std::sync::Arc::new(g))
            }
        }
        DensityDesc::Fbm {
            octaves,
            frequency,
            lacunarity,
            persistence,
            offset,
            scale,
            min,
            max,
            ..
        } => {
            check_noise(p, *octaves, *frequency, *lacunarity, *persistence)?;
            let offset = finite(&p.key("offset"), *offset)?;
            let scale = finite(&p.key("scale"), *scale)?;
            let lo = finite(&p.key("min"), *min)?;
            let hi = finite(&p.key("max"), *max)?;
            if lo < 0.0 {
                return fail(
                    p.key("min"),
                    format!("must be >= 0 (densities are not negative), got {lo}"),
                );
            }
            if hi < lo {
                return fail(p.key("max"), format!("must be >= min ({lo}), got {hi}"));
            }
            let params = d.fbm_params().expect("fbm density has fbm parameters");
            DensityField::Fbm(FbmDensity::new(&params, offset, scale, lo, hi))
        }
    })
}

/// The colour field of key path `p`, files resolved against `base`.
pub(super) fn build_colour(p: &KeyPath, c: &ColourDesc, base: &Path) -> BuildResult<ColourField> {
    Ok(match c {
        ColourDesc::Constant { value } => ColourField::Constant(ConstantColour {
            value: unit3(&p.key("value"), *value)?,
        }),
        ColourDesc::Grid { path } => crate::field::cache_file::load_colour_grid(&base.join(path))
            .map_err(|e| (p.key("path"), format!("{e:#}")))?,
        ColourDesc::Vdb {
            path,
            grid,
            translate,
            rotate,
            scale,
            half,
        } => {
            let placement = placement(p, *translate, *rotate, *scale)?;
            let path = base.join(path);
            if *half {
                let g =
                    vdb_import::load_colour::<[half::f16; 3]>(&path, grid, &placement).map_err(|e| vdb_fail(p, e))?;
                ColourField::GridHalf(std::sync::Arc::new(g))
            } else {
                let g = vdb_import::load_colour::<[f32; 3]>(&path, grid, &placement).map_err(|e| vdb_fail(p, e))?;
                ColourField::Grid(std::sync::Arc::new(g))
            }
        }
        ColourDesc::FbmBlend {
            a,
            b,
            octaves,
            frequency,
            lacunarity,
            persistence,
            offset,
            scale,
            ..
        } => {
            check_noise(p, *octaves, *frequency, *lacunarity, *persistence)?;
            let params = c.fbm_params().expect("fbm blend has fbm parameters");
            ColourField::Blend(BlendColour::new(
                &params,
                unit3(&p.key("a"), *a)?,
                unit3(&p.key("b"), *b)?,
                finite(&p.key("offset"), *offset)?,
                finite(&p.key("scale"), *scale)?,
            ))
        }
    })
}

/// Where a VDB file's world lands in object space.
fn placement(p: &KeyPath, translate: [f32; 3], rotate: [f32; 3], scale: f32) -> BuildResult<vdb_import::Placement> {
    let translate = coord3(&p.key("translate"), translate)?;
    let rotate_deg = finite3(&p.key("rotate"), rotate)?;
    let scale = length(&p.key("scale"), scale)?;
    Ok(vdb_import::Placement {
        scale,
        rotate_deg,
        translate,
    })
}

/// A VDB load error on the key it names (`path` or `grid`).
fn vdb_fail(p: &KeyPath, e: vdb_import::LoadError) -> (KeyPath, String) {
    (p.key(e.0), e.1)
}
