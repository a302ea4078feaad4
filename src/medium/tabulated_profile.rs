//! One material's tabulated diffusion profile: the table of [`super::profile_table`] looked up at
//! the material's reduced albedo per RGB channel and scaled to scene units, and the colour
//! inversion of `diffuse_reflectance` + `mean_free_path` through the table's total reflectance
//! (pbrt-v4's `SubsurfaceFromDiffuse` with `InvertCatmullRom`; Pharr, Jakob and Humphreys,
//! *Physically Based Rendering*, 4th ed., section 11.4.4).
//!
//! `R(r)` here is in inverse scene units squared, per unit flux entered at the point of
//! incidence, normalised by the exit lobe's `c` (see [`super::profile_table`]); the radiance
//! leaving is `exit_factor(cos_o) * sum R E A`, the table's measured exit distribution in place
//! of the dipole's `F_t(w_o) / pi`, with the table's flux. Evaluation costs one `ln` per
//! call (shared by the channels: `ln(sigma_t' r) = ln r + ln sigma_t'`) and a four-tap uniform
//! Catmull-Rom spline in `ln r` per channel.

use super::catmull_rom;
use super::half_space_mc::EXIT_BINS;
use super::profile_table::{embedded, exit_normalisation, ProfileTable, TableError};
use crate::spectrum::Rgb;

/// Radii per channel (the table's grid, pbrt-v4's 64).
pub const RADII: usize = 64;

/// How many disc radii from the exit point [`TabulatedProfile::disc_averaged`] averages over.
pub const NEAR_DISCS: f32 = 6.0;

/// The tabulated profile of one homogeneous medium, per channel. Lengths in scene units.
#[derive(Clone, Debug, PartialEq)]
pub struct TabulatedProfile {
    /// `R(r_j)` in mean free paths^-2 at the channel's reduced albedo, node by node.
    radial: [[f32; RADII]; 3],
    /// `ln sigma_t' - ln r_1` per channel, to turn `ln r` into a node coordinate.
    offset: [f32; 3],
    /// `sigma_t'^2 / c` per channel (0 for an empty channel).
    scale: [f32; 3],
    /// `1 / ln(ratio)` of the radial grid.
    inv_ln_ratio: f32,
    /// Reduced albedo `alpha'` per channel.
    pub alpha_prime: Rgb,
    /// Reduced extinction `sigma_t'`, inverse scene units.
    pub sigma_t_prime: Rgb,
    /// The table's total reflectance (all orders, per unit entered flux) at `alpha'`.
    pub total: Rgb,
    /// The table's reflectance of orders `>= 2` at `alpha'` (what the profile integrates to,
    /// times `1 / c`, up to interpolation and the tail beyond the last radius).
    pub multiple: Rgb,
    /// The exit lobe's normalisation `c` at the medium's index.
    pub c: f32,
    /// Per channel and bin of the exit cosine, `c L_k / R_multiple`: the tabulated radiance
    /// leaving a uniformly lit plane over its flux, times `c` (see [`Self::exit_factor`]).
    exit: [[f32; EXIT_BINS]; 3],
}

impl TabulatedProfile {
    /// The profile of a medium with `sigma_a`, `sigma_s` (>= 0), HG `g` and index `eta`, from
    /// the compiled-in table; an error when the table has no profile for `eta`.
    pub fn new(sigma_a: Rgb, sigma_s: Rgb, g: f32, eta: f32) -> Result<TabulatedProfile, TableError> {
        Self::from_table(embedded(), sigma_a, sigma_s, g, eta)
    }

