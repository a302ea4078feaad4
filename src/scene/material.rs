//! `[materials.NAME]`: a material's description (translucent or diffuse) and its build: the
//! four ways of giving a translucent medium's coefficients (Jensen et al. 2001 table 1
//! presets, the dipole inversion of a look), its phase function, boundary and fields (built
//! by [`super::field`]). Coefficients in inverse scene units.
//!
//! A look may be painted (issue 27): `diffuse_reflectance = { type = "texture", ... }` with
//! `mean_free_path`. The extinction is the inversion's at the map's mean reflectance (where
//! `mean_free_path` holds), the material's albedo is 1, and the colour field is the map
//! inverted per point to the single-scattering albedo whose diffuse reflectance is the texel
//! ([`crate::medium::visible_albedo::albedo_for_reflectance`]), so `sigma_s(x) = sigma_t d(x)
//! alpha(x)` in the march and in the dipole alike, and a region painted `R` renders `R`.
//! Brighter paint diffuses farther (the extinction stays, the absorption falls), as pigment
//! absorbing in one scattering base does; a per-channel extinction varying with the paint
//! (one mean free path everywhere) would need a per-channel density, which no field has.

use std::path::Path;

use serde::{Deserialize, Deserializer, Serialize};

use super::check::{fail, finite, finite3, in_range, non_negative3, unit3, BuildResult};
use super::error::KeyPath;
use super::field::{build_colour, build_density, ColourDesc, DensityDesc};
use super::field_file::Colour;
use super::texture_field::{build_reflectance_map, invert_reflectance, TextureDesc};
use crate::medium::material::MultipleScattering;
use crate::medium::visible_albedo::albedo_for_reflectance;
use crate::medium::{dipole, presets, profile_table, tabulated_profile, Material, Medium, Translucent};
use crate::spectrum::Rgb;

/// A material.
// Parsed once per scene file; boxing the large variant would only complicate the serde mirror.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum MaterialDesc {
    /// A participating medium behind a dielectric boundary.
    Translucent(TranslucentDesc),
    /// Opaque Lambertian surface.
    Diffuse {
        /// Reflectance per channel, [0, 1].
        albedo: [f32; 3],
    },
}

impl MaterialDesc {
    /// The files this material's fields name, each with its key below the material
    /// (`density.path`, `colour.cache`): what the fingerprint replaces by content hashes.
    pub fn files_mut(&mut self) -> Vec<(String, &mut String)> {
        match self {
            MaterialDesc::Translucent(t) => {
                let density = t.density.file_mut().map(|(k, f)| (format!("density.{k}"), f));
                let colour = t.colour.file_mut().map(|(k, f)| (format!("colour.{k}"), f));
                let map = match &mut t.diffuse_reflectance {
                    Some(ReflectanceDesc::Map(ReflectanceMap::Texture(m))) => {
                        Some(("diffuse_reflectance.path".to_string(), &mut m.path))
                    }
                    _ => None,
                };
                density.into_iter().chain(colour).chain(map).collect()
            }
            MaterialDesc::Diffuse { .. } => Vec::new(),
        }
    }
}

