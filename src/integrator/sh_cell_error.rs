//! The interpolation error of an SH light cache's cells ([`super::sh_light_cache`]), estimated
//! from the stored coefficients around each cell when the cache is loaded or baked, as
//! [`super::cell_error`] does for a delta light's `(D, B)` grid (issue 24: the SH cache of area
//! lights erred 1 to 2.7 % of the image mean, more than the delta cache). Index space of the
//! cache's grids (all parts share one layout); the estimate is dimensionless (a relative error
//! of the light delivered).
//!
//! # The estimate
//! A lookup delivers, per channel `c`, `S_c(wo) = exp(-sigma_c D_ref) sum_lm g^l L_lm,c
//! Y_lm(-wo)`, with `D_ref` and every coefficient interpolated trilinearly apart. Each
//! interpolated value errs by at most `e = 1/8 sum_a max_corners |second difference along a|`
//! ([`super::cell_error`]'s bound, per stored value). Real spherical harmonics satisfy
//! `sum_m Y_lm(w)^2 = (2l + 1) / (4 pi)` (the addition theorem), so `|Y_lm| <= sqrt(2l + 1) Y_00`,
//! and the error of the sum is at most `Y_00 sum_l |g|^l sqrt(2l + 1) sum_m e_lm,c`. Relative to
//! the band-0 value `L_00,c Y_00` (the light's mean over view directions; at `g = 0` the whole
//! value) that is `E_c / L_00,c`, and the relative error of `S_c` is at most
//! `sigma_c e_D + E_c / L_00,c`, with `L_00,c` the cell's largest corner value, never less than
//! [`B_FLOOR`] of the grid's largest (the delta cache's floor on `B`). Where the cell's
//! brightest band-0 light `exp(-sigma_c D_ref) L_00,c` is below [`LIGHT_FLOOR`] of the grid's
//! brightest (the light just under the lit boundary: the SH cache has no unattenuated light
//! to refer to, and stores no `E`) the error is taken relative to that floor, as in the delta
//! cache. The estimate is the largest over the three channels.
//!
//! Only band 0 and `D_ref` enter the estimate ([`ESTIMATED_BANDS`]: the higher bands' bake
//! noise dominated their second differences), four of the thirteen grids. Band 0's bake noise
//! shows in its second differences too (a part of the flagged share is noise, and lookups
//! there are marched: unbiased, only slower).

use std::sync::Arc;

use glam::{IVec3, Vec4};

use super::cell_error::{CellFlags, B_FLOOR, LIGHT_FLOOR};
use crate::field::grid::SparseGrid;
use crate::medium::sh::coeff_count;
use crate::spectrum::Rgb;

/// How many bands the estimate weighs (from band 0): 1, band 0 alone. The bake's 64 samples per
/// voxel leave noise in the higher coefficients whose second differences, weighed by
/// `|g|^l sqrt(2l + 1)` and summed over `m`, exceeded the bound in every cell of a constant
/// environment at g = 0.3 (the noise, not the interpolation, flagged them), so the bands above 0
/// are left out of the estimate; at g = 0, where the lookup reads band 0 alone, nothing changes.
pub const ESTIMATED_BANDS: usize = 1;

/// What the estimate of one SH cache needs besides its grids: the medium's extinction and
/// asymmetry, the band, and the grid's brightest values (per channel).
#[derive(Clone, Copy, Debug)]
pub struct ShCellModel {
    /// Extinction per channel, inverse scene units.
    pub sigma_t: Rgb,
    /// HG asymmetry of the medium (the lookup's zonal factors `g^l`).
    pub g: f32,
    /// The highest stored band.
    pub order: u32,
    /// The largest band-0 coefficient `L_00,c` over the grid's voxels.
    pub max_l00: Rgb,
    /// The largest band-0 light `exp(-sigma_c max(D_ref, 0)) L_00,c` over the grid's voxels.
    pub max_light: Rgb,
}

