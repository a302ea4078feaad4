//! Marching a sparse grid along a line: the inner loop of every shadow and view march over a
//! baked cache ([`crate::field::ScalarField::sum_along`]).
//!
//! The march visits the points `origin + step * (k + u)` (object space). Instead of mapping
//! each point from object to index space, the line is mapped once, `r(k) = a + d k` in index
//! coordinates relative to the grid's first voxel, and each step is one multiply-add per
//! axis. The line is clipped once to the run of steps whose 8 trilinear corners are all
//! inside the grid (`inside_run`); there the per-step bounds check is replaced by a clamp
//! that changes no in-range coordinate (it only keeps rounding from reaching past the
//! grid), and only the steps before and after the run take the checked lookup that
//! falls back to the background. On CPUs with AVX2, FMA and F16C the run goes through the
//! 8-lane kernel of `march_avx2` (f32 and f16 grids); elsewhere, and with `vector = false`,
//! through the scalar lookup. The values are those of [`SparseGrid::sample`] at the same
//! points up to float rounding of the positions (about 1e-6 voxels).
//!
//! A march may stop early (`stop`): the scalar loop right after the step that passes it, the
//! kernel at the end of that block of 8 steps (up to 7 steps more; stopping later only
//! lowers the bias of the early exit).

use glam::Vec3;

use super::sparse::SparseGrid;
use super::voxel::Voxel;

impl<S: Voxel<Value = f32>> SparseGrid<S> {
    /// The sum of the grid's values at `origin + step * (k + u)`, `k = 0..steps`, stopping
    /// after the first point where the running sum exceeds `stop` (see
    /// [`crate::field::ScalarField::sum_along`]). Returns the sum and the points evaluated.
    pub fn march_sum(&self, origin: Vec3, step: Vec3, u: f32, steps: u32, stop: f32) -> (f32, u32) {
        self.march_sum_with(origin, step, u, steps, stop, true)
    }

    /// [`Self::march_sum`] with the 8-lane kernel allowed or not: `vector = false` is the
    /// scalar reference loop (tests and benchmarks compare the two).
    pub fn march_sum_with(&self, origin: Vec3, step: Vec3, u: f32, steps: u32, stop: f32, vector: bool) -> (f32, u32) {
        let d = self.relative_dir(step);
        let a = self.relative(origin) + d * u;
        let at = |k: u32| a + d * k as f32;
        let (mut lo, mut hi) = inside_run(a, d, self.last(), steps);
        // The run is shrunk against rounding; take back the end steps that are inside.
        let inside = |k: u32| self.corners_inside(at(k));
        if hi > lo {
            while lo > 0 && inside(lo - 1) {
                lo -= 1;
            }
            while hi < steps && inside(hi) {
                hi += 1;
            }
        }
        let top = self.top();
        let mut sum = 0.0f32;
        for k in 0..lo {
            sum += self.sample_relative(at(k));
            if sum > stop {
                return (sum, k + 1);
            }
        }
        // The run: 8 steps at a time where the CPU can, one by one otherwise.
        if vector {
            let (s, k) = self.sum_blocks(a, d, top, lo, hi, stop, sum);
            sum = s;
            if sum > stop {
                return (sum, k);
            }
            lo = k;
        }
        for k in lo..hi {
            // SAFETY: clamped into [0, top], top just below `last` (a NaN clamps to 0).
            sum += unsafe { self.sample_inside(at(k).clamp(Vec3::ZERO, top)) };
            if sum > stop {
                return (sum, k + 1);
            }
        }
        for k in hi..steps {
            sum += self.sample_relative(at(k));
            if sum > stop {
                return (sum, k + 1);
            }
        }
        (sum, steps)
    }
}

impl<S: Voxel<Value = f32>> SparseGrid<S> {
    /// The steps of the run `lo..hi` through the 8-lane kernel where the CPU and the grid
    /// allow it (see [`super::march_avx2::sum_blocks`]); otherwise none. Returns the sum and
    /// the first step not taken.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn sum_blocks(&self, a: Vec3, d: Vec3, top: Vec3, lo: u32, hi: u32, stop: f32, sum: f32) -> (f32, u32) {
        #[cfg(target_arch = "x86_64")]
        if S::CHANNELS == 1 && hi > lo && super::march_avx2::fits(self) && super::march_avx2::available() {
            // SAFETY: the CPU has AVX2, FMA and F16C and the grid fits the kernel's 32-bit
            // indices; `kernel_sum` views the voxels as the kernel's f32 or f16 lanes.
            return unsafe {
                if S::CHANNEL_BYTES == 4 {
                    self.kernel_sum::<f32>(a, d, top, lo, hi, stop, sum)
                } else {
                    self.kernel_sum::<u16>(a, d, top, lo, hi, stop, sum)
                }
            };
        }
        let _ = (a, d, top, hi, stop);
        (sum, lo)
    }
}

