//! The 8-lane AVX2 kernel of the grid march ([`super::march`]): eight consecutive steps of a
//! line through a sparse `f32` grid per iteration, trilinear lookups included, with no
//! data-dependent branch.
//!
//! Why by hand: a scalar lookup mispredicts the brick-face test on a third of the steps and
//! spends about 40 cycles a step; no crate vectorises a sparse trilinear gather (portable SIMD
//! is nightly-only, and `wide` has no gathers). Here each of the 8 corners of all 8 lookups
//! is found the same way, whether or not it lies across a brick face: per axis, the corner
//! one voxel up is in the next brick exactly when the lower corner is the brick's last voxel,
//! which moves its brick-table index by that axis's table stride and its index inside the
//! brick by `1 - 8` voxels of that axis (`+1` otherwise). Then 8 gathers of table entries,
//! 8 gathers of voxels and 7 vector lerps. A corner in a tile (a brick stored as one value) is
//! rare inside an object; its lane is zeroed and redone by the scalar lookup.
//!
//! Safety: every gather index is clamped into its array (table, brick data), so the kernel
//! reads only inside the grid's arrays whatever their contents; the caller checks that AVX2
//! and FMA are present and that the arrays' lengths fit the 32-bit gather indices.
//!
//! Index space relative to the grid's first voxel, as in [`super::march`].

use std::arch::x86_64::*;

use glam::Vec3;

use super::sparse::SparseGrid;
use super::voxel::Voxel;
use super::BRICK_VOXELS;

/// True when this CPU runs the kernel (checked once per process by the standard library).
#[inline]
pub(super) fn available() -> bool {
    is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma")
}

/// True when the grid's arrays fit the kernel's 32-bit indices and hold at least one brick.
pub(super) fn fits<S: Voxel>(grid: &SparseGrid<S>) -> bool {
    let nxy = grid.bricks.x as u64 * grid.bricks.y as u64;
    !grid.table.is_empty()
        && grid.table.len() < i32::MAX as usize
        && grid.data.len() >= BRICK_VOXELS
        && grid.data.len() < i32::MAX as usize
        && nxy < i32::MAX as u64
}