impl ShCellModel {
    /// The model of the SH cache `grids` (in part order, band `order`) over a medium of
    /// extinction `sigma_t` and asymmetry `g`: reads every voxel once for the brightest values.
    pub fn new(grids: &[Arc<SparseGrid<[f32; 4]>>], order: u32, sigma_t: Rgb, g: f32) -> Self {
        let n = coeff_count(order);
        let (mut max_l00, mut max_light) = (Rgb::ZERO, Rgb::ZERO);
        // By voxel index: the parts share a layout, but each stores its uniform bricks as
        // tiles of its own, so their data arrays do not line up.
        let value = |j: usize, v: IVec3| grids[j / 4].value_at(v)[j % 4];
        if let Some(layout) = grids.first() {
            let (min, dims) = (layout.index_min(), layout.voxel_dims().as_ivec3());
            for z in 0..dims.z {
                for y in 0..dims.y {
                    for x in 0..dims.x {
                        let v = min + IVec3::new(x, y, z);
                        if layout.is_background_at(v) {
                            continue;
                        }
                        let d = value(3 * n, v).max(0.0);
                        for c in 0..3 {
                            let l = value(c * n, v);
                            max_l00[c] = max_l00[c].max(l);
                            max_light[c] = max_light[c].max((-sigma_t[c] * d).exp() * l);
                        }
                    }
                }
            }
        }
        ShCellModel {
            sigma_t,
            g,
            order,
            max_l00,
            max_light,
        }
    }

    /// The weight `|g|^l sqrt(2l + 1)` of band `l` in the error bound (module docs), 0 where the
    /// lookup does not read the band and for the bands from [`ESTIMATED_BANDS`] on.
    fn band_weight(&self, l: usize) -> f32 {
        if l >= ESTIMATED_BANDS {
            return 0.0;
        }
        let gl = if l == 0 { 1.0 } else { self.g.abs().powi(l as i32) };
        gl * ((2 * l + 1) as f32).sqrt()
    }
}

/// The estimated relative error (module docs) of the light a trilinear lookup of the SH cache
/// `grids` delivers in the cell whose first corner is voxel `i`.
pub fn sh_cell_error(grids: &[Arc<SparseGrid<[f32; 4]>>], model: &ShCellModel, i: IVec3) -> f32 {
    let n = coeff_count(model.order);
    let layout = &grids[0];
    let known = |v: IVec3| !layout.is_background_at(v);
    // Which grids hold a value the bound weighs: D_ref's and every weighed band's.
    let mut needed = [false; 16];
    needed[(3 * n) / 4] = true;
    for c in 0..3 {
        for l in 0..=model.order as usize {
            if model.band_weight(l) > 0.0 {
                for j in c * n + l * l..c * n + (l + 1) * (l + 1) {
                    needed[j / 4] = true;
                }
            }
        }
    }
    // Per grid, the largest second difference per axis over the corners.
    let mut largest = [[Vec4::ZERO; 3]; 16];
    let (mut bright, mut light) = ([0.0f32; 3], [0.0f32; 3]);
    let value = |v: IVec3, j: usize| grids[j / 4].value_at(v)[j % 4];
    for c in 0..8 {
        let corner = i + IVec3::new(c & 1, (c >> 1) & 1, (c >> 2) & 1);
        if !known(corner) {
            continue;
        }
        let d = value(corner, 3 * n);
        for ch in 0..3 {
            let l = value(corner, ch * n);
            bright[ch] = bright[ch].max(l);
            light[ch] = light[ch].max((-model.sigma_t[ch] * d).exp() * l);
        }
        for (axis, a) in [IVec3::X, IVec3::Y, IVec3::Z].into_iter().enumerate() {
            let (lo, hi) = (corner - a, corner + a);
            if !known(lo) || !known(hi) {
                continue;
            }
            for (k, g) in grids.iter().enumerate().filter(|(k, _)| needed[*k]) {
                let second = (g.value_at(lo) - 2.0 * g.value_at(corner) + g.value_at(hi)).abs();
                largest[k][axis] = largest[k][axis].max(second);
            }
        }
    }
    let e = |j: usize| {
        let big = &largest[j / 4];
        (big[0][j % 4] + big[1][j % 4] + big[2][j % 4]) / 8.0
    };
    let e_d = e(3 * n);
    let mut worst = 0.0f32;
    for ch in 0..3 {
        let coeffs: f32 = (0..=model.order as usize)
            .map(|l| {
                let w = model.band_weight(l);
                if w == 0.0 {
                    return 0.0;
                }
                w * (ch * n + l * l..ch * n + (l + 1) * (l + 1)).map(e).sum::<f32>()
            })
            .sum();
        let l00 = bright[ch].max(B_FLOOR * model.max_l00[ch]).max(f32::MIN_POSITIVE);
        let floor = (LIGHT_FLOOR * model.max_light[ch]).max(f32::MIN_POSITIVE);
        let relative = (model.sigma_t[ch] * e_d + coeffs / l00) * (light[ch] / floor).min(1.0);
        worst = worst.max(relative);
    }
    if worst.is_nan() {
        f32::INFINITY
    } else {
        worst
    }
}

