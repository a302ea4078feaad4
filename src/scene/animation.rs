//! Camera animation: the camera of frame K, from `[camera.animation]` (keyframes or a
//! turntable orbit), and its validation.
//!
//! Positions and directions are in world space, the field of view in degrees; frames are
//! integers (`render --frame K`).
//! - **Keyframes**: between keys at frames `a < b`, with `t = (K - a) / (b - a)`, position,
//!   look-at point, up vector and field of view are interpolated linearly (`(1 - t) x_a + t
//!   x_b`, kept within the two keys' values, the up vector then made orthogonal to the view as
//!   for any camera); before the first key and after the last the end key holds. At a key's
//!   frame the camera is that key. Key frames lie within ±[`MAX_FRAME`], and the arithmetic on
//!   frame numbers is in i128, so no frame overflows.
//! - **Turntable**: `[camera] position` rotated about the axis through `centre` (default the
//!   look-at point) by `2 pi (K - first_frame) / frames` radians, right-handed (counter-clockwise
//!   seen from the axis's tip); look-at point, up and fov fixed. Frame `first_frame` is the
//!   `[camera]` placement and so is frame `first_frame + frames`.
//!
//! Its checks at load are [`super::animation_check`]'s. Without `--frame` a render uses
//! `[camera]` as written. Nothing here enters a cache key: the
//! caches of every frame are the same files.

use glam::{Quat, Vec3};

use super::check::{fail, BuildResult};
use super::desc::{CameraAnimationDesc, CameraDesc, SceneDesc};
use super::error::KeyPath;
use crate::camera::Camera;

/// The most frames a turntable turn may have (each is checked at load).
pub const MAX_TURNTABLE_FRAMES: u32 = 1_000_000;

/// The most keys `[camera.animation]` may have: far more than any shot needs (a key per
/// frame of a 7-minute shot at 24 fps), while 1,000,000 keys took 30 s and 2.9 GB to load.
pub const MAX_KEYFRAMES: usize = 10_000;

/// Largest `|frame|` of a key or of a turntable's `first_frame`: 2^53, so frame numbers and
/// their differences are exact in f64 and far from i64 overflow (keys at `i64::MIN` and
/// `i64::MAX` overflowed the interpolation's `b - a`).
pub const MAX_FRAME: i64 = 1 << 53;

/// Where a camera is and how it looks, before the image size is applied.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraPose {
    /// Eye position.
    pub position: Vec3,
    /// Point looked at.
    pub look_at: Vec3,
    /// Up vector (not necessarily orthogonal to the view).
    pub up: Vec3,
    /// Vertical field of view, degrees.
    pub fov: f32,
}

impl CameraPose {
    /// The pose `[camera]` writes, without its animation.
    pub fn of(c: &CameraDesc) -> Self {
        CameraPose {
            position: c.position.into(),
            look_at: c.look_at.into(),
            up: c.up.into(),
            fov: c.fov,
        }
    }

    /// `(1 - t) a + t b` per component for `t` in [0, 1], kept within the two keys' values:
    /// rounding never takes the camera outside its keys.
    fn lerp(&self, b: &CameraPose, t: f32) -> CameraPose {
        let t = t.clamp(0.0, 1.0);
        let mix = |x: f32, y: f32| ((1.0 - t) * x + t * y).clamp(x.min(y), x.max(y));
        let mix3 = |x: Vec3, y: Vec3| Vec3::new(mix(x.x, y.x), mix(x.y, y.y), mix(x.z, y.z));
        CameraPose {
            position: mix3(self.position, b.position),
            look_at: mix3(self.look_at, b.look_at),
            up: mix3(self.up, b.up),
            fov: mix(self.fov, b.fov),
        }
    }

    /// True when every component is finite.
    fn is_finite(&self) -> bool {
        self.position.is_finite() && self.look_at.is_finite() && self.up.is_finite() && self.fov.is_finite()
    }
}

