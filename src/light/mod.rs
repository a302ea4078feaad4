//! Light sources: the closed set, sampled from a shading point. World space.
//!
//! Point lights give radiant intensity `I` in W/sr per channel; the irradiance on a surface
//! facing the light at distance `r` is `I / r^2`. Directional lights give the irradiance `E`
//! on a surface facing them. Both are delta lights: [`Light::sample`] returns the direction to
//! the light and the irradiance it delivers perpendicular to that direction.
//!
//! Sphere lights ([`sphere`]) and rectangle lights ([`rect`]) are area lights:
//! [`Light::sample`] takes a 2D sample `u` (table row `Dim::LightPosition`) and returns one
//! direction toward the light with the radiance-over-pdf estimate `L / p(wi)` in place of the
//! irradiance, so a caller that forms `irradiance * f(wi) * cos` (or `* phase`) estimates
//! `∫ L f cos dω` without bias. Delta lights ignore `u` and callers draw it only for area
//! lights ([`Light::is_delta`]).
//!
//! The environment light ([`environment`]) is the radiance of infinitely far surroundings, a
//! constant or a lat-long map importance sampled by its luminance ([`distribution2d`]): it
//! samples like an area light, with `dist = f32::INFINITY` (shadow rays run to infinity, as
//! for directional lights). [`Light::hit`] finds it along any ray, at infinity; camera rays
//! that leave the scene see it as the background ([`background`]).
//!
//! A variant answers for itself (pbrt-v4's `Light::Bounds`, Mitsuba's `bbox`/`to_string`):
//! where equiangular sampling aims ([`Light::equiangular_centre`]), whether it reaches a box
//! ([`Light::reaches_box`]), its light-cache key ([`Light::add_to_key`]) and what `info`
//! prints of it ([`Light::info`]), each an exhaustive `match`, so a new kind is a compile
//! error at every answer it must give. Its description and build are `scene/light.rs`.

pub mod distribution2d;
pub mod environment;
pub mod rect;
pub mod sphere;

use std::sync::Arc;

use glam::{Vec2, Vec3};

pub use environment::Environment;

use crate::field::grid::CacheKey;
use crate::spectrum::Rgb;

/// A light source.
#[derive(Clone, Debug)]
pub enum Light {
    /// Isotropic point light.
    Point {
        /// Position, world space.
        position: Vec3,
        /// Radiant intensity, W/sr.
        intensity: Rgb,
    },
    /// Light from infinitely far away.
    Directional {
        /// Unit direction from the scene toward the light (the opposite of its travel).
        to_light: Vec3,
        /// Irradiance on a surface facing the light.
        irradiance: Rgb,
    },
    /// A sphere emitting uniform radiance outward from its surface ([`sphere`]).
    Sphere {
        /// Centre, world space.
        centre: Vec3,
        /// Radius, scene units (> 0).
        radius: f32,
        /// Emitted radiance, W/(sr scene unit^2).
        radiance: Rgb,
    },
    /// A rectangle emitting uniform radiance from one or both sides ([`rect`]).
    Rect {
        /// Placement, edges and sides.
        rect: rect::Rect,
        /// Emitted radiance, W/(sr scene unit^2).
        radiance: Rgb,
    },
    /// Radiance from infinitely far away by direction: a constant or a lat-long map
    /// ([`environment`]). At most one per scene.
    Environment(Arc<Environment>),
}

/// What a light delivers to a point.
#[derive(Clone, Copy, Debug)]
pub struct LightSample {
    /// Unit direction from the point toward the light.
    pub wi: Vec3,
    /// Distance to the light (infinite for directional and environment lights); for a sphere light, to the
    /// sampled point on its surface (shadow rays stop there).
    pub dist: f32,
    /// Irradiance perpendicular to `wi`, before any occlusion or attenuation; for an area
    /// light its one-sample estimate `L / p(wi)` (solid-angle pdf).
    pub irradiance: Rgb,
}

impl Light {
    /// Whether the light is a delta light (point, directional): its sample ignores `u`.
    #[inline]
    pub fn is_delta(&self) -> bool {
        match self {
            Light::Point { .. } | Light::Directional { .. } => true,
            Light::Sphere { .. } | Light::Rect { .. } | Light::Environment(_) => false,
        }
    }