/// Sums the values at the points `a + d k` (index space relative to the first voxel, clamped
/// into `[0, top]`) for `k = lo, lo + 1, ..., hi - 1` in blocks of 8 (the last one partial),
/// starting from `sum`. Stops after a block that takes the sum above `stop`. Returns the sum
/// and the first step not taken (`hi` when it did not stop).
///
/// # Safety
/// The CPU must support AVX2 and FMA ([`available`]), `data` must be `grid.data` viewed as
/// `f32`, and the grid must pass [`fits`].
#[allow(clippy::too_many_arguments)]
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn sum_blocks<S: Voxel<Value = f32>>(
    grid: &SparseGrid<S>,
    data: &[f32],
    a: Vec3,
    d: Vec3,
    top: Vec3,
    lo: u32,
    hi: u32,
    stop: f32,
    mut sum: f32,
) -> (f32, u32) {
    let table = grid.table.as_ptr() as *const i32;
    let voxels = data.as_ptr();
    let table_max = _mm256_set1_epi32(grid.table.len() as i32 - 1);
    let brick_max = _mm256_set1_epi32((data.len() / BRICK_VOXELS) as i32 - 1);
    let nx = grid.bricks.x as i32;
    let nxy = (grid.bricks.x * grid.bricks.y) as i32;
    let (stride_y, stride_z) = (_mm256_set1_epi32(nx), _mm256_set1_epi32(nxy));
    let one = _mm256_set1_epi32(1);
    let seven = _mm256_set1_epi32(7);
    // Index inside a brick of the corner one voxel up, relative to the lower corner's: +1
    // voxel along the axis, or back to the axis's first voxel of the next brick.
    let (up_x, wrap_x) = (_mm256_set1_epi32(1), _mm256_set1_epi32(-7));
    let (up_y, wrap_y) = (_mm256_set1_epi32(8), _mm256_set1_epi32(-56));
    let (up_z, wrap_z) = (_mm256_set1_epi32(64), _mm256_set1_epi32(-448));
    let lanes = _mm256_setr_ps(0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0);
    let zero = _mm256_setzero_ps();
    let (ax, ay, az) = (_mm256_set1_ps(a.x), _mm256_set1_ps(a.y), _mm256_set1_ps(a.z));
    let (dx, dy, dz) = (_mm256_set1_ps(d.x), _mm256_set1_ps(d.y), _mm256_set1_ps(d.z));
    let (tx, ty, tz) = (_mm256_set1_ps(top.x), _mm256_set1_ps(top.y), _mm256_set1_ps(top.z));

    let mut k = lo;
    while k < hi {
        // The last block may be partial: its lanes past `hi` read clamped points and count 0.
        let active = _mm256_cmp_ps::<_CMP_LT_OQ>(lanes, _mm256_set1_ps((hi - k).min(8) as f32));
        let kf = _mm256_add_ps(_mm256_set1_ps(k as f32), lanes);
        let rx = _mm256_min_ps(_mm256_max_ps(_mm256_fmadd_ps(dx, kf, ax), zero), tx);
        let ry = _mm256_min_ps(_mm256_max_ps(_mm256_fmadd_ps(dy, kf, ay), zero), ty);
        let rz = _mm256_min_ps(_mm256_max_ps(_mm256_fmadd_ps(dz, kf, az), zero), tz);
        // r >= 0: truncation is floor.
        let (ix, iy, iz) = (
            _mm256_cvttps_epi32(rx),
            _mm256_cvttps_epi32(ry),
            _mm256_cvttps_epi32(rz),
        );
        let fx = _mm256_sub_ps(rx, _mm256_cvtepi32_ps(ix));
        let fy = _mm256_sub_ps(ry, _mm256_cvtepi32_ps(iy));
        let fz = _mm256_sub_ps(rz, _mm256_cvtepi32_ps(iz));
        let (lx, ly, lz) = (
            _mm256_and_si256(ix, seven),
            _mm256_and_si256(iy, seven),
            _mm256_and_si256(iz, seven),
        );
        let brick = _mm256_add_epi32(
            _mm256_srli_epi32(ix, 3),
            _mm256_add_epi32(
                _mm256_mullo_epi32(_mm256_srli_epi32(iy, 3), stride_y),
                _mm256_mullo_epi32(_mm256_srli_epi32(iz, 3), stride_z),
            ),
        );
        let local = _mm256_add_epi32(lx, _mm256_add_epi32(_mm256_slli_epi32(ly, 3), _mm256_slli_epi32(lz, 6)));
        let (sx, sy, sz) = (
            _mm256_cmpeq_epi32(lx, seven),
            _mm256_cmpeq_epi32(ly, seven),
            _mm256_cmpeq_epi32(lz, seven),
        );
        let (bx, by, bz) = (
            _mm256_and_si256(sx, one),
            _mm256_and_si256(sy, stride_y),
            _mm256_and_si256(sz, stride_z),
        );
        let qx = _mm256_blendv_epi8(up_x, wrap_x, sx);
        let qy = _mm256_blendv_epi8(up_y, wrap_y, sy);
        let qz = _mm256_blendv_epi8(up_z, wrap_z, sz);

        let mut tiles = _mm256_setzero_si256();
        let mut corner = |db: __m256i, dl: __m256i| {
            let t = _mm256_min_epi32(_mm256_add_epi32(brick, db), table_max);
            let e = _mm256_i32gather_epi32::<4>(table, t);
            tiles = _mm256_or_si256(tiles, e);
            // A tile entry (flag bit set) clamps to the last brick: a safe read, discarded.
            let b = _mm256_min_epu32(e, brick_max);
            let i = _mm256_add_epi32(_mm256_slli_epi32(b, 9), _mm256_add_epi32(local, dl));
            _mm256_i32gather_ps::<4>(voxels, i)
        };
        let z = _mm256_setzero_si256();
        let c000 = corner(z, z);
        let c100 = corner(bx, qx);
        let c010 = corner(by, qy);
        let c110 = corner(_mm256_add_epi32(bx, by), _mm256_add_epi32(qx, qy));
        let c001 = corner(bz, qz);
        let c101 = corner(_mm256_add_epi32(bx, bz), _mm256_add_epi32(qx, qz));
        let c011 = corner(_mm256_add_epi32(by, bz), _mm256_add_epi32(qy, qz));
        let c111 = corner(
            _mm256_add_epi32(_mm256_add_epi32(bx, by), bz),
            _mm256_add_epi32(_mm256_add_epi32(qx, qy), qz),
        );
        let lerp = |a: __m256, b: __m256, t: __m256| _mm256_fmadd_ps(_mm256_sub_ps(b, a), t, a);
        let y0 = lerp(lerp(c000, c100, fx), lerp(c010, c110, fx), fy);
        let y1 = lerp(lerp(c001, c101, fx), lerp(c011, c111, fx), fy);
        let v = lerp(y0, y1, fz);
        let tile_lanes = _mm256_and_ps(active, _mm256_castsi256_ps(_mm256_srai_epi32(tiles, 31)));
        sum += horizontal_sum(_mm256_and_ps(active, _mm256_andnot_ps(tile_lanes, v)));
        let mut redo = _mm256_movemask_ps(tile_lanes) as u32;
        while redo != 0 {
            let j = redo.trailing_zeros();
            redo &= redo - 1;
            let r = (a + d * (k + j) as f32).clamp(Vec3::ZERO, top);
            sum += grid.sample_inside(r);
        }
        k = hi.min(k + 8);
        if sum > stop {
            break;
        }
    }
    (sum, k)
}

#[inline]
#[target_feature(enable = "avx2,fma")]
fn horizontal_sum(v: __m256) -> f32 {
    let s = _mm_add_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps::<1>(v));
    let s = _mm_add_ps(s, _mm_movehl_ps(s, s));
    _mm_cvtss_f32(_mm_add_ss(s, _mm_shuffle_ps::<1>(s, s)))
}
