//! `[[lights]]`: each light's description ([`LightDesc`]: point, directional, sphere,
//! rectangle, environment), its build into a [`Light`] with every value checked, its name
//! (its light-group layer); where area lights may stand is [`super::light_placement`]'s. The
//! environment's map is read by [`super::environment_map`]. World space; radiance
//! in W/(sr scene unit^2), intensity in W/sr, irradiance in W/m^2, power in W.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::check::{coord3, direction, fail, length, non_negative3, root, BuildResult};
use super::desc::SceneDesc;
use super::error::KeyPath;
use super::object_animation::LightAnimationDesc;
use crate::light::Light;
use crate::spectrum::Rgb;

/// A light source.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum LightDesc {
    /// Isotropic point light.
    Point {
        /// Position, world space.
        position: [f32; 3],
        /// Radiant intensity, W/sr per channel.
        intensity: [f32; 3],
        /// `[lights.animation]`: how the light moves from frame to frame (see
        /// [`super::object_animation`]).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        animation: Option<LightAnimationDesc>,
        /// The light's name: its light-group layer in the EXR (`light_<name>`); unique in the
        /// scene. Default `light<i>` (its index in `[[lights]]`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        name: Option<String>,
        /// A light-cache file for this light over the scene's translucent object (relative to
        /// the scene file's folder): `render` reads it, checking its key, and `bake` writes it.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        cache: Option<String>,
    },
    /// Distant light.
    Directional {
        /// Direction the light travels (from the light toward the scene).
        direction: [f32; 3],
        /// Irradiance on a surface facing the light, W/m^2 per channel.
        irradiance: [f32; 3],
        /// `[lights.animation]`: how the light moves from frame to frame (see
        /// [`super::object_animation`]).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        animation: Option<LightAnimationDesc>,
        /// The light's name (see `Point`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        name: Option<String>,
        /// A light-cache file for this light over the scene's translucent object (see `Point`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        cache: Option<String>,
    },
    /// A sphere emitting uniform radiance outward from its surface (no `cache` key: SH-cached
    /// or marched, by the rule of `integrator::sh_light_cache`). Exactly one of `radiance` and `power`.
    Sphere {
        /// Centre, world space.
        position: [f32; 3],
        /// Radius, scene units (> 0).
        radius: f32,
        /// Emitted radiance, W/(sr scene unit^2) per channel.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        radiance: Option<[f32; 3]>,
        /// Emitted power, W per channel: radiance `power / (4 pi^2 radius^2)`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        power: Option<[f32; 3]>,
        /// `[lights.animation]`: how the light moves from frame to frame (see
        /// [`super::object_animation`]).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        animation: Option<LightAnimationDesc>,
        /// The light's name (see `Point`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        name: Option<String>,
    },
    /// A rectangle emitting uniform radiance from one side (the side its normal
    /// `edge_u x edge_v` points to) or both (no `cache` key: SH-cached or marched). Exactly one of
    /// `radiance` and `power`. `type = "rectangle"` is accepted too.
    #[serde(alias = "rectangle")]
    Rect {
        /// Centre, world space: the rectangle spans `position + s edge_u + t edge_v`,
        /// `s, t` in [-1/2, 1/2].
        position: [f32; 3],
        /// First edge vector, scene units (non-zero; its length is the edge's).
        edge_u: [f32; 3],
        /// Second edge vector, scene units (non-zero, perpendicular to `edge_u`).
        edge_v: [f32; 3],
        /// Whether both sides emit (default: only the side `edge_u x edge_v` points to).
        #[serde(default)]
        two_sided: bool,
        /// Emitted radiance, W/(sr scene unit^2) per channel.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        radiance: Option<[f32; 3]>,
        /// Emitted power, W per channel: radiance `power / (pi A)` one-sided,
        /// `power / (2 pi A)` two-sided (`A = |edge_u| |edge_v|`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        power: Option<[f32; 3]>,
        /// `[lights.animation]`: how the light moves from frame to frame (see
        /// [`super::object_animation`]).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        animation: Option<LightAnimationDesc>,
        /// The light's name (see `Point`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        name: Option<String>,
    },
    /// Radiance from infinitely far away (at most one per scene; no `cache` key: SH-cached or
    /// marched). Exactly one of `radiance` and `map`. See [`crate::light::environment`] for
    /// the lat-long convention.
    Environment {
        /// Constant radiance, W/(sr scene unit^2) per channel.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        radiance: Option<[f32; 3]>,
        /// A latitude-longitude EXR map of linear radiance (its `R`, `G`, `B`), relative to the
        /// scene file's folder.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        map: Option<String>,
        /// Intensity multiplier, >= 0.
        #[serde(default = "default_scale")]
        scale: f32,
        /// Degrees about the world +Y axis, counter-clockwise seen from above; or `[x, y, z]`,
        /// degrees about world X, then Y, then Z.
        #[serde(default)]
        rotation: RotationDesc,
        /// `[lights.animation]`: how the light moves from frame to frame (see
        /// [`super::object_animation`]).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        animation: Option<LightAnimationDesc>,
        /// The light's name (see `Point`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        name: Option<String>,
    },
}

