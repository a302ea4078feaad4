//! Real spherical harmonics to band 3 and the Henyey-Greenstein convolution of a function
//! stored in them (Funk-Hecke). Directions are unit world-space vectors; coefficients carry
//! the units of the projected function (for the SH light cache: radiance, W/(sr scene unit^2)).
//!
//! Basis: the orthonormal real harmonics `Y_lm` (`int Y_lm Y_l'm' dw = delta`), in the
//! Cartesian forms of Sloan, "Stupid Spherical Harmonics Tricks" (2008), appendix A2, index
//! `l^2 + l + m`. A function with coefficients `L_lm = int L(w) Y_lm(w) dw` is
//! `sum_lm L_lm Y_lm(w)` to the stored band.
//!
//! **Phase convolution.** HG depends on the deflection cosine only: in the crate's convention
//! (both directions away from the point, pbrt-v4's) `p(wo, wi) = f(-wo . wi)` with
//! `f(mu) = (1 - g^2) / (4 pi (1 + g^2 - 2 g mu)^1.5)`, peaked at `wi = -wo` for `g > 0`. By
//! the Funk-Hecke theorem `int f(n . w) Y_lm(w) dw = Lambda_l Y_lm(n)` with
//! `Lambda_l = 2 pi int_-1^1 f(mu) P_l(mu) dmu = g^l` for HG (its Legendre moments), so
//!
//! `int p(wo, wi) L(wi) dwi = sum_lm g^l L_lm Y_lm(-wo)`
//!
//! exactly for the stored bands ([`hg_convolve`]). What is lost is the bands above: for a
//! compact source and a strongly forward phase both are peaked and the truncation errs;
//! [`cap_truncation_error`] measures it for a uniform cap, the light cache's rule.

use glam::Vec3;

/// Most coefficients per channel: bands 0 to 3.
pub const MAX_COEFFS: usize = 16;

/// Coefficients per channel up to band `order` (`(order + 1)^2`).
#[inline]
pub const fn coeff_count(order: u32) -> usize {
    ((order + 1) * (order + 1)) as usize
}

/// `Y_lm(w)` for all `l <= 3`, index `l^2 + l + m` (the first [`coeff_count`] are a band
/// limit's). `w` must be unit.
#[inline]
pub fn basis(w: Vec3) -> [f32; MAX_COEFFS] {
    let (x, y, z) = (w.x, w.y, w.z);
    let (x2, y2, z2) = (x * x, y * y, z * z);
    [
        0.282_094_8,
        0.488_602_5 * y,
        0.488_602_5 * z,
        0.488_602_5 * x,
        1.092_548_4 * x * y,
        1.092_548_4 * y * z,
        0.315_391_57 * (3.0 * z2 - 1.0),
        1.092_548_4 * x * z,
        0.546_274_2 * (x2 - y2),
        0.590_043_6 * y * (3.0 * x2 - y2),
        2.890_611_4 * x * y * z,
        0.457_045_8 * y * (5.0 * z2 - 1.0),
        0.373_176_33 * z * (5.0 * z2 - 3.0),
        0.457_045_8 * x * (5.0 * z2 - 1.0),
        1.445_305_7 * z * (x2 - y2),
        0.590_043_6 * x * (x2 - 3.0 * y2),
    ]
}

/// The band of coefficient index `i`.
#[inline]
pub fn band(i: usize) -> u32 {
    (i as f32).sqrt() as u32
}

/// `int p(wo, wi) L(wi) dwi` for HG asymmetry `g` and the first `n` coefficients `coeffs` of
/// `L` (one channel per call; see the module docs): `sum g^l L_lm Y_lm(-wo)`. Not clamped.
#[inline]
pub fn hg_convolve(coeffs: &[f32], g: f32, wo: Vec3) -> f32 {
    let y = basis(-wo);
    let mut sum = 0.0;
    let mut gl = 1.0;
    let mut next_band = 1;
    for (i, (c, y)) in coeffs.iter().zip(y).enumerate() {
        if i == next_band * next_band {
            gl *= g;
            next_band += 1;
        }
        sum += c * y * gl;
    }
    sum
}

/// The relative error of band-`order` truncation for the in-scattered radiance of a uniform
/// cap of directions (half-angle `theta`, `cos_theta` its cosine) under HG `g`: the largest
/// over view directions of `|S_order(wo) - S(wo)| / S(wo)`, where `S` is the exact
/// convolution and `S_order` its truncation clamped at 0. Relative per direction, not to the
/// peak: a view that sees only side scattering of a forward phase (a light above, the camera
/// in front) sees the small `S` there, where the truncation's ringing (negative, clamped to
/// 0) is the whole value.
///
/// Both are zonal about the cap's axis, so `S(gamma) = sum_l g^l (2l + 1) / (4 pi) C_l
/// P_l(cos gamma)` with the cap's Legendre moments `C_l = 2 pi int_cos_theta^1 P_l =
/// 2 pi (P_l-1(c) - P_l+1(c)) / (2l + 1)`; the exact sum is taken to 4,000 bands (for
/// `|g| <= 0.99` the omitted tail is below 1e-17 of the first term) and both are sampled at
/// 181 angles.
pub fn cap_truncation_error(cos_theta: f32, g: f32, order: u32) -> f32 {
    cap_profile(cos_theta, g, order)
        .iter()
        .filter(|(exact, _)| *exact > 1e-12)
        .map(|(exact, truncated)| (truncated - exact).abs() / exact)
        .fold(0.0f64, f64::max) as f32
}

