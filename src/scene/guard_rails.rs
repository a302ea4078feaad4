//! Guard rails: warnings, not errors, for values that load but lie far outside what the docs
//! call usual, each naming its key and the likely mistake (issue 31). Computed from the built
//! scene and its description, before any work, so `render` and `bake` print them before they
//! bake or render and `info` lists them.
//!
//! Each rail and its threshold:
//! - `camera.fov` below [`MIN_FOV_DEGREES`]: the field of view is in degrees, and a value
//!   such as 0.49 is radians by mistake (28 degrees) rendering a 0.49 degree close-up.
//! - A translucent object's optical size `tau = sigma_t_max L` (the largest channel's
//!   extinction at the density's upper bound, inverse scene units, times the object's smallest
//!   world extent `L`) below [`MIN_OPTICAL_SIZE`]: the object is less than 1.5 mean free paths
//!   across, so it renders as smoky glass, the look of a `preset_scale` or a coefficient 100
//!   times too small (the example scenes' `tau` run from 3.7 to 120, so each of them 100 times
//!   too thin is below 1.2), or above [`MAX_OPTICAL_SIZE`]: 10000 mean free paths across, an
//!   opaque plaster, the look of a `preset_scale` 1000 times too large (metres' 1000 in a
//!   scene in millimetres; 100 times for the densest examples), since a marble statue a metre
//!   tall in metres, the densest usual case, is about 2400. Volumes (`type = "volume"`) are media on their own,
//!   thin by nature (clouds), and are left out.
//! - A translucent mesh without shading normals (no `vn` in its file and `smooth` not given):
//!   drawn flat-shaded, its facets refract the light each its own way and sparkle; `smooth =
//!   true` computes vertex normals (`smooth = false` asks for facets and is not warned of).
//! - A light whose position (a point light's, a sphere's or a rectangle's centre) lies inside an
//!   opaque closed object: that object hides it from the whole scene.
//! - A dipole-lit object whose irradiance points sit more than
//!   [`crate::integrator::dipole_density::SPARSE_FACTOR`] times the derived spacing apart in
//!   reduced mean free paths (a `render.dipole_points` too small for the medium, or the
//!   derived count at its cap): the multiple layer shows the points as blotches (the error
//!   table in [`crate::integrator::dipole_density`]).
//! - A translucent object whose given view or shadow steps (`render.view_steps` or
//!   `view_step`, the shadow pair) are below
//!   [`crate::integrator::step_density::SPARSE_FRACTION`] of those derived from its optical
//!   depth over its largest extent (half of it for a shadow ray): the march is noisy, two to
//!   three times the derived count's error or more (the tables in
//!   [`crate::integrator::step_density`]).
//! - An object under `multiple_scattering = "cache"` whose cache voxel is more than
//!   [`crate::integrator::ms_cache::MAX_VOXEL_OPTICAL_DEPTH`] optical depths across: the cache
//!   cannot follow the fall of the indirect light below the boundary (the error measured in
//!   docs/multiple-scattering-cache.md), where a diffusion profile is the right tool.

use std::fmt;

use glam::Vec3;

use super::desc::SceneDesc;
use super::material::MaterialDesc;
use super::object::ObjectDesc;
use super::Scene;
use crate::geometry::Shape;
use crate::light::Light;

/// The smallest usual vertical field of view, degrees.
pub const MIN_FOV_DEGREES: f32 = 1.0;

/// The smallest usual optical size of a translucent object (see the module doc).
pub const MIN_OPTICAL_SIZE: f32 = 1.5;

/// The largest usual optical size of a translucent object (see the module doc).
pub const MAX_OPTICAL_SIZE: f32 = 1.0e4;

/// One warning: the key it is about and what is likely wrong.
#[derive(Clone, Debug, PartialEq)]
pub struct GuardRail {
    /// The key path in the scene file (`camera.fov`, `materials.marble.preset_scale`, ...).
    pub key: String,
    /// What the value does and the likely mistake.
    pub message: String,
}

impl fmt::Display for GuardRail {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.key, self.message)
    }
}

