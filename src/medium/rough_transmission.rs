//! How much of a delta light's smooth-boundary transmission a rough boundary keeps, over the
//! whole of its transmission lobe: the factor `Q(cos_l)` by which the light caches turn the
//! smooth exact connection into the rough one ([`crate::integrator::exact_light_cache`];
//! issue 22, "the light caches store what it computes"). Unitless; directions in the local
//! frame of the outward normal.
//!
//! Light of irradiance `E` (normal to its direction) arriving from outside along `w_l` at
//! `cos_l = w_l . n` gives, inside, at a point near the boundary:
//! - a smooth boundary: a delta of radiance along the refracted `w_t`, whose integral over
//!   directions is `int L dw = (1 - F(cos_l)) E cos_l / cos_t` (`F` Fresnel's, `cos_t` the
//!   refracted cosine: the flux `(1 - F) E cos_l` per unit area through a beam of cross
//!   section `cos_t`);
//! - a rough one: `L(w) = f(w, w_l) E cos_l`, spread over a lobe about `w_t`, whose integral
//!   is `E cos_l int f(w, w_l) dw` ([`RoughDielectric::eval`], radiance mode).
//!
//! Their ratio `Q = cos_t int f(w, w_l) dw / (1 - F(cos_l))` is the lobe's share of the smooth
//! transmission: 1 in the smooth limit, below 1 where the microfacets' masking and shadowing
//! and their own Fresnel take more, at grazing light most. The light caches store the smooth
//! exact connection (the Snell path's depth, ray-tube lensing, Fresnel and visibility) times
//! `Q` at its exit and the Snell direction; what that leaves out is the lobe's own spread
//! (the lookup's phase function is taken at the lobe's centre, and the depth and lensing of
//! the lobe's other exit points are those of the centre's), second order in the lobe's width
//! (`alpha (1 - 1 / eta)` radians about normal incidence), measured against the rough
//! connection's unbiased estimator in `src/integrator/rough_light_cache_tests.rs`.
//!
//! The integral is estimated once per boundary at [`TABLE_SIZE`] cosines from
//! [`SAMPLES`] transmission samples each: by reciprocity (`f(w, w_l) = eta^2 f(w_l, w)`,
//! the module docs of [`RoughDielectric`]) it is `eta^2 E[f(w_l, w) / p(w)]` under the
//! transmitted half of the BSDF's own sampling from `w_l`
//! ([`RoughDielectric::sample_transmission`], weight `f |cos w| / p`), over the points of a
//! (0, 2)-sequence, so a table is the same on every run.

use glam::{Vec2, Vec3};

use super::fresnel::fr_dielectric;
use super::rough_dielectric::RoughDielectric;

/// The roughest boundary whose delta lights are cached with `Q` (alpha 0.01). Measured
/// (`src/integrator/rough_light_cache_tests.rs`, 40 random points of a homogeneous unit sphere
/// of `sigma_t` 4 and eta 1.3 under a point light, random view directions, 20,000 samples of
/// the rough connection each, standard error about 1.7 %): at roughness 0.1 the model is within
/// 4 % of the rough connection wherever the Snell path's outside cosine is above 0.05 (the
/// voxels below [`GRAZING_COS`] take the rough connection); at roughness 0.3 it is 5 to 40 %
/// too bright below an outside cosine of 0.6, at 0.5 up to 2x: the lobe's exit points see other
/// depths through a dense medium and its mean direction leaves the Snell direction, first-order
/// effects of its width that `Q` does not hold. Rougher boundaries' caches integrate the lobe
/// at each voxel ([`crate::integrator::rough_lobe_cache`]).
pub const MAX_CACHED_ROUGHNESS: f32 = 0.1;

/// The Snell path's outside cosine below which a rough boundary's cache voxel is marked for the
/// rough connection ([`crate::integrator::exact_light_cache::NO_PATH`]): near grazing the lobe
/// is cut by the horizon and `Q` by the table's steep end (at roughness 0.1 the model was 12 %
/// off at 0.049 and 32 to 59 % off below 0.015).
pub const GRAZING_COS: f32 = 0.1;

/// Cosines in the table, uniform in `cos_l` on (0, 1].
pub const TABLE_SIZE: usize = 64;

/// Transmission samples per tabulated cosine.
pub const SAMPLES: u32 = 4096;

/// `Q(cos_l)` of one rough boundary, tabulated (module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct RoughTransmission {
    /// `Q` at `cos_l = (k + 1) / TABLE_SIZE`, `k = 0 .. TABLE_SIZE`.
    q: Vec<f32>,
}

impl RoughTransmission {
    /// The table of boundary `b` (smooth: `Q = 1` everywhere).
    pub fn new(b: RoughDielectric) -> Self {
        let q = (0..TABLE_SIZE)
            .map(|k| {
                if b.is_rough() {
                    ratio(b, (k + 1) as f32 / TABLE_SIZE as f32, SAMPLES)
                } else {
                    1.0
                }
            })
            .collect();
        RoughTransmission { q }
    }

    /// `Q` at `cos_l` (the light's cosine to the outward normal, outside), linear between the
    /// tabulated cosines and toward 0 below the first (the grazing limit, where no light
    /// enters).
    #[inline]
    pub fn at(&self, cos_l: f32) -> f32 {
        let x = cos_l.clamp(0.0, 1.0) * TABLE_SIZE as f32 - 1.0;
        if x <= 0.0 {
            return self.q[0] * (x + 1.0).max(0.0);
        }
        let i = (x.floor() as usize).min(TABLE_SIZE - 2);
        let t = x - i as f32;
        self.q[i] + t * (self.q[i + 1] - self.q[i])
    }
}