/// A translucent medium: coefficients, phase function, boundary and fields.
///
/// The coefficients come one of four ways: `sigma_a` + `sigma_s`; `sigma_t` + `albedo`; a
/// measured `preset` with its `preset_scale`; or the look, `diffuse_reflectance` +
/// `mean_free_path`, inverted through the dipole (see [`crate::medium::dipole`]), or through the
/// table with `multiple_scattering = "tabulated"` or `"burley"` ([`crate::medium::tabulated_profile`]).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TranslucentDesc {
    /// A row of Jensen et al. 2001 table 1 by name (`skin1`, `marble`, ...; see
    /// [`crate::medium::presets`]), in mm^-1; needs `preset_scale`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub preset: Option<String>,
    /// Millimetres per scene unit for `preset` (1000 for a scene in metres), > 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub preset_scale: Option<f32>,
    /// Total diffuse reflectance per channel, [0, 1), or a painted map of it (with
    /// `mean_free_path`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diffuse_reflectance: Option<ReflectanceDesc>,
    /// Diffuse mean free path `1 / sigma_tr`, scene units, one number or one per channel (with
    /// `diffuse_reflectance`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mean_free_path: Option<OneOrThree>,
    /// Absorption coefficient per channel, inverse scene units (with `sigma_s`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sigma_a: Option<[f32; 3]>,
    /// Scattering coefficient per channel, inverse scene units (with `sigma_a`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sigma_s: Option<[f32; 3]>,
    /// Extinction coefficient per channel, inverse scene units (with `albedo`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sigma_t: Option<[f32; 3]>,
    /// Single-scattering albedo sigma_s / sigma_t per channel (with `sigma_t`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub albedo: Option<[f32; 3]>,
    /// Henyey-Greenstein asymmetry, (-1, 1); > 0 scatters forward (pbrt convention).
    #[serde(default)]
    pub g: f32,
    /// Index of refraction inside over outside, > 0. Default 1.3, or the preset's index.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eta: Option<f32>,
    /// Perceptual GGX roughness of the boundary's specular reflection, [0, 1].
    #[serde(default = "default_roughness")]
    pub roughness: f32,
    /// Density multiplier field.
    #[serde(default)]
    pub density: DensityDesc,
    /// Colour (scattering albedo tint) field.
    #[serde(default, alias = "color")]
    pub colour: ColourDesc,
    /// The multiple-scattering term: `none` (single scattering only), `dipole`, `tabulated`
    /// (the Monte Carlo profile of [`crate::medium::profile_table`]; `eta` the table's) or
    /// `burley` (Burley's normalized diffusion with the table's albedo, [`crate::medium::burley`]).
    #[serde(default)]
    pub multiple_scattering: MultipleScattering,
}

/// `diffuse_reflectance`: one RGB value, or a painted map (issue 27; see the module doc).
#[derive(Clone, Debug, Serialize)]
#[serde(untagged)]
pub enum ReflectanceDesc {
    /// Red, green, blue, each in [0, 1).
    Rgb([f32; 3]),
    /// `{ type = "texture", ... }`: the colour texture's keys, its texels reflectances.
    Map(ReflectanceMap),
}

/// A painted reflectance map.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum ReflectanceMap {
    /// An image texture ([`super::texture_field`]).
    Texture(TextureDesc<Colour>),
}

/// An array is an RGB value, a table a map: read by the value's own shape, so a bad key in a
/// map is reported as the map's error (an untagged enum would only say that neither fits).
impl<'de> Deserialize<'de> for ReflectanceDesc {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::value::{MapAccessDeserializer, SeqAccessDeserializer};
        use serde::de::{MapAccess, SeqAccess, Visitor};
        struct Shape;
        impl<'de> Visitor<'de> for Shape {
            type Value = ReflectanceDesc;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("an RGB array or a texture table { type = \"texture\", path = ... }")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<ReflectanceDesc, A::Error> {
                Deserialize::deserialize(SeqAccessDeserializer::new(seq)).map(ReflectanceDesc::Rgb)
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<ReflectanceDesc, A::Error> {
                Deserialize::deserialize(MapAccessDeserializer::new(map)).map(ReflectanceDesc::Map)
            }
        }
        d.deserialize_any(Shape)
    }
}

/// Index of refraction of a translucent material that gives none and uses no preset.
pub const DEFAULT_ETA: f32 = 1.3;

/// One number for all channels, or one per channel.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
#[serde(untagged)]
pub enum OneOrThree {
    /// The same value in every channel.
    One(f32),
    /// Red, green, blue.
    Three([f32; 3]),
}

impl OneOrThree {
    /// The per-channel values.
    pub fn to_array(self) -> [f32; 3] {
        match self {
            OneOrThree::One(v) => [v; 3],
            OneOrThree::Three(v) => v,
        }
    }
}

fn default_roughness() -> f32 {
    0.3
}

/// The material and, for a translucent one, the medium an object of it holds.
pub(super) fn build_material(p: &KeyPath, m: &MaterialDesc, base: &Path) -> BuildResult<(Material, Option<Medium>)> {
    Ok(match m {
        MaterialDesc::Diffuse { albedo } => (
            Material::Diffuse {
                albedo: unit3(&p.key("albedo"), *albedo)?,
            },
            None,
        ),
        MaterialDesc::Translucent(t) => {
            let medium = build_translucent(p, t, base)?;
            (Material::Translucent(*medium.material()), Some(medium))
        }
    })
}