/// The flags of every cell of the SH cache `grids` whose estimated error exceeds `bound`.
pub fn sh_cell_flags(grids: &[Arc<SparseGrid<[f32; 4]>>], model: &ShCellModel, bound: f32) -> CellFlags {
    match grids.first() {
        Some(layout) => CellFlags::from_cells(layout, |i| sh_cell_error(grids, model, i) > bound),
        None => CellFlags::default(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::grid::bake::bake;
    use crate::geometry::Aabb;
    use glam::Vec3;

    /// Band-3 grids (13 parts) over [-1, 1]^3 at voxel size `h`, value `j` of a voxel at `p`
    /// being `f(p, j)`.
    fn grids(h: f32, f: impl Fn(Vec3, usize) -> f32 + Sync) -> Vec<Arc<SparseGrid<[f32; 4]>>> {
        let b = Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0));
        (0..13)
            .map(|k| {
                let part = |p: Vec3| Vec4::from_array(std::array::from_fn(|c| f(p, 4 * k + c)));
                Arc::new(bake::<[f32; 4]>(&b, h, Vec4::ZERO, part, |_| true, None).unwrap().0)
            })
            .collect()
    }

    fn voxel(g: &SparseGrid<[f32; 4]>, p: Vec3) -> IVec3 {
        g.transform().index_from_world(p).floor().as_ivec3()
    }

    /// Linear coefficients and a linear `D_ref`: no error. A quadratic `D_ref = a x^2` gives
    /// `sigma a h^2 / 4` (the delta cache's estimate of the same `D`), falling 4x per halving.
    #[test]
    fn linear_values_have_none_and_a_quadratic_depth_its_own() {
        let sigma = Rgb::new(2.0, 1.0, 0.5);
        let lin = grids(0.1, |p, j| if j == 48 { 0.3 * p.x + 1.0 } else { 1.0 + 0.1 * p.y });
        let model = ShCellModel::new(&lin, 3, sigma, 0.2);
        let p = Vec3::new(0.13, -0.2, 0.4);
        assert!(sh_cell_error(&lin, &model, voxel(&lin[0], p)) < 1e-5);
        for h in [0.1f32, 0.05] {
            let q = grids(h, |p, j| if j == 48 { 3.0 * p.x * p.x } else { 1.0 });
            let model = ShCellModel::new(&q, 3, sigma, 0.0);
            let e = sh_cell_error(&q, &model, voxel(&q[0], p));
            let want = 2.0 * (2.0 * 3.0 * h * h) / 8.0;
            assert!((e - want).abs() < 1e-3 * want, "h {h}: {e} against {want}");
        }
    }

    /// A jump in a band-1 coefficient counts not at all (at g = 0 the lookup does not read band
    /// 1, and above it the bands from [`ESTIMATED_BANDS`] on are left out); a jump of band 0 (a
    /// shadow edge) is flagged.
    #[test]
    fn a_band_counts_by_the_weight_the_lookup_gives_it() {
        let edge = |p: Vec3| if p.x < 0.05 { 1.0 } else { 0.0 };
        let band1 = grids(0.1, |p, j| match j {
            0 | 16 | 32 => 1.0,
            1 | 17 | 33 => 0.5 * edge(p),
            _ => 0.0,
        });
        let at = voxel(&band1[0], Vec3::new(0.02, 0.3, 0.3));
        let e0 = sh_cell_error(&band1, &ShCellModel::new(&band1, 3, Rgb::ONE, 0.0), at);
        let e2 = sh_cell_error(&band1, &ShCellModel::new(&band1, 3, Rgb::ONE, 0.2), at);
        assert_eq!((e0, e2), (0.0, 0.0));
        let band0 = grids(0.1, |p, j| {
            if j == 0 || j == 16 || j == 32 {
                0.9 * edge(p) + 0.05
            } else {
                0.0
            }
        });
        let model = ShCellModel::new(&band0, 3, Rgb::ONE, 0.0);
        let flags = sh_cell_flags(&band0, &model, 0.05);
        assert!(flags.get(at) && !flags.get(voxel(&band0[0], Vec3::new(-0.5, 0.3, 0.3))));
        assert!(flags.count() > 0);
    }
}
