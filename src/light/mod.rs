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

pub mod distribution2d;
pub mod environment;
pub mod rect;
pub mod sphere;

use std::sync::Arc;

use glam::{Vec2, Vec3};

pub use environment::Environment;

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
        matches!(self, Light::Point { .. } | Light::Directional { .. })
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
            _ => None,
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