/// The keys of each way of giving coefficients, in the order the errors name them.
const COEFFICIENT_WAYS: [(&str, &str); 4] = [
    ("sigma_a", "sigma_s"),
    ("sigma_t", "albedo"),
    ("preset", "preset_scale"),
    ("diffuse_reflectance", "mean_free_path"),
];

/// Resolves the four ways of giving coefficients into `(sigma_a, sigma_s, eta)` in inverse
/// scene units. Exactly one way must be complete; a half-given pair or two ways are errors.
/// `map_mean` is the mean reflectance of a painted `diffuse_reflectance` map, which stands for
/// the map's value in the inversion.
fn coefficients(p: &KeyPath, t: &TranslucentDesc, map_mean: Option<Rgb>) -> BuildResult<(Rgb, Rgb, f32)> {
    let given = [
        (t.sigma_a.is_some(), t.sigma_s.is_some()),
        (t.sigma_t.is_some(), t.albedo.is_some()),
        (t.preset.is_some(), t.preset_scale.is_some()),
        (t.diffuse_reflectance.is_some(), t.mean_free_path.is_some()),
    ];
    for (i, &(a, b)) in given.iter().enumerate() {
        let (ka, kb) = COEFFICIENT_WAYS[i];
        if a != b {
            let (have, missing) = if a { (ka, kb) } else { (kb, ka) };
            let why = if i == 2 {
                " (millimetres per scene unit: the table is in mm^-1; 1000 for a scene in metres)"
            } else {
                ""
            };
            return fail(
                p.key(have),
                format!("{ka} and {kb} go together: give {missing} too{why}"),
            );
        }
    }
    let used: Vec<usize> = (0..4).filter(|&i| given[i].0).collect();
    let eta = match t.eta {
        Some(e) => finite(&p.key("eta"), e)?,
        None => DEFAULT_ETA,
    };
    match used.as_slice() {
        [] => fail(
            p.clone(),
            "give the coefficients: sigma_a and sigma_s, sigma_t and albedo, preset and preset_scale, \
             or diffuse_reflectance and mean_free_path",
        ),
        [0] => Ok((
            non_negative3(&p.key("sigma_a"), t.sigma_a.unwrap_or_default())?,
            non_negative3(&p.key("sigma_s"), t.sigma_s.unwrap_or_default())?,
            eta,
        )),
        [1] => {
            let st = non_negative3(&p.key("sigma_t"), t.sigma_t.unwrap_or_default())?;
            let al = unit3(&p.key("albedo"), t.albedo.unwrap_or_default())?;
            Ok((st * (Rgb::ONE - al), st * al, eta))
        }
        [2] => {
            let name = t.preset.as_deref().unwrap_or_default();
            let Some(preset) = presets::find(name) else {
                return fail(
                    p.key("preset"),
                    format!("unknown preset \"{name}\" (known: {})", presets::names()),
                );
            };
            let scale = finite(&p.key("preset_scale"), t.preset_scale.unwrap_or_default())?;
            if scale <= 0.0 {
                return fail(
                    p.key("preset_scale"),
                    format!("must be > 0 millimetres per scene unit (1000 for metres), got {scale}"),
                );
            }
            let eta = if t.eta.is_some() { eta } else { preset.eta };
            let g = t.g.clamp(-0.999, 0.999);
            let (a, s) = preset.coefficients(scale, g);
            Ok((a, s, eta))
        }
        [3] => {
            let key = p.key("diffuse_reflectance");
            let rd = match (&t.diffuse_reflectance, map_mean) {
                (_, Some(mean)) => {
                    if mean.max_element() >= 1.0 {
                        return fail(
                            key.key("path"),
                            format!(
                                "the map's mean reflectance is {mean}: it must be below 1 in every channel \
                                 (mean_free_path holds at the mean, and a reflectance of 1 has none)"
                            ),
                        );
                    }
                    mean
                }
                (Some(ReflectanceDesc::Rgb(v)), None) => non_negative3(&key, *v)?,
                _ => unreachable!("a map's mean is given with its map"),
            };
            if rd.max_element() >= 1.0 {
                return fail(key, format!("must be in [0, 1) in every channel, got {}", rd));
            }
            let key = p.key("mean_free_path");
            let mfp = finite3(&key, t.mean_free_path.map(|m| m.to_array()).unwrap_or_default())?;
            if mfp.min_element() <= 0.0 {
                return fail(key, format!("must be > 0 scene units in every channel, got {mfp}"));
            }
            if eta <= 0.0 {
                return fail(p.key("eta"), format!("must be > 0 (index of refraction), got {eta}"));
            }
            let g = t.g.clamp(-0.999, 0.999);
            let (a, sp) = if t.multiple_scattering.uses_table() {
                // Issue 29: through the table's total reflectance, so the colour asked is the
                // tabulated profile's (and Burley's, whose albedo is the table's).
                match tabulated_profile::from_diffuse_reflectance(rd, mfp, eta) {
                    Ok(c) => c,
                    Err(e) => return fail(p.key("eta"), e.to_string()),
                }
            } else {
                dipole::from_diffuse_reflectance(rd, mfp, eta)
            };
            Ok((a, sp / (1.0 - g), eta))
        }
        _ => {
            let names: Vec<String> = used
                .iter()
                .map(|&i| format!("{} + {}", COEFFICIENT_WAYS[i].0, COEFFICIENT_WAYS[i].1))
                .collect();
            fail(
                p.key(COEFFICIENT_WAYS[used[1]].0),
                format!("give the coefficients one way only, not {}", names.join(" and ")),
            )
        }
    }
}

