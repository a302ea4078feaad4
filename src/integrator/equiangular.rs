//! Equiangular sampling of a point light along a view segment (Kulla and Fajardo 2012,
//! "Importance Sampling Techniques for Path Tracing in Participating Media", section 4.1).
//!
//! For a segment `x(t) = o + t w`, `t` in `[0, L]` (world space, scene units), and a point
//! light at `c`, let `delta = (c - o) . w` be the foot of the perpendicular from the light and
//! `D = |c - o - delta w|` the light's distance from the line. The light's `1 / r^2 =
//! 1 / (D^2 + (t - delta)^2)` is sampled exactly by a uniform angle `theta` in
//! `[theta_a, theta_b]`, `theta = atan((t - delta) / D)` (paper eq. 6 and 7):
//!
//! `t(u) = delta + D tan(theta_a + u (theta_b - theta_a))`,
//! `pdf(t) = D / ((theta_b - theta_a) (D^2 + (t - delta)^2))`.
//!
//! The pdf is per unit length along the segment.

use glam::Vec3;

/// The equiangular distribution of one point light over one segment.
#[derive(Clone, Copy, Debug)]
pub struct Equiangular {
    delta: f32,
    d: f32,
    theta_a: f32,
    theta_b: f32,
}

impl Equiangular {
    /// The distribution for the segment from `origin` along unit `dir` over `[0, length]`
    /// toward a light at `light`; `None` when it is degenerate (the light on the segment's
    /// line, within a millionth of the segment length, or an empty segment), where the light's
    /// `1 / r^2` has no bounded importance sampler of this kind.
    pub fn new(origin: Vec3, dir: Vec3, length: f32, light: Vec3) -> Option<Self> {
        let v = light - origin;
        let delta = v.dot(dir);
        let d = (v - dir * delta).length();
        // NaN lengths and distances fail these comparisons too.
        let usable = length > 0.0 && d > 1e-6 * length.max(v.length());
        if !usable {
            return None;
        }
        let theta_a = (-delta / d).atan();
        let theta_b = ((length - delta) / d).atan();
        (theta_b > theta_a).then_some(Equiangular {
            delta,
            d,
            theta_a,
            theta_b,
        })
    }

    /// The distance along the segment for `u` in [0, 1); increasing in `u`.
    #[inline]
    pub fn sample(&self, u: f32) -> f32 {
        let theta = self.theta_a + u * (self.theta_b - self.theta_a);
        self.delta + self.d * theta.tan()
    }

    /// The probability density of distance `t`, per unit length.
    #[inline]
    pub fn pdf(&self, t: f32) -> f32 {
        let x = t - self.delta;
        self.d / ((self.theta_b - self.theta_a) * (self.d * self.d + x * x))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The pdf integrates to 1 over the segment, samples stay in it and increase with `u`, and
    /// the sample's CDF is `u` (numerically integrated pdf up to `t(u)`).
    #[test]
    fn pdf_is_normalised_and_matches_the_sampler() {
        let (o, w, len) = (Vec3::new(0.0, 0.0, 1.0), Vec3::new(0.0, 0.0, -1.0), 2.0f32);
        for light in [
            Vec3::new(0.05, 0.0, 0.2),
            Vec3::new(3.0, 1.0, 4.0),
            Vec3::new(0.0, -0.5, -3.0),
        ] {
            let e = Equiangular::new(o, w, len, light).unwrap();
            let n = 200_000;
            let h = len as f64 / n as f64;
            let mut cdf = vec![0.0f64; n + 1];
            for i in 0..n {
                cdf[i + 1] = cdf[i] + e.pdf(((i as f64 + 0.5) * h) as f32) as f64 * h;
            }
            assert!((cdf[n] - 1.0).abs() < 1e-4, "{light}: {}", cdf[n]);
            let mut prev = -1.0;
            for k in 0..50 {
                let u = (k as f32 + 0.5) / 50.0;
                let t = e.sample(u);
                assert!(t > prev && (0.0..=len).contains(&t), "{t}");
                prev = t;
                let at = cdf[((t as f64 / h) as usize).min(n)];
                assert!((at - u as f64).abs() < 1e-3, "{light} u {u}: cdf {at}");
            }
        }
        assert!(Equiangular::new(o, w, len, Vec3::new(0.0, 0.0, 0.5)).is_none());
    }
}
