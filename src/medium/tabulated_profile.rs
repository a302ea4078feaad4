//! One material's tabulated diffusion profile: the table of [`super::profile_table`] looked up at
//! the material's reduced albedo per RGB channel and scaled to scene units, and the colour
//! inversion of `diffuse_reflectance` + `mean_free_path` through the table's total reflectance
//! (pbrt-v4's `SubsurfaceFromDiffuse` with `InvertCatmullRom`; Pharr, Jakob and Humphreys,
//! *Physically Based Rendering*, 4th ed., section 11.4.4).
//!
//! `R(r)` here is in inverse scene units squared, per unit flux entered at the point of
//! incidence, normalised by the exit lobe's `c` (see [`super::profile_table`]); the radiance
//! leaving is `sum R'(r, cos_o) E A` with the kernel [`TabulatedProfile::shaped`] `R' = R f_g(r)
//! (cos_o)`: the table's measured exit distribution of the light leaving at distance `r` from its
//! entry (7 groups of `r`, linear in `ln r` between them) in place of the dipole's `F_t(w_o) /
//! pi`, each group's carrying the table's flux. Between the table's boundary indices the rows
//! are interpolated in `eta` ([`super::profile_table::ProfileTable::rows_at`]). Evaluation costs one `ln` per
//! call (shared by the channels: `ln(sigma_t' r) = ln r + ln sigma_t'`) and a four-tap uniform
//! Catmull-Rom spline in `ln r` per channel.

use super::catmull_rom;
use super::half_space_mc::{exit_bin_weight, EXIT_BINS, EXIT_GROUPS, EXIT_GROUP_EDGES};
use super::profile_table::{embedded, embedded_rows, exit_normalisation, ProfileTable, TableError};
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
    /// Per channel, exit-radius group and bin, `c L_gk / F_g`: the radiance of the light
    /// leaving at distances in group `g` from its entry over that group's flux, times `c`
    /// (see [`Self::shaped`]).
    exit_by_radius: [[[f32; EXIT_BINS]; EXIT_GROUPS]; 3],
    /// Per radial node, its place among the exit-radius groups' centres: group `floor(u)`
    /// weighted `1 - fract(u)`, the next `fract(u)` (linear in `ln r`).
    node_group: [f32; RADII],
}

/// The exit-radius groups' centres (mean free paths): geometric means of their edges, half
/// a doubling in from the first edge and out from the last.
fn group_centres() -> [f64; EXIT_GROUPS] {
    let e = EXIT_GROUP_EDGES;
    let mut c = [0.0; EXIT_GROUPS];
    c[0] = e[0] / std::f64::consts::SQRT_2;
    for g in 1..EXIT_GROUPS - 1 {
        c[g] = (e[g - 1] * e[g]).sqrt();
    }
    c[EXIT_GROUPS - 1] = e[e.len() - 1] * std::f64::consts::SQRT_2;
    c
}

/// The group coordinate `u` of optical radius `r` (see `TabulatedProfile::node_group`),
/// clamped to the first and last centre.
fn group_coordinate(r: f64) -> f32 {
    let c = group_centres();
    if r <= c[0] {
        return 0.0;
    }
    let i = c.partition_point(|&v| v <= r);
    if i >= EXIT_GROUPS {
        return (EXIT_GROUPS - 1) as f32;
    }
    let (a, b) = (c[i - 1], c[i]);
    (i - 1) as f32 + ((r / a).ln() / (b / a).ln()) as f32
}

/// The share of a row's multiply scattered flux below which an exit-radius group's shape is
/// too noisy to fit (its 16 bins hold a few thousand exits or fewer; the table tool prints
/// each group's share and noise): such a group takes its inner neighbour's (see
/// `group_shapes`).
pub const MIN_GROUP_SHARE: f64 = 0.005;

impl TabulatedProfile {
    /// The profile of a medium with `sigma_a`, `sigma_s` (>= 0), HG `g` and index `eta`, from
    /// the compiled-in table; an error when the table has no profile for `eta`.
    pub fn new(sigma_a: Rgb, sigma_s: Rgb, g: f32, eta: f32) -> Result<TabulatedProfile, TableError> {
        Self::from_rows(embedded(), &embedded_rows(eta)?, sigma_a, sigma_s, g, eta)
    }

