//! `[[objects]]`: each object's description (sphere, plane, mesh, volume) and the build of
//! the analytic ones; a mesh is built by `mesh_object.rs`, a volume by
//! `volume_object.rs`. World space, scene units.

use std::path::Path;

use glam::Vec3;
use serde::{Deserialize, Serialize};

use super::check::{coord3, direction, fail, length, BuildResult};
use super::desc::one;
use super::error::KeyPath;
use super::mesh_object::{build_mesh, MeshTransform};
use super::object_animation::ObjectAnimationDesc;
use super::texture_field::place_textures;
use super::Object;
use crate::geometry::plane::Plane;
use crate::geometry::sphere::Sphere;
use crate::geometry::{Shape, MAX_COORD};
use crate::medium::Medium;

/// A shape with a material.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum ObjectDesc {
    /// Analytic sphere.
    Sphere {
        /// Centre, world space.
        #[serde(default, alias = "center")]
        centre: [f32; 3],
        /// Radius, scene units, > 0.
        #[serde(default = "one")]
        radius: f32,
        /// The object's name (see [`object_names`]); default `objects[<i>]`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        name: Option<String>,
        /// `[objects.animation]`: how the object moves from frame to frame (see
        /// [`super::object_animation`]).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        animation: Option<ObjectAnimationDesc>,
        /// Name of an entry of `[materials]`.
        material: String,
    },
    /// Infinite plane (opaque materials only).
    Plane {
        /// A point on the plane.
        point: [f32; 3],
        /// Normal (normalised at load).
        normal: [f32; 3],
        /// The object's name (see [`object_names`]); default `objects[<i>]`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        name: Option<String>,
        /// Name of an entry of `[materials]`.
        material: String,
    },
    /// Triangle mesh from a Wavefront OBJ or Stanford PLY file.
    /// `world = T(translate) Rz Ry Rx S(scale) p`: scale first, then rotate about x, then y,
    /// then z, then translate.
    Mesh {
        /// OBJ file, or PLY file when it ends in `.ply`; a relative path resolves against the
        /// scene file's folder.
        path: String,
        /// Translation, world units; also the origin of the object's field space.
        #[serde(default)]
        translate: [f32; 3],
        /// Rotation about the x, y and z axes, degrees, applied in that order.
        #[serde(default)]
        rotate: [f32; 3],
        /// Scale: one number (uniform) or `[x, y, z]`, applied before the rotation, non-zero.
        #[serde(default)]
        scale: ScaleDesc,
        /// Shading normals: absent, the file's `vn` if it has them, else flat; `true`, the
        /// file's, else area-weighted vertex normals computed at load; `false`, always flat.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        smooth: Option<bool>,
        /// The object's name (see [`object_names`]); default `objects[<i>]`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        name: Option<String>,
        /// `[objects.animation]`: how the object moves from frame to frame (see
        /// [`super::object_animation`]).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        animation: Option<ObjectAnimationDesc>,
        /// Name of an entry of `[materials]`; a translucent one needs a closed mesh.
        material: String,
    },
    /// A grid medium on its own: an axis-aligned box around the support of the material's
    /// density grid (`type = "vdb"` or `"grid"`), with index of refraction 1 unless the
    /// material gives `eta`.
    Volume {
        /// World position of the grid's object-space origin, scene units.
        #[serde(default)]
        translate: [f32; 3],
        /// The object's name (see [`object_names`]); default `objects[<i>]`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        name: Option<String>,
        /// `[objects.animation]`: how the object moves from frame to frame (see
        /// [`super::object_animation`]).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        animation: Option<ObjectAnimationDesc>,
        /// Name of a translucent entry of `[materials]` with a grid density.
        material: String,
    },
}

impl ObjectDesc {
    /// The name the scene gives this object, if any.
    pub fn name(&self) -> Option<&str> {
        match self {
            ObjectDesc::Sphere { name, .. }
            | ObjectDesc::Plane { name, .. }
            | ObjectDesc::Mesh { name, .. }
            | ObjectDesc::Volume { name, .. } => name.as_deref(),
        }
    }

    /// The name, to be filled in (`translucent info` writes every object's).
    pub fn name_mut(&mut self) -> &mut Option<String> {
        match self {
            ObjectDesc::Sphere { name, .. }
            | ObjectDesc::Plane { name, .. }
            | ObjectDesc::Mesh { name, .. }
            | ObjectDesc::Volume { name, .. } => name,
        }
    }

    /// The object's animation, if any (a plane has none).
    pub fn animation(&self) -> Option<&ObjectAnimationDesc> {
        match self {
            ObjectDesc::Sphere { animation, .. }
            | ObjectDesc::Mesh { animation, .. }
            | ObjectDesc::Volume { animation, .. } => animation.as_ref(),
            ObjectDesc::Plane { .. } => None,
        }
    }