    /// The light as seen from `p`, with 2D sample `u` for area lights. `None` when `p` is at
    /// a point light's position, inside a sphere light, or sees no emitting side of a
    /// rectangle light (behind a one-sided one, or in its plane).
    #[inline]
    pub fn sample(&self, p: Vec3, u: Vec2) -> Option<LightSample> {
        match *self {
            Light::Point { position, intensity } => {
                let v = position - p;
                let d2 = v.length_squared();
                if d2 <= 1e-12 {
                    return None;
                }
                // One division for the direction and the inverse square (a light sample is
                // taken per light per view step; six divisions were a tenth of a light-cached
                // shaded point).
                let dist = d2.sqrt();
                let inv = 1.0 / dist;
                Some(LightSample {
                    wi: v * inv,
                    dist,
                    irradiance: intensity * (inv * inv),
                })
            }
            Light::Directional { to_light, irradiance } => Some(LightSample {
                wi: to_light,
                dist: f32::INFINITY,
                irradiance,
            }),
            Light::Sphere {
                centre,
                radius,
                radiance,
            } => {
                let s = sphere::sample(centre, radius, p, u)?;
                Some(LightSample {
                    wi: s.wi,
                    dist: s.dist,
                    irradiance: radiance * s.solid_angle,
                })
            }
            Light::Rect { ref rect, radiance } => {
                let s = rect.sample(p, u)?;
                Some(LightSample {
                    wi: s.wi,
                    dist: s.dist,
                    irradiance: radiance / s.pdf,
                })
            }
            Light::Environment(ref env) => {
                let s = env.sample(u)?;
                Some(LightSample {
                    wi: s.wi,
                    dist: f32::INFINITY,
                    irradiance: s.radiance / s.pdf,
                })
            }
        }
    }

    /// The solid-angle pdf of [`Light::sample`] from `p` for direction `wi` (unit): uniform
    /// over a sphere light's cone (`wi` is taken to point into it, as every caller's does: a
    /// sampled or hit direction; 0 for points inside the sphere), the map's density for an
    /// environment, 0 for delta lights. Rectangle lights: 0 where `wi` misses.
    pub fn pdf(&self, p: Vec3, wi: Vec3) -> f32 {
        match *self {
            Light::Sphere { centre, radius, .. } => {
                let a = sphere::solid_angle(centre, radius, p);
                if a > 0.0 {
                    1.0 / a
                } else {
                    0.0
                }
            }
            Light::Rect { ref rect, .. } => rect.pdf(p, wi),
            Light::Environment(ref env) => env.pdf(wi),
            Light::Point { .. } | Light::Directional { .. } => 0.0,
        }
    }

    /// Where the ray (`o`, unit `d`) meets the emitting surface and the radiance it sees
    /// there, for area lights: `(t, L)`; every ray meets the environment, at `t = infinity`.
    pub fn hit(&self, o: Vec3, d: Vec3) -> Option<(f32, Rgb)> {
        match *self {
            Light::Sphere {
                centre,
                radius,
                radiance,
            } => sphere::intersect(centre, radius, o, d).map(|t| (t, radiance)),
            Light::Rect { ref rect, radiance } => rect.intersect(o, d).map(|t| (t, radiance)),
            Light::Environment(ref env) => Some((f32::INFINITY, env.radiance(d))),
            Light::Point { .. } | Light::Directional { .. } => None,
        }
    }

    /// The cosine factor of the light's emission at its surface point `y` toward unit `w`
    /// (pointing away from the light): `n_y . w` for a sphere, `|n . w|` for a two-sided
    /// rectangle and `n . w` for a one-sided one, 0 where that side does not emit; 1 for
    /// delta and environment lights. The exact light connection
    /// ([`crate::integrator::light_connection`]) rescales a straight sample by the ratio of
    /// two of these.
    pub fn emitted_cos(&self, y: Vec3, w: Vec3) -> f32 {
        match *self {
            Light::Sphere { centre, .. } => (y - centre).normalize_or_zero().dot(w).max(0.0),
            Light::Rect { ref rect, .. } => {
                let c = rect.normal().dot(w);
                if rect.two_sided() {
                    c.abs()
                } else {
                    c.max(0.0)
                }
            }
            Light::Point { .. } | Light::Directional { .. } | Light::Environment(_) => 1.0,
        }
    }

