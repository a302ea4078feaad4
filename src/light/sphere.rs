//! Spherical area lights: a sphere of centre `centre` and radius `r` (scene units) emitting
//! radiance `L` (W/(sr scene unit^2) per channel) uniformly from every point of its surface
//! into the outer hemisphere. World space.
//!
//! Power: a Lambertian emitter of radiance `L` has exitance `M = pi L`, so the sphere's power
//! is `Phi = 4 pi r^2 * pi L` and `L = Phi / (4 pi^2 r^2)`. Far away it is the point light of
//! intensity `Phi / (4 pi)`: the irradiance on a surface facing it at distance `d` is
//! `E = pi L (r / d)^2 = Phi / (4 pi d^2)`.
//!
//! Sampling follows pbrt-v4's `Sphere::Sample(ctx, u)`: directions uniform in the cone the
//! sphere subtends from the shading point (pdf `1 / (2 pi (1 - cos theta_max))`), then the
//! point of the sphere seen along that direction. A point inside the sphere sees only the
//! back of its outward-emitting surface and gets no light (pbrt's area-sampling fallback
//! would return zero radiance there too), so [`sample`] returns `None`.

use glam::{Vec2, Vec3};
use std::f32::consts::TAU;

/// A direction toward the sphere and the point it reaches, from `p`.
#[derive(Clone, Copy, Debug)]
pub struct ConeSample {
    /// Unit direction from `p` toward the sampled point of the sphere.
    pub wi: Vec3,
    /// Distance from `p` to the sampled point.
    pub dist: f32,
    /// The cone's solid angle `2 pi (1 - cos theta_max)`: the inverse of the sample's pdf.
    pub solid_angle: f32,
}

/// Samples the cone subtended by the sphere (`centre`, `radius`) from `p` with `u` in
/// [0, 1)^2. `None` when `p` is inside or on the sphere.
pub fn sample(centre: Vec3, radius: f32, p: Vec3, u: Vec2) -> Option<ConeSample> {
    let v = centre - p;
    let dc2 = v.length_squared();
    let r2 = radius * radius;
    if dc2 <= r2 {
        return None;
    }
    let dc = dc2.sqrt();
    let sin2_max = r2 / dc2;
    let sin_max = sin2_max.sqrt();
    let cos_max = (1.0 - sin2_max).max(0.0).sqrt();
    // Small cones: cos theta from sin^2 theta to keep precision (pbrt-v4, below 1.5 degrees).
    let (cos_theta, sin2_theta, one_minus_cos_max) = if sin2_max < 0.000_685_23 {
        let s2 = sin2_max * u.x;
        ((1.0 - s2).sqrt(), s2, 0.5 * sin2_max)
    } else {
        let c = 1.0 - u.x * (1.0 - cos_max);
        (c, (1.0 - c * c).max(0.0), 1.0 - cos_max)
    };
    // The angle at the centre between -w_c and the sampled point.
    let cos_alpha = sin2_theta / sin_max + cos_theta * (1.0 - sin2_theta / sin2_max).max(0.0).sqrt();
    let sin_alpha = (1.0 - cos_alpha * cos_alpha).max(0.0).sqrt();
    let phi = TAU * u.y;
    let wc = v / dc;
    let (t, b) = wc.any_orthonormal_pair();
    // Outward normal at the sampled point: -w_c tilted by alpha.
    let n = (t * phi.cos() + b * phi.sin()) * sin_alpha - wc * cos_alpha;
    let q = centre + n * radius;
    let d = q - p;
    let dist = d.length();
    if dist <= 0.0 {
        return None;
    }
    Some(ConeSample {
        wi: d / dist,
        dist,
        solid_angle: TAU * one_minus_cos_max,
    })
}

/// The solid angle the sphere subtends from `p` (0 inside).
pub fn solid_angle(centre: Vec3, radius: f32, p: Vec3) -> f32 {
    let dc2 = (centre - p).length_squared();
    let r2 = radius * radius;
    if dc2 <= r2 {
        return 0.0;
    }
    let sin2_max = r2 / dc2;
    let one_minus_cos_max = if sin2_max < 0.000_685_23 {
        0.5 * sin2_max
    } else {
        1.0 - (1.0 - sin2_max).sqrt()
    };
    TAU * one_minus_cos_max
}

/// Distance along the unit ray (`o`, `d`) to the outside of the sphere, if it hits it from
/// outside (a ray starting inside sees the back of the emitter: `None`).
pub fn intersect(centre: Vec3, radius: f32, o: Vec3, d: Vec3) -> Option<f32> {
    let oc = o - centre;
    let c = oc.length_squared() - radius * radius;
    if c <= 0.0 {
        return None;
    }
    let b = oc.dot(d);
    if b >= 0.0 {
        return None;
    }
    let disc = b * b - c;
    if disc < 0.0 {
        return None;
    }
    // The near root, in the cancellation-free form c / (-b + sqrt(disc)).
    Some(c / (-b + disc.sqrt()))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Mean of `cos(theta_i)` times the cone's solid angle over stratified samples: the
    /// estimate of `E / L` for a surface facing the centre.
    fn estimated_e_over_l(centre: Vec3, r: f32, p: Vec3, n: u32) -> f64 {
        let normal = (centre - p).normalize();
        let mut sum = 0.0f64;
        for i in 0..n {
            for j in 0..n {
                let u = Vec2::new((i as f32 + 0.5) / n as f32, (j as f32 + 0.37) / n as f32);
                let s = sample(centre, r, p, u).unwrap();
                sum += (s.wi.dot(normal).max(0.0) * s.solid_angle) as f64;
            }
        }
        sum / (n * n) as f64
    }

    #[test]
    fn cone_sampling_matches_the_closed_form_irradiance() {
        // E = pi L (r/d)^2 on a surface facing the centre, large and small cones.
        for &(r, d) in &[(1.0f32, 1.5f32), (0.5, 3.0), (0.01, 2.0)] {
            let centre = Vec3::new(0.3, -0.2, d);
            let p = Vec3::new(0.3, -0.2, 0.0);
            let want = std::f64::consts::PI * ((r / d) as f64).powi(2);
            let got = estimated_e_over_l(centre, r, p, 64);
            assert!((got - want).abs() < 2e-3 * want, "r {r} d {d}: {got} vs {want}");
        }
    }

    #[test]
    fn samples_lie_on_the_visible_cap() {
        let centre = Vec3::new(1.0, 2.0, 3.0);
        let p = Vec3::new(-1.0, 0.5, 0.0);
        for k in 0..200 {
            let u = Vec2::new((k as f32 * 0.618_034).fract(), (k as f32 + 0.5) / 200.0);
            let s = sample(centre, 0.8, p, u).unwrap();
            let q = p + s.wi * s.dist;
            assert!(((q - centre).length() - 0.8).abs() < 1e-4);
            // Seen from outside: the outward normal faces p.
            assert!((q - centre).dot(-s.wi) >= -1e-4);
            // The ray to q hits the sphere first at q.
            let t = intersect(centre, 0.8, p, s.wi).unwrap();
            assert!((t - s.dist).abs() < 1e-3 * s.dist, "{t} vs {}", s.dist);
        }
        assert!(sample(centre, 0.8, centre + Vec3::X * 0.5, Vec2::splat(0.5)).is_none());
        assert!((solid_angle(centre, 0.8, p) - sample(centre, 0.8, p, Vec2::ZERO).unwrap().solid_angle).abs() < 1e-6);
    }
}