/// The guard rails `scene`, built from `desc`, sets off, in the order of the module doc.
pub fn guard_rails(desc: &SceneDesc, scene: &Scene) -> Vec<GuardRail> {
    let mut out = Vec::new();
    let fov = desc.camera.fov;
    if fov < MIN_FOV_DEGREES {
        out.push(GuardRail {
            key: "camera.fov".into(),
            message: format!(
                "{fov} is a close-up through a {fov} degree field of view; fov is in degrees (were {fov} radians, {:.1} degrees, meant?)",
                fov.to_degrees()
            ),
        });
    }
    for (i, obj) in scene.objects().iter().enumerate() {
        let (Some(tau), Some(b)) = (optical_size(obj), obj.shape().bounds()) else {
            continue;
        };
        let size = (b.max - b.min).min_element();
        let name = &scene.material_names[obj.material()];
        let key = coefficient_key(desc, name);
        if tau < MIN_OPTICAL_SIZE {
            out.push(GuardRail {
                key,
                message: format!(
                    "{} is {size:.3} units across but its mean free path is {:.3} units ({tau:.3} mean free paths across): \
                     it renders as smoky glass; is the value 100x too small (preset_scale is millimetres per scene unit: 10 for centimetres, 1000 for metres)?",
                    scene.object_label(i),
                    size / tau.max(f32::MIN_POSITIVE)
                ),
            });
        } else if tau > MAX_OPTICAL_SIZE {
            out.push(GuardRail {
                key,
                message: format!(
                    "{} is {size:.3} units across, {tau:.0} mean free paths: it renders as an opaque plaster; \
                     is the value 100x or 1000x too large (preset_scale is millimetres per scene unit: 10 for centimetres, 1000 for metres)?",
                    scene.object_label(i)
                ),
            });
        }
        if let (Shape::Mesh(mesh), Some(ObjectDesc::Mesh { smooth: None, .. })) = (obj.shape(), desc.objects.get(i)) {
            if !mesh.has_shading_normals() {
                out.push(GuardRail {
                    key: format!("objects[{i}].smooth"),
                    message: "the translucent mesh has no normals (no vn in its file) and is drawn flat-shaded: \
                              its facets refract light each their own way and sparkle; set smooth = true for vertex normals \
                              (smooth = false keeps the facets without this warning)"
                        .into(),
                });
            }
        }
    }
    for (i, obj) in scene.objects().iter().enumerate() {
        use crate::integrator::ms_cache::{coarse_advice, voxel_optical_depth, MAX_VOXEL_OPTICAL_DEPTH};
        let Some(m) = obj
            .medium()
            .filter(|m| m.multiple() == crate::medium::MultipleScattering::Cache)
        else {
            continue;
        };
        let res = scene.settings.ms_cache.resolution;
        let depth = voxel_optical_depth(m, crate::prepare::light_cache::voxel_size(res, obj.shape()));
        if depth > MAX_VOXEL_OPTICAL_DEPTH {
            let name = &scene.material_names[obj.material()];
            out.push(GuardRail {
                key: format!("materials.{name}.multiple_scattering"),
                message: format!(
                    "objects[{i}]'s multiple-scattering cache: {}",
                    coarse_advice(
                        depth,
                        res,
                        matches!(desc.objects.get(i), Some(ObjectDesc::Volume { .. }))
                    )
                ),
            });
        }
    }
    for i in 0..scene.objects().len() {
        use crate::integrator::dipole_density::{point_density, AUTO_MAX_POINTS, SPARSE_FACTOR};
        let Some(d) = point_density(scene, i).filter(|d| d.is_sparse()) else {
            continue;
        };
        let why = if d.auto {
            format!("the most render.dipole_points derives ({AUTO_MAX_POINTS})")
        } else {
            format!("{} points", d.points)
        };
        out.push(GuardRail {
            key: "render.dipole_points".into(),
            message: format!(
                "{}'s irradiance points ({why}) sit {:.2} reduced mean free paths apart (z_r = {:.4}), above {} z_r on this shape: \
                 the multiple layer shows them as blotches; give about {} points, or leave render.dipole_points out to derive them",
                scene.object_label(i),
                d.spacing_in_z_r(),
                d.z_r,
                SPARSE_FACTOR * d.auto_spacing,
                crate::info::thousands(crate::integrator::dipole_density::auto_points(
                    d.spacing * d.spacing * d.points as f32,
                    d.z_r,
                    d.auto_spacing
                ) as u64)
            ),
        });
    }
    for i in 0..scene.objects().len() {
        use crate::integrator::step_density::{step_density, SPARSE_FRACTION};
        let Some(d) = step_density(scene, i) else { continue };
        for (sparse, key, n, auto) in [
            (d.view_is_sparse(), "view", d.view, d.view_auto),
            (d.shadow_is_sparse(), "shadow", d.shadow, d.shadow_auto),
        ] {
            if sparse {
                out.push(GuardRail {
                    key: format!("render.{key}_steps"),
                    message: format!(
                        "{} takes {n} {key} steps over its {:.3} units, below {SPARSE_FRACTION} of the {auto} its optical depth needs: \
                         the march is noisy; give about {auto}, or leave render.{key}_steps and render.{key}_step out to derive them",
                        scene.object_label(i),
                        if key == "view" { d.chord } else { 0.5 * d.chord },
                    ),
                });
            }
        }
    }
    for (l, light) in scene.lights.iter().enumerate() {
        let Some((p, key)) = light_position(light) else {
            continue;
        };
        let inside = scene
            .objects()
            .iter()
            .position(|o| o.medium().is_none() && o.shape().is_closed() && o.shape().contains(p));
        if let Some(i) = inside {
            out.push(GuardRail {
                key: format!("lights[{l}].{key}"),
                message: format!(
                    "the light at {p} is inside {}, an opaque closed object: it lights nothing outside it (a sign or unit mistake in the position?)",
                    scene.object_label(i)
                ),
            });
        }
    }
    out
}