    /// The area-measure pdf with which [`Light::sample`] from `p` picks the light's surface
    /// point `y` (sphere and rectangle lights): the solid-angle pdf times `cos_y / r^2`, 0
    /// where `p` does not see `y` from the emitting side (the back of a sphere light). 0 for
    /// delta and environment lights.
    pub fn pdf_area(&self, p: Vec3, y: Vec3) -> f32 {
        let v = y - p;
        let r2 = v.length_squared();
        if r2.is_nan() || r2 <= 0.0 || self.is_delta() || self.environment().is_some() {
            return 0.0;
        }
        let wi = v / r2.sqrt();
        let cos = self.emitted_cos(y, -wi);
        if cos <= 0.0 {
            return 0.0;
        }
        self.pdf(p, wi) * cos / r2
    }

    /// The environment, if this is the environment light.
    pub fn environment(&self) -> Option<&Environment> {
        match self {
            Light::Environment(env) => Some(env),
            Light::Point { .. } | Light::Directional { .. } | Light::Sphere { .. } | Light::Rect { .. } => None,
        }
    }

    /// The point that equiangular sampling of a view segment aims at for this light (see
    /// `integrator::equiangular`): a point light's position, a sphere's or a rectangle's
    /// centre (any distance pdf keeps the MIS unbiased); `None` for lights at infinity.
    pub fn equiangular_centre(&self) -> Option<Vec3> {
        match *self {
            Light::Point { position, .. } => Some(position),
            Light::Sphere { centre, .. } => Some(centre),
            Light::Rect { ref rect, .. } => Some(rect.centre()),
            Light::Directional { .. } | Light::Environment(_) => None,
        }
    }

    /// Whether the emitting surface reaches into the axis-aligned box `[min, max]` (world
    /// space): what keeps area lights outside every translucent object. Delta and environment
    /// lights have no surface: false.
    pub fn reaches_box(&self, min: Vec3, max: Vec3) -> bool {
        match *self {
            Light::Sphere { centre, radius, .. } => (centre.clamp(min, max) - centre).length() < radius,
            Light::Rect { ref rect, .. } => rect.overlaps_box(min, max),
            Light::Point { .. } | Light::Directional { .. } | Light::Environment(_) => false,
        }
    }

    /// Adds what a light cache over this light depends on of it to the cache key `k`: its
    /// type and placement (the emission scales a cached value and is not in the key), for an
    /// environment the content hash of its map (texels after scale, size, rotation) or its
    /// constant radiance, since a cache over it would hold direction-dependent light.
    pub fn add_to_key(&self, k: &mut CacheKey) {
        match self {
            Light::Point { position, .. } => k.set("light.type", "point").set("light.position", position.to_array()),
            Light::Directional { to_light, .. } => k
                .set("light.type", "directional")
                .set("light.to_light", to_light.to_array()),
            Light::Sphere { centre, radius, .. } => k
                .set("light.type", "sphere")
                .set("light.position", centre.to_array())
                .set("light.radius", *radius),
            Light::Rect { rect, .. } => k
                .set("light.type", "rect")
                .set("light.position", rect.centre().to_array())
                .set("light.edge_u", rect.edge_u().to_array())
                .set("light.edge_v", rect.edge_v().to_array())
                .set("light.two_sided", rect.two_sided()),
            Light::Environment(env) => k
                .set("light.type", "environment")
                .set("light.content", format!("{:016x}", env.content_hash())),
        };
    }

    /// What `translucent info` prints of the light beyond its description, if anything: for a
    /// rectangle, its normal (the emitting side), area, sides, radiance (derived where the
    /// file gives `power`) and power.
    pub fn info(&self) -> Option<String> {
        match self {
            Light::Rect { rect, radiance } => {
                let n = rect.normal();
                let sides = if rect.two_sided() { 2.0 } else { 1.0 };
                let power = *radiance * (sides * std::f32::consts::PI * rect.area());
                Some(format!(
                    "rectangle, normal [{:.4}, {:.4}, {:.4}] (edge_u x edge_v), area {} square units, {}, \
                     radiance [{:.6}, {:.6}, {:.6}] W/(sr unit^2), power [{:.4}, {:.4}, {:.4}] W",
                    n.x,
                    n.y,
                    n.z,
                    rect.area(),
                    if rect.two_sided() { "two-sided" } else { "one-sided" },
                    radiance.x,
                    radiance.y,
                    radiance.z,
                    power.x,
                    power.y,
                    power.z
                ))
            }
            Light::Point { .. } | Light::Directional { .. } | Light::Sphere { .. } | Light::Environment(_) => None,
        }
    }
}

