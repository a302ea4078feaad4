//! The load-time checks of `[camera.animation]`: keys bounded in number and frame, in
//! increasing frame order, each a valid camera; a turntable with a bounded number of frames, a
//! non-zero axis and a valid camera in every frame of its turn (each frame's pose from
//! [`super::animation::pose_at`]). Errors name the key under `camera.animation`.

use super::animation::{camera_from_pose, pose_at, CameraPose, MAX_FRAME, MAX_KEYFRAMES, MAX_TURNTABLE_FRAMES};
use super::check::{coord3, direction, fail, finite, BuildResult};
use super::desc::{CameraAnimationDesc, CameraDesc};
use super::error::KeyPath;

/// Checks `[camera.animation]` of `c` at `p` (`camera.animation`): keys in increasing frame
/// order, every key a valid camera; a turntable with at least one frame, a non-zero axis and
/// a valid camera in every frame of its turn.
pub(super) fn validate(p: &KeyPath, c: &CameraDesc) -> BuildResult<()> {
    let base = CameraPose::of(c);
    match &c.animation {
        None => Ok(()),
        Some(CameraAnimationDesc::Keyframes { keys }) => {
            if keys.is_empty() {
                return fail(p.key("keys"), "needs at least one [[camera.animation.keys]]");
            }
            if keys.len() > MAX_KEYFRAMES {
                return fail(
                    p.key("keys"),
                    format!("has {} keys; at most {MAX_KEYFRAMES}", keys.len()),
                );
            }
            for (i, k) in keys.iter().enumerate() {
                let kp = p.key("keys").index(i);
                if k.frame.unsigned_abs() > MAX_FRAME as u64 {
                    return fail(
                        kp.key("frame"),
                        format!("must be within ±{MAX_FRAME} (2^53), got {}", k.frame),
                    );
                }
                if i > 0 && k.frame <= keys[i - 1].frame {
                    return fail(
                        kp.key("frame"),
                        format!(
                            "keys must be in increasing frame order: {} follows {}",
                            k.frame,
                            keys[i - 1].frame
                        ),
                    );
                }
                let pose = CameraPose {
                    position: coord3(&kp.key("position"), k.position)?,
                    look_at: match k.look_at {
                        Some(l) => coord3(&kp.key("look_at"), l)?,
                        None => base.look_at,
                    },
                    up: match k.up {
                        Some(u) => direction(&kp.key("up"), u)?,
                        None => base.up,
                    },
                    fov: match k.fov {
                        Some(f) => finite(&kp.key("fov"), f)?,
                        None => base.fov,
                    },
                };
                camera_from_pose(&kp, pose, c.resolution)?;
            }
            Ok(())
        }
        Some(CameraAnimationDesc::Turntable {
            frames,
            first_frame,
            axis,
            centre,
        }) => {
            if *frames == 0 || *frames > MAX_TURNTABLE_FRAMES {
                return fail(
                    p.key("frames"),
                    format!("must be in [1, {MAX_TURNTABLE_FRAMES}], got {frames}"),
                );
            }
            if first_frame.unsigned_abs() > MAX_FRAME as u64 {
                return fail(
                    p.key("first_frame"),
                    format!("must be within ±{MAX_FRAME} (2^53), got {first_frame}"),
                );
            }
            direction(&p.key("axis"), *axis)?;
            if let Some(ce) = centre {
                coord3(&p.key("centre"), *ce)?;
            }
            for k in 0..*frames as i64 {
                let pose = pose_at(c, first_frame + k);
                camera_from_pose(&p.key("axis"), pose, c.resolution).map_err(|(_, m)| {
                    (
                        p.key("axis"),
                        format!("frame {} of the turn gives an invalid camera: {m}", first_frame + k),
                    )
                })?;
            }
            Ok(())
        }
    }
}