fn build_translucent(p: &KeyPath, t: &TranslucentDesc, base: &Path) -> BuildResult<Medium> {
    let g = finite(&p.key("g"), t.g)?;
    if g.abs() >= 1.0 {
        return fail(
            p.key("g"),
            format!("must be in (-1, 1) (Henyey-Greenstein asymmetry), got {g}"),
        );
    }
    let map = match &t.diffuse_reflectance {
        Some(ReflectanceDesc::Map(ReflectanceMap::Texture(m))) => {
            let given = !matches!(t.colour, ColourDesc::Constant { value } if value == [1.0; 3]);
            if given {
                return fail(
                    p.key("colour"),
                    "diffuse_reflectance is a painted map, which sets the colour: give no colour",
                );
            }
            Some(build_reflectance_map(&p.key("diffuse_reflectance"), m, base)?)
        }
        _ => None,
    };
    let (mut sigma_a, mut sigma_s, eta) = coefficients(p, t, map.as_ref().map(|m| m.1))?;
    if eta <= 0.0 {
        return fail(p.key("eta"), format!("must be > 0 (index of refraction), got {eta}"));
    }
    if t.multiple_scattering.uses_table() {
        if let Err(e) = profile_table::embedded().covers(eta) {
            // Asked for by name: never silently another model (docs/dipole.md, "Which profile").
            return fail(
                p.key("eta"),
                format!(
                    "{e}: multiple_scattering = \"{}\" needs the profile table at the boundary's index \
                     (use multiple_scattering = \"dipole\" for others)",
                    t.multiple_scattering.key()
                ),
            );
        }
    }
    let density = build_density(&p.key("density"), &t.density, base)?;
    let roughness = in_range(&p.key("roughness"), t.roughness, 0.0, 1.0, "in [0, 1]")?;
    let colour = match map {
        // The painted map is the albedo: the material scatters all it extinguishes, and the
        // colour field (the map inverted point by point) sets the albedo.
        Some((map, _)) => {
            (sigma_a, sigma_s) = (Rgb::ZERO, sigma_a + sigma_s);
            let multiple = t.multiple_scattering;
            invert_reflectance(map, |r| albedo_for_reflectance(r, g, eta, multiple))
        }
        None => build_colour(&p.key("colour"), &t.colour, base)?,
    };
    let material = Translucent::new(sigma_a, sigma_s, g, eta, roughness, t.multiple_scattering);
    // Baked files the scene names explicitly, resolved against its folder.
    let density_cache = t.density.cache().map(|c| base.join(c));
    let colour_cache = t.colour.cache().map(|c| base.join(c));
    Ok(Medium::new(material, density, colour, density_cache, colour_cache))
}
