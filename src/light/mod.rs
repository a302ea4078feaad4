//! Light sources: the closed set, sampled from a shading point. World space.
//!
//! Point lights give radiant intensity `I` in W/sr per channel; the irradiance on a surface
//! facing the light at distance `r` is `I / r^2`. Directional lights give the irradiance `E`
//! on a surface facing them. Both are delta lights: [`Light::sample`] returns the direction to
//! the light and the irradiance it delivers perpendicular to that direction.

use glam::Vec3;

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
}

/// What a light delivers to a point.
#[derive(Clone, Copy, Debug)]
pub struct LightSample {
    /// Unit direction from the point toward the light.
    pub wi: Vec3,
    /// Distance to the light (infinite for directional lights).
    pub dist: f32,
    /// Irradiance perpendicular to `wi`, before any occlusion or attenuation.
    pub irradiance: Rgb,
}

impl Light {
    /// The light as seen from `p`. `None` when `p` is at the light's position.
    #[inline]
    pub fn sample(&self, p: Vec3) -> Option<LightSample> {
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
        }
    }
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
        let s = l.sample(Vec3::ZERO).unwrap();
        assert!((s.irradiance.x - 2.0).abs() < 1e-6 && (s.wi - Vec3::Z).length() < 1e-6);
        assert!((s.dist - 4.0).abs() < 1e-6);
        assert!(l.sample(Vec3::new(0.0, 0.0, 4.0)).is_none());
    }
}