#[cfg(target_arch = "x86_64")]
impl<S: Voxel<Value = f32>> SparseGrid<S> {
    /// [`super::march_avx2::sum_blocks`] with the voxels viewed as `V` (f32, or u16 holding
    /// f16 bits; `V` must have `S`'s size).
    ///
    /// # Safety
    /// As `sum_blocks`: the CPU passes `march_avx2::available` and the grid `fits`.
    #[allow(clippy::too_many_arguments)]
    unsafe fn kernel_sum<V: super::march_avx2::Lanes>(
        &self,
        a: Vec3,
        d: Vec3,
        top: Vec3,
        lo: u32,
        hi: u32,
        stop: f32,
        sum: f32,
    ) -> (f32, u32) {
        let data: &[V] = bytemuck::cast_slice(self.data());
        super::march_avx2::sum_blocks(self, data, a, d, top, lo, hi, stop, sum)
    }
}

/// The largest float below `x` for `x > 0` (`f32::next_down`, newer than our MSRV).
pub(super) fn just_below(x: f32) -> f32 {
    if x > 0.0 && x.is_finite() {
        f32::from_bits(x.to_bits() - 1)
    } else {
        x
    }
}

/// The steps `k` in `[lo, hi)` (within `0..steps`) at which `a + d k` lies in `[0, last)` on
/// every axis, shrunk by one step at each end so that rounding in the division cannot admit
/// a point outside. An empty run is `(0, 0)`; non-finite input gives an empty run.
pub(super) fn inside_run(a: Vec3, d: Vec3, last: Vec3, steps: u32) -> (u32, u32) {
    if !(a.is_finite() && d.is_finite()) {
        return (0, 0);
    }
    let (mut lo, mut hi) = (0.0f32, steps as f32);
    for axis in 0..3 {
        let (a, d, l) = (a[axis], d[axis], last[axis]);
        if d == 0.0 {
            if !(a >= 0.0 && a < l) {
                return (0, 0);
            }
            continue;
        }
        let (t0, t1) = ((0.0 - a) / d, (l - a) / d);
        lo = lo.max(t0.min(t1));
        hi = hi.min(t0.max(t1));
    }
    let lo = (lo.ceil() + 1.0).max(0.0);
    let hi = (hi.floor() - 1.0).min(steps as f32);
    if lo < hi {
        (lo as u32, hi as u32)
    } else {
        (0, 0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::grid::bake::bake;
    use crate::geometry::Aabb;
    use crate::sampling::Pcg32;

    /// A varying field over a box, bricks outside a ball left unallocated (background tiles),
    /// and constant beyond x = 0.3, so that bricks there become tiles of value 2 in the ball.
    fn test_grid<S: Voxel<Value = f32>>() -> SparseGrid<S> {
        let bounds = Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0));
        let f = |p: Vec3| {
            if p.x > 0.3 {
                2.0
            } else {
                1.0 + (3.0 * p.x).sin() * (2.0 * p.y).cos() + p.z * p.z
            }
        };
        let ball = |b: &Aabb| Vec3::ZERO.clamp(b.min, b.max).length() <= 0.8;
        let (g, _) = bake::<S>(&bounds, 2.0 / 40.0, 0.0, f, ball, None).unwrap();
        assert!(g.tiles().iter().any(|t| t.load() == 2.0) && g.allocated_bricks() > 8);
        g
    }

    #[test]
    fn inside_run_holds_only_inside_points() {
        let last = Vec3::new(15.0, 23.0, 7.0);
        let mut rng = Pcg32::new(9, 1);
        let mut r = || rng.next_f32() * 40.0 - 12.0;
        for _ in 0..20_000 {
            let a = Vec3::new(r(), r(), r());
            let d = Vec3::new(r(), r(), r()) * 0.05;
            let steps = 200;
            let (lo, hi) = inside_run(a, d, last, steps);
            assert!(lo <= hi && hi <= steps);
            for k in 0..steps {
                let p = a + d * k as f32;
                let inside = p.cmpge(Vec3::ZERO).all() && p.cmplt(last).all();
                if (lo..hi).contains(&k) {
                    assert!(inside, "{a} {d} step {k} in [{lo}, {hi}) is outside");
                }
            }
        }
        // Axis-parallel lines and non-finite input.
        assert_eq!(inside_run(Vec3::new(1.0, 1.0, 1.0), Vec3::X, last, 100), (1, 13));
        assert_eq!(inside_run(Vec3::new(1.0, -1.0, 1.0), Vec3::X, last, 100), (0, 0));
        assert_eq!(inside_run(Vec3::NAN, Vec3::X, last, 100), (0, 0));
    }

    #[test]
    fn march_sum_matches_pointwise_samples() {
        check_march_sum(&test_grid::<f32>());
        check_march_sum(&test_grid::<half::f16>());
    }

    #[test]
    fn march_reads_the_last_voxel_of_the_data() {
        // One brick holding 0..512; steps near index (7, 7, 7) reach its last value, which
        // the f16 gather reads through its end-of-array path.
        let data: Vec<f32> = (0..512).map(|k| k as f32 / 512.0).collect();
        let f32_grid = SparseGrid::new(
            crate::field::grid::GridTransform::uniform(1.0),
            glam::IVec3::ZERO,
            glam::UVec3::ONE,
            vec![0],
            vec![0.0],
            data.clone(),
            vec![0.0, 511.0 / 512.0],
        )
        .unwrap();
        let half_grid = SparseGrid::new(
            f32_grid.transform(),
            glam::IVec3::ZERO,
            glam::UVec3::ONE,
            vec![0],
            vec![half::f16::ZERO],
            data.iter().map(|&v| half::f16::from_f32(v)).collect(),
            vec![0.0, 511.0 / 512.0],
        )
        .unwrap();
        let (o, step) = (Vec3::splat(6.5), Vec3::splat(0.049));
        let at = |k: u32| o + step * (k as f32 + 0.5);
        let (sum, n) = f32_grid.march_sum(o, step, 0.5, 10, f32::INFINITY);
        let expect: f32 = (0..10).map(|k| f32_grid.sample(at(k))).sum();
        assert!(n == 10 && (sum - expect).abs() < 1e-5, "{sum} vs {expect}");
        let (sum, n) = half_grid.march_sum(o, step, 0.5, 10, f32::INFINITY);
        let expect: f32 = (0..10).map(|k| half_grid.sample(at(k))).sum();
        assert!(n == 10 && (sum - expect).abs() < 1e-5, "{sum} vs {expect}");
    }

    fn check_march_sum<S: Voxel<Value = f32>>(grid: &SparseGrid<S>) {
        // Lines that start and end outside the grid, inside it and across tiles.
        let mut rng = Pcg32::new(3, 3);
        for _ in 0..500 {
            let o = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 3.0 - 1.5;
            let dir = (Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) - 0.5).normalize();
            let steps = 1 + (rng.next_f32() * 150.0) as u32;
            let step = dir * (3.0 / steps as f32);
            let u = rng.next_f32();
            let expect: f32 = (0..steps).map(|k| grid.sample(o + step * (k as f32 + u))).sum();
            // The first step at which the reference loop's sum passes half its total.
            let stop = 0.5 * expect;
            let mut acc = 0.0;
            let mut m = 0;
            for k in 0..steps {
                acc += grid.sample(o + step * (k as f32 + u));
                m = k + 1;
                if acc > stop {
                    break;
                }
            }
            for vector in [false, true] {
                let (sum, n) = grid.march_sum_with(o, step, u, steps, f32::INFINITY, vector);
                assert_eq!(n, steps);
                assert!(
                    (sum - expect).abs() <= 1e-4 * expect.abs().max(1.0),
                    "{sum} vs {expect}"
                );
                // Stopping: the scalar loop stops where the reference does (within rounding),
                // the vector kernel at the end of that block of 8 steps.
                let (sum, n) = grid.march_sum_with(o, step, u, steps, stop, vector);
                let late = if vector { 8 } else { 1 };
                assert!(
                    n + 1 >= m && n <= m + late,
                    "vector {vector}: stopped after {n}, reference {m}"
                );
                let partial: f32 = (0..n).map(|k| grid.sample(o + step * (k as f32 + u))).sum();
                assert!((sum - partial).abs() <= 1e-4 * partial.abs().max(1.0));
            }
        }
    }
}