    /// [`Self::new`] from a given table (which must have [`RADII`] radii).
    pub fn from_table(
        t: &ProfileTable,
        sigma_a: Rgb,
        sigma_s: Rgb,
        g: f32,
        eta: f32,
    ) -> Result<TabulatedProfile, TableError> {
        if t.grid.n != RADII {
            return Err(TableError::Format(format!(
                "{} radii, this build uses {RADII}",
                t.grid.n
            )));
        }
        let e = t.eta_index(eta)?;
        let rows = t.rows_of(e);
        let c = exit_normalisation(eta);
        let sigma_sp = sigma_s * (1.0 - g);
        let sigma_tp = sigma_a + sigma_sp;
        let mut out = TabulatedProfile {
            radial: [[0.0; RADII]; 3],
            offset: [0.0; 3],
            scale: [0.0; 3],
            inv_ln_ratio: (1.0 / t.grid.ratio.ln()) as f32,
            alpha_prime: Rgb::ZERO,
            sigma_t_prime: sigma_tp,
            total: Rgb::ZERO,
            multiple: Rgb::ZERO,
            c,
            exit: [[0.0; EXIT_BINS]; 3],
        };
        let (mut alpha, mut total, mut multiple) = ([0.0f32; 3], [0.0f32; 3], [0.0f32; 3]);
        for ch in 0..3 {
            if sigma_tp[ch] <= 0.0 {
                continue;
            }
            let a = (sigma_sp[ch] / sigma_tp[ch]).clamp(0.0, 1.0) as f64;
            alpha[ch] = a as f32;
            let (offset, w) = catmull_rom::weights(&t.albedos, a).expect("albedo in [0, 1]");
            // Light scattered twice or more goes as albedo^2 near 0, where the grid's first
            // step is 0.078: the spline runs through `X / rho^2` and multiplies back (else it
            // is linear in albedo there, 3.3 times too bright at albedo 0.02, ketchup's blue).
            let a2 = (a * a) as f32;
            for (k, wk) in w.iter().enumerate() {
                let i = offset + k as isize;
                if *wk == 0.0 || i < 0 || i as usize >= rows.len() {
                    continue;
                }
                let row = &rows[i as usize];
                let per_a2 = |x: &dyn Fn(&super::profile_table::Row) -> f32| per_albedo_squared(t, rows, i as usize, x);
                for j in 0..RADII {
                    out.radial[ch][j] += (*wk * per_a2(&|r| r.profile[j]) as f64) as f32 * a2;
                }
                total[ch] += (*wk * row.total.0 as f64) as f32;
                multiple[ch] += (*wk * per_a2(&|r| r.multiple.0) as f64) as f32 * a2;
                for k in 0..EXIT_BINS {
                    out.exit[ch][k] += (*wk * per_a2(&|r| r.exit[k]) as f64) as f32 * a2;
                }
            }
            let norm = if multiple[ch] > 0.0 { c / multiple[ch] } else { 0.0 };
            out.exit[ch].iter_mut().for_each(|v| *v = (*v * norm).max(0.0));
            out.offset[ch] = sigma_tp[ch].ln() - t.grid.r1.ln() as f32;
            out.scale[ch] = sigma_tp[ch] * sigma_tp[ch] / c;
        }
        out.alpha_prime = Rgb::from_array(alpha);
        out.total = Rgb::from_array(total);
        out.multiple = Rgb::from_array(multiple);
        Ok(out)
    }

    /// `R` at squared distance `r2` from the point of incidence, per scene unit squared.
    #[inline]
    pub fn rd_squared(&self, r2: f32) -> Rgb {
        let ln_r = 0.5 * r2.ln();
        let mut out = [0.0f32; 3];
        for (ch, o) in out.iter_mut().enumerate() {
            let p = &self.radial[ch];
            // Node coordinate: node j >= 1 sits at u = j.
            let u = (ln_r + self.offset[ch]) * self.inv_ln_ratio + 1.0;
            let v = if u.is_nan() || u < 1.0 {
                // Inside the first radius (or r = 0): the profile's value there.
                p[1]
            } else if u >= (RADII - 1) as f32 {
                0.0
            } else {
                let i = u as usize;
                let t = u - i as f32;
                let p0 = p[(i - 1).max(1)];
                let (p1, p2) = (p[i], p[i + 1]);
                let p3 = p[(i + 2).min(RADII - 1)];
                // Uniform Catmull-Rom (tangents (p2 - p0)/2, (p3 - p1)/2).
                let s = 2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3 + t * (3.0 * (p1 - p2) + p3 - p0);
                (p1 + 0.5 * t * (p2 - p0 + t * s)).max(0.0)
            };
            *o = v * self.scale[ch];
        }
        Rgb::from_array(out)
    }

