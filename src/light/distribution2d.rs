//! Piecewise-constant 1D and 2D distributions on `[0, 1)` and `[0, 1)^2`, sampled by inverting
//! their cumulative distribution functions: the importance sampling behind the environment
//! map ([`super::environment`]).
//!
//! After pbrt-v4's `PiecewiseConstant1D` and `PiecewiseConstant2D` (pbrt 4th ed., sections
//! A.4.5 and A.5.2): a 1D distribution over `n` equal cells with non-negative values `f_i` has
//! density `p(x) = f_i / I` on cell `i`, where `I = sum f_i / n` is the function's integral; a
//! 2D one over `nu x nv` cells (row-major, `v` the row) is a marginal over the rows (the row
//! integrals) times a conditional per row, so `p(u, v) = f(u, v) / I`. Where every value is 0
//! the distribution is uniform (pbrt's choice), so sampling never fails; a cell of value 0 in
//! a distribution that is not all zero is never sampled and has density 0.

/// A piecewise-constant density on `[0, 1)` over equal cells.
#[derive(Clone, Debug)]
pub struct Distribution1D {
    /// The cell values (non-negative, finite).
    func: Vec<f32>,
    /// `cdf[i]`: the probability of the cells before `i`; `cdf[n] = 1`.
    cdf: Vec<f32>,
    /// The integral of the function over `[0, 1)`: `sum f_i / n` (0 when all values are 0).
    integral: f32,
}

impl Distribution1D {
    /// The distribution of `func`, whose values must be finite and non-negative (one at least).
    pub fn new(func: Vec<f32>) -> Self {
        assert!(!func.is_empty(), "a distribution needs at least one cell");
        debug_assert!(func.iter().all(|f| f.is_finite() && *f >= 0.0));
        let n = func.len();
        // Sums in f64: a 4k map's rows add thousands of values spanning many magnitudes.
        let mut cdf = Vec::with_capacity(n + 1);
        let mut acc = 0.0f64;
        cdf.push(0.0f64);
        for f in &func {
            acc += *f as f64 / n as f64;
            cdf.push(acc);
        }
        let integral = acc;
        let cdf = if integral > 0.0 {
            cdf.iter().map(|c| (c / integral) as f32).collect()
        } else {
            (0..=n).map(|i| i as f32 / n as f32).collect()
        };
        Distribution1D {
            func,
            cdf,
            integral: integral as f32,
        }
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.func.len()
    }

    /// Whether there are no cells (never: [`Self::new`] refuses that).
    pub fn is_empty(&self) -> bool {
        self.func.is_empty()
    }

    /// The integral of the function over `[0, 1)`.
    pub fn integral(&self) -> f32 {
        self.integral
    }

    /// The density on cell `i`: `f_i / I` (1 for an all-zero function).
    pub fn cell_pdf(&self, i: usize) -> f32 {
        if self.integral > 0.0 {
            self.func[i] / self.integral
        } else {
            1.0
        }
    }

    /// The density at `x` in `[0, 1)` (clamped into the cells).
    pub fn pdf(&self, x: f32) -> f32 {
        self.cell_pdf(self.cell_of(x))
    }

    /// The cell holding `x`.
    pub fn cell_of(&self, x: f32) -> usize {
        ((x * self.len() as f32) as usize).min(self.len() - 1)
    }

    /// Inverts the CDF at `u` in `[0, 1)`: `(x, pdf(x), cell)`, with `x` in the cell's
    /// interval `[i / n, (i + 1) / n)`.
    pub fn sample(&self, u: f32) -> (f32, f32, usize) {
        let n = self.len();
        // cdf[i] <= u < cdf[i + 1], so the cell found has positive probability, except for
        // u >= 1 (the last cells may have none: step back to one that has).
        let upper = self.cdf.partition_point(|&c| c <= u);
        let mut i = upper.saturating_sub(1).min(n - 1);
        while self.cdf[i + 1] <= self.cdf[i] && i > 0 {
            i -= 1;
        }
        let width = self.cdf[i + 1] - self.cdf[i];
        let du = if width > 0.0 {
            ((u - self.cdf[i]) / width).clamp(0.0, 1.0)
        } else {
            0.5
        };
        // Stay inside the cell (x < (i + 1) / n) so that cell_of(x) == i.
        let x = ((i as f32 + du) / n as f32).min(f32_prev((i + 1) as f32 / n as f32));
        (x, self.cell_pdf(i), i)
    }
}

/// The largest f32 below `x` (`x > 0`).
fn f32_prev(x: f32) -> f32 {
    f32::from_bits(x.to_bits() - 1)
}

/// A piecewise-constant density on `[0, 1)^2` over `nu x nv` cells: a marginal over rows `v`
/// and a conditional over `u` per row.
#[derive(Clone, Debug)]
pub struct Distribution2D {
    /// One distribution over `u` per row.
    conditional: Vec<Distribution1D>,
    /// The distribution over rows of the rows' integrals.
    marginal: Distribution1D,
}

