//! The scene file as written: the root [`SceneDesc`], serde structs one to one with the TOML
//! (unknown keys rejected), and the re-exports of each section's description, which lives with
//! its build: [`super::camera`], [`super::settings`], [`super::light`], [`super::material`],
//! [`super::field`], [`super::object`], [`super::object_animation`].
//!
//! Every defaulted key has its default filled in by serde, so serialising a parsed
//! [`SceneDesc`] prints the complete scene (`translucent info`). Nothing here is validated:
//! [`super::build`] checks ranges and references and turns a description into a render-ready
//! [`super::Scene`]. The key-by-key reference with units and ranges is `docs/scene-format.md`.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

pub use super::camera::{CameraAnimationDesc, CameraDesc, CameraKeyDesc};
pub use super::field::{ColourDesc, DensityDesc};
pub use super::field_file::{Colour, Density, FieldKind, VdbDesc};
pub use super::light::{LightDesc, RotationDesc};
pub use super::material::{MaterialDesc, OneOrThree, TranslucentDesc, DEFAULT_ETA};
pub use super::object::{ObjectDesc, ScaleDesc};
pub use super::object_animation::{
    AnimationDesc, LightAnimationDesc, LightKeyDesc, ObjectAnimationDesc, ObjectKeyDesc,
};
pub use super::settings::RenderDesc;

/// A whole scene file.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneDesc {
    /// The pinhole camera.
    pub camera: CameraDesc,
    /// Integration settings.
    #[serde(default)]
    pub render: RenderDesc,
    /// Light sources.
    #[serde(default)]
    pub lights: Vec<LightDesc>,
    /// Named materials.
    #[serde(default)]
    pub materials: BTreeMap<String, MaterialDesc>,
    /// Shapes, each naming a material.
    #[serde(default)]
    pub objects: Vec<ObjectDesc>,
}

/// Fixed-size arrays of structs that toml deserialises directly (`[camera]`, `[render]`): its
/// array deserialiser stops after N elements and drops the rest without a word, so
/// `resolution = [8, 4, 3, 4]` rendered at 8 x 4. Reading a `Vec` first sees every element.
/// (Keys inside tagged enums, such as `[[lights]]` and `[materials]`, go through serde's
/// buffered content, which already refuses extra elements.)
pub(super) mod exact {
    use serde::de::Error;
    use serde::{Deserialize, Deserializer};

    /// `[T; N]` from a sequence of exactly N elements.
    pub fn deserialize<'de, D, T, const N: usize>(d: D) -> Result<[T; N], D::Error>
    where
        D: Deserializer<'de>,
        T: Deserialize<'de>,
    {
        let v = Vec::<T>::deserialize(d)?;
        let n = v.len();
        v.try_into()
            .map_err(|_| D::Error::invalid_length(n, &format!("an array of {N} elements").as_str()))
    }
}

/// The default of keys whose default is 1 (a radius, a density, a scale).
pub(super) fn one() -> f32 {
    1.0
}
