//! The tabulated diffusion profile (issue 29): radial searchlight profiles `R(r)` of a
//! semi-infinite medium computed by the project's own Monte Carlo ([`super::half_space_mc`]) on
//! pbrt-v4's grid (Pharr, Jakob and Humphreys, *Physically Based Rendering*, 4th ed., section
//! 11.4: `BSSRDFTable`, `TabulatedBSSRDF`), stored in `data/profile_table.bin` and compiled into
//! the binary; `examples/profile_table.rs` regenerates it.
//!
//! **Layout.** Per boundary index `eta` of [`ETAS`], per reduced single-scattering albedo of the
//! grid `rho_i = (1 - e^(-8 i / (n - 1))) / (1 - e^(-8))` (pbrt-v4's, 100 albedos, denser near
//! 1), per radius of [`RadialGrid::PBRT`] (64 radii, `r_j = 2.5e-3 * 1.2^(j - 1)` mean free
//! paths): `R(r_j)` of the light scattered **twice or more** (the once-scattered light is the
//! single-scattering integrator's, and the renderer's `multiple` layer holds orders `>= 2`), per
//! unit area in mean free paths^-2 per unit flux *entered*, with its standard error; per albedo
//! the total (all orders), once-scattered and multiply scattered reflectances with their standard
//! errors, the paths, scattering events and wall time the Monte Carlo took, and (format 3) the
//! radiance the multiply scattered light of a uniformly lit plane leaves with, in 16 bins of the
//! exit cosine for each of 7 groups of the distance from its entry (format 2 had one
//! distribution for all distances).
//!
//! **Between the boundary indices** (0.1 apart from 1.0 to 1.7) each albedo's row is
//! interpolated in `eta` by a Catmull-Rom spline over the nodes ([`ProfileTable::rows_at`]), every
//! quantity the renderer reads alike (the reflectances the colour inversion uses, the profile,
//! the exit radiances per group); the process keeps each index's interpolated rows
//! ([`embedded_rows`]). Outside `[1.0, 1.7]` the lookup returns [`TableError::Eta`].
//!
//! **Reduced coefficients.** The table is computed for isotropic scattering and is used through
//! similarity theory: a medium with `sigma_s`, `g` is looked up at `sigma_s' = sigma_s (1 - g)`,
//! `sigma_t' = sigma_a + sigma_s'` and `alpha' = sigma_s' / sigma_t'`, with radii in units of
//! `1 / sigma_t'` (as the dipole does). The error of that is not in the table's noise.
//!
//! **Lookup.** Per material and channel, the 64 radial values are interpolated in albedo by a
//! Catmull-Rom spline ([`super::catmull_rom`]) once; at run time `R(r)` is the uniform
//! Catmull-Rom spline in `ln r` over the nodes (`r < r_1` takes `R(r_1)`, beyond `r_63` (about
//! 203 mean free paths) zero). In scene units `R_scene(r) = sigma_t'^2 R(sigma_t' r) / c`, where
//! `c = 2 integral_0^1 (1 - F_r(mu)) mu dmu` is the fraction of a cosine lobe the boundary
//! passes (pbrt-v4's `Sw` normalisation); the radiance leaving is then shaped by the table's
//! exit distribution ([`super::tabulated_profile::TabulatedProfile::exit_factor`]), whose flux
//! is `c` per unit of the sum, so the flux leaving is the table's; per radius
//! ([`super::tabulated_profile::TabulatedProfile::shaped`]) the distribution of that radius's
//! group, each group's carrying `c`, so the flux per radius is the profile's.
//!
//! **File format** (little-endian): magic `TLPT`, format version `u32`, counts `n_eta`,
//! `n_albedo`, `n_radius`, `n_exit`, `n_groups` (`u32`), `r_1` and the ratio (`f64`), the
//! `n_groups - 1` edges of the exit-radius groups (`f64`), the etas (`f32`), the albedos (`f64`),
//! then per (eta, albedo) row: paths and events (`u64`), wall seconds, total, its error,
//! single, its error, multiple, its error, lost (`f32`), the profile and its errors (`n_radius`
//! `f32` each), the exit radiance (`n_groups x n_exit` `f32`, group-major); last the xxh3-64 of
//! everything before it (`u64`).

use std::borrow::Cow;
use std::sync::{Arc, OnceLock, RwLock};

