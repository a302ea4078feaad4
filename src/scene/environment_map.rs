//! Loading and validating an environment light (`[[lights]] type = "environment"`): the
//! constant radiance or the lat-long EXR map, its `scale` and `rotation`, and the rules that
//! hold across the scene (one environment at most; `[render] background` left unset beside
//! one, since the environment is the background).
//!
//! A map is the first part of an EXR file (any size from 1 x 1, scanline or tiled, any sample
//! type) read through [`crate::image::exr_io::read_exr`]: its `R`, `G`, `B` channels are
//! linear radiance in W/(sr scene unit^2), `A` and any other channel ignored, row 0 the top
//! of the image (the zenith; convention in [`crate::light::environment`]). Every texel must be
//! finite and >= 0 in every channel; the first that is not is named (column, row).

use std::path::Path;
use std::sync::Arc;

use super::check::{fail, finite, finite3, BuildResult};
use super::desc::RotationDesc;
use super::error::KeyPath;
use super::light::{check_radiance, MAX_RADIANCE};
use crate::image::exr_io::{read_exr, ExrError};
use crate::light::{Environment, Light};
use crate::spectrum::Rgb;

/// Largest accepted rotation magnitude, degrees (a turn is 360; beyond this a typo).
pub const MAX_ROTATION_DEG: f32 = 36_000.0;

/// The environment light of `[[lights]]` entry `p` from its keys (see
/// [`super::desc::LightDesc::Environment`]), its map resolved against `base`.
pub(super) fn build_environment(
    p: &KeyPath,
    radiance: Option<[f32; 3]>,
    map: Option<&str>,
    scale: f32,
    rotation: RotationDesc,
    base: &Path,
) -> BuildResult<Light> {
    let scale = finite(&p.key("scale"), scale)?;
    if scale < 0.0 {
        return fail(p.key("scale"), format!("must be >= 0, got {scale}"));
    }
    let rotation = finite3(&p.key("rotation"), rotation.to_array())?;
    if rotation.abs().max_element() > MAX_ROTATION_DEG {
        return fail(
            p.key("rotation"),
            format!(
                "must be within ±{MAX_ROTATION_DEG} degrees, got {:?}",
                rotation.to_array()
            ),
        );
    }
    let env = match (radiance, map) {
        (Some(_), Some(_)) => {
            return fail(
                p.key("map"),
                "give either `radiance` or `map` of an environment light, not both",
            )
        }
        (None, None) => {
            return fail(
                p.key("radiance"),
                "an environment light needs `radiance` (W/(sr unit^2)) or `map` (a lat-long EXR)",
            )
        }
        (Some(l), None) => {
            let key = p.key("radiance");
            let c = finite3(&key, l)?;
            if c.min_element() < 0.0 {
                return fail(key, format!("must be >= 0 in every channel, got {l:?}"));
            }
            check_radiance(p, false, "environment", "scale", c * scale)?;
            // A constant looks the same turned any way: rotation is kept for `info` only.
            Environment::constant(c * scale)
        }
        (None, Some(file)) => {
            let key = p.key("map");
            let path = base.join(file);
            let (w, h, texels) = read_map(&key, &path)?;
            // The brightest texel after `scale`: the map's radiance times its scale must stay
            // below the bound (a texel of 1e30 or a scale of 1e38 overflowed, rendering black).
            let brightest = texels.iter().fold(0.0f32, |m, t| m.max(t.max_element()));
            if !(brightest * scale).is_finite() || brightest * scale > MAX_RADIANCE {
                return fail(
                    p.key("scale"),
                    format!(
                        "environment map {}: its brightest texel {brightest:e} times `scale` {scale:e} is above {:e} W/(sr unit^2); lower the scale",
                        path.display(),
                        MAX_RADIANCE
                    ),
                );
            }
            Environment::map_rotated(w, h, texels, scale, rotation)
        }
    };
    Ok(Light::Environment(Arc::new(env)))
}

/// The texels of the lat-long map at `path`: `(width, height, row-major RGB)`, each checked.
fn read_map(key: &KeyPath, path: &Path) -> BuildResult<(usize, usize, Vec<Rgb>)> {
    if !path.is_file() {
        return fail(
            key.clone(),
            format!("environment map {} does not exist or is not a file", path.display()),
        );
    }
    let film = match read_exr(path) {
        Ok(f) => f,
        Err(ExrError::NoRgb { .. }) => {
            return fail(
                key.clone(),
                format!("environment map {} has no R, G, B channels", path.display()),
            )
        }
        Err(e) => {
            return fail(
                key.clone(),
                format!("cannot read environment map {} as an EXR: {e:#}", path.display()),
            )
        }
    };
    let (w, h) = (film.width as usize, film.height as usize);
    let Some((_, texels)) = film.layers.into_iter().find(|(name, _)| name.is_empty()) else {
        return fail(
            key.clone(),
            format!("environment map {} has no R, G, B channels", path.display()),
        );
    };
    if w == 0 || h == 0 {
        return fail(key.clone(), format!("environment map {} is empty", path.display()));
    }
    for (k, t) in texels.iter().enumerate() {
        if !t.is_finite() || t.min_element() < 0.0 {
            let what = if t.is_nan() {
                "NaN"
            } else if !t.is_finite() {
                "infinite"
            } else {
                "negative"
            };
            return fail(
                key.clone(),
                format!(
                    "environment map {}: texel (column {}, row {}) is {what}: {:?}; radiance must be finite and >= 0",
                    path.display(),
                    k % w,
                    k / w,
                    t.to_array()
                ),
            );
        }
    }
    Ok((w, h, texels))
}

/// At most one environment light, and `[render] background` unset (black) beside it: the
/// environment is what rays leaving the scene see.
pub(super) fn check_environments(lights: &[Light], background: Rgb) -> BuildResult<()> {
    let envs: Vec<usize> = (0..lights.len())
        .filter(|&i| lights[i].environment().is_some())
        .collect();
    if let [first, second, ..] = envs[..] {
        return fail(
            KeyPath::default().key("lights").index(second).key("type"),
            format!("light {second} is a second environment light (light {first} is one); a scene has at most one"),
        );
    }
    if let Some(&i) = envs.first() {
        if background != Rgb::ZERO {
            return fail(
                KeyPath::default().key("render").key("background"),
                format!(
                    "the scene has an environment light (light {i}), which is the background: leave `background` out \
                     (got {:?})",
                    background.to_array()
                ),
            );
        }
    }
    Ok(())
}