    /// [`Self::new`] from a given table (which must have [`RADII`] radii).
    pub fn from_table(
        t: &ProfileTable,
        sigma_a: Rgb,
        sigma_s: Rgb,
        g: f32,
        eta: f32,
    ) -> Result<TabulatedProfile, TableError> {
        let rows = t.rows_at(eta)?;
        Self::from_rows(t, &rows, sigma_a, sigma_s, g, eta)
    }

    /// [`Self::from_table`] with the table's rows at `eta` given ([`ProfileTable::rows_at`]).
    pub fn from_rows(
        t: &ProfileTable,
        rows: &[super::profile_table::Row],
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
            exit_by_radius: [[[0.0; EXIT_BINS]; EXIT_GROUPS]; 3],
            node_group: [0.0; RADII],
        };
        for (j, u) in out.node_group.iter_mut().enumerate() {
            *u = group_coordinate(t.grid.radius(j.max(1)));
        }
        let (mut alpha, mut total, mut multiple) = ([0.0f32; 3], [0.0f32; 3], [0.0f32; 3]);
        for ch in 0..3 {
            if sigma_tp[ch] <= 0.0 {
                continue;
            }
            let a = (sigma_sp[ch] / sigma_tp[ch]).clamp(0.0, 1.0) as f64;
            alpha[ch] = a as f32;
            let (offset, w) = catmull_rom::weights(&t.albedos, a).expect("albedo in [0, 1]");
            let mut se2 = [0.0f32; RADII];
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
                for (j, (v, e2)) in out.radial[ch].iter_mut().zip(se2.iter_mut()).enumerate() {
                    *v += (*wk * per_a2(&|r| r.profile[j]) as f64) as f32 * a2;
                    *e2 += ((*wk * per_a2(&|r| r.profile_se[j]) as f64) as f32 * a2).powi(2);
                }
                total[ch] += (*wk * row.total.0 as f64) as f32;
                multiple[ch] += (*wk * per_a2(&|r| r.multiple.0) as f64) as f32 * a2;
                for g in 0..EXIT_GROUPS {
                    for k in 0..EXIT_BINS {
                        let v = (*wk * per_a2(&|r| r.exit[g * EXIT_BINS + k]) as f64) as f32 * a2;
                        out.exit_by_radius[ch][g][k] += v;
                        out.exit[ch][k] += v;
                    }
                }
            }
            let norm = if multiple[ch] > 0.0 { c / multiple[ch] } else { 0.0 };
            out.exit[ch].iter_mut().for_each(|v| *v = (*v * norm).max(0.0));
            out.exit_by_radius[ch] = group_shapes(&out.exit[ch], &out.exit_by_radius[ch], c);
            pool_noisy_core(&mut out.radial[ch], &se2, t.grid.ratio);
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
    /// `cos_o` (outside), in place of the dipole's cosine lobe `F_t(cos_o) / pi`, averaged over
    /// the radii: the table's angular distribution of the multiply scattered light of a
    /// uniformly lit plane, `c L(mu_o) / R_multiple`, linear between the bins' centres. It
    /// carries the same flux as the lobe (both integrate to `c` against `cos_o`), shaped as the
    /// Monte Carlo found it. The renderer uses [`Self::shaped`], which resolves it by radius.
    pub fn exit_factor(&self, cos_o: f32) -> Rgb {
        let (k, t) = exit_bin(cos_o);
        Rgb::from_array([0, 1, 2].map(|c| self.exit[c][k] * (1.0 - t) + self.exit[c][k + 1] * t))
    }

