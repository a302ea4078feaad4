//! Burley's normalized diffusion (Christensen and Burley 2015, "Approximate Reflectance
//! Profiles for Efficient Subsurface Scattering", Pixar Technical Memo 15-04), per RGB channel,
//! as `multiple_scattering = "burley"`: a third radial profile for the irradiance cloud's
//! hierarchical sum, beside the dipole ([`super::dipole`]) and the table
//! ([`super::tabulated_profile`]).
//!
//! The paper's profile (its eq. 2 and 3), for a surface albedo `A` and a shape length `d`:
//!
//! `R(r) = A (e^(-r/d) + e^(-r/(3d))) / (8 pi d r)`, i.e. `A s (e^(-s r) + e^(-s r / 3)) / (8 pi r)`
//! with `s = 1/d`; it integrates over the plane to `A` (its CDF in `r` is `1 - e^(-r/d)/4 -
//! 3 e^(-r/(3d))/4`, eq. 11), and `d = l / s_A` with the scaling of the paper's fit for the
//! searchlight configuration and the mean free path `l` (its eq. 5):
//!
//! `s_A = 1.85 - A + 7 |A - 0.8|^3`
//!
//! (the same three formulas in appleseed's `src/appleseed/renderer/modeling/bssrdf/sss.cpp`,
//! `normalized_diffusion_profile` and `normalized_diffusion_s_mfp`; the paper's eq. 8, `s =
//! 3.5 + 100 (A - 0.33)^4` with the diffuse mean free path, is the other parameterisation and
//! is not used).
//!
//! **What `A` and `l` are here.** The paper fits `s_A` to Monte Carlo references whose
//! albedo `A` is the medium's total reflectance; it gives no `A` as a function of the
//! single-scattering albedo. The project's own half-space Monte Carlo is that function
//! ([`super::profile_table`]), so `A` is the table's total reflectance at the medium's reduced
//! albedo `alpha'` (which needs `eta` in the table, as `"tabulated"` does), `l = 1 / sigma_t'`
//! (reduced, so anisotropy enters by similarity as in the other two), and the profile is
//! scaled to carry the table's light scattered twice or more, `R_multiple / c` (the single
//! layer renders the once-scattered part), leaving through the dipole's cosine lobe `F_t(w_o)
//! / pi` (whose flux is `c`). So a Burley material reflects the table's total: the colour
//! inversion of `diffuse_reflectance` is the table's ([`super::tabulated_profile::from_diffuse_reflectance`]),
//! and only the radial shape and the exit lobe are Burley's. Lengths in scene units; `R` in
//! inverse scene units squared, per unit flux entered.
//!
//! **Near the exit point** `R` grows as `1/r`, so a sum over irradiance points that each stand
//! for an area would be dominated by the nearest one: [`Burley::disc_averaged`] replaces `R`
//! inside the disc of one point's area about the exit point by its mean over that disc (closed
//! form, `A CDF(a) / (pi a^2)`), and out to [`NEAR_DISCS`] disc radii by the mean over the
//! disc about each point, to second order (`R + (a^2 / 8) lap R`, closed form), as the
//! tabulated profile's kernel does numerically: without the second part the nearest ring of
//! points counts `R` at its centre, below its disc's mean (`1 / r` is subharmonic), and the
//! rendered round trip of a blue look came out 2.3 % dark.

use super::profile_table::TableError;
use super::tabulated_profile::TabulatedProfile;
use crate::spectrum::Rgb;

/// How many disc radii from the exit point [`Burley::disc_averaged`] corrects the profile to
/// the disc's mean (as the tabulated profile's [`super::tabulated_profile::NEAR_DISCS`]).
pub const NEAR_DISCS: f32 = 6.0;

/// Christensen and Burley 2015 eq. 5: the scaling `s` of the searchlight fit for total
/// reflectance `a` (in [0, 1]); `d = l / s`.
#[inline]
pub fn searchlight_scaling(a: f32) -> f32 {
    let x = (a - 0.8).abs();
    1.85 - a + 7.0 * x * x * x
}