/// The pose of frame `frame` (see the module doc); `[camera]` itself without an animation.
pub fn pose_at(c: &CameraDesc, frame: i64) -> CameraPose {
    let base = CameraPose::of(c);
    match &c.animation {
        None => base,
        Some(CameraAnimationDesc::Keyframes { keys }) => {
            let pose = |i: usize| {
                let k = &keys[i];
                CameraPose {
                    position: k.position.into(),
                    look_at: k.look_at.map_or(base.look_at, Vec3::from),
                    up: k.up.map_or(base.up, Vec3::from),
                    fov: k.fov.unwrap_or(base.fov),
                }
            };
            if keys.is_empty() {
                return base;
            }
            let after = keys.iter().position(|k| k.frame > frame);
            match after {
                Some(0) => pose(0),
                None => pose(keys.len() - 1),
                Some(b) => {
                    let (fa, fb) = (keys[b - 1].frame, keys[b].frame);
                    // In i128, then f64: any two i64 frames' difference fits (a --frame far
                    // from the keys too), and t must be exactly 0 at a key.
                    let t = ((frame as i128 - fa as i128) as f64 / (fb as i128 - fa as i128) as f64) as f32;
                    pose(b - 1).lerp(&pose(b), t)
                }
            }
        }
        Some(CameraAnimationDesc::Turntable {
            frames,
            first_frame,
            axis,
            centre,
        }) => {
            let centre = centre.map_or(base.look_at, Vec3::from);
            // In i128: `frame - first_frame` of any two i64 frames fits.
            let turns = (frame as i128 - *first_frame as i128).rem_euclid(*frames as i128) as f64 / *frames as f64;
            let q = Quat::from_axis_angle(Vec3::from(*axis).normalize(), (turns * std::f64::consts::TAU) as f32);
            CameraPose {
                position: centre + q * (base.position - centre),
                ..base
            }
        }
    }
}

/// The camera of a valid pose at `resolution`, or the key at fault.
pub(super) fn camera_from_pose(p: &KeyPath, pose: CameraPose, resolution: [u32; 2]) -> BuildResult<Camera> {
    if !pose.is_finite() {
        return fail(p.key("position"), format!("the camera is not finite: {pose:?}"));
    }
    let fov = pose.fov;
    if fov <= 0.0 || fov >= 180.0 {
        return fail(p.key("fov"), format!("must be in (0, 180) degrees, got {fov}"));
    }
    let forward = pose.look_at - pose.position;
    if forward.length_squared() < 1e-12 {
        return fail(p.key("look_at"), "must differ from camera.position");
    }
    if forward.normalize().cross(pose.up.normalize()).length_squared() < 1e-8 {
        return fail(p.key("up"), "must not be parallel to the view direction");
    }
    let [w, h] = resolution;
    let max = super::camera::MAX_RESOLUTION;
    if w == 0 || h == 0 || w > max || h > max {
        return fail(
            p.key("resolution"),
            format!("must be between 1 and {max} pixels per side, got [{w}, {h}]"),
        );
    }
    Ok(Camera::new(pose.position, pose.look_at, pose.up, fov, w, h))
}

/// The camera of `frame` (or `[camera]` as written without one) at `size` (or
/// `camera.resolution`), for `render --frame K` and `--size`.
pub fn camera_for_frame(desc: &SceneDesc, frame: Option<i64>, size: Option<(u32, u32)>) -> Result<Camera, FrameError> {
    let c = &desc.camera;
    let pose = frame.map_or(CameraPose::of(c), |k| pose_at(c, k));
    let resolution = size.map_or(c.resolution, |(w, h)| [w, h]);
    let at = KeyPath::default().key("camera").key("animation");
    camera_from_pose(&at, pose, resolution).map_err(|(key, message)| FrameError {
        key: key.to_string(),
        frame,
        message,
    })
}

/// Why [`camera_for_frame`] gives no camera: the pose of the frame (or the size asked for)
/// makes an invalid camera. Prints `camera.animation.KEY at frame K: why`.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{key}{}: {message}", frame.map(|k| format!(" at frame {k}")).unwrap_or_default())]
pub struct FrameError {
    /// The key path of the value that is wrong (`camera.animation.fov`).
    pub key: String,
    /// The frame, when one was asked for.
    pub frame: Option<i64>,
    /// What is wrong.
    pub message: String,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::parse_scene;

    fn camera(animation: &str) -> CameraDesc {
        let src =
            format!("[camera]\nposition = [0, 1, 10]\nlook_at = [0, 1, 0]\nfov = 40\nresolution = [8, 8]\n{animation}");
        parse_scene("anim.toml", &src).unwrap().desc.camera
    }

