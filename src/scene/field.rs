//! A translucent material's `density` and `colour` fields: their descriptions (constant,
//! fbm noise (its tables in [`super::fbm_desc`]), a baked cache file, an OpenVDB grid: the last two in [`super::field_file`]) and their build into the
//! [`DensityField`] and [`ColourField`] the medium samples, in object space (a mesh's: its
//! model file's coordinates).

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::check::{fail, finite, unit3, BuildResult};
use super::desc::one;
use super::error::KeyPath;
use super::fbm_desc::check_noise;
pub use super::fbm_desc::{FbmBlendDesc, FbmDensityDesc};
use super::field_file::{build_cache_file, build_vdb};
use super::field_file::{Colour, Density, VdbDesc};
use crate::field::fbm::FbmParams;
use crate::field::{BlendColour, ColourField, ConstantColour, ConstantDensity, DensityField, FbmDensity};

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
    Fbm(FbmDensityDesc),
    /// A cache file (`translucent bake`) used as the field itself, without a key check.
    Grid {
        /// Path of the `.tcache` file, relative to the scene file's folder.
        path: String,
    },
    /// A float grid of an OpenVDB file, converted at load into a sparse grid.
    Vdb(VdbDesc<Density>),
}

impl DensityDesc {
    /// The fbm parameters, for an fbm density.
    pub fn fbm_params(&self) -> Option<FbmParams> {
        match self {
            DensityDesc::Fbm(f) => Some(f.noise()),
            DensityDesc::Constant { .. } | DensityDesc::Grid { .. } | DensityDesc::Vdb(_) => None,
        }
    }

    /// The baked cache file the scene names for an fbm density (`cache`), if any.
    pub fn cache(&self) -> Option<&str> {
        match self {
            DensityDesc::Fbm(f) => f.cache.as_deref(),
            DensityDesc::Constant { .. } | DensityDesc::Grid { .. } | DensityDesc::Vdb(_) => None,
        }
    }

    /// The file this field names, with the key that names it (`cache` or `path`), if any:
    /// what the fingerprint replaces by the file's content hash.
    pub fn file_mut(&mut self) -> Option<(&'static str, &mut String)> {
        match self {
            DensityDesc::Fbm(f) => f.cache.as_mut().map(|c| ("cache", c)),
            DensityDesc::Grid { path } | DensityDesc::Vdb(VdbDesc { path, .. }) => Some(("path", path)),
            DensityDesc::Constant { .. } => None,
        }
    }
}

impl ColourDesc {
    /// The fbm parameters, for an fbm blend.
    pub fn fbm_params(&self) -> Option<FbmParams> {
        match self {
            ColourDesc::FbmBlend(f) => Some(f.noise()),
            ColourDesc::Constant { .. } | ColourDesc::Grid { .. } | ColourDesc::Vdb(_) => None,
        }
    }

    /// The baked cache file the scene names for an fbm blend (`cache`), if any.
    pub fn cache(&self) -> Option<&str> {
        match self {
            ColourDesc::FbmBlend(f) => f.cache.as_deref(),
            ColourDesc::Constant { .. } | ColourDesc::Grid { .. } | ColourDesc::Vdb(_) => None,
        }
    }

    /// The file this field names, with the key that names it (see [`DensityDesc::file_mut`]).
    pub fn file_mut(&mut self) -> Option<(&'static str, &mut String)> {
        match self {
            ColourDesc::FbmBlend(f) => f.cache.as_mut().map(|c| ("cache", c)),
            ColourDesc::Grid { path } | ColourDesc::Vdb(VdbDesc { path, .. }) => Some(("path", path)),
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
    FbmBlend(FbmBlendDesc),
    /// A cache file (`translucent bake`) used as the field itself, without a key check.
    Grid {
        /// Path of the `.tcache` file, relative to the scene file's folder.
        path: String,
    },
    /// A vec3s grid of an OpenVDB file, converted at load into a sparse grid.
    Vdb(VdbDesc<Colour>),
}

impl Default for ColourDesc {
    fn default() -> Self {
        ColourDesc::Constant { value: white() }
    }
}

fn white() -> [f32; 3] {
    [1.0; 3]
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
        DensityDesc::Fbm(f) => {
            let noise = f.noise();
            check_noise(p, &noise)?;
            let offset = finite(&p.key("offset"), f.offset)?;
            let scale = finite(&p.key("scale"), f.scale)?;
            let lo = finite(&p.key("min"), f.min)?;
            let hi = finite(&p.key("max"), f.max)?;
            if lo < 0.0 {
                return fail(
                    p.key("min"),
                    format!("must be >= 0 (densities are not negative), got {lo}"),
                );
            }
            if hi < lo {
                return fail(p.key("max"), format!("must be >= min ({lo}), got {hi}"));
            }
            DensityField::Fbm(FbmDensity::new(&noise, offset, scale, lo, hi))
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
        ColourDesc::FbmBlend(f) => {
            let noise = f.noise();
            check_noise(p, &noise)?;
            ColourField::Blend(BlendColour::new(
                &noise,
                unit3(&p.key("a"), f.a)?,
                unit3(&p.key("b"), f.b)?,
                finite(&p.key("offset"), f.offset)?,
                finite(&p.key("scale"), f.scale)?,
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

    /// The fbm noise keys, written once (`fbm_table!`) for both roles, are read with their
    /// defaults, refuse unknown keys with the list of expected ones (what the loader's error
    /// narrowing reads), and serialise in the order of the file format.
    #[test]
    fn fbm_noise_keys_are_shared_and_strict() {
        let d: DensityDesc = parse(r#"{ type = "fbm", octaves = 3, seed = 7 }"#).unwrap();
        let c: ColourDesc =
            parse(r#"{ type = "fbm_blend", a = [0.0, 0.0, 0.0], b = [1.0, 1.0, 1.0], frequency = 4 }"#).unwrap();
        let (dn, cn) = (d.fbm_params().unwrap(), c.fbm_params().unwrap());
        assert_eq!(
            (dn.octaves, dn.seed, dn.frequency),
            (3, 7, crate::field::fbm::DEFAULT_FREQUENCY)
        );
        assert_eq!((cn.octaves, cn.frequency), (crate::field::fbm::DEFAULT_OCTAVES, 4.0));
        let e = parse::<DensityDesc>(r#"{ type = "fbm", octave = 3 }"#).unwrap_err();
        assert!(e.to_string().contains("unknown field `octave`, expected one of"), "{e}");
        let e = parse::<ColourDesc>(r#"{ type = "fbm_blend", a = [0.0, 0.0, 0.0], b = [1.0, 1.0, 1.0], min = 0.1 }"#)
            .unwrap_err();
        assert!(e.to_string().contains("unknown field `min`"), "{e}");
        assert_eq!(
            toml::to_string(&Table { f: d }).unwrap(),
            "[f]\ntype = \"fbm\"\noctaves = 3\nfrequency = 2.0\nlacunarity = 2.0\npersistence = 0.5\n\
             seed = 7\noffset = 0.5\nscale = 0.5\nmin = 0.0\nmax = 1.0\n"
        );
        assert_eq!(
            toml::to_string(&Table { f: c }).unwrap(),
            "[f]\ntype = \"fbm_blend\"\na = [0.0, 0.0, 0.0]\nb = [1.0, 1.0, 1.0]\noctaves = 6\nfrequency = 4.0\n\
             lacunarity = 2.0\npersistence = 0.5\nseed = 0\noffset = 0.5\nscale = 0.5\n"
        );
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