/// Burley's normalized diffusion of one homogeneous medium, per channel. Lengths in scene
/// units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Burley {
    /// The profile's shape length `d = l / s_A` per channel, scene units (1 for an empty
    /// channel, whose weight is 0).
    pub d: Rgb,
    /// What the profile integrates to per channel, `R_multiple / c`.
    pub weight: Rgb,
    /// Reduced albedo `alpha'` per channel.
    pub alpha_prime: Rgb,
    /// Reduced extinction `sigma_t'`, inverse scene units.
    pub sigma_t_prime: Rgb,
    /// The table's total reflectance at `alpha'`: Burley's `A`.
    pub total: Rgb,
    /// The table's reflectance of orders `>= 2` at `alpha'`.
    pub multiple: Rgb,
    /// Radius of the disc about the exit point over which `R` is averaged (0: not averaged).
    disc_radius: f32,
    /// `R`'s mean over that disc per channel.
    disc_mean: Rgb,
}

impl Burley {
    /// The profile of a medium with `sigma_a`, `sigma_s` (>= 0), HG `g` and index `eta`; an
    /// error when the profile table has no `eta` (it gives `A`).
    pub fn new(sigma_a: Rgb, sigma_s: Rgb, g: f32, eta: f32) -> Result<Burley, TableError> {
        let t = TabulatedProfile::new(sigma_a, sigma_s, g, eta)?;
        let mut d = [1.0f32; 3];
        let mut weight = [0.0f32; 3];
        for c in 0..3 {
            if t.sigma_t_prime[c] > 0.0 && t.multiple[c] > 0.0 {
                d[c] = 1.0 / (t.sigma_t_prime[c] * searchlight_scaling(t.total[c].clamp(0.0, 1.0)));
                weight[c] = t.multiple[c] / t.c;
            }
        }
        Ok(Burley {
            d: Rgb::from_array(d),
            weight: Rgb::from_array(weight),
            alpha_prime: t.alpha_prime,
            sigma_t_prime: t.sigma_t_prime,
            total: t.total,
            multiple: t.multiple,
            disc_radius: 0.0,
            disc_mean: Rgb::ZERO,
        })
    }

    /// `R` at squared distance `r2` from the point of incidence, per scene unit squared.
    #[inline]
    pub fn rd_squared(&self, r2: f32) -> Rgb {
        if r2 < self.disc_radius * self.disc_radius {
            return self.disc_mean;
        }
        let r = r2.sqrt().max(1e-30);
        // Within NEAR_DISCS disc radii, each term's mean over the disc of radius a about the
        // point, to second order: f + (a^2 / 8) lap f, with lap(e^(-k r) / r) = (k^2 + k / r +
        // 1 / r^2) e^(-k r) / r in the plane.
        let near = r < NEAR_DISCS * self.disc_radius;
        let a2_8 = 0.125 * self.disc_radius * self.disc_radius;
        let mut out = [0.0f32; 3];
        for (c, o) in out.iter_mut().enumerate() {
            let d = self.d[c];
            // e^(-r/d) = (e^(-r/(3d)))^3: one exponential per channel.
            let e3 = (-r / (3.0 * d)).exp();
            let (e1, k1, k3) = (e3 * e3 * e3, 1.0 / d, 1.0 / (3.0 * d));
            let (w1, w3) = if near {
                let lap = |k: f32| 1.0 + a2_8 * (k * k + k / r + 1.0 / r2);
                (lap(k1), lap(k3))
            } else {
                (1.0, 1.0)
            };
            *o = self.weight[c] * (e1 * w1 + e3 * w3) / (8.0 * std::f32::consts::PI * d * r);
        }
        Rgb::from_array(out)
    }

    /// `R(r)`, per scene unit squared.
    #[inline]
    pub fn rd(&self, r: f32) -> Rgb {
        self.rd_squared(r * r)
    }

    /// The fraction of the profile's integral within radius `r`, per channel (eq. 11).
    pub fn cdf(&self, r: f32) -> Rgb {
        Rgb::from_array([0, 1, 2].map(|c| {
            let e3 = (-r / (3.0 * self.d[c])).exp();
            1.0 - 0.25 * e3 * e3 * e3 - 0.75 * e3
        }))
    }

