//! The classical dipole diffusion profile of Jensen, Marschner, Levoy and Hanrahan 2001 ("A
//! Practical Model for Subsurface Light Transport", section 2.4 and eq. 4), per RGB channel.
//!
//! From the medium's `sigma_a`, `sigma_s`, `g` (inverse scene units) and relative index `eta`:
//!
//! - reduced scattering `sigma_s' = sigma_s (1 - g)`, `sigma_t' = sigma_a + sigma_s'`,
//!   reduced albedo `alpha' = sigma_s' / sigma_t'`;
//! - effective transport coefficient `sigma_tr = sqrt(3 sigma_a sigma_t')`;
//! - the diffuse Fresnel reflectance fit `Fdr = -1.440/eta^2 + 0.710/eta + 0.668 + 0.0636 eta`
//!   (Jensen 2001 section 2.4, after Egan and Hilgeman) and `A = (1 + Fdr) / (1 - Fdr)`;
//! - real source depth `z_r = 1 / sigma_t'` and virtual source height `z_v = z_r (1 + 4A/3)`;
//! - the diffusion profile, in inverse scene units squared (radiant exitance per unit incident
//!   power), with `d_{r,v} = sqrt(r^2 + z_{r,v}^2)`:
//!
//! `Rd(r) = alpha'/(4 pi) [z_r (1 + sigma_tr d_r) e^(-sigma_tr d_r) / d_r^3
//! + z_v (1 + sigma_tr d_v) e^(-sigma_tr d_v) / d_v^3]`
//!
//! Integrating `2 pi r Rd(r)` in closed form (each term is `d/dd [-z e^(-sigma_tr d)/d]`) gives
//! the tail beyond radius `R`, `alpha'/2 [z_r e^(-sigma_tr D_r)/D_r + z_v e^(-sigma_tr D_v)/D_v]`
//! with `D = sqrt(R^2 + z^2)`, and at `R = 0` the total diffuse reflectance
//! `Rd(alpha') = (alpha'/2)(1 + e^(-(4/3) A sqrt(3(1 - alpha')))) e^(-sqrt(3(1 - alpha')))`.
//!
//! `sigma_a = 0` (spectralon) is regular: `sigma_tr = 0`, the profile falls as `1/r^3`, the
//! total reflectance is 1, and [`Dipole::radius_for_tail`] stays finite because the tail
//! decays as `1/R`. A channel with `sigma_t' = 0` (nothing in the medium) has a zero profile.
//!
//! [`from_diffuse_reflectance`] inverts the total reflectance for `alpha'` by bisection and
//! sets `sigma_tr = 1 / mean_free_path`, as pbrt-v2's `SubsurfaceFromDiffuse` does, but with
//! `sigma_t' = sigma_tr / sqrt(3 (1 - alpha'))` (pbrt-v2 writes `sqrtf(3.f * 1.f - alphap)`).

use crate::spectrum::Rgb;

/// Jensen 2001's rational fit of the diffuse Fresnel reflectance for relative index `eta`.
#[inline]
pub fn fdr(eta: f32) -> f32 {
    -1.440 / (eta * eta) + 0.710 / eta + 0.668 + 0.0636 * eta
}

/// The boundary coefficient `A = (1 + Fdr) / (1 - Fdr)`.
#[inline]
pub fn boundary_a(eta: f32) -> f32 {
    let f = fdr(eta);
    (1.0 + f) / (1.0 - f)
}

/// Closed-form total diffuse reflectance `Rd(alpha')` for boundary coefficient `a`.
pub fn total_diffuse_reflectance(alpha_prime: f64, a: f64) -> f64 {
    let s = (3.0 * (1.0 - alpha_prime)).max(0.0).sqrt();
    0.5 * alpha_prime * (1.0 + (-(4.0 / 3.0) * a * s).exp()) * (-s).exp()
}