use super::catmull_rom;
use super::half_space_mc::{exit_bin_weight, RadialGrid, EXIT_BINS, EXIT_GROUPS, EXIT_GROUP_EDGES};

/// The boundary indices (inside over outside) the table holds, 0.1 apart: index matched,
/// Jensen 2001's measured materials (1.3), wax and skin layers (1.4), marble (1.5), jade
/// (1.66, between 1.6 and 1.7). Between them every row quantity is a Catmull-Rom spline in
/// `eta` ([`ProfileTable::rows_at`]); outside `[1.0, 1.7]` the lookup refuses.
pub const ETAS: [f32; 8] = [1.0, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6, 1.7];

/// The number of albedos (pbrt-v4's).
pub const ALBEDOS: usize = 100;

/// The file format's version; a reader refuses other versions.
pub const FORMAT_VERSION: u32 = 3;

const MAGIC: &[u8; 4] = b"TLPT";

/// What is wrong with a table file or a lookup.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum TableError {
    /// The bytes do not parse as a table.
    #[error("profile table: {0}")]
    Format(String),
    /// The checksum at the end does not match the contents.
    #[error("profile table: checksum mismatch (file corrupt or edited)")]
    Checksum,
    /// The boundary index is outside the table's range.
    #[error("the tabulated profile covers boundary indices 1.0 to 1.7 only, got eta {0}")]
    Eta(f32),
}

/// pbrt-v4's albedo grid with `n` values from 0 to 1.
pub fn albedo_grid(n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| (1.0 - (-8.0 * i as f64 / (n - 1) as f64).exp()) / (1.0 - (-8.0f64).exp()))
        .collect()
}

/// The Monte Carlo's result for one (eta, albedo).
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// Paths traced.
    pub paths: u64,
    /// Scattering events traced.
    pub events: u64,
    /// Wall time of this row's Monte Carlo, seconds.
    pub wall_s: f32,
    /// Total reflectance (all orders) per unit entered flux, and its standard error.
    pub total: (f32, f32),
    /// Once-scattered reflectance and its standard error.
    pub single: (f32, f32),
    /// Reflectance scattered twice or more and its standard error.
    pub multiple: (f32, f32),
    /// Fraction of the flux given up by the Monte Carlo (long paths at albedo 1).
    pub lost: f32,
    /// `R(r_j)` of orders `>= 2`, mean free paths^-2 per unit entered flux.
    pub profile: Vec<f32>,
    /// The standard error of each `profile` entry.
    pub profile_se: Vec<f32>,
    /// The radiance leaving a uniformly lit plane per unit entered irradiance, orders `>= 2`,
    /// per exit-radius group (of [`EXIT_GROUP_EDGES`]) and bin of the exit cosine outside
    /// (uniform over `[0, 1]`), group-major: `exit[g * EXIT_BINS + k]` (see
    /// [`super::half_space_mc::Estimate::exit`]).
    pub exit: Vec<f32>,
}

impl Row {
    /// The whole plane's radiance in exit bin `k` (all radius groups).
    pub fn exit_all(&self, k: usize) -> f32 {
        (0..EXIT_GROUPS).map(|g| self.exit[g * EXIT_BINS + k]).sum()
    }

    /// The flux of exit-radius group `g` (its radiance integrated over the exit cosine).
    pub fn group_flux(&self, g: usize) -> f64 {
        (0..EXIT_BINS)
            .map(|k| self.exit[g * EXIT_BINS + k] as f64 * exit_bin_weight(k))
            .sum()
    }

