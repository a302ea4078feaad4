//! Majorant grids (pbrt-v4's `MajorantGrid` and `DDAMajorantIterator`, `media.h`): coarse
//! cells over a density field, each holding a lower and an upper bound of the density over
//! the cell, walked along a ray by a 3D DDA so that delta and ratio tracking sample against
//! the local bound instead of one global majorant (Mitsuba 3's, whose null collisions scale
//! with max / mean density).
//!
//! # Cells of a sparse grid
//! Cell coordinates are the grid's index coordinates relative to voxel `index_min` divided by
//! [`CELL_VOXELS`], shifted by one cell: cell `j` (per axis) covers relative coordinates
//! `[k (j - 1), k j)` (`k` = [`CELL_VOXELS`]), so cell 0 is the layer just below the grid
//! whose lookups still interpolate toward its first voxels, and the last cell the layer whose
//! upper corners lie past the brick table (the background). A trilinear lookup at a point of
//! cell `j` interpolates the voxels `[k (j - 1), k j]`: the cell's own voxels *and the first
//! voxel layer of the next cell* (for a cell that ends a brick, that layer lies in the next
//! brick). A cell's bounds are the minimum and maximum over exactly those `(k + 1)^3`
//! voxels (the background where they fall outside the table), so they bound every trilinear
//! value inside the cell: a trilinear value is a convex combination of its 8 corners. Points
//! outside all cells interpolate the background alone, [`MajorantGrid`]'s `outside` bounds.
//! The bounds are computed from the voxels themselves, not from the bricks' stored ranges, so
//! they hold for any grid `SparseGrid::new` accepts (its ranges are only checked for files),
//! and a cell inside a tile (or in background bricks) takes the tile values without reading
//! voxels.
//!
//! [`MajorantGrid::collapsed`] is the grid as one global bound (its mean as the control) and
//! [`MajorantGrid::fill`] the mean of the cells' maxima over the global maximum: the
//! integrator walks the cells only where they save enough lookups (`integrator::tracking`).
//!
//! # Other fields
//! A constant density is one bound everywhere (`min = max`, which makes residual ratio
//! tracking exact, see `integrator::tracking`); procedural fields (fbm, textures) have no
//! cheap conservative local bound, so they fall back to one cell over all space, their global
//! bounds ([`MajorantGrid::uniform`]): the global majorant of before. Baked caches are grids.
//!
//! Units: bounds are dimensionless densities (multipliers of `sigma_t`); the walk's `t` is the
//! caller's ray parameter (world length), kept exactly by the affine map to cell space.

use glam::{IVec3, Mat3, Vec3};

use super::sparse::SparseGrid;
use super::voxel::Voxel;
use super::BRICK;

/// Voxels per cell side of a sparse grid's majorant grid: one brick. Smaller cells bound more
/// tightly but cost more DDA steps and `(k + 1)^3 / k^3` voxel reads per voxel to build.
pub const CELL_VOXELS: i32 = 8;

/// A lower and an upper bound of a density over a region, and the control density of
/// residual ratio tracking there (`integrator::tracking`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DensityBounds {
    /// A lower bound.
    pub min: f32,
    /// An upper bound (the majorant, times `sigma_t`).
    pub max: f32,
    /// A value in `[min, max]` near the region's mean density: a grid cell's mean over its
    /// support voxels, a constant's value, the lower bound where the mean is unknown.
    pub control: f32,
}

impl DensityBounds {
    /// Nothing bounded yet: the identity of [`DensityBounds::union`].
    const EMPTY: DensityBounds = DensityBounds {
        min: f32::INFINITY,
        max: f32::NEG_INFINITY,
        control: f32::INFINITY,
    };

    /// The bounds of the single value `v`.
    pub const fn point(v: f32) -> Self {
        DensityBounds {
            min: v,
            max: v,
            control: v,
        }
    }

    /// The bounds `[min, max]` of a region whose mean is unknown (the control is `min`).
    pub const fn range(min: f32, max: f32) -> Self {
        DensityBounds { min, max, control: min }
    }