impl RoughTransmission {
    /// `Q` for a Snell path whose inside direction makes cosine `cos_t` with the normal at its
    /// exit, at relative index `eta` (inside over outside): [`Self::at`] of the outside cosine
    /// `cos_l = sqrt(1 - eta^2 (1 - cos_t^2))`; 0 beyond the critical angle.
    #[inline]
    pub fn at_inside(&self, cos_t: f32, eta: f32) -> f32 {
        let c = 1.0 - eta * eta * (1.0 - cos_t * cos_t);
        if c <= 0.0 {
            return 0.0;
        }
        self.at(c.sqrt())
    }
}

/// `Q(cos_l)` of boundary `b` from `n` samples (module docs).
pub fn ratio(b: RoughDielectric, cos_l: f32, n: u32) -> f32 {
    let normal = Vec3::Z;
    let w_l = Vec3::new((1.0 - cos_l * cos_l).max(0.0).sqrt(), 0.0, cos_l);
    let f_smooth = 1.0 - fr_dielectric(cos_l, b.eta);
    // Snell: the refracted cosine inside.
    let sin_t2 = (1.0 - cos_l * cos_l) / (b.eta * b.eta);
    let cos_t = (1.0 - sin_t2).max(0.0).sqrt();
    if f_smooth <= 0.0 || cos_t <= 0.0 {
        return 0.0;
    }
    let mut sum = 0.0f64;
    for k in 0..n {
        let u = Vec2::new(sobol_burley::sample(k, 0, 0x5eed), sobol_burley::sample(k, 1, 0x5eed));
        if let Some((w, weight)) = b.sample_transmission(w_l, normal, u) {
            let cos_w = w.dot(normal).abs();
            if cos_w > 0.0 {
                sum += (weight / cos_w) as f64;
            }
        }
    }
    let integral = b.eta as f64 * b.eta as f64 * sum / n as f64;
    (cos_t as f64 * integral / f_smooth as f64) as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    /// In the smooth limit the lobe carries the smooth transmission: `Q -> 1` at every
    /// cosine as the roughness falls.
    #[test]
    fn q_tends_to_one_as_the_boundary_gets_smooth() {
        for eta in [1.3f32, 1.5] {
            for cos_l in [1.0f32, 0.7, 0.4] {
                let q = ratio(RoughDielectric { roughness: 0.02, eta }, cos_l, 4096);
                assert!((q - 1.0).abs() < 0.01, "eta {eta}, cos {cos_l}: Q {q}");
            }
        }
    }

    /// The integral against an independent quadrature: `int f(w, w_l) dw` over the inside
    /// hemisphere by a fine midpoint rule in `(cos, phi)` of the BSDF evaluated directly (no
    /// reciprocity, no sampling), at roughness 0.5 where the lobe is wide enough for the grid.
    #[test]
    fn q_matches_a_direct_quadrature() {
        let b = RoughDielectric {
            roughness: 0.5,
            eta: 1.4,
        };
        for cos_l in [0.95f32, 0.6, 0.3] {
            let w_l = Vec3::new((1.0 - cos_l * cos_l).sqrt(), 0.0, cos_l);
            let (nc, np) = (800, 400);
            let mut integral = 0.0f64;
            for i in 0..nc {
                let c = (i as f32 + 0.5) / nc as f32; // |cos| of the inside direction
                let s = (1.0 - c * c).sqrt();
                for j in 0..np {
                    let phi = std::f32::consts::TAU * (j as f32 + 0.5) / np as f32;
                    let w = Vec3::new(s * phi.cos(), s * phi.sin(), -c);
                    integral += b.eval(w, w_l, Vec3::Z) as f64;
                }
            }
            integral *= (1.0 / nc as f64) * (std::f64::consts::TAU / np as f64);
            let cos_t = (1.0 - (1.0 - cos_l * cos_l) / (b.eta * b.eta)).sqrt();
            let want = cos_t as f64 * integral / (1.0 - fr_dielectric(cos_l, b.eta)) as f64;
            let got = ratio(b, cos_l, 16_384) as f64;
            assert!((got - want).abs() < 0.01 * want, "cos {cos_l}: {got} vs {want}");
        }
    }

    /// About normal incidence the lobe keeps the smooth transmission (to 1 %), toward grazing
    /// far more (tilted microfacets face the light where the smooth boundary reflects nearly
    /// all: 1.8x at an outside cosine of 0.1 at roughness 0.3); the table rises monotonically,
    /// reads its own entries and goes to 0 at grazing.
    #[test]
    fn q_rises_toward_grazing_and_the_table_interpolates() {
        let b = RoughDielectric {
            roughness: 0.3,
            eta: 1.3,
        };
        let t = RoughTransmission::new(b);
        assert!((t.at(1.0) - 1.0).abs() < 0.01, "{}", t.at(1.0));
        assert!(t.at(0.1) > 1.5 && t.at(0.1) < 2.2, "{}", t.at(0.1));
        for k in 1..TABLE_SIZE {
            let (a, c) = (k as f32 / TABLE_SIZE as f32, (k + 1) as f32 / TABLE_SIZE as f32);
            assert!(
                t.at(a) >= t.at(c) - 1e-3,
                "not monotonic at {a}: {} < {}",
                t.at(a),
                t.at(c)
            );
        }
        let k = 31;
        let c = (k + 1) as f32 / TABLE_SIZE as f32;
        assert!((t.at(c) - ratio(b, c, SAMPLES)).abs() < 1e-6);
        assert_eq!(t.at(0.0), 0.0);
        let smooth = RoughTransmission::new(RoughDielectric {
            roughness: 0.0,
            eta: 1.5,
        });
        assert_eq!(smooth.at(0.37), 1.0);
    }
}