    /// The weighted sum `sum_k w_k rows_k` of every quantity the renderer reads (the counts and
    /// wall time are the first row's; the standard errors combine as independent ones).
    fn combination(rows: &[&Row], w: &[f64]) -> Row {
        let mix = |f: &dyn Fn(&Row) -> f32| rows.iter().zip(w).map(|(r, w)| *w * f(r) as f64).sum::<f64>() as f32;
        // Independent errors: the root of the weighted squares.
        let mix_se = |f: &dyn Fn(&Row) -> f32| {
            rows.iter()
                .zip(w)
                .map(|(r, w)| (*w * f(r) as f64).powi(2))
                .sum::<f64>()
                .sqrt() as f32
        };
        let vec =
            |f: &dyn Fn(&Row) -> &Vec<f32>| (0..f(rows[0]).len()).map(|j| mix(&|r| f(r)[j])).collect::<Vec<f32>>();
        Row {
            paths: rows[0].paths,
            events: rows[0].events,
            wall_s: rows[0].wall_s,
            total: (mix(&|r| r.total.0), mix_se(&|r| r.total.1)),
            single: (mix(&|r| r.single.0), mix_se(&|r| r.single.1)),
            multiple: (mix(&|r| r.multiple.0), mix_se(&|r| r.multiple.1)),
            lost: mix(&|r| r.lost),
            profile: vec(&|r| &r.profile),
            profile_se: (0..rows[0].profile_se.len())
                .map(|j| mix_se(&|r| r.profile_se[j]))
                .collect(),
            exit: vec(&|r| &r.exit),
        }
    }
}

/// The whole table.
#[derive(Clone, Debug, PartialEq)]
pub struct ProfileTable {
    /// Boundary indices.
    pub etas: Vec<f32>,
    /// Reduced single-scattering albedos, increasing from 0 to 1.
    pub albedos: Vec<f64>,
    /// The radii.
    pub grid: RadialGrid,
    /// Row of (eta `e`, albedo `a`) at `e * albedos.len() + a`.
    pub rows: Vec<Row>,
}

struct Reader<'a>(&'a [u8]);

impl Reader<'_> {
    fn take<const N: usize>(&mut self) -> Result<[u8; N], TableError> {
        if self.0.len() < N {
            return Err(TableError::Format("truncated".into()));
        }
        let (a, b) = self.0.split_at(N);
        self.0 = b;
        Ok(a.try_into().expect("N bytes"))
    }
    fn u32(&mut self) -> Result<u32, TableError> {
        self.take().map(u32::from_le_bytes)
    }
    fn u64(&mut self) -> Result<u64, TableError> {
        self.take().map(u64::from_le_bytes)
    }
    fn f32(&mut self) -> Result<f32, TableError> {
        self.take().map(f32::from_le_bytes)
    }
    fn f64(&mut self) -> Result<f64, TableError> {
        self.take().map(f64::from_le_bytes)
    }
}

impl ProfileTable {
    /// The table as bytes of the file format, checksum included.
    pub fn encode(&self) -> Vec<u8> {
        let mut b = Vec::new();
        b.extend_from_slice(MAGIC);
        b.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        for n in [self.etas.len(), self.albedos.len(), self.grid.n, EXIT_BINS, EXIT_GROUPS] {
            b.extend_from_slice(&(n as u32).to_le_bytes());
        }
        b.extend_from_slice(&self.grid.r1.to_le_bytes());
        b.extend_from_slice(&self.grid.ratio.to_le_bytes());
        EXIT_GROUP_EDGES
            .iter()
            .for_each(|e| b.extend_from_slice(&e.to_le_bytes()));
        self.etas.iter().for_each(|e| b.extend_from_slice(&e.to_le_bytes()));
        self.albedos.iter().for_each(|a| b.extend_from_slice(&a.to_le_bytes()));
        for r in &self.rows {
            b.extend_from_slice(&r.paths.to_le_bytes());
            b.extend_from_slice(&r.events.to_le_bytes());
            for v in [
                r.wall_s,
                r.total.0,
                r.total.1,
                r.single.0,
                r.single.1,
                r.multiple.0,
                r.multiple.1,
                r.lost,
            ] {
                b.extend_from_slice(&v.to_le_bytes());
            }
            r.profile
                .iter()
                .chain(&r.profile_se)
                .chain(&r.exit)
                .for_each(|v| b.extend_from_slice(&v.to_le_bytes()));
        }
        let sum = xxhash_rust::xxh3::xxh3_64(&b);
        b.extend_from_slice(&sum.to_le_bytes());
        b
    }