    /// The bounds of both regions (the control is the lower bound).
    #[inline]
    fn union(self, o: DensityBounds) -> Self {
        let min = self.min.min(o.min);
        DensityBounds {
            min,
            max: self.max.max(o.max),
            control: min,
        }
    }

    /// These bounds with the control `mean`, kept in `[min, max]`.
    fn with_control(self, mean: f32) -> Self {
        DensityBounds {
            control: mean.clamp(self.min, self.max),
            ..self
        }
    }
}

/// Coarse cells bounding a density field; see the module docs.
#[derive(Clone, Debug, PartialEq)]
pub struct MajorantGrid {
    /// Object space to cell coordinates: `linear * p + offset`.
    linear: Mat3,
    offset: Vec3,
    /// Cells per axis (zero for a uniform grid: everything is `outside`).
    res: IVec3,
    /// Per cell, x fastest.
    cells: Vec<DensityBounds>,
    /// The bounds outside every cell.
    outside: DensityBounds,
    /// The bounds over all space, the control the mean of the cells' controls.
    global: DensityBounds,
    /// The shortest edge of a cell, object-space units (infinite for a uniform grid).
    cell_length: f32,
    /// The mean of the cells' maxima over the global maximum (1 for a uniform grid).
    fill: f32,
}

/// One piece of a ray over which the bounds are constant: parameters `[t0, t1)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MajorantSegment {
    /// Start of the piece.
    pub t0: f32,
    /// End of the piece.
    pub t1: f32,
    /// The density's bounds over it.
    pub bounds: DensityBounds,
}

impl MajorantGrid {
    /// One bound over all space (no cells).
    pub fn uniform(bounds: DensityBounds) -> Self {
        MajorantGrid {
            linear: Mat3::ZERO,
            offset: Vec3::ZERO,
            res: IVec3::ZERO,
            cells: Vec::new(),
            outside: bounds,
            global: bounds,
            cell_length: f32::INFINITY,
            fill: 1.0,
        }
    }