    /// This profile times the exit distribution at exit cosine `cos_o` (outside) of the light
    /// leaving at each node's distance from its entry (table format 3): the kernel whose sum
    /// `sum R' E A` is the radiance leaving, in place of [`Self::exit_factor`] times `sum R E
    /// A`. Per channel and exit-radius group the factor is `c L_g(mu_o) / F_g` (linear between
    /// the bins' centres), per node linear in `ln r` between the groups' centres; every
    /// group's factor integrates to `c` against `cos_o`, so the flux leaving from each radius
    /// is the profile's (a uniformly lit face exits what it did with the averaged factor),
    /// while light leaving near its entry leaves closer to the normal than light from farther
    /// out (docs/dipole.md, "The radial profile"). Costs 24 interpolations and 192 products.
    pub fn shaped(&self, cos_o: f32) -> TabulatedProfile {
        let (k, t) = exit_bin(cos_o);
        let mut out = self.clone();
        for ch in 0..3 {
            let f: [f32; EXIT_GROUPS] = std::array::from_fn(|g| {
                self.exit_by_radius[ch][g][k] * (1.0 - t) + self.exit_by_radius[ch][g][k + 1] * t
            });
            for (v, &u) in out.radial[ch].iter_mut().zip(&self.node_group) {
                let g = (u as usize).min(EXIT_GROUPS - 2);
                let s = u - g as f32;
                *v *= f[g] * (1.0 - s) + f[g + 1] * s;
            }
        }
        out
    }
}

/// The exit distribution of each exit-radius group, `c L_gk / F_g`, from the whole plane's
/// `whole` (`c L_k / R_multiple`) and the groups' raw radiances `raw` (`L_gk`, any common
/// scale). The Monte Carlo's bins are noisy (a row at albedo 0.999 has some 50 000 paths, so
/// the groups' bins are 4 % to 6 % apart by noise, against the 5 % to 15 % the shape varies
/// by radius), so the group's ratio to the whole, `q_g(mu) = (L_g(mu) / F_g) / (L(mu) / R)`,
/// which is smooth, is fitted by a quadratic in `mu` (weighted least squares over the bins'
/// centres, weights the group's flux per bin, about the inverse variance), and the group's
/// distribution is `whole * q_g`, renormalised to carry `c`. A group holding less than
/// [`MIN_GROUP_SHARE`] of the flux takes its inner neighbour's ratio (the first, 1).
fn group_shapes(
    whole: &[f32; EXIT_BINS],
    raw: &[[f32; EXIT_BINS]; EXIT_GROUPS],
    c: f32,
) -> [[f32; EXIT_BINS]; EXIT_GROUPS] {
    let flux =
        |l: &[f32; EXIT_BINS]| -> f64 { l.iter().enumerate().map(|(k, v)| *v as f64 * exit_bin_weight(k)).sum() };
    let fluxes: Vec<f64> = raw.iter().map(flux).collect();
    let total: f64 = fluxes.iter().sum();
    let whole_flux = flux(whole);
    let centre = |k: usize| (k as f64 + 0.5) / EXIT_BINS as f64 - 0.5;
    let mut q_prev = [1.0f64, 0.0, 0.0];
    let mut out = [[0.0f32; EXIT_BINS]; EXIT_GROUPS];
    for g in 0..EXIT_GROUPS {
        let q = if total > 0.0 && whole_flux > 0.0 && fluxes[g] > MIN_GROUP_SHARE * total {
            // Normal equations of the weighted fit of 1, x, x^2.
            let (mut m, mut b) = ([[0.0f64; 3]; 3], [0.0f64; 3]);
            for k in 0..EXIT_BINS {
                if whole[k] <= 0.0 {
                    continue;
                }
                let ratio = (raw[g][k] as f64 / fluxes[g]) / (whole[k] as f64 / whole_flux);
                let v = raw[g][k].max(0.0) as f64 * exit_bin_weight(k);
                let x = centre(k);
                let basis = [1.0, x, x * x];
                for i in 0..3 {
                    b[i] += v * basis[i] * ratio;
                    for j in 0..3 {
                        m[i][j] += v * basis[i] * basis[j];
                    }
                }
            }
            solve3(m, b).unwrap_or(q_prev)
        } else {
            q_prev
        };
        q_prev = q;
        let mut shape: [f32; EXIT_BINS] = std::array::from_fn(|k| {
            let x = centre(k);
            (whole[k] as f64 * (q[0] + q[1] * x + q[2] * x * x)).max(0.0) as f32
        });
        let f = flux(&shape);
        let norm = if f > 0.0 { (c as f64 / f) as f32 } else { 0.0 };
        shape.iter_mut().for_each(|v| *v *= norm);
        out[g] = shape;
    }
    out
}