    #[test]
    fn the_camera_at_a_keyframe_is_the_keyframe() {
        let c = camera(
            "[camera.animation]\ntype = \"keyframes\"\n\
             [[camera.animation.keys]]\nframe = 1\nposition = [0, 1, 10]\n\
             [[camera.animation.keys]]\nframe = 11\nposition = [10, 3, 0]\nlook_at = [1, 0, 0]\nfov = 20\n\
             [[camera.animation.keys]]\nframe = 12\nposition = [0.1, 0.2, 7.3]\nup = [1, 1, 0]\n",
        );
        let Some(CameraAnimationDesc::Keyframes { keys }) = &c.animation else {
            panic!()
        };
        for k in keys {
            let p = pose_at(&c, k.frame);
            assert_eq!(p.position, Vec3::from(k.position), "frame {}", k.frame);
            assert_eq!(p.look_at, k.look_at.map_or(Vec3::new(0.0, 1.0, 0.0), Vec3::from));
            assert_eq!(p.up, k.up.map_or(Vec3::Y, Vec3::from));
            assert_eq!(p.fov, k.fov.unwrap_or(40.0));
        }
        // Linear between keys, held outside them.
        let mid = pose_at(&c, 6);
        assert!((mid.position - Vec3::new(5.0, 2.0, 5.0)).length() < 1e-6, "{mid:?}");
        assert!((mid.fov - 30.0).abs() < 1e-5);
        assert_eq!(pose_at(&c, -5), pose_at(&c, 1));
        assert_eq!(pose_at(&c, 99), pose_at(&c, 12));
    }

    #[test]
    fn a_turntable_returns_to_its_start() {
        let c = camera("[camera.animation]\ntype = \"turntable\"\nframes = 24\n");
        let start = pose_at(&c, 1);
        assert_eq!(start, CameraPose::of(&c));
        let end = pose_at(&c, 25);
        assert!((end.position - start.position).length() < 1e-6, "{end:?}");
        // A quarter turn about +Y, counter-clockwise from above: +Z goes to +X.
        let q = pose_at(&c, 7);
        assert!((q.position - Vec3::new(10.0, 1.0, 0.0)).length() < 1e-4, "{q:?}");
        // The distance to the centre is kept in every frame.
        for k in 1..=25 {
            let d = (pose_at(&c, k).position - Vec3::new(0.0, 1.0, 0.0)).length();
            assert!((d - 10.0).abs() < 1e-4, "frame {k}: {d}");
        }
    }

