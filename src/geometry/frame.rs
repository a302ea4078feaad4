//! The object space an object's density and colour fields live in, and the map to it from
//! world space (scene units in both).
//!
//! A field follows its object's whole transform (issue 16): a mesh's fields are evaluated at
//! the model-file point `object = (T Rz Ry Rx S)^-1 world` ([`super::obj::Transform`]), so
//! rotating or scaling the object rotates or scales its density and colour with it, and a
//! cache baked in object space stays valid when only the placement changes. Spheres, planes
//! and volumes have only a position (`centre`, `point`, `translate`): their object space is
//! world space moved there, and so is a mesh's when it is neither rotated nor scaled; that
//! case keeps the plain subtraction `world - origin`, so its values are bit for bit those of
//! before.
//!
//! Lengths stay world lengths: a march takes world step lengths along the object-space
//! image of its direction ([`FieldFrame::vector`], not unit under a scale), so optical depths
//! are in the world's units as the coefficients are.

use glam::{Affine3A, Vec3};

use super::aabb::Aabb;
use super::obj::Transform;

/// How world points map into an object's field space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FieldFrame {
    /// Object space is world space moved to this origin: `object = world - origin`.
    Translate(Vec3),
    /// Object space is the model's own (rotated and/or scaled).
    Affine {
        /// The inverse of the object's transform.
        object_from_world: Affine3A,
        /// The object's transform, `T Rz Ry Rx S`.
        world_from_object: Affine3A,
    },
}

impl FieldFrame {
    /// The frame of a mesh placed by `t`: a translation when `t` neither rotates nor scales.
    pub fn of_transform(t: &Transform) -> Self {
        if t.rotate_deg == Vec3::ZERO && t.scale == Vec3::ONE {
            return FieldFrame::Translate(t.translate);
        }
        let world_from_object = t.world_from_object();
        FieldFrame::Affine {
            object_from_world: world_from_object.inverse(),
            world_from_object,
        }
    }

    /// The object-space point of world point `p`.
    #[inline(always)]
    pub fn point(&self, p: Vec3) -> Vec3 {
        match self {
            FieldFrame::Translate(o) => p - *o,
            FieldFrame::Affine { object_from_world, .. } => object_from_world.transform_point3(p),
        }
    }

    /// The object-space image of world vector `v` (not renormalised).
    #[inline(always)]
    pub fn vector(&self, v: Vec3) -> Vec3 {
        match self {
            FieldFrame::Translate(_) => v,
            FieldFrame::Affine { object_from_world, .. } => object_from_world.transform_vector3(v),
        }
    }

    /// The world point of object-space point `p`.
    #[inline]
    pub fn world_point(&self, p: Vec3) -> Vec3 {
        match self {
            FieldFrame::Translate(o) => p + *o,
            FieldFrame::Affine { world_from_object, .. } => world_from_object.transform_point3(p),
        }
    }

    /// The world-space box around object-space box `b` (exact for a translation, the box
    /// around its eight mapped corners otherwise).
    pub fn world_box(&self, b: &Aabb) -> Aabb {
        match self {
            FieldFrame::Translate(o) => b.translated(*o),
            FieldFrame::Affine { world_from_object, .. } => box_of(b, |p| world_from_object.transform_point3(p)),
        }
    }

    /// The object-space box around world-space box `b`.
    pub fn object_box(&self, b: &Aabb) -> Aabb {
        match self {
            FieldFrame::Translate(o) => b.translated(-*o),
            FieldFrame::Affine { object_from_world, .. } => box_of(b, |p| object_from_world.transform_point3(p)),
        }
    }

    /// The world position of the object-space origin.
    pub fn origin(&self) -> Vec3 {
        self.world_point(Vec3::ZERO)
    }

    /// The linear part of the world-from-object map as text for cache keys, `None` for a
    /// translation (keys of unrotated, unscaled objects are what they were).
    pub fn linear_key(&self) -> Option<String> {
        match self {
            FieldFrame::Translate(_) => None,
            FieldFrame::Affine { world_from_object, .. } => {
                Some(format!("{:?}", world_from_object.matrix3.to_cols_array()))
            }
        }
    }
}

/// The box around the images of `b`'s eight corners under `f`.
fn box_of(b: &Aabb, f: impl Fn(Vec3) -> Vec3) -> Aabb {
    let mut lo = Vec3::splat(f32::INFINITY);
    let mut hi = Vec3::splat(f32::NEG_INFINITY);
    for k in 0..8 {
        let c = Vec3::new(
            if k & 1 == 0 { b.min.x } else { b.max.x },
            if k & 2 == 0 { b.min.y } else { b.max.y },
            if k & 4 == 0 { b.min.z } else { b.max.z },
        );
        let p = f(c);
        lo = lo.min(p);
        hi = hi.max(p);
    }
    Aabb::new(lo, hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_translation_is_a_subtraction_and_an_affine_frame_inverts_the_transform() {
        let t = Transform {
            translate: Vec3::new(1.0, 2.0, 3.0),
            ..Default::default()
        };
        let f = FieldFrame::of_transform(&t);
        let p = Vec3::new(0.3, -0.7, 2.9);
        assert_eq!(f.point(p), p - t.translate);
        assert_eq!(f.vector(p), p);
        let t = Transform {
            translate: Vec3::new(1.0, 2.0, 3.0),
            rotate_deg: Vec3::new(10.0, 0.0, 90.0),
            scale: Vec3::new(2.0, 1.0, 0.5),
        };
        let f = FieldFrame::of_transform(&t);
        let q = Vec3::new(0.25, -0.5, 0.75);
        let w = t.world_from_object().transform_point3(q);
        assert!((f.point(w) - q).length() < 1e-5);
        assert!((f.world_point(q) - w).length() < 1e-5);
        // A world step of a line maps to the object step of the same line.
        let d = Vec3::new(0.0, 0.6, 0.8);
        assert!((f.point(w + d * 0.3) - (f.point(w) + f.vector(d) * 0.3)).length() < 1e-5);
        let b = Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0));
        let wb = f.world_box(&b);
        assert!(wb.contains(w) && f.object_box(&wb).contains(q));
        assert!(f.linear_key().is_some() && FieldFrame::Translate(Vec3::ONE).linear_key().is_none());
    }
}
