//! The fbm-driven fields' tables: an fbm density and an fbm colour blend share the five noise
//! keys (`octaves`, `frequency`, `lacunarity`, `persistence`, `seed`), written here once by
//! [`fbm_table!`] between each role's own keys, and checked once by [`check_noise`].
//!
//! Why a macro and not `#[serde(flatten)]` of [`FbmParams`]: serde's flatten buffers the table
//! and reports an unknown key without the list of expected keys, which the scene loader needs
//! to find the offending table when two tables of a material hold a key of that name
//! ([`super::toml_error::narrow`]); the macro keeps one plain struct per role, so errors, the
//! defaults and the serialised key order (the canonical text of the fingerprint) stay what the
//! file format documents.

use serde::{Deserialize, Serialize};

use super::check::{fail, finite, in_range, BuildResult};
use super::desc::one;
use super::error::KeyPath;
use crate::field::fbm::FbmParams;
use crate::geometry::MAX_FREQUENCY;

/// Declares the table struct of an fbm-driven field: the role's leading keys, then the noise
/// keys, then its trailing keys, in that (serialised) order, with `noise()` gathering the
/// noise keys into [`FbmParams`].
macro_rules! fbm_table {
    (
        $(#[$meta:meta])*
        pub struct $name:ident {
            $( $(#[$lead_meta:meta])* pub $lead:ident : $lead_ty:ty, )*
            @noise,
            $( $(#[$trail_meta:meta])* pub $trail:ident : $trail_ty:ty, )*
        }
    ) => {
        $(#[$meta])*
        #[derive(Clone, Debug, Serialize, Deserialize)]
        #[serde(deny_unknown_fields)]
        pub struct $name {
            $( $(#[$lead_meta])* pub $lead: $lead_ty, )*
            /// fbm octaves, 1 to 16.
            #[serde(default = "crate::field::fbm::default_octaves")]
            pub octaves: u32,
            /// fbm base frequency, cycles per object-space unit (a mesh's: per model-file
            /// unit), > 0.
            #[serde(default = "crate::field::fbm::default_frequency")]
            pub frequency: f32,
            /// fbm frequency multiplier between octaves, > 0.
            #[serde(default = "crate::field::fbm::default_lacunarity")]
            pub lacunarity: f32,
            /// fbm amplitude multiplier between octaves, (0, 1].
            #[serde(default = "crate::field::fbm::default_persistence")]
            pub persistence: f32,
            /// Noise seed.
            #[serde(default)]
            pub seed: u32,
            $( $(#[$trail_meta])* pub $trail: $trail_ty, )*
        }

        impl $name {
            /// The noise keys as the field's parameters.
            pub fn noise(&self) -> FbmParams {
                FbmParams {
                    octaves: self.octaves,
                    frequency: self.frequency,
                    lacunarity: self.lacunarity,
                    persistence: self.persistence,
                    seed: self.seed,
                }
            }
        }
    };
}

fbm_table! {
    /// `clamp(offset + scale * fbm(p), min, max)`: the `type = "fbm"` density.
    pub struct FbmDensityDesc {
        @noise,
        /// Added after scaling.
        #[serde(default = "half")]
        pub offset: f32,
        /// Multiplies the raw fbm value (about [-1, 1]).
        #[serde(default = "half")]
        pub scale: f32,
        /// Lower clamp, >= 0.
        #[serde(default)]
        pub min: f32,
        /// Upper clamp, >= min.
        #[serde(default = "one")]
        pub max: f32,
        /// A baked cache file to render from; it must have been baked from exactly these
        /// parameters (its key is checked). Relative to the scene file's folder.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub cache: Option<String>,
    }
}

fbm_table! {
    /// `lerp(a, b, clamp(offset + scale * fbm(p), 0, 1))`: the `type = "fbm_blend"` colour.
    pub struct FbmBlendDesc {
        /// Colour at t = 0.
        pub a: [f32; 3],
        /// Colour at t = 1.
        pub b: [f32; 3],
        @noise,
        /// Added after scaling.
        #[serde(default = "half")]
        pub offset: f32,
        /// Multiplies the raw fbm value.
        #[serde(default = "half")]
        pub scale: f32,
        /// A baked cache file to render from (key checked), relative to the scene's folder.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub cache: Option<String>,
    }
}

fn half() -> f32 {
    0.5
}

/// Checks the noise keys of the fbm table at key path `p`.
pub(super) fn check_noise(p: &KeyPath, noise: &FbmParams) -> BuildResult<()> {
    let FbmParams {
        octaves,
        frequency,
        lacunarity,
        persistence,
        seed: _,
    } = *noise;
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
