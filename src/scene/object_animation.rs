//! Object and light animation (issue 31): `[objects.animation]` and `[lights.animation]`,
//! keyframes or a turntable, and the scene description of frame K ([`posed`]).
//!
//! The same two kinds as `[camera.animation]` ([`super::animation`]), for what a lookdev
//! turntable turns: the asset, a light or the environment, under a fixed camera.
//! - **Keyframes**: each key gives some of the item's own placement keys (a mesh's
//!   `translate`, `rotate` and `scale`; a sphere's `centre`; a volume's `translate`; a point,
//!   sphere or rectangle light's `position`; a directional light's `direction`; the
//!   environment's `rotation`); a key that leaves one out takes the item's value. Between keys
//!   at frames `a < b`, `t = (K - a) / (b - a)`, every value is interpolated linearly per
//!   component (rotations as their angles in degrees, so keys at 0 and 360 make a full turn),
//!   kept within the two keys' values; before the first key and after the last the end key
//!   holds; at a key's frame the item is that key.
//! - **Turntable**: the item turned as a rigid body about the axis through `centre` by
//!   `2 pi (K - first_frame) / frames` radians, right-handed (counter-clockwise seen from the
//!   axis's tip): a mesh (its fields turn with it: [`crate::geometry::FieldFrame`]) about its
//!   own origin by default; a light's position, edges or direction about the world origin by
//!   default; the environment's map. Spheres and volumes keep their fields in world axes, so
//!   they take keyframed positions but no turntable.
//!
//! World space, scene units, degrees. The description of frame K is the scene with each
//! animated item's keys replaced by their values at K; the build then checks them as written
//! values. The animation is in the scene's fingerprint, the frame is not: field caches are in
//! object space, so every frame of a turning mesh uses the same files; a light cache is keyed
//! by the placement of its light and of every object ([`crate::prepare`]), so a frame whose
//! poses differ re-bakes it, and a frame that repeats a pose finds its files.
//!
//! Its checks at load are [`super::object_animation_check`]'s.

use glam::{EulerRot, Quat, Vec3};
use serde::{Deserialize, Serialize};

use super::desc::{exact, LightDesc, ObjectDesc, RotationDesc, ScaleDesc, SceneDesc};

/// `[objects.animation]` or `[lights.animation]`: keyframes of `K`, or a turntable.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum AnimationDesc<K> {
    /// Keyframes, interpolated linearly and held outside the first and last.
    Keyframes {
        /// `[[objects.animation.keys]]` or `[[lights.animation.keys]]`, in increasing frame order.
        keys: Vec<K>,
    },
    /// One turn about an axis in `frames` frames from `first_frame`.
    Turntable {
        /// Frames per turn (frame `first_frame + frames` is back at the start).
        frames: u32,
        /// The first frame (the item as written).
        #[serde(default = "default_first_frame")]
        first_frame: i64,
        /// The rotation axis (right-handed: counter-clockwise seen from its tip).
        #[serde(default = "default_axis", deserialize_with = "exact::deserialize")]
        axis: [f32; 3],
        /// A point on the axis; default: a mesh's `translate`, the world origin for a light.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        centre: Option<[f32; 3]>,
    },
}

/// `[objects.animation]`.
pub type ObjectAnimationDesc = AnimationDesc<ObjectKeyDesc>;

/// `[lights.animation]`.
pub type LightAnimationDesc = AnimationDesc<LightKeyDesc>;

fn default_first_frame() -> i64 {
    1
}

fn default_axis() -> [f32; 3] {
    [0.0, 1.0, 0.0]
}

/// One key of `[[objects.animation.keys]]`: the object's placement keys at `frame`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectKeyDesc {
    /// The frame number.
    pub frame: i64,
    /// A mesh's or volume's `translate`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub translate: Option<[f32; 3]>,
    /// A mesh's `rotate`, degrees about x, then y, then z.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotate: Option<[f32; 3]>,
    /// A mesh's `scale`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scale: Option<ScaleDesc>,
    /// A sphere's `centre`.
    #[serde(default, skip_serializing_if = "Option::is_none", alias = "center")]
    pub centre: Option<[f32; 3]>,
}

/// One key of `[[lights.animation.keys]]`: the light's placement keys at `frame`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LightKeyDesc {
    /// The frame number.
    pub frame: i64,
    /// A point, sphere or rectangle light's `position`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position: Option<[f32; 3]>,
    /// A directional light's `direction`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub direction: Option<[f32; 3]>,
    /// The environment's `rotation`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotation: Option<RotationDesc>,
}