/// The radiance a ray of unit direction `d` that leaves the scene sees: the environment
/// light's, where `lights` has one, else `fallback` (`[render] background`, which a scene
/// with an environment light may not set).
#[inline]
pub fn background(lights: &[Light], fallback: Rgb, d: Vec3) -> Rgb {
    match lights.iter().find_map(Light::environment) {
        Some(env) => env.radiance(d),
        None => fallback,
    }
}

/// The nearest emitting surface of `lights` along the ray (`o`, unit `d`) before `t_max`:
/// `(light index, t, radiance)`. The environment, at infinity, is never before `t_max` (a ray
/// that leaves the scene sees it through [`background`]).
pub fn nearest_emitter(lights: &[Light], o: Vec3, d: Vec3, t_max: f32) -> Option<(usize, f32, Rgb)> {
    let mut best: Option<(usize, f32, Rgb)> = None;
    for (i, l) in lights.iter().enumerate() {
        if let Some((t, radiance)) = l.hit(o, d) {
            if t < t_max && best.is_none_or(|b| t < b.1) {
                best = Some((i, t, radiance));
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each light answers where equiangular sampling aims, whether it reaches a box, and its
    /// cache key, itself: every kind a different key, the lights at infinity no centre.
    #[test]
    fn each_light_answers_its_centre_its_reach_and_its_key() {
        let rect = rect::Rect::new(Vec3::new(0.0, 3.0, 0.0), Vec3::X, Vec3::Z, false).unwrap();
        let lights = [
            Light::Point {
                position: Vec3::new(0.0, 0.0, 4.0),
                intensity: Rgb::ONE,
            },
            Light::Directional {
                to_light: Vec3::Y,
                irradiance: Rgb::ONE,
            },
            Light::Sphere {
                centre: Vec3::new(2.0, 0.0, 0.0),
                radius: 0.5,
                radiance: Rgb::ONE,
            },
            Light::Rect {
                rect,
                radiance: Rgb::ONE,
            },
            Light::Environment(Arc::new(Environment::constant(Rgb::ONE))),
        ];
        let centres: Vec<Option<Vec3>> = lights.iter().map(Light::equiangular_centre).collect();
        assert_eq!(
            centres,
            [
                Some(Vec3::new(0.0, 0.0, 4.0)),
                None,
                Some(Vec3::new(2.0, 0.0, 0.0)),
                Some(Vec3::new(0.0, 3.0, 0.0)),
                None
            ]
        );
        // A unit box at the origin: the sphere reaches it only when grown, the rectangle only
        // when the box is raised to its plane.
        let (lo, hi) = (Vec3::splat(-1.0), Vec3::splat(1.0));
        assert!(lights.iter().all(|l| !l.reaches_box(lo, hi)));
        assert!(lights[2].reaches_box(lo + Vec3::X * 0.6, hi + Vec3::X * 0.6));
        assert!(lights[3].reaches_box(lo + Vec3::Y * 2.5, hi + Vec3::Y * 2.5));
        let keys: Vec<String> = lights
            .iter()
            .map(|l| {
                let mut k = CacheKey::default();
                l.add_to_key(&mut k);
                format!("{:?}", k.params)
            })
            .collect();
        for (i, a) in keys.iter().enumerate() {
            assert!(keys[i + 1..].iter().all(|b| b != a), "{a}");
        }
        assert!(lights[3].info().is_some_and(|t| t.starts_with("rectangle, normal")));
        assert!(lights.iter().filter(|l| l.info().is_some()).count() == 1);
    }

    #[test]
    fn point_light_falls_off_with_inverse_square() {
        let l = Light::Point {
            position: Vec3::new(0.0, 0.0, 4.0),
            intensity: Rgb::splat(32.0),
        };
        let s = l.sample(Vec3::ZERO, Vec2::ZERO).unwrap();
        assert!((s.irradiance.x - 2.0).abs() < 1e-6 && (s.wi - Vec3::Z).length() < 1e-6);
        assert!((s.dist - 4.0).abs() < 1e-6);
        assert!(l.sample(Vec3::new(0.0, 0.0, 4.0), Vec2::ZERO).is_none());
    }
}