    /// Issue 25, item 9: keys far apart overflowed the interpolation (`b - a` of frames near
    /// the i64 ends; a panic in debug builds, a wrapped `t` outside [0, 1] in release, so a
    /// camera outside its keys). Every frame of two keys as far apart as i64 allows, and far
    /// outside them, gives a finite pose within the keys; such keys are refused at load.
    #[test]
    fn keys_far_apart_interpolate_finitely_within_their_keys() {
        let mut c = camera(
            "[camera.animation]\ntype = \"keyframes\"\n\
             [[camera.animation.keys]]\nframe = 1\nposition = [-1e6, 1, 10]\nfov = 10\n\
             [[camera.animation.keys]]\nframe = 2\nposition = [1e6, -3, 5]\nfov = 170\n",
        );
        for (fa, fb) in [(i64::MIN, i64::MAX), (-MAX_FRAME, MAX_FRAME), (i64::MAX - 1, i64::MAX)] {
            let Some(CameraAnimationDesc::Keyframes { keys }) = &mut c.animation else {
                panic!()
            };
            (keys[0].frame, keys[1].frame) = (fa, fb);
            let (a, b) = (Vec3::from(keys[0].position), Vec3::from(keys[1].position));
            for k in [i64::MIN, fa, fa / 2 + fb / 2, fb - 1, fb, i64::MAX, 0, -7, 12345] {
                let p = pose_at(&c, k);
                assert!(p.is_finite(), "keys {fa} {fb}, frame {k}: {p:?}");
                assert!(
                    p.position.cmpge(a.min(b)).all() && p.position.cmple(a.max(b)).all(),
                    "keys {fa} {fb}, frame {k}: {p:?}"
                );
                assert!((10.0..=170.0).contains(&p.fov), "{p:?}");
            }
        }
        let turntable = |first: i64| {
            let mut c = camera("[camera.animation]\ntype = \"turntable\"\nframes = 24\n");
            if let Some(CameraAnimationDesc::Turntable { first_frame, .. }) = &mut c.animation {
                *first_frame = first;
            }
            c
        };
        for (first, k) in [(i64::MIN, i64::MAX), (i64::MAX, i64::MIN), (0, i64::MIN)] {
            let p = pose_at(&turntable(first), k);
            assert!(
                p.is_finite() && ((p.position - Vec3::Y).length() - 10.0).abs() < 1e-3,
                "{p:?}"
            );
        }
        // At load: frames beyond ±2^53 are refused, naming the key.
        let far = format!(
            "[camera]\nposition = [0, 1, 10]\nlook_at = [0, 1, 0]\n[camera.animation]\ntype = \"keyframes\"\n\
             [[camera.animation.keys]]\nframe = {}\nposition = [0, 0, 5]\n\
             [[camera.animation.keys]]\nframe = {}\nposition = [0, 0, 6]\n",
            i64::MIN,
            i64::MAX
        );
        let e = match parse_scene("anim.toml", &far) {
            Ok(_) => panic!("accepted"),
            Err(e) => e.to_string(),
        };
        assert!(
            e.contains("camera.animation.keys[0].frame") && e.contains("2^53"),
            "{e}"
        );
        let far = format!(
            "[camera]\nposition = [0, 1, 10]\nlook_at = [0, 1, 0]\n[camera.animation]\ntype = \"turntable\"\nframes = 4\nfirst_frame = {}\n",
            i64::MAX
        );
        let e = match parse_scene("anim.toml", &far) {
            Ok(_) => panic!("accepted"),
            Err(e) => e.to_string(),
        };
        assert!(e.contains("camera.animation.first_frame"), "{e}");
    }

    /// Issue 25, item 13: the keyframe count is bounded (stated in docs/scene-format.md).
    #[test]
    fn more_keys_than_the_bound_are_refused() {
        let keys = |n: usize| {
            (0..n)
                .map(|i| {
                    format!(
                        "[[camera.animation.keys]]\nframe = {i}\nposition = [0, 1, {}]\n",
                        5 + i % 3
                    )
                })
                .collect::<String>()
        };
        let src = |n| {
            format!(
                "[camera]\nposition = [0, 1, 10]\nlook_at = [0, 1, 0]\n[camera.animation]\ntype = \"keyframes\"\n{}",
                keys(n)
            )
        };
        parse_scene("anim.toml", &src(MAX_KEYFRAMES)).unwrap();
        let e = match parse_scene("anim.toml", &src(MAX_KEYFRAMES + 1)) {
            Ok(_) => panic!("accepted"),
            Err(e) => e.to_string(),
        };
        assert!(
            e.contains("camera.animation.keys") && e.contains("at most 10000"),
            "{e}"
        );
    }

    #[test]
    fn bad_animations_name_their_key() {
        for (anim, key) in [
            ("type = \"keyframes\"\nkeys = []\n", "camera.animation.keys"),
            (
                "type = \"keyframes\"\n[[camera.animation.keys]]\nframe = 2\nposition = [0, 0, 5]\n[[camera.animation.keys]]\nframe = 2\nposition = [0, 0, 6]\n",
                "camera.animation.keys[1].frame",
            ),
            (
                "type = \"keyframes\"\n[[camera.animation.keys]]\nframe = 2\nposition = [0, 1, 0]\n",
                "camera.animation.keys[0].look_at",
            ),
            ("type = \"turntable\"\nframes = 0\n", "camera.animation.frames"),
            ("type = \"turntable\"\nframes = 4\naxis = [0, 0, 0]\n", "camera.animation.axis"),
            ("type = \"orbit\"\n", "camera.animation"),
        ] {
            let src = format!("[camera]\nposition = [0, 1, 10]\nlook_at = [0, 1, 0]\n[camera.animation]\n{anim}");
            let Err(e) = parse_scene("anim.toml", &src) else {
                panic!("accepted: {anim}")
            };
            let e = e.to_string();
            assert!(e.contains(key) && e.contains("anim.toml"), "{anim}: {e}");
        }
    }
}