/// Where frame `frame` falls among keys at `frames` (increasing): a key held, or the keys
/// before and after with the fraction `t` in [0, 1] between them.
fn segment(frames: &[i64], frame: i64) -> (usize, usize, f32) {
    match frames.iter().position(|&f| f > frame) {
        Some(0) => (0, 0, 0.0),
        None => (frames.len() - 1, frames.len() - 1, 0.0),
        Some(b) => {
            let (fa, fb) = (frames[b - 1], frames[b]);
            // In i128, then f64, as the camera's keys (t exactly 0 at a key).
            let t = ((frame as i128 - fa as i128) as f64 / (fb as i128 - fa as i128) as f64) as f32;
            (b - 1, b, t)
        }
    }
}

/// `(1 - t) a + t b` per component, kept within the two values.
fn mix3(a: [f32; 3], b: [f32; 3], t: f32) -> [f32; 3] {
    let t = t.clamp(0.0, 1.0);
    std::array::from_fn(|i| ((1.0 - t) * a[i] + t * b[i]).clamp(a[i].min(b[i]), a[i].max(b[i])))
}

/// The value of one key field at `frame`: each key's own or `base`, interpolated.
fn keyed(frames: &[i64], values: &[Option<[f32; 3]>], base: [f32; 3], frame: i64) -> [f32; 3] {
    let (a, b, t) = segment(frames, frame);
    mix3(values[a].unwrap_or(base), values[b].unwrap_or(base), t)
}

/// The turn of frame `frame` of a turntable: `None` at a whole number of turns (the item as
/// written, bit for bit), else the rotation and its angle in degrees.
fn turn(frames: u32, first_frame: i64, axis: [f32; 3], frame: i64) -> Option<(Quat, f32)> {
    // In i128: `frame - first_frame` of any two i64 frames fits.
    let step = (frame as i128 - first_frame as i128).rem_euclid(frames as i128);
    if step == 0 {
        return None;
    }
    let turns = step as f64 / frames as f64;
    let angle = (turns * std::f64::consts::TAU) as f32;
    Some((
        Quat::from_axis_angle(Vec3::from(axis).normalize(), angle),
        (turns * 360.0) as f32,
    ))
}

/// The rotation `R_z R_y R_x` of angles `deg` (degrees), as meshes and environments apply it.
fn rotation_of(deg: [f32; 3]) -> Quat {
    let r = Vec3::from(deg) * (std::f32::consts::PI / 180.0);
    Quat::from_rotation_z(r.z) * Quat::from_rotation_y(r.y) * Quat::from_rotation_x(r.x)
}

/// The angles (degrees about x, then y, then z) of `q` followed by `R_z R_y R_x` of `deg`.
fn turned_angles(q: Quat, deg: [f32; 3]) -> [f32; 3] {
    let (z, y, x) = (q * rotation_of(deg)).to_euler(EulerRot::ZYX);
    [x.to_degrees(), y.to_degrees(), z.to_degrees()]
}

/// True when any object or light of `desc` is animated.
pub fn any_animated(desc: &SceneDesc) -> bool {
    desc.objects.iter().any(|o| o.animation().is_some()) || desc.lights.iter().any(|l| l.animation().is_some())
}

/// Whether the value at `key` (a key path's text) may have been set by an animation of
/// `desc`: under an animated object or light, or the camera's position (which an animated
/// object may come to hold), so an error there says the frame.
pub(super) fn moved_by_animation(desc: &SceneDesc, key: &str) -> bool {
    let under = |prefix: &str| {
        key.strip_prefix(prefix)
            .is_some_and(|r| r.is_empty() || r.starts_with('.'))
    };
    under("camera.position")
        || (0..desc.objects.len()).any(|i| desc.objects[i].animation().is_some() && under(&format!("objects[{i}]")))
        || (0..desc.lights.len()).any(|i| desc.lights[i].animation().is_some() && under(&format!("lights[{i}]")))
}

/// The description of frame `frame`: every animated object's and light's placement keys
/// replaced by their values at that frame (see the module doc); the animations stay. The
/// description must have passed [`check`].
pub fn posed(desc: &SceneDesc, frame: i64) -> SceneDesc {
    let mut d = desc.clone();
    for o in &mut d.objects {
        pose_object(o, frame);
    }
    for l in &mut d.lights {
        pose_light(l, frame);
    }
    d
}