fn default_scale() -> f32 {
    1.0
}

/// An environment's rotation: one angle about +Y, or three about X, then Y, then Z (degrees).
#[derive(Clone, Copy, Debug, Serialize)]
#[serde(untagged)]
pub enum RotationDesc {
    /// Degrees about the world +Y axis (right-handed: counter-clockwise seen from above).
    AboutUp(f32),
    /// Degrees about world X, then Y, then Z (`R = R_z R_y R_x`).
    Euler([f32; 3]),
}

impl Default for RotationDesc {
    fn default() -> Self {
        RotationDesc::AboutUp(0.0)
    }
}

impl<'de> Deserialize<'de> for RotationDesc {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        /// The same shapes, for serde's untagged matching; its error names neither.
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Raw {
            AboutUp(f32),
            Euler([f32; 3]),
        }
        match Raw::deserialize(d) {
            Ok(Raw::AboutUp(y)) => Ok(RotationDesc::AboutUp(y)),
            Ok(Raw::Euler(a)) => Ok(RotationDesc::Euler(a)),
            Err(_) => Err(serde::de::Error::custom(
                "`rotation` must be a number (degrees about +Y) or [x, y, z] (degrees about X, then Y, then Z)",
            )),
        }
    }
}

impl RotationDesc {
    /// The angles about X, Y and Z, degrees.
    pub fn to_array(self) -> [f32; 3] {
        match self {
            RotationDesc::AboutUp(y) => [0.0, y, 0.0],
            RotationDesc::Euler(a) => a,
        }
    }
}

impl LightDesc {
    /// The name the scene gives this light, if any.
    pub fn name(&self) -> Option<&str> {
        match self {
            LightDesc::Point { name, .. }
            | LightDesc::Directional { name, .. }
            | LightDesc::Sphere { name, .. }
            | LightDesc::Rect { name, .. }
            | LightDesc::Environment { name, .. } => name.as_deref(),
        }
    }

    /// The light's animation, if any.
    pub fn animation(&self) -> Option<&LightAnimationDesc> {
        match self {
            LightDesc::Point { animation, .. }
            | LightDesc::Directional { animation, .. }
            | LightDesc::Sphere { animation, .. }
            | LightDesc::Rect { animation, .. }
            | LightDesc::Environment { animation, .. } => animation.as_ref(),
        }
    }

    /// The light-cache file the scene names for this light, if any.
    pub fn cache(&self) -> Option<&str> {
        match self {
            LightDesc::Point { cache, .. } | LightDesc::Directional { cache, .. } => cache.as_deref(),
            LightDesc::Sphere { .. } | LightDesc::Rect { .. } | LightDesc::Environment { .. } => None,
        }
    }

    /// The name, to be filled in (`translucent info` writes every light's).
    pub fn name_mut(&mut self) -> &mut Option<String> {
        match self {
            LightDesc::Point { name, .. }
            | LightDesc::Directional { name, .. }
            | LightDesc::Sphere { name, .. }
            | LightDesc::Rect { name, .. }
            | LightDesc::Environment { name, .. } => name,
        }
    }