/// The in-scattered radiance of a uniform cap of unit radiance (cosine `cos_theta`) under HG
/// `g`, exact and truncated at band `order` (clamped at 0), at the 181 angles of 0 to 180
/// degrees between the view's `-wo` and the cap's axis (see [`cap_truncation_error`]).
pub fn cap_profile(cos_theta: f32, g: f32, order: u32) -> Vec<(f64, f64)> {
    const BANDS: usize = 4000;
    let c = cos_theta.clamp(-1.0, 1.0) as f64;
    let g = (g as f64).clamp(-0.99, 0.99);
    // P_l(c) for l = 0 ..= BANDS + 1.
    let mut p_c = vec![0.0f64; BANDS + 2];
    p_c[0] = 1.0;
    p_c[1] = c;
    for l in 1..=BANDS {
        p_c[l + 1] = ((2 * l + 1) as f64 * c * p_c[l] - l as f64 * p_c[l - 1]) / (l + 1) as f64;
    }
    // The zonal weight of band l: g^l (2l + 1) / (4 pi) C_l = g^l (P_l-1 - P_l+1) / 2, and
    // (1 - c) / 2 for l = 0.
    let mut w = vec![0.0f64; BANDS + 1];
    w[0] = 0.5 * (1.0 - c);
    let mut gl = 1.0;
    for l in 1..=BANDS {
        gl *= g;
        w[l] = gl * 0.5 * (p_c[l - 1] - p_c[l + 1]);
    }
    (0..=180)
        .map(|k| {
            let x = (k as f64).to_radians().cos();
            let (mut p0, mut p1) = (1.0f64, x);
            let (mut exact, mut truncated) = (w[0], w[0]);
            for (l, wl) in w.iter().enumerate().skip(1) {
                exact += wl * p1;
                if l as u32 <= order {
                    truncated += wl * p1;
                }
                let p2 = ((2 * l + 1) as f64 * x * p1 - l as f64 * p0) / (l + 1) as f64;
                p0 = p1;
                p1 = p2;
            }
            (exact, truncated.max(0.0))
        })
        .collect()
}