/// The relative standard error above which a radial node near `r = 0` is pooled.
pub const MAX_NODE_NOISE: f32 = 0.2;

/// Pools the noisy nodes near `r = 0` (`radial` node by node, `se2` their squared standard
/// errors): the innermost bins of the Monte Carlo, a few thousandths of a mean free path wide,
/// catch few exits (at high albedo some are empty, others 100 % uncertain), so the nodes from 1
/// up to the first whose relative error is below [`MAX_NODE_NOISE`] are replaced by their
/// flux's mean over the disc they cover (`R = 2 ln m sum R_j r_j^2 / r_edge^2` with `r_edge` the
/// last pooled bin's outer edge; radii relative, the factor `r_1^2` cancels): the flux is
/// kept, the zig-zag (and the zeros the spline would clamp) goes. Node 0 (`r = 0`) follows
/// node 1.
fn pool_noisy_core(radial: &mut [f32; RADII], se2: &[f32; RADII], ratio: f64) {
    let first_good = (1..RADII)
        .find(|&j| radial[j] > 0.0 && se2[j].sqrt() < MAX_NODE_NOISE * radial[j])
        .unwrap_or(RADII);
    if first_good <= 1 || first_good >= RADII / 2 {
        return;
    }
    let (m, mut flux) = (ratio, 0.0f64);
    for (j, v) in radial.iter().enumerate().take(first_good).skip(1) {
        flux += *v as f64 * m.powi(2 * (j as i32 - 1));
    }
    let edge2 = m.powi(2 * (first_good as i32 - 2)) * m;
    let pooled = (2.0 * m.ln() * flux / edge2) as f32;
    radial.iter_mut().take(first_good).for_each(|v| *v = pooled);
}

/// The solution of the 3 x 3 system `m x = b` (Cramer's rule), `None` when singular.
fn solve3(m: [[f64; 3]; 3], b: [f64; 3]) -> Option<[f64; 3]> {
    let det = |a: [[f64; 3]; 3]| {
        a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
    };
    let d = det(m);
    if d.abs() < 1e-300 || !d.is_finite() {
        return None;
    }
    Some(std::array::from_fn(|i| {
        let mut a = m;
        for (r, row) in a.iter_mut().enumerate() {
            row[i] = b[r];
        }
        det(a) / d
    }))
}