    /// `R(r)`, per scene unit squared.
    #[inline]
    pub fn rd(&self, r: f32) -> Rgb {
        self.rd_squared(r * r)
    }

    /// This profile averaged, near the exit point, over a disc of area `area` (scene units^2):
    /// the kernel of a sum over irradiance points that each stand for `area`. Each node within
    /// [`NEAR_DISCS`] disc radii `a = sqrt(area / pi)` holds the mean of `R` over the disc of
    /// radius `a` centred at the node's distance, `(1 / pi a^2) integral R(s) l(s) ds` with `l(s)`
    /// the length of the circle of radius `s` about the exit point inside that disc (midpoint
    /// rule, 512 steps); farther nodes keep `R` (there the mean differs from it by about `a^2 /
    /// (8 d^2)` of the value, under 0.4 %). Why: the profile of orders `>= 2` is sharp as `r ->
    /// 0`, so a point sitting near the exit point adds `R(d) A` where the disc it stands for
    /// holds far less or more: the sum over an even lattice then moves by up to 3 % with the
    /// point count at the spacing the dipole needs (docs/dipole.md, "The colour round trip").
    /// The disc's mean keeps the profile's integral.
    pub fn disc_averaged(&self, area: f32) -> TabulatedProfile {
        let mut out = self.clone();
        let a = (area / std::f32::consts::PI).sqrt();
        if !(a > 0.0 && a.is_finite()) {
            return out;
        }
        for ch in 0..3 {
            if self.scale[ch] <= 0.0 {
                continue;
            }
            for j in 1..RADII {
                let d = self.node_radius(ch, j);
                if d > NEAR_DISCS * a {
                    break;
                }
                out.radial[ch][j] = self.disc_mean(ch, d, a) / self.scale[ch];
            }
        }
        out
    }

    /// The mean of channel `ch` of `R` over the disc of radius `a` centred at distance `d`.
    fn disc_mean(&self, ch: usize, d: f32, a: f32) -> f32 {
        let (lo, hi) = ((d - a).max(0.0) as f64, (d + a) as f64);
        let n = 512;
        let h = (hi - lo) / n as f64;
        let (d, a) = (d as f64, a as f64);
        let sum: f64 = (0..n)
            .map(|k| {
                let s = lo + (k as f64 + 0.5) * h;
                let arc = if s + d <= a {
                    2.0 * std::f64::consts::PI * s
                } else {
                    2.0 * s * ((s * s + d * d - a * a) / (2.0 * s * d)).clamp(-1.0, 1.0).acos()
                };
                self.rd_squared((s * s) as f32)[ch] as f64 * arc * h
            })
            .sum();
        (sum / (std::f64::consts::PI * a * a)) as f32
    }

    /// The radius of node `j` (`1..RADII`) of channel `ch`, scene units: `r_1 ratio^(j - 1) /
    /// sigma_t'` (what [`super::profile_sampling`] lays its pieces on); meaningless for an empty
    /// channel (`sigma_t' = 0`).
    pub fn node_radius(&self, ch: usize, j: usize) -> f32 {
        ((j as f32 - 1.0) / self.inv_ln_ratio - self.offset[ch]).exp()
    }