    /// The model file this object names, with its key (`path`), if any: what the fingerprint
    /// replaces by the file's content hash.
    pub fn file_mut(&mut self) -> Option<(&'static str, &mut String)> {
        match self {
            ObjectDesc::Mesh { path, .. } => Some(("path", path)),
            ObjectDesc::Sphere { .. } | ObjectDesc::Plane { .. } | ObjectDesc::Volume { .. } => None,
        }
    }
}

/// A uniform or per-axis scale factor.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum ScaleDesc {
    /// The same factor on every axis.
    Uniform(f32),
    /// One factor per axis.
    PerAxis([f32; 3]),
}

impl Default for ScaleDesc {
    fn default() -> Self {
        ScaleDesc::Uniform(1.0)
    }
}

impl ScaleDesc {
    /// The per-axis factors.
    pub fn per_axis(self) -> [f32; 3] {
        match self {
            ScaleDesc::Uniform(s) => [s; 3],
            ScaleDesc::PerAxis(v) => v,
        }
    }
}

/// Every object's name (its own or [`super::default_object_name`], `objects[<i>]`): what
/// Cryptomatte's object mattes hash, `info` and the cache files' provenance print. A given
/// name is non-empty, of letters, digits, `_`, `-`, `.`, `/` and `:` (no spaces, `;` or `=`,
/// which the header's object list separates entries with; no `[`, so it never takes another
/// object's default), and unique in the scene.
pub(super) fn object_names(objects: &[ObjectDesc]) -> BuildResult<Vec<String>> {
    let mut names: Vec<String> = Vec::new();
    for (i, o) in objects.iter().enumerate() {
        let p = super::check::root("objects").index(i).key("name");
        let name = match o.name() {
            Some(n) => {
                let allowed = |c: char| c.is_ascii_alphanumeric() || "_-./:".contains(c);
                if n.is_empty() || !n.chars().all(allowed) {
                    return fail(
                        p,
                        format!("must be letters, digits, '_', '-', '.', '/' or ':' (it names a Cryptomatte matte), got {n:?}"),
                    );
                }
                n.to_string()
            }
            None => super::default_object_name(i),
        };
        if let Some(j) = names.iter().position(|m| *m == name) {
            return fail(
                p,
                format!("{name:?} is also the name of objects[{j}]; object names must be unique"),
            );
        }
        names.push(name);
    }
    Ok(names)
}

/// The index of material `name` among `names`, or an error at `p.material` listing them.
pub(super) fn material_index(p: &KeyPath, name: &str, names: &[String]) -> BuildResult<usize> {
    names.iter().position(|n| n == name).ok_or_else(|| {
        let known = if names.is_empty() {
            "none are defined".to_string()
        } else {
            format!("defined: {}", names.join(", "))
        };
        (
            p.key("material"),
            format!("material \"{name}\" is not defined under [materials] ({known})"),
        )
    })
}

/// The sphere, plane or mesh object at key path `p`.
pub(super) fn build_object(
    p: &KeyPath,
    o: &ObjectDesc,
    media: &[Option<Medium>],
    names: &[String],
    base: &Path,
) -> BuildResult<Object> {
    Ok(match o {
        ObjectDesc::Sphere {
            centre,
            radius,
            material,
            ..
        } => {
            let centre = coord3(&p.key("centre"), *centre)?;
            let radius = length(&p.key("radius"), *radius)?;
            if (centre.abs() + Vec3::splat(radius)).max_element() > MAX_COORD {
                return fail(
                    p.key("radius"),
                    format!("the sphere must lie within ±{MAX_COORD:e} scene units on every axis (centre {centre}, radius {radius})"),
                );
            }
            let material = material_index(p, material, names)?;
            let shape = Shape::Sphere(Sphere { centre, radius });
            let mut medium = media[material].clone();
            if let Some(m) = medium.as_mut() {
                place_textures(p, m, &shape, &names[material])?;
            }
            Object::new(shape, material, medium)
        }
        ObjectDesc::Plane {
            point,
            normal,
            material,
            ..
        } => {
            let point = coord3(&p.key("point"), *point)?;
            let normal = direction(&p.key("normal"), *normal)?;
            let material = material_index(p, material, names)?;
            if media[material].is_some() {
                return fail(
                    p.key("material"),
                    "a plane is open and cannot hold a translucent medium; use a diffuse material",
                );
            }
            Object::new(Shape::Plane(Plane { point, normal }), material, None)
        }
        ObjectDesc::Mesh {
            path,
            translate,
            rotate,
            scale,
            smooth,
            material,
            ..
        } => {
            let material = material_index(p, material, names)?;
            let translucent = media[material].is_some();
            let transform = MeshTransform {
                translate: *translate,
                rotate: *rotate,
                scale: *scale,
            };
            let mesh = build_mesh(p, path, transform, *smooth, translucent, base)?;
            let shape = Shape::Mesh(mesh);
            let mut medium = media[material].clone();
            if let Some(m) = medium.as_mut() {
                place_textures(p, m, &shape, &names[material])?;
            }
            Object::new(shape, material, medium)
        }
        // `build` builds volumes itself (they may add a material).
        ObjectDesc::Volume { .. } => return fail(p.clone(), "a volume object must be built by build_volume"),
    })
}
