//! Ray marching of a density field: the optical-depth integral along a segment.
//!
//! The segment `[0, length]` is split into `n` equal strata and each is sampled once at the
//! same random offset `u` within its stratum, `s_k = (k + u) length / n` (systematic
//! sampling, pbrt-v2's `SingleScatteringIntegrator`): the estimate of `integral d(x(s)) ds` is
//! unbiased for any density (averaged over `u`, the samples cover the segment uniformly) and
//! its error is noise, not banding. One offset per ray rather than one per stratum makes the
//! sample points an arithmetic progression, which a grid steps through in index space
//! ([`crate::field::ScalarField::sum_along`]); for a smooth density it is also the more
//! accurate of the two (its error falls faster with `n`). The march stops early once even the least
//! extinguishing channel has transmittance below the scene's `min_transmittance`
//! (`d_cut`), which bounds the bias by that fraction.
//!
//! Generic over the concrete field type, so the loop is monomorphised per field (dispatch
//! once per ray). Positions are object space (the caller subtracts the object origin).

use glam::Vec3;

use crate::field::ScalarField;
use crate::sampling::Pcg32;

/// The density integral along a segment and how many field evaluations it took.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MarchResult {
    /// `integral d ds` over the marched part, scene units times density.
    pub density_integral: f32,
    /// Field evaluations made.
    pub evals: u32,
}

/// Integrates `field` from `origin` along unit `dir` over `[0, length]` with `steps` strata,
/// at an offset drawn from `rng`. Stops once the integral exceeds `d_cut`.
#[inline]
pub fn density_integral<F: ScalarField>(
    field: &F,
    origin: Vec3,
    dir: Vec3,
    length: f32,
    steps: u32,
    d_cut: f32,
    rng: &mut Pcg32,
) -> MarchResult {
    density_integral_at(field, origin, dir, length, steps, d_cut, rng.next_f32())
}

/// [`density_integral`] at the given offset `u` in [0, 1) (a sampler's value).
#[inline]
pub fn density_integral_at<F: ScalarField>(
    field: &F,
    origin: Vec3,
    dir: Vec3,
    length: f32,
    steps: u32,
    d_cut: f32,
    u: f32,
) -> MarchResult {
    let dt = length / steps as f32;
    // `sum * dt > d_cut`, without a multiply per step.
    let stop = if dt > 0.0 { d_cut / dt } else { f32::INFINITY };
    let (sum, evals) = field.sum_along(origin, dir * dt, u, steps, stop);
    MarchResult {
        density_integral: sum * dt,
        evals,
    }
}

/// The density integral beyond which `exp(-sigma_t_min * D) < min_transmittance`.
#[inline]
pub fn cutoff(sigma_t_min: f32, min_transmittance: f32) -> f32 {
    if min_transmittance <= 0.0 || sigma_t_min <= 0.0 {
        f32::INFINITY
    } else {
        -min_transmittance.ln() / sigma_t_min
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::ConstantDensity;
    use crate::field::EvalKind;

    struct Linear;
    impl ScalarField for Linear {
        const KIND: EvalKind = EvalKind::Noise;
        fn eval(&self, p: Vec3) -> f32 {
            p.x
        }
    }

    #[test]
    fn constant_density_integral_is_exact() {
        let mut rng = Pcg32::new(1, 2);
        let r = density_integral(
            &ConstantDensity { value: 2.0 },
            Vec3::ZERO,
            Vec3::X,
            3.0,
            17,
            f32::INFINITY,
            &mut rng,
        );
        assert!((r.density_integral - 6.0).abs() < 1e-5);
        assert_eq!(r.evals, 17);
    }

    #[test]
    fn linear_density_integral_is_unbiased() {
        let mut rng = Pcg32::new(5, 2);
        let mut mean = 0.0;
        let n = 20_000;
        for _ in 0..n {
            mean +=
                density_integral(&Linear, Vec3::ZERO, Vec3::X, 2.0, 4, f32::INFINITY, &mut rng).density_integral as f64;
        }
        assert!((mean / n as f64 - 2.0).abs() < 5e-3, "{}", mean / n as f64);
    }

    #[test]
    fn stops_once_opaque() {
        let mut rng = Pcg32::new(1, 2);
        let r = density_integral(
            &ConstantDensity { value: 1.0 },
            Vec3::ZERO,
            Vec3::X,
            100.0,
            100,
            cutoff(1.0, 1e-4),
            &mut rng,
        );
        assert!(r.evals < 12, "{}", r.evals);
        assert!(cutoff(0.0, 1e-4).is_infinite());
    }
}
