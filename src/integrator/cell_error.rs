//! The interpolation error of a delta light cache's cells, estimated from the stored values
//! around each cell when the cache is loaded, so that a lookup knows whether its trilinear
//! value is within the cache's bound or must compute the connection instead (issue 24's error
//! estimate per lookup). Index space of the cache's `(D, B)` grid; the estimate is
//! dimensionless (a relative error of the light delivered).
//!
//! # The estimate
//! Trilinear interpolation is the tensor product of three linear interpolations, each a
//! contraction in the maximum norm, so for a C2 function `f` over a cell of sizes `h_a` its
//! error is at most `sum_a h_a^2 / 8 max |d^2 f / dx_a^2|` (the one-dimensional bound `h^2 / 8
//! max |f''|` applied axis by axis; de Boor, *A Practical Guide to Splines*, ch. 2). The grid
//! gives `h_a^2 f_aa` at each voxel as the second difference `v(i + e_a) - 2 v(i) + v(i - e_a)`
//! (the mean of `h_a^2 f_aa` over the two neighbouring cells), so the estimate of a cell is
//! `e = 1/8 sum_a max over the cell's 8 corners of |second difference along a|`, per channel:
//! `e_D` for `D`, `e_B` for each channel of `B`. It is an estimate, not a bound: a feature
//! narrower than a voxel between two voxels shows in no second difference. A jump of `B` (a
//! shadow edge) or a kink (a grazing exit, the fold of a caustic) shows as a second difference
//! of the jump's size, so the cell is flagged, as the corner-spread test flagged it before.
//!
//! The cache delivers `q = exp(-sigma_t D) B` per channel, with `D` and `B` interpolated
//! separately, so the relative error of `q` is at most `sigma_t e_D + e_B / B`: with `B` the
//! cell's largest corner value (the error relative to the cell's brightest light), and never
//! divided by less than [`B_FLOOR`] (light below it is too dim to matter, and a cell in full
//! shadow has `e_B = 0`). Where the cell's brightest light `exp(-sigma_t D) B` is below
//! [`LIGHT_FLOOR`] (1 % of the light unattenuated) the error is taken relative to that floor
//! instead: deep in a dense medium (skin, marble, milk) `D` curves over most cells, but the
//! light there is orders of magnitude below what reaches the points a camera sees, and an
//! error relative to it would compute nearly every lookup for nothing. (A medium lit only
//! through such depths, with nothing brighter in view, is then held to 1 % of 1 % absolute.)
//! The estimate is the largest over the three channels.
//!
//! Neighbours in bricks that the bake did not evaluate (the background, outside the reach of
//! every lookup) are not values of the function: a second difference that needs one is left
//! out, and the cell's other corners give the estimate along that axis.
//!
//! The estimate depends only on the stored values and the medium's extinction, so it is not
//! stored: [`CellFlags::estimate`] computes it for every cell when a cache is loaded or baked
//! and keeps one bit per cell, whether it exceeds the cache's bound.

use glam::{IVec3, UVec3, Vec4};
use rayon::prelude::*;

use crate::field::grid::SparseGrid;
use crate::spectrum::Rgb;

/// The smallest `B` a relative error is taken against (see the module docs).
pub const B_FLOOR: f32 = 1e-3;

/// The light `exp(-sigma_t D) B` (a share of the unattenuated light) below which a cell's
/// error counts as absolute, relative to this share (see the module docs).
pub const LIGHT_FLOOR: f32 = 0.01;

/// The estimated relative error (module docs) of the light delivered by a trilinear lookup
/// in the cell whose first corner is voxel `i` of the `(D, B)` grid `values`, for a medium of
/// extinction `sigma_t` (inverse scene units: `D` is a density integral in scene units).
pub fn cell_error(values: &SparseGrid<[f32; 4]>, i: IVec3, sigma_t: Rgb) -> f32 {
    let known = |v: IVec3| (!values.is_background_at(v)).then(|| values.value_at(v));
    let mut bright = Vec4::ZERO;
    // The cell's brightest delivered light per channel, exp(-sigma_t D) B at a corner.
    let mut light = [0.0f32; 3];
    // Per axis, the largest second difference over the corners.
    let mut largest = [Vec4::ZERO; 3];
    for c in 0..8 {
        let corner = i + IVec3::new(c & 1, (c >> 1) & 1, (c >> 2) & 1);
        let Some(v) = known(corner) else { continue };
        bright = bright.max(v);
        for (c, l) in light.iter_mut().enumerate() {
            *l = l.max((-sigma_t[c] * v.x).exp() * v[c + 1]);
        }
        for (axis, big) in [IVec3::X, IVec3::Y, IVec3::Z].into_iter().zip(&mut largest) {
            if let (Some(a), Some(b)) = (known(corner - axis), known(corner + axis)) {
                *big = big.max((a - 2.0 * v + b).abs());
            }
        }
    }
    let e = (largest[0] + largest[1] + largest[2]) / 8.0;
    // Relative to the cell's light, or to LIGHT_FLOOR of the unattenuated light where the
    // cell's is dimmer: light attenuated below it is an absolute error too small to show.
    let relative =
        |c: usize| (sigma_t[c] * e.x + e[c + 1] / bright[c + 1].max(B_FLOOR)) * (light[c] / LIGHT_FLOOR).min(1.0);
    let worst = relative(0).max(relative(1)).max(relative(2));
    if worst.is_nan() {
        f32::INFINITY
    } else {
        worst
    }
}