/// A bound on the relative truncation error of a source made of two parts: a compact cap
/// (cosine `cos_compact`) holding the fraction `f` of the light's energy, and the rest, itself
/// modelled as a cap (cosine `cos_rest`) in an unknown direction. Per view direction `k` of
/// the compact part's profile, the errors add (triangle inequality) and the rest contributes
/// its worst error over the least radiance it can add there:
/// `(f E_c(k) + (1 - f) max E_r) / (f S_c(k) + (1 - f) min S_r)`, each part per unit energy
/// (its profile over its solid angle). For `f = 1` it is [`cap_truncation_error`] of the
/// compact cap.
pub fn two_cap_truncation_error(f: f32, cos_compact: f32, cos_rest: f32, g: f32, order: u32) -> f32 {
    let f = f.clamp(0.0, 1.0) as f64;
    let per_energy = |cos: f32| {
        let omega = (1.0 - cos.clamp(-1.0, 1.0) as f64).max(1e-12);
        cap_profile(cos, g, order)
            .into_iter()
            .map(move |(e, t)| (e / omega, (t - e).abs() / omega))
            .collect::<Vec<_>>()
    };
    let compact = per_energy(cos_compact);
    let (rest_min, rest_err) = if f < 1.0 {
        let rest = per_energy(cos_rest);
        (
            rest.iter().map(|x| x.0).fold(f64::INFINITY, f64::min),
            rest.iter().map(|x| x.1).fold(0.0, f64::max),
        )
    } else {
        (0.0, 0.0)
    };
    compact
        .iter()
        .map(|(s, e)| (f * s + (1.0 - f) * rest_min, f * e + (1.0 - f) * rest_err))
        .filter(|(s, _)| *s > 1e-12)
        .map(|(s, e)| e / s)
        .fold(0.0f64, f64::max) as f32
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::medium::phase::hg;

    /// Directions of a Fibonacci sphere, each of solid angle `4 pi / n`.
    fn sphere_points(n: usize) -> impl Iterator<Item = Vec3> {
        let golden = std::f32::consts::PI * (3.0 - 5f32.sqrt());
        (0..n).map(move |i| {
            let z = 1.0 - (2 * i + 1) as f32 / n as f32;
            let r = (1.0 - z * z).max(0.0).sqrt();
            let phi = golden * i as f32;
            Vec3::new(r * phi.cos(), r * phi.sin(), z)
        })
    }

    #[test]
    fn the_basis_is_orthonormal() {
        let n = 200_000;
        let mut gram = [[0.0f64; MAX_COEFFS]; MAX_COEFFS];
        for w in sphere_points(n) {
            let y = basis(w);
            for i in 0..MAX_COEFFS {
                for j in 0..MAX_COEFFS {
                    gram[i][j] += (y[i] * y[j]) as f64;
                }
            }
        }
        let dw = 4.0 * std::f64::consts::PI / n as f64;
        for (i, row) in gram.iter().enumerate() {
            for (j, v) in row.iter().enumerate() {
                let want = if i == j { 1.0 } else { 0.0 };
                assert!((v * dw - want).abs() < 1e-3, "({i}, {j}): {}", v * dw);
            }
        }
        assert_eq!(
            [band(0), band(3), band(4), band(8), band(9), band(15)],
            [0, 1, 2, 2, 3, 3]
        );
    }

    /// For a function inside the stored bands the convolution is exact: a numeric
    /// `int p(wo, wi) L(wi) dwi` with the crate's `hg` matches `hg_convolve`, for g of both
    /// signs (the sign check: with g > 0 the lobe sits on -wo).
    #[test]
    fn the_hg_convolution_of_band_limited_radiance_is_exact() {
        // L = 1 + 0.8 x - 0.5 z + 0.3 xy + 0.2 y(3x^2 - y^2), positive, within band 3.
        let l = |w: Vec3| 1.0 + 0.8 * w.x - 0.5 * w.z + 0.3 * w.x * w.y + 0.2 * w.y * (3.0 * w.x * w.x - w.y * w.y);
        let n = 400_000;
        let dw = 4.0 * std::f32::consts::PI / n as f32;
        let mut coeffs = [0.0f64; MAX_COEFFS];
        for w in sphere_points(n) {
            for (c, y) in coeffs.iter_mut().zip(basis(w)) {
                *c += (l(w) * y * dw) as f64;
            }
        }
        let coeffs = coeffs.map(|c| c as f32);
        for g in [-0.5f32, 0.0, 0.3, 0.6] {
            for wo in [Vec3::X, Vec3::new(0.3, -0.5, 0.8).normalize(), -Vec3::Z] {
                let numeric: f64 = sphere_points(n).map(|wi| (hg(wo.dot(wi), g) * l(wi) * dw) as f64).sum();
                let got = hg_convolve(&coeffs, g, wo) as f64;
                assert!(
                    (got - numeric).abs() < 2e-3 * numeric,
                    "g {g} wo {wo}: {got} vs {numeric}"
                );
            }
        }
    }

    #[test]
    fn the_two_cap_bound_is_the_caps_own_error_at_its_ends_and_grows_with_the_compact_share() {
        let (compact, wide) = (6f32.to_radians().cos(), 60f32.to_radians().cos());
        for g in [0.2f32, 0.5] {
            let alone = cap_truncation_error(compact, g, 3);
            assert!((two_cap_truncation_error(1.0, compact, wide, g, 3) - alone).abs() <= 1e-4 * alone);
            // No compact part: the rest's worst error over its least radiance, at least its
            // own per-direction error.
            assert!(two_cap_truncation_error(0.0, compact, wide, g, 3) >= cap_truncation_error(wide, g, 3));
            let shares = [0.2f32, 0.5, 0.8].map(|f| two_cap_truncation_error(f, compact, wide, g, 3));
            assert!(shares[0] < shares[1] && shares[1] < shares[2], "g {g}: {shares:?}");
        }
        // Isotropic: exact at band 0 whatever the parts.
        assert!(two_cap_truncation_error(0.7, compact, wide, 0.0, 3) < 1e-6);
    }

    #[test]
    fn the_cap_error_grows_as_the_source_shrinks_and_the_phase_sharpens() {
        // Isotropic phase: only band 0 matters, no error at any order.
        assert!(cap_truncation_error(0.9, 0.0, 2) < 1e-4);
        // A whole sphere of directions: constant, exact.
        assert!(cap_truncation_error(-1.0, 0.8, 2) < 1e-4);
        let wide = cap_truncation_error(50f32.to_radians().cos(), 0.8, 2);
        let compact = cap_truncation_error(10f32.to_radians().cos(), 0.8, 2);
        assert!(compact > wide, "{compact} vs {wide}");
        assert!(cap_truncation_error(10f32.to_radians().cos(), 0.8, 3) < compact);
        assert!(cap_truncation_error(10f32.to_radians().cos(), 0.3, 2) < compact);
        // A compact source under strong forward scattering is far off at band 2 (its side
        // scattering is clamped to nothing).
        assert!(compact > 1.0, "{compact}");
    }
}