fn pose_object(o: &mut ObjectDesc, frame: i64) {
    let Some(anim) = o.animation().cloned() else {
        return;
    };
    match (o, anim) {
        (
            ObjectDesc::Mesh {
                translate,
                rotate,
                scale,
                ..
            },
            anim,
        ) => match anim {
            AnimationDesc::Keyframes { keys } => {
                let frames: Vec<i64> = keys.iter().map(|k| k.frame).collect();
                let t: Vec<_> = keys.iter().map(|k| k.translate).collect();
                let r: Vec<_> = keys.iter().map(|k| k.rotate).collect();
                let s: Vec<_> = keys.iter().map(|k| k.scale.map(ScaleDesc::per_axis)).collect();
                *translate = keyed(&frames, &t, *translate, frame);
                *rotate = keyed(&frames, &r, *rotate, frame);
                if s.iter().any(Option::is_some) {
                    *scale = ScaleDesc::PerAxis(keyed(&frames, &s, scale.per_axis(), frame));
                }
            }
            AnimationDesc::Turntable {
                frames,
                first_frame,
                axis,
                centre,
            } => {
                if let Some((q, _)) = turn(frames, first_frame, axis, frame) {
                    let c = Vec3::from(centre.unwrap_or(*translate));
                    *translate = (c + q * (Vec3::from(*translate) - c)).to_array();
                    *rotate = turned_angles(q, *rotate);
                }
            }
        },
        (ObjectDesc::Sphere { centre, .. }, AnimationDesc::Keyframes { keys }) => {
            let frames: Vec<i64> = keys.iter().map(|k| k.frame).collect();
            let c: Vec<_> = keys.iter().map(|k| k.centre).collect();
            *centre = keyed(&frames, &c, *centre, frame);
        }
        (ObjectDesc::Volume { translate, .. }, AnimationDesc::Keyframes { keys }) => {
            let frames: Vec<i64> = keys.iter().map(|k| k.frame).collect();
            let t: Vec<_> = keys.iter().map(|k| k.translate).collect();
            *translate = keyed(&frames, &t, *translate, frame);
        }
        // Refused by `check` (no turntable for a sphere or a volume; a plane has no animation).
        _ => {}
    }
}

fn pose_light(l: &mut LightDesc, frame: i64) {
    let Some(anim) = l.animation().cloned() else {
        return;
    };
    match anim {
        AnimationDesc::Keyframes { keys } => {
            let frames: Vec<i64> = keys.iter().map(|k| k.frame).collect();
            match l {
                LightDesc::Point { position, .. }
                | LightDesc::Sphere { position, .. }
                | LightDesc::Rect { position, .. } => {
                    let v: Vec<_> = keys.iter().map(|k| k.position).collect();
                    *position = keyed(&frames, &v, *position, frame);
                }
                LightDesc::Directional { direction, .. } => {
                    let v: Vec<_> = keys.iter().map(|k| k.direction).collect();
                    *direction = keyed(&frames, &v, *direction, frame);
                }
                LightDesc::Environment { rotation, .. } => {
                    let v: Vec<_> = keys.iter().map(|k| k.rotation.map(RotationDesc::to_array)).collect();
                    *rotation = RotationDesc::Euler(keyed(&frames, &v, rotation.to_array(), frame));
                }
            }
        }
        AnimationDesc::Turntable {
            frames,
            first_frame,
            axis,
            centre,
        } => {
            let Some((q, degrees)) = turn(frames, first_frame, axis, frame) else {
                return;
            };
            let c = Vec3::from(centre.unwrap_or([0.0; 3]));
            let about = |p: [f32; 3]| (c + q * (Vec3::from(p) - c)).to_array();
            match l {
                LightDesc::Point { position, .. } | LightDesc::Sphere { position, .. } => *position = about(*position),
                LightDesc::Rect {
                    position,
                    edge_u,
                    edge_v,
                    ..
                } => {
                    *position = about(*position);
                    *edge_u = (q * Vec3::from(*edge_u)).to_array();
                    *edge_v = (q * Vec3::from(*edge_v)).to_array();
                }
                LightDesc::Directional { direction, .. } => *direction = (q * Vec3::from(*direction)).to_array(),
                LightDesc::Environment { rotation, .. } => {
                    *rotation = match *rotation {
                        // About +Y exactly: the angle adds, so no round trip through a matrix.
                        RotationDesc::AboutUp(y) if axis == [0.0, 1.0, 0.0] => RotationDesc::AboutUp(y + degrees),
                        r => RotationDesc::Euler(turned_angles(q, r.to_array())),
                    }
                }
            }
        }
    }
}

pub(super) use super::object_animation_check::check;

#[cfg(test)]
#[path = "object_animation_tests.rs"]
mod tests;