/// One bit per cell of a light cache's grid: whether the cell's estimated error
/// ([`cell_error`]) exceeds a bound.
#[derive(Clone, Debug, Default)]
pub struct CellFlags {
    /// The first voxel of the grid, index space.
    min: IVec3,
    /// Voxels per axis.
    dims: UVec3,
    /// The bits, x fastest.
    bits: Vec<u64>,
    /// How many cells are flagged.
    count: u64,
}

impl CellFlags {
    /// The flags of every cell of `values` whose estimated error for extinction `sigma_t`
    /// exceeds `bound` (cells wholly in unevaluated background bricks are never flagged: no
    /// lookup reaches them).
    pub fn estimate(values: &SparseGrid<[f32; 4]>, sigma_t: Rgb, bound: f32) -> Self {
        Self::from_cells(values, |i| cell_error(values, i, sigma_t) > bound)
    }

    /// The flags of the cells of `layout`'s grid (any grid of the cache: they share one
    /// layout) for which `flagged` holds, asked only of cells not in an unevaluated background
    /// brick. Rows in parallel; the result does not depend on the thread count.
    pub fn from_cells(layout: &SparseGrid<[f32; 4]>, flagged: impl Fn(IVec3) -> bool + Sync) -> Self {
        let values = layout;
        let min = values.index_min();
        let dims = values.voxel_dims();
        let (nx, ny) = (dims.x as usize, dims.y as usize);
        let words_per_row = nx.div_ceil(64);
        // Rows (one y and z each) in parallel: each is its own run of words.
        let rows: Vec<Vec<u64>> = (0..dims.z as usize * ny)
            .into_par_iter()
            .map(|row| {
                let (y, z) = ((row % ny) as i32, (row / ny) as i32);
                let mut words = vec![0u64; words_per_row];
                for x in 0..nx {
                    let i = min + IVec3::new(x as i32, y, z);
                    if !values.is_background_at(i) && flagged(i) {
                        words[x / 64] |= 1 << (x % 64);
                    }
                }
                words
            })
            .collect();
        let bits: Vec<u64> = rows.into_iter().flatten().collect();
        let count = bits.iter().map(|w| w.count_ones() as u64).sum();
        CellFlags { min, dims, bits, count }
    }

    /// Whether the cell whose first corner is voxel `i` is flagged (false outside the grid).
    #[inline(always)]
    pub fn get(&self, i: IVec3) -> bool {
        let r = i - self.min;
        if r.cmplt(IVec3::ZERO).any() || r.as_uvec3().cmpge(self.dims).any() {
            return false;
        }
        let r = r.as_uvec3();
        let words_per_row = self.dims.x.div_ceil(64) as usize;
        let word = (r.z as usize * self.dims.y as usize + r.y as usize) * words_per_row + r.x as usize / 64;
        self.bits[word] >> (r.x % 64) & 1 == 1
    }