    /// This profile with `R` inside the disc of area `area` (scene units^2) about the exit
    /// point replaced by its mean there, `weight CDF(a) / (pi a^2)`, `a = sqrt(area / pi)`,
    /// and out to [`NEAR_DISCS`] `a` by its mean over the disc about the point (second order):
    /// the kernel of a sum over irradiance points that each stand for `area` (see the module
    /// doc). Farther out the profile is unchanged.
    pub fn disc_averaged(&self, area: f32) -> Burley {
        let a = (area / std::f32::consts::PI).sqrt();
        if !(a > 0.0 && a.is_finite()) {
            return Burley {
                disc_radius: 0.0,
                disc_mean: Rgb::ZERO,
                ..*self
            };
        }
        Burley {
            disc_radius: a,
            disc_mean: self.weight * self.cdf(a) / (std::f32::consts::PI * a * a),
            ..*self
        }
    }

    /// The area of the disc [`Self::disc_averaged`] averaged over (0 when not averaged).
    pub fn disc_area(&self) -> f32 {
        std::f32::consts::PI * self.disc_radius * self.disc_radius
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `2 pi integral R(r) r dr` by the midpoint rule in `ln r`, from `1e-6 d` to `200 d`.
    fn integral(p: &Burley, c: usize) -> f64 {
        let d = p.d[c] as f64;
        let (lo, hi, n) = (1e-6 * d, 200.0 * d, 20000);
        let h = (hi / lo).ln() / n as f64;
        let inner = p.weight[c] as f64 * (1.0 - 0.25 * (-lo / d).exp() - 0.75 * (-lo / (3.0 * d)).exp());
        inner
            + (0..n)
                .map(|k| {
                    let r = lo * ((k as f64 + 0.5) * h).exp();
                    2.0 * std::f64::consts::PI * r * r * h * p.rd(r as f32)[c] as f64
                })
                .sum::<f64>()
    }

    #[test]
    fn searchlight_scaling_is_the_papers_fit() {
        // Eq. 5 at its anchor points: A = 0.8 leaves 1.05; A = 0 gives 1.85 + 7 * 0.512.
        assert!((searchlight_scaling(0.8) - 1.05).abs() < 1e-6);
        assert!((searchlight_scaling(0.0) - 5.434).abs() < 1e-5);
        assert!((searchlight_scaling(1.0) - 0.906).abs() < 1e-5);
    }

    /// The profile integrates to the table's multiple reflectance over `c`, its CDF is the
    /// integral's, and the disc-averaged kernel keeps the integral (within its second-order
    /// near field's 0.4 %).
    #[test]
    fn profile_integrates_to_the_tables_multiple_reflectance() {
        for eta in [1.0f32, 1.3, 1.5] {
            let p = Burley::new(Rgb::new(0.02, 0.3, 2.0), Rgb::new(2.0, 1.5, 1.0), 0.0, eta).unwrap();
            let t = TabulatedProfile::new(Rgb::new(0.02, 0.3, 2.0), Rgb::new(2.0, 1.5, 1.0), 0.0, eta).unwrap();
            for c in 0..3 {
                let want = t.multiple[c] as f64 / t.c as f64;
                let got = integral(&p, c);
                assert!(
                    (got - want).abs() < 2e-3 * want,
                    "eta {eta} channel {c}: {got} vs {want}"
                );
                let avg = p.disc_averaged(0.01 * p.d[c] * p.d[c]);
                // The second-order near field adds up to 0.3 % (measured).
                let got = integral(&avg, c);
                assert!(
                    (got - want).abs() < 4e-3 * want,
                    "averaged, channel {c}: {got} vs {want}"
                );
                // Half the light within the CDF's median, found by bisection on `cdf`.
                let (mut lo, mut hi) = (0.0f32, 100.0 * p.d[c]);
                for _ in 0..60 {
                    let mid = 0.5 * (lo + hi);
                    if p.cdf(mid)[c] < 0.5 {
                        lo = mid
                    } else {
                        hi = mid
                    }
                }
                let n = 4000;
                let inner: f64 = (0..n)
                    .map(|k| {
                        let r = (k as f64 + 0.5) / n as f64 * lo as f64;
                        2.0 * std::f64::consts::PI * r * p.rd(r as f32)[c] as f64 * lo as f64 / n as f64
                    })
                    .sum();
                assert!((inner / want - 0.5).abs() < 0.01, "channel {c}: {}", inner / want);
            }
        }
    }

    #[test]
    fn shape_follows_the_searchlight_fit_and_the_reduced_coefficients() {
        let p = Burley::new(Rgb::splat(0.1), Rgb::splat(4.0), 0.75, 1.3).unwrap();
        let q = Burley::new(Rgb::splat(0.1), Rgb::splat(1.0), 0.0, 1.3).unwrap();
        assert!((p.rd(0.3) - q.rd(0.3)).abs().max_element() < 1e-5 * q.rd(0.3).max_element());
        let want = 1.0 / (q.sigma_t_prime.x * searchlight_scaling(q.total.x));
        assert!((q.d.x - want).abs() < 1e-6 * want);
        // Decreasing, finite, non-negative; an empty channel is zero.
        let e = Burley::new(Rgb::new(0.0, 0.5, 0.1), Rgb::new(0.0, 1.0, 2.0), 0.0, 1.0).unwrap();
        let mut prev = e.rd(1e-4);
        for k in 1..100 {
            let v = e.rd(k as f32 * 0.05);
            assert!(
                v.is_finite() && v.min_element() >= 0.0 && v.cmple(prev).all(),
                "{k}: {v}"
            );
            prev = v;
        }
        assert_eq!(e.rd(0.1).x, 0.0);
    }

    /// Inside the averaged disc `R` is the disc's mean, `(1 / pi a^2) integral_0^a R 2 pi s ds`.
    #[test]
    fn the_disc_average_is_the_mean_over_the_disc() {
        let p = Burley::new(Rgb::new(0.05, 0.5, 7.0), Rgb::new(5.0, 4.5, 3.0), 0.0, 1.5).unwrap();
        let area = 0.002f32;
        let q = p.disc_averaged(area);
        let a = (area / std::f32::consts::PI).sqrt() as f64;
        assert!((q.disc_area() - area).abs() < 1e-6 * area);
        for c in 0..3 {
            let n = 20000;
            let mean: f64 = (0..n)
                .map(|k| {
                    let s = (k as f64 + 0.5) / n as f64 * a;
                    p.rd(s as f32)[c] as f64 * 2.0 * s / (a * a) * (a / n as f64)
                })
                .sum();
            let got = q.rd(0.0)[c] as f64;
            assert!((got - mean).abs() < 0.01 * mean, "channel {c}: {got} vs {mean}");
            assert_eq!(q.rd(6.5 * a as f32)[c], p.rd(6.5 * a as f32)[c]);
            // Near the exit point, the mean over the disc about the point (a grid over it).
            for rho in [2.0 * a, 4.0 * a] {
                let (mut sum, mut n) = (0.0f64, 0u32);
                let m = 400;
                for i in 0..m {
                    for j in 0..m {
                        let (x, y) = (
                            (i as f64 + 0.5) / m as f64 * 2.0 - 1.0,
                            (j as f64 + 0.5) / m as f64 * 2.0 - 1.0,
                        );
                        if x * x + y * y < 1.0 {
                            let r = ((rho + a * x).powi(2) + (a * y).powi(2)).sqrt();
                            sum += p.rd(r as f32)[c] as f64;
                            n += 1;
                        }
                    }
                }
                let mean = sum / n as f64;
                let got = q.rd(rho as f32)[c] as f64;
                // Second order: up to 3.3 % low at 1.5 a where a is near d (measured), closer
                // farther out.
                assert!(
                    (got - mean).abs() < 0.03 * mean,
                    "channel {c} at {}a: {got} vs {mean}",
                    rho / a
                );
                assert!(
                    got > p.rd(rho as f32)[c] as f64,
                    "channel {c}: the disc's mean is above the centre's"
                );
            }
        }
    }

    #[test]
    fn untabulated_eta_is_an_error() {
        assert_eq!(
            Burley::new(Rgb::ONE, Rgb::ONE, 0.0, 2.5).unwrap_err(),
            TableError::Eta(2.5)
        );
    }
}