    /// Parses and checks the file format.
    pub fn decode(bytes: &[u8]) -> Result<ProfileTable, TableError> {
        if bytes.len() < 8 + 4 {
            return Err(TableError::Format("too short".into()));
        }
        let (body, sum) = bytes.split_at(bytes.len() - 8);
        if xxhash_rust::xxh3::xxh3_64(body) != u64::from_le_bytes(sum.try_into().expect("8 bytes")) {
            return Err(TableError::Checksum);
        }
        let mut r = Reader(body);
        if &r.take::<4>()? != MAGIC {
            return Err(TableError::Format("not a profile table".into()));
        }
        let version = r.u32()?;
        if version != FORMAT_VERSION {
            return Err(TableError::Format(format!(
                "version {version}, this build reads {FORMAT_VERSION}"
            )));
        }
        let (ne, na, nr) = (r.u32()? as usize, r.u32()? as usize, r.u32()? as usize);
        let (nx, ng) = (r.u32()? as usize, r.u32()? as usize);
        if nx != EXIT_BINS || ng != EXIT_GROUPS {
            return Err(TableError::Format(format!(
                "{nx} exit bins in {ng} radius groups, this build uses {EXIT_BINS} in {EXIT_GROUPS}"
            )));
        }
        if ne == 0 || ne > 64 || !(2..=4096).contains(&na) || !(4..=1024).contains(&nr) {
            return Err(TableError::Format(format!("bad sizes {ne} x {na} x {nr}")));
        }
        let grid = RadialGrid {
            r1: r.f64()?,
            ratio: r.f64()?,
            n: nr,
        };
        for want in EXIT_GROUP_EDGES {
            let got = r.f64()?;
            if got != want {
                return Err(TableError::Format(format!(
                    "exit radius group edge {got}, this build uses {want}"
                )));
            }
        }
        let etas = (0..ne).map(|_| r.f32()).collect::<Result<Vec<_>, _>>()?;
        let albedos = (0..na).map(|_| r.f64()).collect::<Result<Vec<_>, _>>()?;
        let mut rows = Vec::with_capacity(ne * na);
        for _ in 0..ne * na {
            let (paths, events) = (r.u64()?, r.u64()?);
            let v: Vec<f32> = (0..8).map(|_| r.f32()).collect::<Result<_, _>>()?;
            let profile = (0..nr).map(|_| r.f32()).collect::<Result<Vec<_>, _>>()?;
            let profile_se = (0..nr).map(|_| r.f32()).collect::<Result<Vec<_>, _>>()?;
            let exit = (0..nx * ng).map(|_| r.f32()).collect::<Result<Vec<_>, _>>()?;
            rows.push(Row {
                paths,
                events,
                wall_s: v[0],
                total: (v[1], v[2]),
                single: (v[3], v[4]),
                multiple: (v[5], v[6]),
                lost: v[7],
                profile,
                profile_se,
                exit,
            });
        }
        if !r.0.is_empty() {
            return Err(TableError::Format("trailing bytes".into()));
        }
        Ok(ProfileTable {
            etas,
            albedos,
            grid,
            rows,
        })
    }

    /// The index of the tabulated boundary `eta` in the table (within 1e-3), if it is a node.
    pub fn eta_index(&self, eta: f32) -> Result<usize, TableError> {
        self.etas
            .iter()
            .position(|e| (e - eta).abs() < 1e-3)
            .ok_or(TableError::Eta(eta))
    }

    /// Whether the table serves boundary `eta`: a node, or between the first and last node
    /// (interpolated by [`Self::rows_at`]); else the typed error.
    pub fn covers(&self, eta: f32) -> Result<(), TableError> {
        let (lo, hi) = (self.etas[0], self.etas[self.etas.len() - 1]);
        if self.eta_index(eta).is_ok() || (eta >= lo && eta <= hi) {
            Ok(())
        } else {
            Err(TableError::Eta(eta))
        }
    }

    /// The rows of tabulated boundary `e`.
    pub fn rows_of(&self, e: usize) -> &[Row] {
        &self.rows[e * self.albedos.len()..(e + 1) * self.albedos.len()]
    }

