//! `[camera]`: the pinhole camera's description (position, look-at, up, field of view,
//! resolution, and the `[camera.animation]` section), and its build into the [`Camera`] of
//! the scene (frame 1 of an animation; [`super::animation`] interpolates the others).
//! World space, degrees, pixels.

use serde::{Deserialize, Serialize};

use super::check::{coord3, direction, finite, root, BuildResult};
use super::desc::{exact, SceneDesc};
use crate::camera::Camera;

/// Largest accepted image side, pixels.
pub const MAX_RESOLUTION: u32 = 32_768;

/// Pinhole camera.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraDesc {
    /// Eye position, world space.
    #[serde(deserialize_with = "exact::deserialize")]
    pub position: [f32; 3],
    /// Point the camera looks at.
    #[serde(default, deserialize_with = "exact::deserialize")]
    pub look_at: [f32; 3],
    /// Up vector (need not be orthogonal to the view direction).
    #[serde(default = "default_up", deserialize_with = "exact::deserialize")]
    pub up: [f32; 3],
    /// Vertical field of view, degrees, in (0, 180).
    #[serde(default = "default_fov")]
    pub fov: f32,
    /// Image width and height in pixels.
    #[serde(default = "default_resolution", deserialize_with = "exact::deserialize")]
    pub resolution: [u32; 2],
    /// Camera animation over frames (`render --frame K`); without one the camera is the same
    /// in every frame.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub animation: Option<CameraAnimationDesc>,
}

/// `[camera.animation]`: how the camera moves from frame to frame (see
/// [`super::animation`] for the interpolation).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum CameraAnimationDesc {
    /// Keyframes, interpolated linearly between neighbours and held before the first and
    /// after the last.
    Keyframes {
        /// `[[camera.animation.keys]]`, in increasing `frame` order.
        keys: Vec<CameraKeyDesc>,
    },
    /// An orbit of `[camera] position` about an axis through `centre`, one turn in `frames`
    /// frames, starting at `first_frame`; `look_at`, `up` and `fov` stay as `[camera]` has them.
    Turntable {
        /// Frames per turn (frame `first_frame + frames` is back at the start).
        frames: u32,
        /// The first frame (the camera as `[camera]` places it).
        #[serde(default = "default_first_frame")]
        first_frame: i64,
        /// The rotation axis (right-handed: counter-clockwise seen from its tip).
        #[serde(default = "default_up", deserialize_with = "exact::deserialize")]
        axis: [f32; 3],
        /// A point on the axis; default: `[camera] look_at`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        centre: Option<[f32; 3]>,
    },
}

/// One keyframe of `[[camera.animation.keys]]`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraKeyDesc {
    /// The frame number.
    pub frame: i64,
    /// Eye position, world space.
    #[serde(deserialize_with = "exact::deserialize")]
    pub position: [f32; 3],
    /// Point looked at; default: `[camera] look_at`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub look_at: Option<[f32; 3]>,
    /// Up vector; default: `[camera] up`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub up: Option<[f32; 3]>,
    /// Vertical field of view, degrees; default: `[camera] fov`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fov: Option<f32>,
}

fn default_first_frame() -> i64 {
    1
}

fn default_up() -> [f32; 3] {
    [0.0, 1.0, 0.0]
}
fn default_fov() -> f32 {
    30.0
}
fn default_resolution() -> [u32; 2] {
    [512, 512]
}

/// The camera of `desc` (the pose of `[camera]`), its animation checked.
pub(super) fn build_camera(desc: &SceneDesc) -> BuildResult<Camera> {
    let c = &desc.camera;
    let p = root("camera");
    let pose = super::animation::CameraPose {
        position: coord3(&p.key("position"), c.position)?,
        look_at: coord3(&p.key("look_at"), c.look_at)?,
        up: direction(&p.key("up"), c.up)?,
        fov: finite(&p.key("fov"), c.fov)?,
    };
    let camera = super::animation::camera_from_pose(&p, pose, c.resolution)?;
    super::animation_check::validate(&p.key("animation"), c)?;
    Ok(camera)
}