    /// The majorant grid of `grid` (channel 0), with cells of `k` voxels per side (`k` >= 1;
    /// [`CELL_VOXELS`] is the grids' own, [`SparseGrid::majorants`]).
    pub fn of_grid<S: Voxel<Value = f32>>(grid: &SparseGrid<S>, k: i32) -> Self {
        assert!(k >= 1, "a cell holds at least one voxel");
        let bricks = grid.bricks().as_ivec3();
        let dims = bricks * BRICK;
        // Cells up to the first whose support lies wholly past the table (background).
        let res = (dims + IVec3::splat(k - 1)) / k + IVec3::ONE;
        let background = DensityBounds::point(grid.background());
        // Bounds of brick `b`'s values when it is a tile or outside the table, `None` for an
        // allocated brick (whose voxels must be read).
        let brick_value = |b: IVec3| -> Option<DensityBounds> {
            if b.cmplt(IVec3::ZERO).any() || b.cmpge(bricks).any() {
                return Some(background);
            }
            let e = grid.table()[((b.z * bricks.y + b.y) * bricks.x + b.x) as usize];
            (e & super::sparse::TILE_FLAG != 0)
                .then(|| DensityBounds::point(grid.tiles()[(e & !super::sparse::TILE_FLAG) as usize].load()))
        };
        let mut cells = Vec::with_capacity((res.x * res.y * res.z) as usize);
        for z in 0..res.z {
            for y in 0..res.y {
                for x in 0..res.x {
                    // The support: relative voxels lo..=hi per axis.
                    let lo = (IVec3::new(x, y, z) - IVec3::ONE) * k;
                    let hi = lo + IVec3::splat(k);
                    let (b_lo, b_hi): (IVec3, IVec3) = (lo >> IVec3::splat(3), hi >> IVec3::splat(3));
                    let mut b = DensityBounds::EMPTY;
                    // The control: the mean of the support's values (of the tiles' values,
                    // unweighted, when they are all tiles: any value in the bounds is valid).
                    let (mut sum, mut count) = (0.0f64, 0u32);
                    let mut all_tiles = true;
                    'bricks: for bz in b_lo.z..=b_hi.z {
                        for by in b_lo.y..=b_hi.y {
                            for bx in b_lo.x..=b_hi.x {
                                match brick_value(IVec3::new(bx, by, bz)) {
                                    Some(v) => {
                                        b = b.union(v);
                                        sum += v.min as f64;
                                        count += 1;
                                    }
                                    None => {
                                        all_tiles = false;
                                        break 'bricks;
                                    }
                                }
                            }
                        }
                    }
                    if !all_tiles {
                        (b, sum, count) = (DensityBounds::EMPTY, 0.0, 0);
                        for vz in lo.z..=hi.z {
                            for vy in lo.y..=hi.y {
                                for vx in lo.x..=hi.x {
                                    let v = grid.value_at(grid.index_min() + IVec3::new(vx, vy, vz));
                                    b = b.union(DensityBounds::point(v));
                                    sum += v as f64;
                                    count += 1;
                                }
                            }
                        }
                    }
                    let b = b.with_control((sum / count as f64) as f32);
                    cells.push(b);
                }
            }
        }
        let to_relative = grid.relative_linear();
        let linear = to_relative * (1.0 / k as f32);
        let offset = Vec3::ONE - linear * grid.first();
        let mean = cells.iter().map(|c| c.control as f64).sum::<f64>() / cells.len().max(1) as f64;
        let global = cells
            .iter()
            .fold(background, |a, &b| a.union(b))
            .with_control(mean as f32);
        let voxel = grid.transform().voxel_size;
        let mean_max = cells.iter().map(|c| c.max as f64).sum::<f64>() / cells.len().max(1) as f64;
        let fill = if global.max > 0.0 {
            (mean_max / global.max as f64) as f32
        } else {
            1.0
        };
        MajorantGrid {
            linear,
            offset,
            res,
            cells,
            outside: background,
            global,
            cell_length: k as f32 * voxel[0].min(voxel[1]).min(voxel[2]),
            fill,
        }
    }

    /// One cell over all space with this grid's global bounds ([`Self::global`]).
    pub fn collapsed(&self) -> MajorantGrid {
        MajorantGrid::uniform(self.global)
    }

    /// The shortest edge of a cell, object-space units (infinite for a uniform grid).
    pub fn cell_length(&self) -> f32 {
        self.cell_length
    }

    /// The mean of the cells' maxima over the global maximum, in [0, 1] (1 for a uniform
    /// grid): about the fraction of the global majorant's tentative collisions that remain
    /// when walking the cells.
    pub fn fill(&self) -> f32 {
        self.fill
    }

    /// Cells per axis (zero for a uniform grid).
    pub fn resolution(&self) -> IVec3 {
        self.res
    }

    /// The bounds over all space: the union of every cell and the outside (control: the
    /// mean of the cells' controls).
    pub fn global(&self) -> DensityBounds {
        self.global
    }

    /// The cell of cell-space point `c`, if inside the grid.
    #[inline]
    fn cell_index(&self, c: IVec3) -> Option<usize> {
        if c.cmplt(IVec3::ZERO).any() || c.cmpge(self.res).any() {
            return None;
        }
        Some(((c.z * self.res.y + c.y) * self.res.x + c.x) as usize)
    }

    /// The bounds of the cell holding object-space point `p`.
    pub fn bounds_at(&self, p: Vec3) -> DensityBounds {
        let c = (self.linear * p + self.offset).floor();
        if !c.is_finite() {
            return self.outside;
        }
        self.cell_index(c.as_ivec3()).map_or(self.outside, |i| self.cells[i])
    }

    /// The pieces of the ray `o + t v` (object space; `v` need not be unit) for `t` in
    /// `[0, t_max)`, in order, each with its cell's bounds (the outside bounds before and
    /// after the grid).
    pub fn walk(&self, o: Vec3, v: Vec3, t_max: f32) -> MajorantWalk<'_> {
        let mut w = MajorantWalk {
            grid: self,
            t: 0.0,
            t_max,
            t_exit: t_max,
            phase: Phase::After,
            cell: IVec3::ZERO,
            next: Vec3::ZERO,
            delta: Vec3::ZERO,
            step: IVec3::ZERO,
        };
        if t_max.is_nan() || t_max <= 0.0 {
            w.phase = Phase::Done;
            return w;
        }
        if self.cells.is_empty() {
            return w;
        }
        let (oc, dc) = (self.linear * o + self.offset, self.linear * v);
        // Slabs of the box [0, res] (pbrt's Bounds3::IntersectP).
        let (mut t0, mut t1) = (0.0f32, t_max);
        let hi = self.res.as_vec3();
        for a in 0..3 {
            let inv = 1.0 / dc[a];
            let (mut near, mut far) = ((0.0 - oc[a]) * inv, (hi[a] - oc[a]) * inv);
            if near > far {
                std::mem::swap(&mut near, &mut far);
            }
            // NaN (a zero direction component on a face) keeps the previous bounds.
            if near > t0 {
                t0 = near;
            }
            if far < t1 {
                t1 = far;
            }
        }
        if t0 >= t1 {
            return w;
        }
        let p = oc + dc * t0;
        let cell = p.floor().as_ivec3().clamp(IVec3::ZERO, self.res - IVec3::ONE);
        for a in 0..3 {
            if dc[a] > 0.0 {
                w.next[a] = t0 + (cell[a] as f32 + 1.0 - p[a]) / dc[a];
                w.delta[a] = 1.0 / dc[a];
                w.step[a] = 1;
            } else if dc[a] < 0.0 {
                w.next[a] = t0 + (cell[a] as f32 - p[a]) / dc[a];
                w.delta[a] = -1.0 / dc[a];
                w.step[a] = -1;
            } else {
                w.next[a] = f32::INFINITY;
                w.delta[a] = f32::INFINITY;
            }
        }
        w.cell = cell;
        w.t_exit = t1;
        w.phase = if t0 > 0.0 { Phase::Before(t0) } else { Phase::Inside };
        w
    }
}