    /// The file this light names, with its key (`cache` or `map`), if any: what the
    /// fingerprint replaces by the file's content hash.
    pub fn file_mut(&mut self) -> Option<(&'static str, &mut String)> {
        match self {
            LightDesc::Point { cache, .. } | LightDesc::Directional { cache, .. } => {
                cache.as_mut().map(|c| ("cache", c))
            }
            LightDesc::Environment { map, .. } => map.as_mut().map(|m| ("map", m)),
            LightDesc::Sphere { .. } | LightDesc::Rect { .. } => None,
        }
    }

    /// The light less what decides no cached value: its name (a layer's) and the file its
    /// cache is kept in (the fingerprint's [`super::Fingerprint::light`]).
    pub fn identity(&self) -> LightDesc {
        let mut l = self.clone();
        *l.name_mut() = None;
        match &mut l {
            LightDesc::Point { cache, .. } | LightDesc::Directional { cache, .. } => *cache = None,
            LightDesc::Sphere { .. } | LightDesc::Rect { .. } | LightDesc::Environment { .. } => {}
        }
        // The animation neither: a frame's pose enters a light cache's key from the built
        // light ([`crate::light::Light::add_to_key`]), whatever keys led to it.
        match &mut l {
            LightDesc::Point { animation, .. }
            | LightDesc::Directional { animation, .. }
            | LightDesc::Sphere { animation, .. }
            | LightDesc::Rect { animation, .. }
            | LightDesc::Environment { animation, .. } => *animation = None,
        }
        l
    }
}

/// Every light's name (its own or `light<i>`): non-empty, letters, digits, `_` and `-` only
/// (an EXR layer name, where `.` separates layer and channel), unique in the scene.
pub(super) fn light_names(desc: &SceneDesc) -> BuildResult<Vec<String>> {
    let mut names: Vec<String> = Vec::new();
    for (i, l) in desc.lights.iter().enumerate() {
        let p = root("lights").index(i).key("name");
        let name = match l.name() {
            Some(n) => {
                if n.is_empty() || !n.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-') {
                    return fail(
                        p,
                        format!("must be letters, digits, '_' or '-' (it names an EXR layer), got {n:?}"),
                    );
                }
                n.to_string()
            }
            None => super::default_light_name(i),
        };
        if let Some(j) = names.iter().position(|m| *m == name) {
            return fail(
                p,
                format!("{name:?} is also the name of light {j}; light names must be unique"),
            );
        }
        names.push(name);
    }
    Ok(names)
}

/// The light of `[[lights]]` entry `p`, every value checked; a map resolves against `base`.
pub(super) fn build_light(p: &KeyPath, l: &LightDesc, base: &Path) -> BuildResult<Light> {
    Ok(match l {
        LightDesc::Environment {
            radiance,
            map,
            scale,
            rotation,
            ..
        } => super::environment_map::build_environment(p, *radiance, map.as_deref(), *scale, *rotation, base)?,
        LightDesc::Point {
            position, intensity, ..
        } => Light::Point {
            position: coord3(&p.key("position"), *position)?,
            intensity: non_negative3(&p.key("intensity"), *intensity)?,
        },
        LightDesc::Directional {
            direction: d,
            irradiance,
            ..
        } => Light::Directional {
            to_light: -direction(&p.key("direction"), *d)?,
            irradiance: non_negative3(&p.key("irradiance"), *irradiance)?,
        },
        LightDesc::Sphere {
            position,
            radius,
            radiance,
            power,
            ..
        } => {
            let r = length(&p.key("radius"), *radius)?;
            // In f64: the radiance of one watt overflows f32 for radii below about 1e-20, where
            // a light's radiance can still be within the bound (found by the fuzz tests).
            let per_unit_power = 4.0 * std::f64::consts::PI * std::f64::consts::PI * (r as f64) * (r as f64);
            let radiance = radiance_or_power(p, "sphere", *radiance, *power, |w| (w as f64 / per_unit_power) as f32)?;
            check_radiance(p, power.is_some(), "sphere", "radius", radiance)?;
            Light::Sphere {
                centre: coord3(&p.key("position"), *position)?,
                radius: r,
                radiance,
            }
        }
        LightDesc::Rect {
            position,
            edge_u,
            edge_v,
            two_sided,
            radiance,
            power,
            ..
        } => build_rect_light(p, *position, *edge_u, *edge_v, *two_sided, *radiance, *power)?,
    })
}

