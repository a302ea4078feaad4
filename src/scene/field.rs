//! A translucent material's `density` and `colour` fields: their descriptions (constant,
//! fbm noise, a baked cache file, an OpenVDB grid: the last two in [`super::field_file`]) and their build into the
//! [`DensityField`] and [`ColourField`] the medium samples, in object space (a mesh's: its
//! model file's coordinates).

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::check::{fail, finite, in_range, unit3, BuildResult};
use super::desc::one;
use super::error::KeyPath;
use super::field_file::{build_cache_file, build_vdb};
use super::field_file::{Colour, Density, VdbDesc};
use super::texture_field::{build_texture, TextureDesc};
use crate::field::fbm::FbmParams;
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
    Vdb(VdbDesc<Density>),
    /// An image texture's red channel at the nearest surface point ([`super::texture_field`]).
    Texture(TextureDesc<Density>),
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
            DensityDesc::Constant { .. } | DensityDesc::Grid { .. } | DensityDesc::Vdb(_) | DensityDesc::Texture(_) => {
                None
            }
        }
    }

    /// The baked cache file the scene names for an fbm density (`cache`), if any.
    pub fn cache(&self) -> Option<&str> {
        match self {
            DensityDesc::Fbm { cache, .. } => cache.as_deref(),
            DensityDesc::Constant { .. } | DensityDesc::Grid { .. } | DensityDesc::Vdb(_) | DensityDesc::Texture(_) => {
                None
            }
        }
    }

    /// The file this field names, with the key that names it (`cache` or `path`), if any:
    /// what the fingerprint replaces by the file's content hash.
    pub fn file_mut(&mut self) -> Option<(&'static str, &mut String)> {
        match self {
            DensityDesc::Fbm { cache, .. } => cache.as_mut().map(|c| ("cache", c)),
            DensityDesc::Grid { path }
            | DensityDesc::Vdb(VdbDesc { path, .. })
            | DensityDesc::Texture(TextureDesc { path, .. }) => Some(("path", path)),
            DensityDesc::Constant { .. } => None,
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
            ColourDesc::Constant { .. } | ColourDesc::Grid { .. } | ColourDesc::Vdb(_) | ColourDesc::Texture(_) => None,
        }
    }

    /// The baked cache file the scene names for an fbm blend (`cache`), if any.
    pub fn cache(&self) -> Option<&str> {
        match self {
            ColourDesc::FbmBlend { cache, .. } => cache.as_deref(),
            ColourDesc::Constant { .. } | ColourDesc::Grid { .. } | ColourDesc::Vdb(_) | ColourDesc::Texture(_) => None,
        }
    }

    /// The file this field names, with the key that names it (see [`DensityDesc::file_mut`]).
    pub fn file_mut(&mut self) -> Option<(&'static str, &mut String)> {
        match self {
            ColourDesc::FbmBlend { cache, .. } => cache.as_mut().map(|c| ("cache", c)),
            ColourDesc::Grid { path }
            | ColourDesc::Vdb(VdbDesc { path, .. })
            | ColourDesc::Texture(TextureDesc { path, .. }) => Some(("path", path)),
            ColourDesc::Constant { .. } => None,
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
    Vdb(VdbDesc<Colour>),
    /// An image texture at the nearest surface point ([`super::texture_field`]).
    Texture(TextureDesc<Colour>),
}

impl Default for ColourDesc {
    fn default() -> Self {
        ColourDesc::Constant { value: white() }
    }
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
        DensityDesc::Grid { path } => build_cache_file::<Density>(p, path, base)?,
        DensityDesc::Vdb(v) => build_vdb(p, v, base)?,
        DensityDesc::Texture(t) => build_texture(p, t, base)?,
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
        ColourDesc::Grid { path } => build_cache_file::<Colour>(p, path, base)?,
        ColourDesc::Vdb(v) => build_vdb(p, v, base)?,
        ColourDesc::Texture(t) => build_texture(p, t, base)?,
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A field as a TOML table (a bare enum serialises only inside a table).
    #[derive(Serialize, Deserialize)]
    struct Table<T> {
        f: T,
    }

    fn parse<T: serde::de::DeserializeOwned>(src: &str) -> Result<T, toml::de::Error> {
        toml::from_str::<Table<T>>(&format!("f = {src}")).map(|t| t.f)
    }

    /// The VDB keys, written once for both roles, read each role's default grid and
    /// serialise in the order of the file format (the canonical text of the fingerprint).
    #[test]
    fn vdb_keys_are_shared_and_each_role_has_its_default_grid() {
        let d: DensityDesc = parse(r#"{ type = "vdb", path = "a.vdb" }"#).unwrap();
        let c: ColourDesc = parse(r#"{ type = "vdb", path = "a.vdb", half = true }"#).unwrap();
        let (DensityDesc::Vdb(dv), ColourDesc::Vdb(cv)) = (&d, &c) else {
            panic!("{d:?} {c:?}")
        };
        assert_eq!((dv.grid.as_str(), cv.grid.as_str()), ("density", "color"));
        assert!(cv.half && !dv.half);
        let text = toml::to_string(&Table { f: d }).unwrap();
        assert_eq!(
            text,
            "[f]\ntype = \"vdb\"\npath = \"a.vdb\"\ngrid = \"density\"\ntranslate = [0.0, 0.0, 0.0]\n\
             rotate = [0.0, 0.0, 0.0]\nscale = 1.0\nhalf = false\n"
        );
        let e = parse::<ColourDesc>(r#"{ type = "vdb", path = "a.vdb", grids = "x" }"#).unwrap_err();
        assert!(e.to_string().contains("unknown field `grids`"), "{e}");
    }

    /// Every file a field names is the one its `file_mut` gives, under its key.
    #[test]
    fn a_field_answers_its_file_and_its_cache() {
        let mut fbm: DensityDesc = parse(r#"{ type = "fbm", cache = "d.tcache" }"#).unwrap();
        assert_eq!(fbm.cache(), Some("d.tcache"));
        assert_eq!(
            fbm.file_mut().map(|(k, f)| (k, f.clone())),
            Some(("cache", "d.tcache".into()))
        );
        let mut grid: ColourDesc = parse(r#"{ type = "grid", path = "c.tcache" }"#).unwrap();
        assert_eq!(grid.cache(), None);
        assert_eq!(
            grid.file_mut().map(|(k, f)| (k, f.clone())),
            Some(("path", "c.tcache".into()))
        );
        assert!(DensityDesc::default().file_mut().is_none());
        assert!(ColourDesc::default().fbm_params().is_none());
    }
}
