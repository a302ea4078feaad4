//! The value checks every section's build shares: finite numbers, positions within the
//! coordinate bound, lengths, non-negative and unit colours, directions, ranges. Each failure
//! is the key path of the value and a message; [`super::load::SceneSource::build`] turns it
//! into a [`super::error::SceneError`] naming file, line and key (or the flag that set it).

use glam::Vec3;

use super::error::KeyPath;
use crate::geometry::MAX_COORD;
use crate::spectrum::Rgb;

/// The result of a build step: the value, or the key path of the bad value and why.
pub(super) type BuildResult<T> = Result<T, (KeyPath, String)>;

/// An error at `path`.
pub(super) fn fail<T>(path: KeyPath, msg: impl Into<String>) -> BuildResult<T> {
    Err((path, msg.into()))
}

/// The key path of a top-level key (`render`, `lights`).
pub(super) fn root(k: &str) -> KeyPath {
    KeyPath::default().key(k)
}

/// A finite number.
pub(super) fn finite(path: &KeyPath, v: f32) -> BuildResult<f32> {
    if v.is_finite() {
        Ok(v)
    } else {
        fail(path.clone(), format!("must be a finite number, got {v}"))
    }
}

/// Three finite numbers.
pub(super) fn finite3(path: &KeyPath, v: [f32; 3]) -> BuildResult<Vec3> {
    for (i, x) in v.iter().enumerate() {
        if !x.is_finite() {
            return fail(path.clone(), format!("component {i} must be a finite number, got {x}"));
        }
    }
    Ok(Vec3::from_array(v))
}

/// A position: finite and within `±MAX_COORD` on every axis.
pub(super) fn coord3(path: &KeyPath, v: [f32; 3]) -> BuildResult<Vec3> {
    let c = finite3(path, v)?;
    if c.abs().max_element() > MAX_COORD {
        return fail(
            path.clone(),
            format!(
                "must be within ±{MAX_COORD:e} scene units on every axis (the documented coordinate bound), got {v:?}"
            ),
        );
    }
    Ok(c)
}

/// A length: finite, > 0 and at most `MAX_COORD`.
pub(super) fn length(path: &KeyPath, v: f32) -> BuildResult<f32> {
    let v = finite(path, v)?;
    if v <= 0.0 || v > MAX_COORD {
        return fail(
            path.clone(),
            format!("must be > 0 and at most {MAX_COORD:e} scene units (the documented length bound), got {v}"),
        );
    }
    Ok(v)
}

/// A colour or coefficient: finite and >= 0 in every channel.
pub(super) fn non_negative3(path: &KeyPath, v: [f32; 3]) -> BuildResult<Rgb> {
    let c = finite3(path, v)?;
    if c.min_element() < 0.0 {
        return fail(path.clone(), format!("must be >= 0 in every channel, got {v:?}"));
    }
    Ok(c)
}

/// A reflectance or albedo: in [0, 1] in every channel.
pub(super) fn unit3(path: &KeyPath, v: [f32; 3]) -> BuildResult<Rgb> {
    let c = non_negative3(path, v)?;
    if c.max_element() > 1.0 {
        return fail(path.clone(), format!("must be in [0, 1] in every channel, got {v:?}"));
    }
    Ok(c)
}

/// A non-zero vector, normalised.
pub(super) fn direction(path: &KeyPath, v: [f32; 3]) -> BuildResult<Vec3> {
    let d = finite3(path, v)?;
    if d.length_squared() < 1e-12 {
        return fail(path.clone(), "must be a non-zero vector");
    }
    Ok(d.normalize())
}

/// A finite number in `[lo, hi]`; `what` states the range in the message.
pub(super) fn in_range(path: &KeyPath, v: f32, lo: f32, hi: f32, what: &str) -> BuildResult<f32> {
    let v = finite(path, v)?;
    if v < lo || v > hi {
        return fail(path.clone(), format!("must be {what}, got {v}"));
    }
    Ok(v)
}