/// The exit bin below `cos_o`'s place among the bins' centres and the weight of the next.
#[inline]
fn exit_bin(cos_o: f32) -> (usize, f32) {
    let x = (cos_o.clamp(0.0, 1.0) * EXIT_BINS as f32 - 0.5).clamp(0.0, (EXIT_BINS - 1) as f32);
    let k = (x as usize).min(EXIT_BINS - 2);
    (k, x - k as f32)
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
    let rows = embedded_rows(eta)?;
    let mut sigma_a = [0.0f32; 3];
    let mut sigma_sp = [0.0f32; 3];
    for c in 0..3 {
        let alpha = t.albedo_for(&rows, reflectance[c] as f64).min(1.0 - 1e-7);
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

    /// The radius-dependent exit distribution keeps the flux leaving from every radius: the
    /// shaped profile integrated over the exit cosine (`2 pi integral R'(r, mu) mu dmu`) is `c
    /// R(r)`, within the linear interpolation's 1 %, at radii from 0.01 to 30 mean free paths.
    #[test]
    fn shaped_profile_keeps_the_flux_at_every_radius() {
        for eta in [1.0f32, 1.3, 1.45] {
            let p = TabulatedProfile::new(Rgb::new(0.002, 0.05, 0.5), Rgb::splat(1.0), 0.0, eta).unwrap();
            let n = 400;
            let shaped: Vec<TabulatedProfile> = (0..n).map(|k| p.shaped((k as f32 + 0.5) / n as f32)).collect();
            for r in [0.01f32, 0.1, 0.4, 0.9, 2.5, 7.0, 30.0] {
                let want = p.rd(r) * p.c;
                let got = shaped.iter().enumerate().fold(Rgb::ZERO, |a, (k, s)| {
                    a + s.rd(r) * (2.0 * std::f32::consts::PI * (k as f32 + 0.5) / n as f32 / n as f32)
                });
                for ch in 0..3 {
                    if want[ch] > 1e-12 {
                        assert!(
                            (got[ch] / want[ch] - 1.0).abs() < 0.01,
                            "eta {eta} r {r} channel {ch}: {got} vs {want}"
                        );
                    }
                }
            }
        }
    }

    /// The exit distribution by radius is the Monte Carlo's: per exit-radius group holding 5 %
    /// of the flux or more, the mean exit cosine `integral mu L_g mu dmu / integral L_g mu dmu`
    /// of the table's group shape (fitted, interpolated in albedo) is within 4 standard errors
    /// plus 0.5 % of an independent run's (64 000 paths), and near the entry (`r < 0.5`) it
    /// differs from the whole plane's by more than that: a separable table fails this.
    #[test]
    fn exit_distribution_by_radius_is_the_monte_carlos() {
        use crate::medium::half_space_mc::{estimate, HalfSpace, RadialGrid};
        let mean_cos = |l: &dyn Fn(usize) -> f64| {
            let centre = |k: usize| (k as f64 + 0.5) / EXIT_BINS as f64;
            let f: f64 = (0..EXIT_BINS).map(|k| l(k) * exit_bin_weight(k)).sum();
            (0..EXIT_BINS)
                .map(|k| l(k) * exit_bin_weight(k) * centre(k))
                .sum::<f64>()
                / f
        };
        for (albedo, eta) in [(0.95f32, 1.0f32), (0.9, 1.3)] {
            let p = TabulatedProfile::new(Rgb::splat(1.0 - albedo), Rgb::splat(albedo), 0.0, eta).unwrap();
            let mc = estimate(
                HalfSpace {
                    albedo: albedo as f64,
                    g: 0.0,
                    eta: eta as f64,
                },
                RadialGrid::PBRT,
                16,
                4000,
                77,
            );
            let whole = mean_cos(&|k| p.exit[0][k] as f64);
            for g in 0..EXIT_GROUPS {
                let flux = mc.group_flux(g);
                if flux < 0.05 * mc.multiple.0 {
                    continue;
                }
                let want = mean_cos(&|k| mc.exit[g][k]);
                // Propagated from the bins' errors.
                let se = (0..EXIT_BINS)
                    .map(|k| {
                        let centre = (k as f64 + 0.5) / EXIT_BINS as f64;
                        (exit_bin_weight(k) * (centre - want) / flux * mc.exit_se[g][k]).powi(2)
                    })
                    .sum::<f64>()
                    .sqrt();
                let got = mean_cos(&|k| p.exit_by_radius[0][g][k] as f64);
                assert!(
                    (got - want).abs() < 4.0 * se + 0.005 * want,
                    "albedo {albedo} eta {eta} group {g}: table {got} vs Monte Carlo {want} +- {se}"
                );
                if g == 0 {
                    assert!(
                        (got - whole).abs() > 4.0 * se + 0.005 * want,
                        "albedo {albedo} eta {eta}: near the entry {got}, whole {whole}"
                    );
                }
            }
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

    /// Outside the tabulated range `[1.0, 1.7]` the lookup refuses with the typed error; inside
    /// it, between the nodes too, it serves.
    #[test]
    fn eta_outside_the_table_is_an_error() {
        for eta in [0.9f32, 1.75, 2.0] {
            let e = TabulatedProfile::new(Rgb::ONE, Rgb::ONE, 0.0, eta).unwrap_err();
            assert_eq!(e, TableError::Eta(eta));
            assert!(from_diffuse_reflectance(Rgb::splat(0.5), Rgb::ONE, eta).is_err());
            assert_eq!(embedded().covers(eta), Err(TableError::Eta(eta)));
        }
        for eta in [1.0f32, 1.33, 1.45, 1.66, 1.7] {
            assert!(TabulatedProfile::new(Rgb::ONE, Rgb::ONE, 0.0, eta).is_ok(), "{eta}");
            assert_eq!(embedded().covers(eta), Ok(()));
        }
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