/// An area light's radiance from exactly one of `radiance` (W/(sr unit^2)) and `power` (W),
/// each >= 0 per channel; `from_power` turns one channel's power into its radiance for this
/// light's shape (in f64: a tiny light's radiance per watt is beyond f32).
fn radiance_or_power(
    p: &KeyPath,
    what: &str,
    radiance: Option<[f32; 3]>,
    power: Option<[f32; 3]>,
    from_power: impl Fn(f32) -> f32,
) -> BuildResult<Rgb> {
    match (radiance, power) {
        (Some(l), None) => non_negative3(&p.key("radiance"), l),
        (None, Some(w)) => {
            let w = non_negative3(&p.key("power"), w)?;
            Ok(Rgb::new(from_power(w.x), from_power(w.y), from_power(w.z)))
        }
        (Some(_), Some(_)) => fail(
            p.key("power"),
            format!("give either `radiance` or `power` of a {what} light, not both"),
        ),
        (None, None) => fail(
            p.key("radiance"),
            format!("a {what} light needs `radiance` (W/(sr unit^2)) or `power` (W)"),
        ),
    }
}

/// A rectangle light: edges non-zero, perpendicular and within the coordinate bound; exactly
/// one of `radiance` and `power`.
fn build_rect_light(
    p: &KeyPath,
    position: [f32; 3],
    edge_u: [f32; 3],
    edge_v: [f32; 3],
    two_sided: bool,
    radiance: Option<[f32; 3]>,
    power: Option<[f32; 3]>,
) -> BuildResult<Light> {
    use crate::light::rect::{Rect, RectError};
    let centre = coord3(&p.key("position"), position)?;
    let eu = coord3(&p.key("edge_u"), edge_u)?;
    let ev = coord3(&p.key("edge_v"), edge_v)?;
    let rect = Rect::new(centre, eu, ev, two_sided).or_else(|e| {
        let key = match e {
            RectError::ZeroEdgeU => "edge_u",
            _ => "edge_v",
        };
        fail(
            p.key(key),
            format!("{e} (a rectangle light needs two perpendicular, non-zero edges)"),
        )
    })?;
    // In f64, as for sphere lights: the area of tiny edges underflows f32.
    let sides = if two_sided { 2.0 } else { 1.0 };
    let per_unit_power = sides * std::f64::consts::PI * eu.as_dvec3().length() * ev.as_dvec3().length();
    let radiance = radiance_or_power(p, "rectangle", radiance, power, |w| (w as f64 / per_unit_power) as f32)?;
    check_radiance(p, power.is_some(), "rectangle", "area", radiance)?;
    Ok(Light::Rect { rect, radiance })
}

/// Largest accepted radiance of an area light or environment, W/(sr unit^2) per channel,
/// after `power` is turned into radiance or `scale` applied: far above any physical source
/// (the sun's is about 2e7 W/(sr m^2)), and far enough below the f32 range that what the
/// renderer derives from it (irradiance over a sample's pdf, sums of samples, SH
/// coefficients) stays finite.
pub const MAX_RADIANCE: f32 = 1e20;

/// Refuses a radiance above [`MAX_RADIANCE`] (or not finite): a `what` light's `power` over a
/// tiny `size`, or a huge `radiance`, would otherwise overflow and render black. The error is
/// at `power` when the radiance came from it.
pub(super) fn check_radiance(p: &KeyPath, from_power: bool, what: &str, size: &str, radiance: Rgb) -> BuildResult<()> {
    if radiance.is_finite() && radiance.max_element() <= MAX_RADIANCE {
        return Ok(());
    }
    fail(
        p.key(if from_power { "power" } else { "radiance" }),
        format!(
            "the {what} light's radiance {:?} is above {MAX_RADIANCE:e} W/(sr unit^2) (from `radiance`, or `power` over its {size}); lower it",
            radiance.to_array()
        ),
    )
}