    /// The rows (one per albedo) at boundary `eta`: a node's own (within 1e-3), or between
    /// nodes every quantity of each albedo's row (reflectances, profile, exit radiance, and
    /// their errors) as a Catmull-Rom spline in `eta` over the nodes ([`catmull_rom::weights`],
    /// the same non-uniform method as in albedo; one-sided slopes at 1.0 and 1.7). The error
    /// of that, measured against Monte Carlo rows at 1.45 and 1.66, is in docs/dipole.md.
    pub fn rows_at(&self, eta: f32) -> Result<Cow<'_, [Row]>, TableError> {
        if let Ok(e) = self.eta_index(eta) {
            return Ok(Cow::Borrowed(self.rows_of(e)));
        }
        self.covers(eta)?;
        let nodes: Vec<f64> = self.etas.iter().map(|&e| e as f64).collect();
        let (offset, w) = catmull_rom::weights(&nodes, eta as f64).ok_or(TableError::Eta(eta))?;
        let taps: Vec<(usize, f64)> = (0..4)
            .filter_map(|k| {
                let e = offset + k as isize;
                (w[k] != 0.0 && e >= 0 && (e as usize) < nodes.len()).then_some((e as usize, w[k]))
            })
            .collect();
        let weights: Vec<f64> = taps.iter().map(|t| t.1).collect();
        Ok(Cow::Owned(
            (0..self.albedos.len())
                .map(|a| {
                    let rows: Vec<&Row> = taps.iter().map(|&(e, _)| &self.rows_of(e)[a]).collect();
                    Row::combination(&rows, &weights)
                })
                .collect(),
        ))
    }

    /// The interpolated total reflectance (all orders, per unit entered flux) at reduced albedo
    /// `albedo` of the rows of one boundary ([`Self::rows_at`]).
    pub fn total_reflectance(&self, rows: &[Row], albedo: f64) -> f64 {
        let totals: Vec<f64> = rows.iter().map(|r| r.total.0 as f64).collect();
        catmull_rom::eval(&self.albedos, &totals, albedo)
    }

    /// The reduced albedo whose interpolated total reflectance is `reflectance` (the rows of
    /// one boundary).
    pub fn albedo_for(&self, rows: &[Row], reflectance: f64) -> f64 {
        let totals: Vec<f64> = rows.iter().map(|r| r.total.0 as f64).collect();
        catmull_rom::invert(&self.albedos, &totals, reflectance)
    }
}

/// The bytes of `data/profile_table.bin`, compiled in.
const EMBEDDED: &[u8] = include_bytes!("../../data/profile_table.bin");

/// The table compiled into this build; its decoding is checked by the tests, so a failure here
/// is a build from a corrupt checkout.
pub fn embedded() -> &'static ProfileTable {
    static TABLE: OnceLock<ProfileTable> = OnceLock::new();
    TABLE.get_or_init(|| ProfileTable::decode(EMBEDDED).expect("data/profile_table.bin: run examples/profile_table.rs"))
}

/// One index's interpolated rows, keyed by the bits of its `eta`.
type CachedRows = (u32, Arc<Vec<Row>>);

/// The rows of the embedded table at boundary `eta` ([`ProfileTable::rows_at`]), interpolated
/// once per index and kept for the process (a material's profile is built per exit point
/// where its fields vary; the interpolation of 100 rows costs tens of microseconds).
pub fn embedded_rows(eta: f32) -> Result<EtaRows, TableError> {
    static CACHE: OnceLock<RwLock<Vec<CachedRows>>> = OnceLock::new();
    let t = embedded();
    let rows = match t.rows_at(eta)? {
        Cow::Borrowed(rows) => return Ok(EtaRows::Node(rows)),
        Cow::Owned(rows) => rows,
    };
    let cache = CACHE.get_or_init(|| RwLock::new(Vec::new()));
    let key = eta.to_bits();
    if let Some((_, r)) = cache.read().expect("cache lock").iter().find(|(k, _)| *k == key) {
        return Ok(EtaRows::Between(r.clone()));
    }
    let rows = Arc::new(rows);
    let mut w = cache.write().expect("cache lock");
    if w.len() < 64 {
        w.push((key, rows.clone()));
    }
    Ok(EtaRows::Between(rows))
}