/// The reduced albedo whose total diffuse reflectance is `reflectance`, in `[0, 1)`, by
/// bisection (the reflectance grows monotonically from 0 at `alpha' = 0` to 1 at `alpha' = 1`).
pub fn alpha_prime_from_reflectance(reflectance: f64, a: f64) -> f64 {
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..64 {
        let mid = 0.5 * (lo + hi);
        if total_diffuse_reflectance(mid, a) < reflectance {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// `(sigma_a, sigma_s')` per channel, inverse scene units, of a medium whose dipole total
/// diffuse reflectance is `reflectance` (each channel in `[0, 1)`) and whose diffuse mean free
/// path `1 / sigma_tr` is `mean_free_path` (scene units, > 0). The caller validates the ranges.
pub fn from_diffuse_reflectance(reflectance: Rgb, mean_free_path: Rgb, eta: f32) -> (Rgb, Rgb) {
    let a = boundary_a(eta) as f64;
    let mut sigma_a = [0.0f32; 3];
    let mut sigma_sp = [0.0f32; 3];
    for c in 0..3 {
        let alpha = alpha_prime_from_reflectance(reflectance[c] as f64, a);
        let sigma_tr = 1.0 / mean_free_path[c] as f64;
        let sigma_tp = sigma_tr / (3.0 * (1.0 - alpha)).sqrt();
        sigma_sp[c] = (alpha * sigma_tp) as f32;
        sigma_a[c] = (sigma_tp - alpha * sigma_tp) as f32;
    }
    (Rgb::from_array(sigma_a), Rgb::from_array(sigma_sp))
}

/// The dipole of one homogeneous medium, per channel. Lengths in scene units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dipole {
    /// Reduced albedo `alpha'`.
    pub alpha_prime: Rgb,
    /// Reduced extinction `sigma_t'`, inverse scene units.
    pub sigma_t_prime: Rgb,
    /// Effective transport coefficient `sigma_tr`, inverse scene units.
    pub sigma_tr: Rgb,
    /// Real source depth `z_r`.
    pub z_r: Rgb,
    /// Virtual source height `z_v`.
    pub z_v: Rgb,
    /// Boundary coefficient `A`.
    pub a: f32,
}

impl Dipole {
    /// The dipole of a medium with `sigma_a`, `sigma_s` (>= 0), HG `g` and index `eta`.
    pub fn new(sigma_a: Rgb, sigma_s: Rgb, g: f32, eta: f32) -> Dipole {
        let a = boundary_a(eta);
        let sigma_sp = sigma_s * (1.0 - g);
        let sigma_tp = sigma_a + sigma_sp;
        let mut alpha = [0.0f32; 3];
        let mut z_r = [1.0f32; 3];
        for c in 0..3 {
            // A channel with nothing in it keeps a finite dummy depth and alpha' = 0: Rd = 0.
            if sigma_tp[c] > 0.0 {
                alpha[c] = sigma_sp[c] / sigma_tp[c];
                z_r[c] = 1.0 / sigma_tp[c];
            }
        }
        let z_r = Rgb::from_array(z_r);
        Dipole {
            alpha_prime: Rgb::from_array(alpha),
            sigma_t_prime: sigma_tp,
            sigma_tr: (3.0 * sigma_a * sigma_tp).max(Rgb::ZERO).powf(0.5),
            z_r,
            z_v: z_r * (1.0 + 4.0 * a / 3.0),
            a,
        }
    }

    /// `Rd` at squared distance `r2` from the point of incidence, per scene unit squared.
    #[inline]
    pub fn rd_squared(&self, r2: f32) -> Rgb {
        let mut out = [0.0f32; 3];
        for (c, o) in out.iter_mut().enumerate() {
            let st = self.sigma_tr[c];
            let term = |z: f32| {
                let d2 = r2 + z * z;
                let d = d2.sqrt();
                let x = st * d;
                z * (1.0 + x) * (-x).exp() / (d2 * d)
            };
            *o = self.alpha_prime[c] * (term(self.z_r[c]) + term(self.z_v[c]));
        }
        Rgb::from_array(out) * (0.25 / std::f32::consts::PI)
    }

    /// `Rd(r)`, per scene unit squared.
    #[inline]
    pub fn rd(&self, r: f32) -> Rgb {
        self.rd_squared(r * r)
    }

    /// `2 pi integral_R^inf Rd(r) r dr`: the reflectance arriving farther than `radius`.
    pub fn tail(&self, radius: f32) -> Rgb {
        let mut out = [0.0f32; 3];
        for (c, o) in out.iter_mut().enumerate() {
            let r2 = radius as f64 * radius as f64;
            let st = self.sigma_tr[c] as f64;
            let term = |z: f64| {
                let d = (r2 + z * z).sqrt();
                z * (-st * d).exp() / d
            };
            *o = (0.5 * self.alpha_prime[c] as f64 * (term(self.z_r[c] as f64) + term(self.z_v[c] as f64))) as f32;
        }
        Rgb::from_array(out)
    }

    /// The closed-form total diffuse reflectance per channel (equals `tail(0)`).
    pub fn total_reflectance(&self) -> Rgb {
        let a = self.a as f64;
        Rgb::from_array(
            self.alpha_prime
                .to_array()
                .map(|al| total_diffuse_reflectance(al as f64, a) as f32),
        )
    }

    /// The smallest radius beyond which every channel's tail is at most `fraction` (in (0, 1))
    /// of its total reflectance. Finite for `sigma_a = 0` too (the tail decays as `1/R`).
    pub fn radius_for_tail(&self, fraction: f32) -> f32 {
        let total = self.total_reflectance();
        let done = |r: f32| {
            let t = self.tail(r);
            (0..3).all(|c| t[c] <= fraction * total[c])
        };
        let mut hi = self.z_v.max_element().max(1e-30);
        // The tail is at most alpha' (z_r + z_v) / (2R), so this doubling ends.
        for _ in 0..200 {
            if done(hi) {
                break;
            }
            hi *= 2.0;
        }
        let mut lo = 0.0f32;
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            if done(mid) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        hi
    }
}

/// `2 pi integral_0^R Rd(r) r dr` for one channel by composite Simpson quadrature in
/// `u = ln(r + z_r)`, used by the tests to check the closed forms.
#[cfg(test)]
fn quadrature(d: &Dipole, c: usize, radius: f64, n: usize) -> f64 {
    let z = d.z_r[c] as f64;
    let (u0, u1) = (z.ln(), (radius + z).ln());
    let h = (u1 - u0) / n as f64;
    let f = |u: f64| {
        let r = u.exp() - z;
        let r = r.max(0.0);
        // f32 profile, f64 accumulation: dr = (r + z) du.
        2.0 * std::f64::consts::PI * r * (r + z) * d.rd(r as f32)[c] as f64
    };
    let mut sum = f(u0) + f(u1);
    for i in 1..n {
        sum += f(u0 + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    sum * h / 3.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn boundary_coefficient_matches_published_values() {
        assert!((boundary_a(1.3) - 2.602).abs() < 5e-4, "{}", boundary_a(1.3));
        assert!((boundary_a(1.5) - 3.959).abs() < 5e-4, "{}", boundary_a(1.5));
        // Index matched: no internal reflection to speak of, A close to 1.
        assert!(fdr(1.0).abs() < 0.01);
    }

    #[test]
    fn integrated_profile_equals_closed_form_total_reflectance() {
        for albedo in [0.01f32, 0.3, 0.7, 0.9, 0.99, 0.999] {
            for eta in [1.0f32, 1.3, 1.5] {
                let sigma_t = 2.0;
                let d = Dipole::new(
                    Rgb::splat(sigma_t * (1.0 - albedo)),
                    Rgb::splat(sigma_t * albedo),
                    0.0,
                    eta,
                );
                let total = d.total_reflectance().x as f64;
                let closed = total_diffuse_reflectance(albedo as f64, boundary_a(eta) as f64);
                assert!((total - closed).abs() < 1e-6);
                let radius = d.radius_for_tail(1e-7) as f64;
                let q = quadrature(&d, 0, radius, 4000);
                assert!(
                    (q - total).abs() < 2e-4 * total,
                    "albedo {albedo} eta {eta}: {q} vs {total}"
                );
                // And the closed-form tail agrees at an intermediate radius.
                let mid = 2.0 / d.sigma_tr.x as f64;
                let inner = quadrature(&d, 0, mid, 4000);
                let tail = d.tail(mid as f32).x as f64;
                assert!(
                    (inner + tail - total).abs() < 2e-4 * total,
                    "albedo {albedo}: {inner} + {tail}"
                );
            }
        }
    }

    #[test]
    fn anisotropy_enters_through_the_reduced_coefficients() {
        let a = Dipole::new(Rgb::splat(0.1), Rgb::splat(4.0), 0.75, 1.3);
        let b = Dipole::new(Rgb::splat(0.1), Rgb::splat(1.0), 0.0, 1.3);
        assert!((a.sigma_tr - b.sigma_tr).abs().max_element() < 1e-6);
        assert!((a.rd(0.3) - b.rd(0.3)).abs().max_element() < 1e-6 * b.rd(0.3).max_element());
    }

    #[test]
    fn non_absorbing_medium_reflects_everything_with_a_finite_radius() {
        // Spectralon: sigma_a = 0.
        let d = Dipole::new(Rgb::ZERO, Rgb::new(11.6, 20.4, 14.9), 0.0, 1.3);
        assert_eq!(d.sigma_tr, Rgb::ZERO);
        assert!((d.total_reflectance() - Rgb::ONE).abs().max_element() < 1e-6);
        let r = d.radius_for_tail(1e-3);
        assert!(r.is_finite() && r > 0.0);
        for r in [0.0f32, 1e-3, 0.1, 1.0, 100.0] {
            let v = d.rd(r);
            assert!(v.is_finite() && v.min_element() > 0.0, "{r}: {v}");
        }
        let q = quadrature(&d, 1, r as f64, 4000);
        assert!((q - (1.0 - d.tail(r).y as f64)).abs() < 1e-4, "{q}");
    }

    #[test]
    fn empty_channels_give_a_zero_profile() {
        let d = Dipole::new(Rgb::new(0.0, 0.5, 0.0), Rgb::new(0.0, 0.0, 1.0), 0.0, 1.3);
        let v = d.rd(0.0);
        assert!(v.is_finite());
        assert_eq!(v.x, 0.0);
        assert_eq!(v.y, 0.0);
        assert!(v.z > 0.0);
        assert_eq!(d.total_reflectance().x, 0.0);
    }

    #[test]
    fn profile_decreases_with_distance() {
        let d = Dipole::new(Rgb::new(0.032, 0.17, 0.48), Rgb::new(0.74, 0.88, 1.01), 0.0, 1.3);
        let mut prev = d.rd(0.0);
        for i in 1..200 {
            let v = d.rd(i as f32 * 0.1);
            assert!(v.cmple(prev).all(), "{i}");
            prev = v;
        }
    }

    #[test]
    fn diffuse_reflectance_inversion_round_trips() {
        for eta in [1.3f32, 1.5] {
            let colour = Rgb::new(0.83, 0.41, 0.05);
            let mfp = Rgb::new(1.2, 0.5, 0.25);
            let (sigma_a, sigma_sp) = from_diffuse_reflectance(colour, mfp, eta);
            assert!(sigma_a.min_element() > 0.0 && sigma_sp.min_element() > 0.0);
            let d = Dipole::new(sigma_a, sigma_sp, 0.0, eta);
            let back = d.total_reflectance();
            assert!((back - colour).abs().max_element() < 1e-4, "{back} vs {colour}");
            let mfp_back = Rgb::ONE / d.sigma_tr;
            assert!(((mfp_back - mfp) / mfp).abs().max_element() < 1e-4, "{mfp_back}");
        }
        // Black inverts to a purely absorbing medium.
        let (sa, ss) = from_diffuse_reflectance(Rgb::ZERO, Rgb::ONE, 1.3);
        assert!(ss.max_element() < 1e-6 && (sa - Rgb::splat(1.0 / 3f32.sqrt())).abs().max_element() < 1e-5);
    }
}