    /// The factor that turns the sum `M = sum R E A` into radiance leaving at exit cosine
    /// `cos_o` (outside), in place of the dipole's cosine lobe `F_t(cos_o) / pi`: the table's
    /// angular distribution of the multiply scattered light of a uniformly lit plane, `c L(mu_o)
    /// / R_multiple`, linear between the bins' centres. It carries the same flux as the lobe
    /// (both integrate to `c` against `cos_o`), shaped as the Monte Carlo found it.
    pub fn exit_factor(&self, cos_o: f32) -> Rgb {
        let x = (cos_o.clamp(0.0, 1.0) * EXIT_BINS as f32 - 0.5).clamp(0.0, (EXIT_BINS - 1) as f32);
        let k = (x as usize).min(EXIT_BINS - 2);
        let t = x - k as f32;
        Rgb::from_array([0, 1, 2].map(|c| self.exit[c][k] * (1.0 - t) + self.exit[c][k + 1] * t))
    }
}

/// `x(row i) / rho_i^2` of the table's albedo `rho_i` (multiply scattered quantities, which go
/// as `rho^2` near 0); at `rho_0 = 0` the line through rows 1 and 2.
fn per_albedo_squared(
    t: &ProfileTable,
    rows: &[super::profile_table::Row],
    i: usize,
    x: &dyn Fn(&super::profile_table::Row) -> f32,
) -> f32 {
    let at = |k: usize| x(&rows[k]) as f64 / (t.albedos[k] * t.albedos[k]);
    if i > 0 {
        return at(i) as f32;
    }
    let (a1, a2) = (t.albedos[1], t.albedos[2]);
    (at(1) - (at(2) - at(1)) * a1 / (a2 - a1)) as f32
}