/// The optical size `tau` of a translucent object that is not a volume (see the module doc);
/// `None` for opaque objects, volumes and unbounded shapes.
pub fn optical_size(obj: &super::Object) -> Option<f32> {
    let m = obj.medium()?;
    let b = obj.shape().bounds()?;
    if matches!(obj.shape(), Shape::Cuboid(_)) {
        return None;
    }
    Some(m.sigma_t().max_element() * m.density_bound() * (b.max - b.min).min_element())
}

/// The key that gives material `name`'s coefficients: `preset_scale`, `mean_free_path`,
/// `sigma_t` or `sigma_s`, as the material gives them.
fn coefficient_key(desc: &SceneDesc, name: &str) -> String {
    let which = match desc.materials.get(name) {
        Some(MaterialDesc::Translucent(t)) if t.preset.is_some() => "preset_scale",
        Some(MaterialDesc::Translucent(t)) if t.mean_free_path.is_some() => "mean_free_path",
        Some(MaterialDesc::Translucent(t)) if t.sigma_t.is_some() => "sigma_t",
        _ => "sigma_s",
    };
    format!("materials.{name}.{which}")
}

/// A light's position and the key that gives it; `None` for lights at infinity.
fn light_position(light: &Light) -> Option<(Vec3, &'static str)> {
    match light {
        Light::Point { position, .. } => Some((*position, "position")),
        Light::Sphere { centre, .. } => Some((*centre, "centre")),
        Light::Rect { rect, .. } => Some((rect.centre(), "position")),
        Light::Directional { .. } | Light::Environment(_) => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::parse_scene;

    const CAMERA: &str = "[camera]\nposition = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\nresolution = [8, 8]\n";
    const LIGHT: &str = "[[lights]]\ntype = \"point\"\nposition = [2.0, 3.0, 3.0]\nintensity = [20.0, 20.0, 20.0]\n";

    fn rails(dir: &std::path::Path, src: &str) -> Vec<GuardRail> {
        let file = dir.join("s.toml");
        let loaded = parse_scene(&file.display().to_string(), src).unwrap_or_else(|e| panic!("{e}"));
        guard_rails(&loaded.desc, &loaded.scene)
    }

    fn keys(r: &[GuardRail]) -> Vec<&str> {
        r.iter().map(|g| g.key.as_str()).collect()
    }

    fn sphere_of(material: &str) -> String {
        format!("{LIGHT}[materials.m]\n{material}\n[[objects]]\ntype = \"sphere\"\nradius = 1.0\nmaterial = \"m\"\n")
    }

    #[test]
    fn a_cache_too_coarse_for_its_medium_is_warned_of() {
        let dir = tempfile::tempdir().unwrap();
        let body = |render: &str| {
            format!(
                "{CAMERA}[render]\n{render}\n{}",
                sphere_of(
                    "type = \"translucent\"\nsigma_s = [3.6, 3.6, 3.6]\nsigma_a = [0.4, 0.4, 0.4]\nmultiple_scattering = \"cache\""
                )
            )
        };
        // Extinction 4 over a sphere 2 across: 0.5 optical depths per voxel at 16, 2 at 4.
        assert!(rails(dir.path(), &body("ms_cache_resolution = 16")).is_empty());
        let r = rails(dir.path(), &body("ms_cache_resolution = 4"));
        assert_eq!(keys(&r), ["materials.m.multiple_scattering"]);
        assert!(
            r[0].message.contains("2.000 optical depths")
                && r[0].message.contains("to 16 or more")
                && r[0].message.contains("dipole"),
            "{}",
            r[0]
        );
    }

    #[test]
    fn a_fov_in_radians_is_warned_of() {
        let dir = tempfile::tempdir().unwrap();
        let body = sphere_of("type = \"diffuse\"\nalbedo = [0.5, 0.5, 0.5]");
        let r = rails(dir.path(), &format!("{CAMERA}fov = 0.49\n{body}"));
        assert_eq!(keys(&r), ["camera.fov"]);
        assert!(r[0].message.contains("28.1 degrees"), "{}", r[0]);
        assert!(rails(dir.path(), &format!("{CAMERA}fov = 30.0\n{body}")).is_empty());
    }

    /// Marble at 10 mm per unit (a 2 cm ball, optical size 60) is usual; at 0.1 (100x too
    /// small) the ball is 0.6 mean free paths across, and at 10000 (1000x too large: metres'
    /// scale in a scene in centimetres) 60000.
    #[test]
    fn a_preset_scale_100x_wrong_is_warned_of() {
        let dir = tempfile::tempdir().unwrap();
        let marble = |scale: f32| {
            rails(
                dir.path(),
                &format!(
                    "{CAMERA}{}",
                    sphere_of(&format!(
                        "type = \"translucent\"\npreset = \"marble\"\npreset_scale = {scale:?}\nmultiple_scattering = \"dipole\""
                    ))
                ),
            )
        };
        assert!(marble(10.0).is_empty(), "{:?}", marble(10.0));
        let thin = marble(0.1);
        assert_eq!(keys(&thin), ["materials.m.preset_scale"]);
        assert!(thin[0].message.contains("smoky glass"), "{}", thin[0]);
        let dense = marble(10_000.0);
        // A reduced mean free path of 3e-5 units: the derived irradiance points, at their cap,
        // are far too sparse, which the dipole's rail says too.
        assert_eq!(keys(&dense), ["materials.m.preset_scale", "render.dipole_points"]);
        assert!(dense[0].message.contains("plaster"), "{}", dense[0]);
        assert!(dense[1].message.contains("blotches"), "{}", dense[1]);
        // Coefficients given directly name their own key.
        let coeffs = rails(
            dir.path(),
            &format!(
                "{CAMERA}{}",
                sphere_of("type = \"translucent\"\nsigma_s = [0.02, 0.02, 0.02]\nsigma_a = [0.01, 0.01, 0.01]")
            ),
        );
        assert_eq!(keys(&coeffs), ["materials.m.sigma_s"]);
    }

    #[test]
    fn a_translucent_mesh_without_normals_is_warned_of() {
        let dir = tempfile::tempdir().unwrap();
        // A closed tetrahedron without `vn`.
        std::fs::write(
            dir.path().join("t.obj"),
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n",
        )
        .unwrap();
        let mesh = |smooth: &str, material: &str| {
            rails(
                dir.path(),
                &format!(
                    "{CAMERA}{LIGHT}[materials.m]\n{material}\n[[objects]]\ntype = \"mesh\"\npath = \"t.obj\"\n{smooth}material = \"m\"\n"
                ),
            )
        };
        let wax = "type = \"translucent\"\nsigma_s = [2.0, 2.0, 2.0]\nsigma_a = [0.1, 0.1, 0.1]";
        let r = mesh("", wax);
        assert_eq!(keys(&r), ["objects[0].smooth"]);
        assert!(r[0].message.contains("flat-shaded"), "{}", r[0]);
        assert!(mesh("smooth = true\n", wax).is_empty());
        assert!(mesh("smooth = false\n", wax).is_empty());
        assert!(mesh("", "type = \"diffuse\"\nalbedo = [0.5, 0.5, 0.5]").is_empty());
    }

    #[test]
    fn a_light_inside_an_opaque_object_is_warned_of() {
        let dir = tempfile::tempdir().unwrap();
        let scene = |at: &str| {
            format!(
                "{CAMERA}[[lights]]\ntype = \"point\"\nposition = {at}\nintensity = [20.0, 20.0, 20.0]\n\n\
                 [materials.m]\ntype = \"diffuse\"\nalbedo = [0.5, 0.5, 0.5]\n\n\
                 [[objects]]\ntype = \"sphere\"\nradius = 1.0\nmaterial = \"m\"\n"
            )
        };
        let r = rails(dir.path(), &scene("[0.2, 0.3, 0.0]"));
        assert_eq!(keys(&r), ["lights[0].position"]);
        assert!(r[0].message.contains("inside objects[0]"), "{}", r[0]);
        assert!(rails(dir.path(), &scene("[2.0, 3.0, 3.0]")).is_empty());
    }
}