impl Distribution2D {
    /// The distribution of `func`, `nu` values per row, row-major (`func.len()` a positive
    /// multiple of `nu`); values finite and non-negative.
    pub fn new(func: &[f32], nu: usize) -> Self {
        assert!(nu > 0 && !func.is_empty() && func.len() % nu == 0, "a grid of cells");
        let conditional: Vec<Distribution1D> = func.chunks(nu).map(|row| Distribution1D::new(row.to_vec())).collect();
        let marginal = Distribution1D::new(conditional.iter().map(Distribution1D::integral).collect());
        Distribution2D { conditional, marginal }
    }

    /// Cells across (`u`) and down (`v`).
    pub fn size(&self) -> (usize, usize) {
        (self.conditional[0].len(), self.conditional.len())
    }

    /// The integral of the function over `[0, 1)^2`.
    pub fn integral(&self) -> f32 {
        self.marginal.integral()
    }

    /// A point `(u, v)` for the sample `s` in `[0, 1)^2`: `((u, v), pdf, (column, row))`.
    pub fn sample(&self, s: glam::Vec2) -> (glam::Vec2, f32, (usize, usize)) {
        let (v, pdf_v, row) = self.marginal.sample(s.y);
        let (u, pdf_u, col) = self.conditional[row].sample(s.x);
        (glam::Vec2::new(u, v), pdf_v * pdf_u, (col, row))
    }

    /// The density at `(u, v)`.
    pub fn pdf(&self, uv: glam::Vec2) -> f32 {
        let row = self.marginal.cell_of(uv.y);
        self.marginal.cell_pdf(row) * self.conditional[row].pdf(uv.x)
    }

    /// The density on cell `(column, row)`.
    pub fn cell_pdf(&self, col: usize, row: usize) -> f32 {
        self.marginal.cell_pdf(row) * self.conditional[row].cell_pdf(col)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec2;

    #[test]
    fn a_1d_sample_lands_in_proportion_to_the_values() {
        let d = Distribution1D::new(vec![1.0, 0.0, 3.0, 0.0]);
        assert!((d.integral() - 1.0).abs() < 1e-6);
        // cdf: 0, 0.25, 0.25, 1, 1
        let (x, pdf, i) = d.sample(0.1);
        assert_eq!(i, 0);
        assert!((x - 0.1).abs() < 1e-6 && (pdf - 1.0).abs() < 1e-6);
        let (x, pdf, i) = d.sample(0.25);
        assert_eq!(i, 2, "u on a flat cdf step goes to the next cell with probability");
        assert!((0.5..0.75).contains(&x) && (pdf - 3.0).abs() < 1e-6);
        let (x, _, i) = d.sample(0.999_999_9);
        assert_eq!(i, 2);
        assert!(x < 0.75 && d.cell_of(x) == 2);
        for k in 0..1000 {
            let (x, pdf, i) = d.sample(k as f32 / 1000.0);
            assert!(pdf > 0.0 && d.cell_of(x) == i && (d.pdf(x) - pdf).abs() < 1e-6);
        }
    }

    #[test]
    fn an_all_zero_function_samples_uniformly() {
        let d = Distribution1D::new(vec![0.0; 5]);
        let (x, pdf, i) = d.sample(0.5);
        assert_eq!((i, pdf), (2, 1.0));
        assert!((x - 0.5).abs() < 1e-6);
    }

    #[test]
    fn the_2d_density_integrates_to_one_and_matches_the_sampled_cells() {
        let func: Vec<f32> = (0..24).map(|i| ((i * 7) % 5) as f32).collect();
        let d = Distribution2D::new(&func, 6);
        assert_eq!(d.size(), (6, 4));
        let total: f32 = (0..4)
            .flat_map(|r| (0..6).map(move |c| (c, r)))
            .map(|(c, r)| d.cell_pdf(c, r))
            .sum();
        assert!((total / 24.0 - 1.0).abs() < 1e-5, "{total}");
        for (c, r) in (0..4).flat_map(|r| (0..6).map(move |c| (c, r))) {
            let want = func[r * 6 + c] / (func.iter().sum::<f32>() / 24.0);
            assert!((d.cell_pdf(c, r) - want).abs() < 1e-5);
        }
        for k in 0..400 {
            let s = Vec2::new((k % 20) as f32 / 20.0 + 0.01, (k / 20) as f32 / 20.0 + 0.02);
            let (uv, pdf, (c, r)) = d.sample(s);
            assert!(pdf > 0.0 && func[r * 6 + c] > 0.0);
            assert_eq!(((uv.x * 6.0) as usize, (uv.y * 4.0) as usize), (c, r));
            assert!((d.pdf(uv) - pdf).abs() < 1e-5 * pdf);
        }
    }
}