/// Where a [`MajorantWalk`] is.
#[derive(Clone, Copy, Debug)]
enum Phase {
    /// Before the grid, which starts at this parameter.
    Before(f32),
    /// In the grid, at `cell`.
    Inside,
    /// Past the grid (or no grid): one outside piece to `t_max` left.
    After,
    Done,
}

/// The iterator of [`MajorantGrid::walk`].
#[derive(Clone, Debug)]
pub struct MajorantWalk<'g> {
    grid: &'g MajorantGrid,
    t: f32,
    t_max: f32,
    t_exit: f32,
    phase: Phase,
    cell: IVec3,
    /// Parameter of the next crossing per axis.
    next: Vec3,
    /// Parameter between crossings per axis.
    delta: Vec3,
    step: IVec3,
}

impl Iterator for MajorantWalk<'_> {
    type Item = MajorantSegment;

    #[inline]
    fn next(&mut self) -> Option<MajorantSegment> {
        let g = self.grid;
        let seg = |t0: f32, t1: f32, bounds| Some(MajorantSegment { t0, t1, bounds });
        match self.phase {
            Phase::Done => None,
            Phase::After => {
                self.phase = Phase::Done;
                if self.t < self.t_max {
                    seg(self.t, self.t_max, g.outside)
                } else {
                    None
                }
            }
            Phase::Before(t0) => {
                self.phase = Phase::Inside;
                let t = self.t;
                self.t = t0;
                seg(t, t0, g.outside)
            }
            Phase::Inside => {
                let Some(i) = g.cell_index(self.cell) else {
                    self.phase = Phase::After;
                    return self.next();
                };
                let a = if self.next.x < self.next.y {
                    if self.next.x < self.next.z {
                        0
                    } else {
                        2
                    }
                } else if self.next.y < self.next.z {
                    1
                } else {
                    2
                };
                let t1 = self.next[a].min(self.t_exit);
                let t0 = self.t;
                self.t = t1;
                if t1 >= self.t_exit {
                    self.phase = Phase::After;
                } else {
                    self.cell[a] += self.step[a];
                    self.next[a] += self.delta[a];
                }
                seg(t0, t1, g.cells[i])
            }
        }
    }
}

#[cfg(test)]
#[path = "majorant_tests.rs"]
mod tests;
