//! The load-time checks of `[objects.animation]` and `[lights.animation]`
//! ([`super::object_animation`]): keys bounded in number and frame, in increasing frame order,
//! each giving only the placement keys its item has, finite; a turntable with a bounded number
//! of frames, a bounded first frame, a non-zero axis and a finite centre, on a mesh or a light
//! only; no named light cache (one pose) with an animation. Errors name the key under
//! `objects[i].animation` or `lights[i].animation` (or the `cache` at fault). The values of a
//! frame's pose are checked by the build of that frame's description, as written values.

use super::animation::{MAX_FRAME, MAX_KEYFRAMES, MAX_TURNTABLE_FRAMES};
use super::check::{coord3, direction, fail, finite3, root, BuildResult};
use super::desc::{LightDesc, ObjectDesc, SceneDesc};
use super::error::KeyPath;
use super::object_animation::AnimationDesc;

/// The checks of every animation in `desc` (see [`check_animation`]), and that no light with a
/// named cache file (one pose) is animated or lights an animated object.
pub(crate) fn check(desc: &SceneDesc) -> BuildResult<()> {
    for (i, o) in desc.objects.iter().enumerate() {
        let Some(anim) = o.animation() else { continue };
        let p = root("objects").index(i).key("animation");
        let what = match o {
            ObjectDesc::Mesh { .. } => "a mesh",
            ObjectDesc::Sphere { .. } => "a sphere",
            ObjectDesc::Volume { .. } => "a volume",
            ObjectDesc::Plane { .. } => "a plane",
        };
        check_animation(&p, anim, |kp, k| {
            let allowed: &[(&str, bool)] = match o {
                ObjectDesc::Mesh { .. } => &[
                    ("translate", true),
                    ("rotate", true),
                    ("scale", true),
                    ("centre", false),
                ],
                ObjectDesc::Sphere { .. } => &[
                    ("translate", false),
                    ("rotate", false),
                    ("scale", false),
                    ("centre", true),
                ],
                _ => &[
                    ("translate", true),
                    ("rotate", false),
                    ("scale", false),
                    ("centre", false),
                ],
            };
            let given = [
                k.translate.is_some(),
                k.rotate.is_some(),
                k.scale.is_some(),
                k.centre.is_some(),
            ];
            for ((name, ok), given) in allowed.iter().zip(given) {
                if given && !ok {
                    let takes: Vec<&str> = allowed.iter().filter(|(_, ok)| *ok).map(|(n, _)| *n).collect();
                    return fail(
                        kp.key(name),
                        format!("{what}'s keys take {}, not `{name}`", takes.join(", ")),
                    );
                }
            }
            for (name, v) in [("translate", k.translate), ("rotate", k.rotate), ("centre", k.centre)] {
                if let Some(v) = v {
                    finite3(&kp.key(name), v)?;
                }
            }
            Ok(k.frame)
        })?;
        if matches!(anim, AnimationDesc::Turntable { .. }) && !matches!(o, ObjectDesc::Mesh { .. }) {
            return fail(
                p.key("type"),
                format!("{what}'s fields stay in world axes and cannot turn; give it keyframes, or make it a mesh to turn it"),
            );
        }
        if let Some(j) = desc.lights.iter().position(|l| l.cache().is_some()) {
            return fail(
                root("lights").index(j).key("cache"),
                format!("a named light cache holds one pose, and objects[{i}] is animated; leave `cache` out (--light-cache auto keys a file per pose)"),
            );
        }
    }
    for (i, l) in desc.lights.iter().enumerate() {
        let Some(anim) = l.animation() else { continue };
        let p = root("lights").index(i).key("animation");
        if l.cache().is_some() {
            return fail(
                root("lights").index(i).key("cache"),
                "a named light cache holds one pose and this light is animated; leave `cache` out (--light-cache auto keys a file per pose)",
            );
        }
        let takes = match l {
            LightDesc::Point { .. } | LightDesc::Sphere { .. } | LightDesc::Rect { .. } => "position",
            LightDesc::Directional { .. } => "direction",
            LightDesc::Environment { .. } => "rotation",
        };
        check_animation(&p, anim, |kp, k| {
            let given = [
                ("position", k.position.is_some()),
                ("direction", k.direction.is_some()),
                ("rotation", k.rotation.is_some()),
            ];
            if let Some((name, _)) = given.iter().find(|(n, g)| *g && *n != takes) {
                return fail(kp.key(name), format!("this light's keys take `{takes}`, not `{name}`"));
            }
            if let Some(v) = k.position {
                coord3(&kp.key("position"), v)?;
            }
            if let Some(v) = k.direction {
                direction(&kp.key("direction"), v)?;
            }
            if let Some(r) = k.rotation {
                finite3(&kp.key("rotation"), r.to_array())?;
            }
            Ok(k.frame)
        })?;
    }
    Ok(())
}

/// The checks of one animation at `p`: keys bounded in number and frame, in increasing frame
/// order, each checked by `key` (which returns its frame); a turntable with a bounded number of
/// frames, a bounded first frame, a non-zero axis and a finite centre.
fn check_animation<K>(
    p: &KeyPath,
    anim: &AnimationDesc<K>,
    key: impl Fn(&KeyPath, &K) -> BuildResult<i64>,
) -> BuildResult<()> {
    match anim {
        AnimationDesc::Keyframes { keys } => {
            if keys.is_empty() {
                return fail(p.key("keys"), "needs at least one key");
            }
            if keys.len() > MAX_KEYFRAMES {
                return fail(
                    p.key("keys"),
                    format!("has {} keys; at most {MAX_KEYFRAMES}", keys.len()),
                );
            }
            let mut previous: Option<i64> = None;
            for (i, k) in keys.iter().enumerate() {
                let kp = p.key("keys").index(i);
                let frame = key(&kp, k)?;
                if frame.unsigned_abs() > MAX_FRAME as u64 {
                    return fail(
                        kp.key("frame"),
                        format!("must be within ±{MAX_FRAME} (2^53), got {frame}"),
                    );
                }
                if let Some(before) = previous.filter(|&b| frame <= b) {
                    return fail(
                        kp.key("frame"),
                        format!("keys must be in increasing frame order: {frame} follows {before}"),
                    );
                }
                previous = Some(frame);
            }
            Ok(())
        }
        AnimationDesc::Turntable {
            frames,
            first_frame,
            axis,
            centre,
        } => {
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
            if let Some(c) = centre {
                coord3(&p.key("centre"), *c)?;
            }
            Ok(())
        }
    }
}