/// `(sigma_a, sigma_s')` per channel, inverse scene units, of a medium whose tabulated total
/// reflectance (all orders, per unit entered flux, at the boundary `eta`) is `reflectance`
/// (each channel in `[0, 1)`) and whose diffuse mean free path `1 / sigma_tr`, `sigma_tr =
/// sqrt(3 sigma_a sigma_t')`, is `mean_free_path` (scene units, > 0): the same meaning of the
/// two keys as the dipole's inversion ([`super::dipole::from_diffuse_reflectance`]).
pub fn from_diffuse_reflectance(reflectance: Rgb, mean_free_path: Rgb, eta: f32) -> Result<(Rgb, Rgb), TableError> {
    let t = embedded();
    let e = t.eta_index(eta)?;
    let mut sigma_a = [0.0f32; 3];
    let mut sigma_sp = [0.0f32; 3];
    for c in 0..3 {
        let alpha = t.albedo_for(e, reflectance[c] as f64).min(1.0 - 1e-7);
        let sigma_tr = 1.0 / mean_free_path[c] as f64;
        let sigma_tp = sigma_tr / (3.0 * (1.0 - alpha)).sqrt();
        sigma_sp[c] = (alpha * sigma_tp) as f32;
        sigma_a[c] = (sigma_tp - alpha * sigma_tp) as f32;
    }
    Ok((Rgb::from_array(sigma_a), Rgb::from_array(sigma_sp)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::medium::profile_table::ETAS;

    /// `2 pi integral R(r) r dr` in scene units by the midpoint rule in `ln r`.
    fn integral(p: &TabulatedProfile, c: usize) -> f64 {
        let (lo, hi, n) = (
            1e-5f64 / p.sigma_t_prime[c] as f64,
            400.0 / p.sigma_t_prime[c] as f64,
            20000,
        );
        let h = (hi / lo).ln() / n as f64;
        (0..n)
            .map(|k| {
                let r = lo * ((k as f64 + 0.5) * h).exp();
                2.0 * std::f64::consts::PI * r * r * h * p.rd(r as f32)[c] as f64
            })
            .sum()
    }

    #[test]
    fn profile_in_scene_units_integrates_to_the_table_reflectance_over_c() {
        for eta in ETAS {
            let p = TabulatedProfile::new(Rgb::new(0.02, 0.3, 2.0), Rgb::new(2.0, 1.5, 1.0), 0.0, eta).unwrap();
            for c in 0..3 {
                let want = p.multiple[c] as f64 / p.c as f64;
                let got = integral(&p, c);
                assert!(
                    (got - want).abs() < 0.015 * want,
                    "eta {eta} channel {c}: {got} vs {want}"
                );
            }
        }
    }

    /// The exit factor carries the same flux as the cosine lobe `F_t / pi` it replaces:
    /// `2 pi integral factor(mu) mu dmu = c` (within the linear interpolation's 1 %), and at
    /// eta 1, albedo 0.99, it is about 5 % above the lobe head-on (Chandrasekhar's reflection
    /// law: `w (H(1)^2 - 1) / 8` against `R_multiple`; `chandrasekhar::tests::head_on_table`).
    #[test]
    fn exit_factor_keeps_the_flux_of_the_cosine_lobe() {
        for eta in ETAS {
            let p = TabulatedProfile::new(Rgb::new(0.01, 0.3, 3.0), Rgb::new(1.0, 1.0, 1.0), 0.0, eta).unwrap();
            let n = 2000;
            let flux: Rgb = (0..n)
                .map(|k| {
                    let mu = (k as f32 + 0.5) / n as f32;
                    p.exit_factor(mu) * (2.0 * std::f32::consts::PI * mu / n as f32)
                })
                .fold(Rgb::ZERO, |a, b| a + b);
            assert!(
                ((flux - Rgb::splat(p.c)) / p.c).abs().max_element() < 0.01,
                "eta {eta}: {flux} vs {}",
                p.c
            );
        }
        let p = TabulatedProfile::new(Rgb::splat(0.01), Rgb::splat(0.99), 0.0, 1.0).unwrap();
        let head_on = p.exit_factor(1.0).x * std::f32::consts::PI;
        assert!(head_on > 1.0 && head_on < 1.15, "{head_on}");
    }

    /// Between the table's albedos the multiple reflectance is the half-space Monte Carlo's,
    /// within 3 % and 3 standard errors, near albedo 0 too (where it goes as albedo^2 and the
    /// grid's first step is 0.078: ketchup's blue is 0.02).
    #[test]
    fn multiple_reflectance_between_the_nodes_is_the_monte_carlos() {
        use crate::medium::half_space_mc::{estimate, HalfSpace, RadialGrid};
        for (k, albedo) in [0.02f32, 0.05, 0.5].into_iter().enumerate() {
            let p = TabulatedProfile::new(Rgb::splat(1.0 - albedo), Rgb::splat(albedo), 0.0, 1.3).unwrap();
            let m = HalfSpace {
                albedo: albedo as f64,
                g: 0.0,
                eta: 1.3,
            };
            let (mc, se) = estimate(m, RadialGrid::PBRT, 8, 4000, 40 + k as u64).multiple;
            let got = p.multiple.x as f64;
            assert!(
                (got - mc).abs() < 0.03 * mc + 3.0 * se,
                "albedo {albedo}: table {got} vs Monte Carlo {mc} +- {se}"
            );
        }
    }

    #[test]
    fn profile_is_finite_non_negative_and_falls_far_out() {
        let p = TabulatedProfile::new(Rgb::new(0.01, 0.1, 1.0), Rgb::splat(10.0), 0.0, 1.3).unwrap();
        for r in [0.0f32, 1e-6, 1e-3, 0.05, 0.3, 1.0, 3.0, 10.0, 30.0] {
            let v = p.rd(r);
            assert!(v.is_finite() && v.min_element() >= 0.0, "{r}: {v}");
        }
        assert!(p.rd(0.3).cmplt(p.rd(0.01)).all());
        assert_eq!(p.rd(1e4), Rgb::ZERO);
        // An empty channel has a zero profile.
        let empty = TabulatedProfile::new(Rgb::new(0.0, 1.0, 1.0), Rgb::new(0.0, 1.0, 1.0), 0.0, 1.0).unwrap();
        assert_eq!(empty.rd(0.1).x, 0.0);
    }

    #[test]
    fn anisotropy_enters_through_the_reduced_coefficients() {
        let a = TabulatedProfile::new(Rgb::splat(0.1), Rgb::splat(4.0), 0.75, 1.3).unwrap();
        let b = TabulatedProfile::new(Rgb::splat(0.1), Rgb::splat(1.0), 0.0, 1.3).unwrap();
        assert!((a.rd(0.3) - b.rd(0.3)).abs().max_element() < 1e-5 * b.rd(0.3).max_element());
    }

    #[test]
    fn untabulated_eta_is_an_error() {
        let e = TabulatedProfile::new(Rgb::ONE, Rgb::ONE, 0.0, 1.33).unwrap_err();
        assert_eq!(e, TableError::Eta(1.33));
        assert!(from_diffuse_reflectance(Rgb::splat(0.5), Rgb::ONE, 1.2).is_err());
    }

    /// The disc-averaged profile keeps the integral (within the quadratures' 1 %), is the
    /// profile far from the exit point, and at the exit point is the disc's mean: finite and
    /// below the sharp profile's value there.
    #[test]
    fn the_disc_average_keeps_the_integral_and_the_far_profile() {
        let p = TabulatedProfile::new(Rgb::new(0.05, 0.5, 7.0), Rgb::new(5.0, 4.5, 3.0), 0.0, 1.3).unwrap();
        let area = 0.01f32;
        let q = p.disc_averaged(area);
        let a = (area / std::f32::consts::PI).sqrt();
        for c in 0..3 {
            let (i, j) = (integral(&p, c), integral(&q, c));
            assert!((i - j).abs() < 0.01 * i, "channel {c}: {i} vs {j}");
            let far = 8.0 * a;
            assert_eq!(p.rd(far)[c], q.rd(far)[c]);
            assert!(q.rd(0.0)[c] < 0.5 * p.rd(0.0)[c], "channel {c}");
            // The disc's mean at the exit point, directly: (1 / pi a^2) integral_0^a R 2 pi s ds.
            let n = 4000;
            let mean: f64 = (0..n)
                .map(|k| {
                    let s = (k as f64 + 0.5) / n as f64 * a as f64;
                    p.rd(s as f32)[c] as f64 * 2.0 * s / (a as f64 * a as f64) * (a as f64 / n as f64)
                })
                .sum();
            let got = q.rd(0.0)[c] as f64;
            assert!((got - mean).abs() < 0.03 * mean, "channel {c}: {got} vs {mean}");
        }
        assert_eq!(p.disc_averaged(0.0), p);
    }

    /// Colour inversion: the asked total reflectance comes back from the table at the inverted
    /// albedo, and the mean free path from the coefficients.
    #[test]
    fn diffuse_reflectance_inversion_round_trips() {
        for eta in ETAS {
            let colour = Rgb::new(0.83, 0.41, 0.05);
            let mfp = Rgb::new(1.2, 0.5, 0.25);
            let (sigma_a, sigma_sp) = from_diffuse_reflectance(colour, mfp, eta).unwrap();
            assert!(sigma_a.min_element() > 0.0 && sigma_sp.min_element() > 0.0);
            let p = TabulatedProfile::new(sigma_a, sigma_sp, 0.0, eta).unwrap();
            assert!(
                (p.total - colour).abs().max_element() < 2e-4,
                "eta {eta}: {} vs {colour}",
                p.total
            );
            let sigma_tr = (3.0 * sigma_a * (sigma_a + sigma_sp)).powf(0.5);
            assert!(((Rgb::ONE / sigma_tr - mfp) / mfp).abs().max_element() < 1e-4);
        }
    }
}