    /// How many cells are flagged.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// The cells of `layout`'s grid that a lookup inside the medium can reach (a corner inside:
    /// `inside` of a point of the grid's space) and how many of them are flagged: `(flagged,
    /// reached)`. Cells wholly outside are never looked up, however their continued values
    /// curve (an area light's lines that miss the object beside those that hit it), so the
    /// share that decides whether a cache is used counts only these.
    pub fn reached(&self, layout: &SparseGrid<[f32; 4]>, inside: impl Fn(glam::Vec3) -> bool + Sync) -> (u64, u64) {
        let (min, dims) = (layout.index_min(), layout.voxel_dims());
        let t = layout.transform();
        let ny = dims.y as usize;
        (0..dims.z as usize * ny)
            .into_par_iter()
            .map(|row| {
                let (y, z) = ((row % ny) as i32, (row / ny) as i32);
                let (mut flagged, mut reached) = (0u64, 0u64);
                for x in 0..dims.x as i32 {
                    let i = min + IVec3::new(x, y, z);
                    if layout.is_background_at(i) {
                        continue;
                    }
                    let hit = (0..8).any(|c| {
                        let corner = i + IVec3::new(c & 1, (c >> 1) & 1, (c >> 2) & 1);
                        inside(t.world_from_index(corner.as_vec3()))
                    });
                    if hit {
                        reached += 1;
                        flagged += self.get(i) as u64;
                    }
                }
                (flagged, reached)
            })
            .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1))
    }

    /// Heap bytes held.
    pub fn memory_bytes(&self) -> usize {
        self.bits.len() * 8
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::grid::bake::bake;
    use crate::geometry::Aabb;
    use glam::Vec3;

    /// A grid of voxel size `h` over [-1, 1]^3 holding `f` at each voxel.
    fn grid(h: f32, f: impl Fn(Vec3) -> Vec4 + Sync) -> SparseGrid<[f32; 4]> {
        let b = Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0));
        bake::<[f32; 4]>(&b, h, Vec4::ZERO, f, |_| true, None).unwrap().0
    }

    fn voxel(g: &SparseGrid<[f32; 4]>, p: Vec3) -> IVec3 {
        g.transform().index_from_world(p).floor().as_ivec3()
    }

    /// `D` linear and `B` constant: trilinear interpolation is exact, and so is the estimate.
    #[test]
    fn linear_values_have_no_error() {
        let g = grid(0.1, |p| Vec4::new(2.0 * p.x - p.y + 3.0, 0.9, 0.8, 0.7));
        let e = cell_error(&g, voxel(&g, Vec3::new(0.13, -0.2, 0.4)), Rgb::splat(4.0));
        assert!(e < 1e-5, "{e}");
    }

    /// A quadratic `D = a x^2`: the estimate is `sigma_t a h^2 / 8`, the true largest error of
    /// the cell (at its centre), for every channel's `sigma_t`; and it falls 4x per halving.
    #[test]
    fn a_quadratic_gives_its_true_error() {
        let a = 3.0;
        for h in [0.1f32, 0.05] {
            let g = grid(h, |p| Vec4::new(a * p.x * p.x, 1.0, 1.0, 1.0));
            let i = voxel(&g, Vec3::new(0.31, 0.12, -0.07));
            let e = cell_error(&g, i, Rgb::new(1.0, 2.0, 0.5));
            // sigma_t 2 (the largest) times e_D = |2 a h^2| / 8.
            let want = 2.0 * (2.0 * a * h * h) / 8.0;
            assert!((e - want).abs() < 1e-3 * want, "h {h}: {e} against {want}");
            // The true error at the cell's centre: the interpolated D minus D there.
            let lo = g.transform().world_from_index(i.as_vec3());
            let centre = lo + Vec3::splat(h / 2.0);
            let interpolated = g.sample(centre).x;
            let truth = a * centre.x * centre.x;
            assert!(
                ((interpolated - truth) - a * h * h / 4.0).abs() < 1e-4,
                "{interpolated} {truth}"
            );
        }
    }

    /// A shadow edge (B jumping from 0.9 to 0) across the cell is flagged at the largest
    /// estimate; a cell away from it is not.
    #[test]
    fn an_edge_is_flagged() {
        let g = grid(0.1, |p| {
            let b = if p.x < 0.05 { 0.9 } else { 0.0 };
            Vec4::new(1.0, b, b, b)
        });
        let at_edge = cell_error(&g, voxel(&g, Vec3::new(0.02, 0.3, 0.3)), Rgb::splat(1.0));
        assert!(at_edge >= 0.1, "{at_edge}");
        let away = cell_error(&g, voxel(&g, Vec3::new(-0.5, 0.3, 0.3)), Rgb::splat(1.0));
        assert_eq!(away, 0.0);
    }

    /// Background bricks (never evaluated) do not count as values: a cell next to one keeps
    /// the estimate of its own side.
    #[test]
    fn unevaluated_bricks_are_left_out() {
        let b = Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0));
        let g = bake::<[f32; 4]>(
            &b,
            0.1,
            Vec4::ZERO,
            |p| Vec4::new(1.0 + p.x, 0.5, 0.5, 0.5),
            |bx| bx.min.x < 0.0,
            None,
        )
        .unwrap()
        .0;
        // The last evaluated voxels along x sit next to unevaluated bricks.
        let mut flagged = 0;
        for x in -10..12 {
            let i = voxel(&g, Vec3::new(x as f32 * 0.1 + 0.01, 0.0, 0.0));
            if !g.is_background_at(i) && cell_error(&g, i, Rgb::splat(1.0)) > 1e-5 {
                flagged += 1;
            }
        }
        assert_eq!(flagged, 0);
    }

    /// The flags are the cells whose estimate exceeds the bound, and a lookup finds its cell's.
    #[test]
    fn flags_mark_the_cells_over_the_bound() {
        let g = grid(0.1, |p| {
            let b = if p.x < 0.05 { 0.9 } else { 0.2 };
            Vec4::new(p.y * p.y, b, b, b)
        });
        let sigma = Rgb::new(1.0, 2.0, 3.0);
        let flags = CellFlags::estimate(&g, sigma, 0.05);
        let (min, dims) = (g.index_min(), g.voxel_dims().as_ivec3());
        let mut n = 0;
        for z in 0..dims.z {
            for y in 0..dims.y {
                for x in 0..dims.x {
                    let i = min + IVec3::new(x, y, z);
                    let want = cell_error(&g, i, sigma) > 0.05;
                    assert_eq!(flags.get(i), want, "{i}");
                    n += want as u64;
                }
            }
        }
        assert_eq!(flags.count(), n);
        assert!(n > 0 && n < (dims.x * dims.y * dims.z) as u64 / 4, "{n}");
        assert!(!flags.get(min - IVec3::ONE) && !flags.get(min + dims));
        let p = Vec3::new(0.04, 0.3, -0.2);
        assert_eq!(g.cell_of(p), voxel(&g, p));
    }
}
