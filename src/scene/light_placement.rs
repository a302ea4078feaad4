//! Where area lights may stand: sphere and rectangle lights stay outside every translucent
//! object's world-space bounding box (the light connection reaches a medium through its
//! boundary, from outside), and a sphere light does not contain the camera. Checked on the
//! built [`Scene`], after [`super::light::build_light`]; errors name the `[[lights]]` entry.

use super::check::{fail, root, BuildResult};
use super::Scene;
use crate::light::Light;

/// Sphere lights stay clear of the camera (it would see the inside of an emitter, which
/// emits outward only) and of every translucent object's bounding box (the light connection
/// assumes light reaches a medium from outside it, through its boundary).
pub(super) fn check_sphere_lights(scene: &Scene) -> BuildResult<()> {
    for (i, l) in scene.lights.iter().enumerate() {
        let (centre, radius) = match *l {
            Light::Sphere { centre, radius, .. } => (centre, radius),
            // Rectangles: `check_rect_lights`; delta and environment lights have no surface.
            Light::Rect { .. } | Light::Point { .. } | Light::Directional { .. } | Light::Environment(_) => continue,
        };
        let p = root("lights").index(i);
        if (scene.camera.origin() - centre).length() <= radius {
            return fail(
                p.key("radius"),
                format!("the camera is inside or on sphere light {i}; the sphere must not contain the camera"),
            );
        }
        for (j, b) in translucent_bounds(scene) {
            if l.reaches_box(b.min, b.max) {
                return fail(
                    p.key("radius"),
                    format!(
                        "sphere light {i} (centre {:?}, radius {radius}) reaches the bounding box of translucent object {}; \
                         sphere lights must lie outside every translucent object",
                        centre.to_array(),
                        scene.object_label(j)
                    ),
                );
            }
        }
    }
    Ok(())
}

/// The world-space bounding boxes of the translucent objects, with their indices: what an
/// area light must stay out of (unbounded shapes, planes, hold no medium and are skipped).
fn translucent_bounds(scene: &Scene) -> impl Iterator<Item = (usize, crate::geometry::Aabb)> + '_ {
    scene.objects().iter().enumerate().filter_map(|(j, o)| {
        o.medium()?;
        let shape = o.shape();
        let b = shape
            .bounds()
            .or_else(|| shape.origin_bounds().map(|b| b.translated(shape.object_origin())))?;
        Some((j, b))
    })
}

/// Rectangle lights stay clear of every translucent object's bounding box, as sphere lights
/// do: the light connection reaches a medium through its boundary from outside, and a light
/// partly inside would light the medium without the boundary's Fresnel factor and be seen
/// (by a reference path hitting it from inside) as no other integrator sees it.
pub(super) fn check_rect_lights(scene: &Scene) -> BuildResult<()> {
    for (i, l) in scene.lights.iter().enumerate() {
        let rect = match l {
            Light::Rect { rect, .. } => rect,
            // Spheres: `check_sphere_lights`; delta and environment lights have no surface.
            Light::Sphere { .. } | Light::Point { .. } | Light::Directional { .. } | Light::Environment(_) => continue,
        };
        for (j, b) in translucent_bounds(scene) {
            if l.reaches_box(b.min, b.max) {
                return fail(
                    root("lights").index(i).key("position"),
                    format!(
                        "rectangle light {i} (centre {:?}) reaches the bounding box of translucent object {}; \
                         rectangle lights must lie outside every translucent object's bounding box",
                        rect.centre().to_array(),
                        scene.object_label(j)
                    ),
                );
            }
        }
    }
    Ok(())
}