/// The embedded table's rows of one boundary: a node's, or interpolated between nodes.
#[derive(Clone, Debug)]
pub enum EtaRows {
    /// A tabulated index's own rows.
    Node(&'static [Row]),
    /// Rows interpolated in `eta`.
    Between(Arc<Vec<Row>>),
}

impl std::ops::Deref for EtaRows {
    type Target = [Row];
    fn deref(&self) -> &[Row] {
        match self {
            EtaRows::Node(r) => r,
            EtaRows::Between(r) => r,
        }
    }
}

/// `c = 2 integral_0^1 (1 - F_r(mu, eta)) mu dmu`: the fraction of a cosine-weighted lobe that
/// the boundary transmits, from outside (composite Simpson, 512 panels).
pub fn exit_normalisation(eta: f32) -> f32 {
    let n = 512;
    let f = |mu: f64| 2.0 * (1.0 - super::fresnel::fr_dielectric(mu as f32, eta) as f64) * mu;
    let h = 1.0 / n as f64;
    let mut s = f(0.0) + f(1.0);
    for i in 1..n {
        s += f(i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    (s * h / 3.0) as f32
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::medium::chandrasekhar::{normal_incidence_reflectance, normal_incidence_single_reflectance};

    #[test]
    fn embedded_table_decodes_round_trips_and_has_the_stated_layout() {
        let t = embedded();
        assert_eq!(t.etas, ETAS.to_vec());
        assert_eq!(t.albedos, albedo_grid(ALBEDOS));
        assert_eq!(t.grid, RadialGrid::PBRT);
        assert_eq!(t.rows.len(), ETAS.len() * ALBEDOS);
        assert_eq!(t.encode(), EMBEDDED);
        assert!(t.rows.iter().all(|r| r.paths >= 8192 && r.profile.len() == 64));
        // A flipped byte is caught by the checksum, a wrong version by the header.
        let mut bad = EMBEDDED.to_vec();
        bad[100] ^= 1;
        assert_eq!(ProfileTable::decode(&bad), Err(TableError::Checksum));
        // A format-2 file (one exit distribution per row), checksum valid, is refused by version.
        let mut old = EMBEDDED[..EMBEDDED.len() - 8].to_vec();
        old[4..8].copy_from_slice(&2u32.to_le_bytes());
        let sum = xxhash_rust::xxh3::xxh3_64(&old);
        old.extend_from_slice(&sum.to_le_bytes());
        assert!(
            matches!(ProfileTable::decode(&old), Err(TableError::Format(m)) if m.contains("version 2")),
            "a format-2 header must be refused"
        );
        assert_eq!(t.rows[0].exit.len(), EXIT_GROUPS * EXIT_BINS);
        let mut other = t.clone();
        other.rows.truncate(1);
        other.etas.truncate(1);
        other.albedos.truncate(1);
        assert!(matches!(
            ProfileTable::decode(&other.encode()),
            Err(TableError::Format(_))
        ));
    }

    /// Issue 29's exact check: at eta 1 every tabulated albedo's total reflectance is within
    /// 0.5 % of `1 - H(1) sqrt(1 - albedo)` (the Monte Carlo is isotropic and index-matched, so
    /// nothing but its noise, about 0.07 % (1 sigma) by construction, separates them).
    #[test]
    fn total_reflectance_matches_chandrasekhar_at_every_albedo() {
        let t = embedded();
        let e = t.eta_index(1.0).unwrap();
        for (row, &albedo) in t.rows_of(e).iter().zip(&t.albedos) {
            let exact = normal_incidence_reflectance(albedo);
            let got = row.total.0 as f64;
            assert!(
                (got - exact).abs() <= 5e-3 * exact + 1e-9,
                "albedo {albedo}: {got} vs {exact}"
            );
            let single = normal_incidence_single_reflectance(albedo);
            assert!(
                (row.single.0 as f64 - single).abs() <= 4.0 * row.single.1 as f64 + 1e-7,
                "albedo {albedo}: single {:?} vs {single}",
                row.single
            );
        }
    }

    /// The radial profile integrates to the multiply scattered reflectance: midpoint rule in
    /// `ln r` over the nodes, within 1 % (the flux inside `r_1 / sqrt(1.2)` and beyond
    /// `r_63 sqrt(1.2)` is missing) for albedos up to 0.999, at every eta.
    #[test]
    fn profiles_integrate_to_the_multiple_reflectance() {
        let t = embedded();
        for e in 0..t.etas.len() {
            for (row, &albedo) in t.rows_of(e).iter().zip(&t.albedos) {
                if albedo > 0.999 || row.multiple.0 < 1e-4 {
                    continue;
                }
                let integral: f64 = (1..t.grid.n)
                    .map(|j| {
                        let r = t.grid.radius(j);
                        row.profile[j] as f64 * 2.0 * std::f64::consts::PI * r * r * t.grid.ratio.ln()
                    })
                    .sum();
                let m = row.multiple.0 as f64;
                assert!(
                    (integral - m).abs() < 0.01 * m,
                    "eta {} albedo {albedo}: {integral} vs {m}",
                    t.etas[e]
                );
            }
        }
    }

    /// The interpolation in `eta` against the Monte Carlo at two indices the table does not
    /// hold, 1.45 and 1.66 (the wax's and jade's): total and multiple reflectance within 0.5 %
    /// plus 3 standard errors of 64 000 direct paths at albedos 0.5, 0.9 and 0.99 (the nearest
    /// node's total is 3.4 % to 4.5 % off, RMS over the albedos, up to 8 %, so an interpolation
    /// that takes it fails); the rows
    /// are the interpolated ones the renderer reads.
    #[test]
    fn rows_between_the_etas_are_the_monte_carlos() {
        use crate::medium::half_space_mc::{estimate, HalfSpace};
        let t = embedded();
        for (k, eta) in [1.45f32, 1.66].into_iter().enumerate() {
            assert!(t.eta_index(eta).is_err(), "{eta} is held out");
            let rows = t.rows_at(eta).unwrap();
            for (i, albedo) in [0.5f64, 0.9, 0.99].into_iter().enumerate() {
                let m = HalfSpace {
                    albedo,
                    g: 0.0,
                    eta: eta as f64,
                };
                let mc = estimate(m, RadialGrid::PBRT, 16, 4000, 1450 + (3 * k + i) as u64);
                let total = t.total_reflectance(&rows, albedo);
                let multiples: Vec<f64> = rows.iter().map(|r| r.multiple.0 as f64).collect();
                let multiple = catmull_rom::eval(&t.albedos, &multiples, albedo);
                for (name, got, (want, se)) in [("total", total, mc.total), ("multiple", multiple, mc.multiple)] {
                    assert!(
                        (got - want).abs() < 5e-3 * want + 3.0 * se,
                        "eta {eta} albedo {albedo} {name}: table {got} vs Monte Carlo {want} +- {se}"
                    );
                }
            }
        }
    }

    /// The interpolation error in `eta`, measured: the table's rows at held-out indices against
    /// Monte Carlo rows of the same tool at those indices (`cargo run --release --example
    /// profile_table -- --etas 1.45,1.66 --rel-se 2e-3 --max-paths 1000000 --out
    /// /tmp/heldout.bin`, then `HELD_OUT=/tmp/heldout.bin cargo test --release --lib
    /// profile_table::tests::held_out_table -- --ignored --nocapture`). Per index, over the
    /// albedos from 0.05 up: the largest and RMS relative difference of the total and multiple
    /// reflectance (beside the held-out rows' own standard error and the nearest node's
    /// difference), of the profile (flux-weighted over the radii from 0.1 to 10 mean free
    /// paths), and of the exit radiance (flux-weighted over the bins, whole plane and per
    /// exit-radius group).
    #[test]
    #[ignore = "measurement for docs/dipole.md; needs HELD_OUT, run with --ignored --nocapture"]
    fn held_out_table() {
        let path = std::env::var("HELD_OUT").expect("HELD_OUT=path of the held-out rows");
        let held = ProfileTable::decode(&std::fs::read(&path).expect("HELD_OUT readable")).unwrap();
        let t = embedded();
        let rel = |a: f64, b: f64| (a - b) / b;
        for (e, &eta) in held.etas.iter().enumerate() {
            let rows = t.rows_at(eta).unwrap();
            let nearest = t
                .etas
                .iter()
                .enumerate()
                .min_by(|a, b| (a.1 - eta).abs().total_cmp(&(b.1 - eta).abs()))
                .unwrap()
                .0;
            let mut stats: Vec<(&str, Vec<f64>)> = [
                "total",
                "total se",
                "total nearest",
                "multiple",
                "profile",
                "exit",
                "exit by radius",
            ]
            .iter()
            .map(|n| (*n, Vec::new()))
            .collect();
            for (a, mc) in held.rows_of(e).iter().enumerate() {
                if t.albedos[a] < 0.05 || mc.multiple.0 <= 0.0 {
                    continue;
                }
                let tab = &rows[a];
                stats[0].1.push(rel(tab.total.0 as f64, mc.total.0 as f64));
                stats[1].1.push(mc.total.1 as f64 / mc.total.0 as f64);
                stats[2]
                    .1
                    .push(rel(t.rows_of(nearest)[a].total.0 as f64, mc.total.0 as f64));
                stats[3].1.push(rel(tab.multiple.0 as f64, mc.multiple.0 as f64));
                let (mut num, mut den) = (0.0, 0.0);
                for j in 1..t.grid.n {
                    let r = t.grid.radius(j);
                    if (0.1..=10.0).contains(&r) && mc.profile[j] > 0.0 {
                        let w = mc.profile[j] as f64 * r * r;
                        num += w * rel(tab.profile[j] as f64, mc.profile[j] as f64).abs();
                        den += w;
                    }
                }
                stats[4].1.push(num / den);
                let (mut num, mut den) = (0.0, 0.0);
                for k in 0..EXIT_BINS {
                    let w = mc.exit_all(k) as f64 * exit_bin_weight(k);
                    num += w * rel(tab.exit_all(k) as f64, mc.exit_all(k) as f64).abs();
                    den += w;
                }
                stats[5].1.push(num / den);
                let (mut num, mut den) = (0.0, 0.0);
                for i in 0..EXIT_GROUPS * EXIT_BINS {
                    let w = mc.exit[i] as f64 * exit_bin_weight(i % EXIT_BINS);
                    if mc.exit[i] > 0.0 {
                        num += w * rel(tab.exit[i] as f64, mc.exit[i] as f64).abs();
                        den += w;
                    }
                }
                stats[6].1.push(num / den);
            }
            for (name, v) in &stats {
                let max = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                let rms = (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
                println!(
                    "eta {eta}: {name}: largest {:.3} %, RMS {:.3} % over {} albedos",
                    100.0 * max,
                    100.0 * rms,
                    v.len()
                );
            }
        }
    }

    /// Between nodes the rows are the spline through the nodes: at a node the node's own, and
    /// just beside it (2 % of the way to the next) near it; outside `[1.0, 1.7]` the typed error.
    #[test]
    fn rows_at_a_node_are_its_own_and_continuous_beside_it() {
        let t = embedded();
        for (e, &eta) in t.etas.iter().enumerate() {
            assert_eq!(&*t.rows_at(eta).unwrap(), t.rows_of(e));
            if e + 1 < t.etas.len() {
                let beside = t.rows_at(eta + 2e-3).unwrap();
                // 2 % of the way to the next node: within 5 % of the step between the nodes (and the
                // albedo-1 rows' noise, 3e-4, where the step is smaller).
                let next = t.rows_of(e + 1);
                for (a, (r, s)) in beside.iter().zip(t.rows_of(e)).enumerate() {
                    let step = (next[a].total.0 - s.total.0).abs();
                    assert!(
                        (r.total.0 - s.total.0).abs() <= 0.05 * step + 1e-4,
                        "eta {eta} row {a}: {} vs {} (next {})",
                        r.total.0,
                        s.total.0,
                        next[a].total.0
                    );
                }
            }
        }
        assert_eq!(t.rows_at(1.8).unwrap_err(), TableError::Eta(1.8));
        assert_eq!(t.rows_at(0.95).unwrap_err(), TableError::Eta(0.95));
    }

    #[test]
    fn reflectance_rises_with_albedo_and_falls_with_eta() {
        let t = embedded();
        for e in 0..t.etas.len() {
            let rows = t.rows_of(e);
            for k in 1..rows.len() {
                assert!(rows[k].total.0 > rows[k - 1].total.0, "eta {} row {k}", t.etas[e]);
            }
        }
        for a in [0.5, 0.9, 0.99] {
            let r: Vec<f64> = (0..t.etas.len())
                .map(|e| t.total_reflectance(t.rows_of(e), a))
                .collect();
            assert!(r.windows(2).all(|w| w[0] > w[1]), "{a}: {r:?}");
        }
    }

    #[test]
    fn exit_normalisation_is_one_when_index_matched_and_the_known_hemispherical_value() {
        assert!((exit_normalisation(1.0) - 1.0).abs() < 1e-6);
        // 1 - 2 integral F_r mu dmu from outside: 0.0918 of a cosine lobe reflects at 1.5.
        assert!(
            (exit_normalisation(1.5) - (1.0 - 0.0918)).abs() < 2e-3,
            "{}",
            exit_normalisation(1.5)
        );
    }
}
