//! The 8-lane AVX2 kernel of the grid march ([`super::march`]): eight trilinear lookups at
//! consecutive steps of a line per iteration, with no data-dependent branch.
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
//! f16 grids are gathered as 32-bit words at 2-byte steps and converted with F16C, so a half
//! cache marches as fast as a float one instead of converting in software lane by lane.
//!
//! Safety: every gather index is clamped into its array (table, brick data), and [`fits`]
//! checks before each march that the arrays fit 32-bit indices and agree with the brick
//! counts, so the kernel reads only inside the grid's arrays whatever their contents; the
//! caller checks that AVX2, FMA and F16C are present.
//!
//! A batched lookup at arbitrary points through the same kernel was measured and left out:
//! for random points in a cache larger than L2 it was no faster than the scalar lookup (the
//! time goes to cache misses, which gathers do not hide), and along rays 9 % faster.
//!
//! Index space relative to the grid's first voxel, as in [`super::march`].

use std::arch::x86_64::*;

use glam::Vec3;

use super::sparse::SparseGrid;
use super::voxel::Voxel;
use super::BRICK_VOXELS;

/// True when this CPU runs the kernel (checked once per process by the standard library).
/// Every CPU with AVX2 and FMA so far also has F16C (used for f16 grids).
#[inline]
pub(super) fn available() -> bool {
    is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma") && is_x86_feature_detected!("f16c")
}

/// Voxel storage the kernel gathers from: `f32`, or `u16` holding f16 bits.
pub(super) trait Lanes: Copy + bytemuck::Pod {
    /// The 8 values at element indices `i` (each in `[0, len)`) of the `len` elements at
    /// `ptr`, as f32.
    ///
    /// # Safety
    /// AVX2, FMA and F16C present; `ptr` valid for `len >= 2` elements.
    unsafe fn gather(ptr: *const Self, len: usize, i: __m256i) -> __m256;
}

impl Lanes for f32 {
    #[inline]
    #[target_feature(enable = "avx2,fma,f16c")]
    unsafe fn gather(ptr: *const f32, _len: usize, i: __m256i) -> __m256 {
        _mm256_i32gather_ps::<4>(ptr, i)
    }
}

impl Lanes for u16 {
    #[inline]
    #[target_feature(enable = "avx2,fma,f16c")]
    unsafe fn gather(ptr: *const u16, len: usize, i: __m256i) -> __m256 {
        // There is no 16-bit gather: 32-bit gathers at 2-byte steps read each element with
        // the next one. The last element would read 2 bytes past the array, so it is read
        // one element early and shifted down.
        let j = _mm256_min_epi32(i, _mm256_set1_epi32(len as i32 - 2));
        let shift = _mm256_slli_epi32(_mm256_sub_epi32(i, j), 4);
        let w = _mm256_srlv_epi32(_mm256_i32gather_epi32::<2>(ptr as *const i32, j), shift);
        let w = _mm256_and_si256(w, _mm256_set1_epi32(0xffff));
        let h = _mm_packus_epi32(_mm256_castsi256_si128(w), _mm256_extracti128_si256::<1>(w));
        _mm256_cvtph_ps(h)
    }
}

/// True when the grid's arrays fit the kernel's 32-bit indices and hold at least one brick
/// ([`SparseGrid::vector_ok`], derived once in `SparseGrid::new`). The rest the kernel relies
/// on is the grid's type invariant, checked once by `SparseGrid::new`: the table has one
/// entry per brick and the lookup bound `last` is derived from the brick counts. Then every
/// brick index a lookup computes is below the table's length, with no 32-bit overflow on the
/// way.
#[inline]
pub(super) fn fits<S: Voxel>(grid: &SparseGrid<S>) -> bool {
    grid.vector_ok()
}

/// The grid's arrays and the constants of one lookup, set up once per call.
struct Kernel<V: Lanes> {
    table: *const i32,
    voxels: *const V,
    len: usize,
    table_max: __m256i,
    brick_max: __m256i,
    stride_y: __m256i,
    stride_z: __m256i,
    one: __m256i,
    seven: __m256i,
    // Index inside a brick of the corner one voxel up, relative to the lower corner's: +1
    // voxel along the axis, or back to the axis's first voxel of the next brick.
    up: [__m256i; 3],
    wrap: [__m256i; 3],
}

impl<V: Lanes> Kernel<V> {
    /// # Safety
    /// [`available`]; `data` is `grid.data` as `V`; the grid passes [`fits`].
    #[target_feature(enable = "avx2,fma,f16c")]
    unsafe fn new<S: Voxel>(grid: &SparseGrid<S>, data: &[V]) -> Self {
        Kernel {
            table: grid.table().as_ptr() as *const i32,
            voxels: data.as_ptr(),
            len: data.len(),
            table_max: _mm256_set1_epi32(grid.table().len() as i32 - 1),
            brick_max: _mm256_set1_epi32((data.len() / BRICK_VOXELS) as i32 - 1),
            stride_y: _mm256_set1_epi32(grid.bricks().x as i32),
            stride_z: _mm256_set1_epi32((grid.bricks().x * grid.bricks().y) as i32),
            one: _mm256_set1_epi32(1),
            seven: _mm256_set1_epi32(7),
            up: [_mm256_set1_epi32(1), _mm256_set1_epi32(8), _mm256_set1_epi32(64)],
            wrap: [_mm256_set1_epi32(-7), _mm256_set1_epi32(-56), _mm256_set1_epi32(-448)],
        }
    }

    /// The voxels of one corner of 8 lookups: brick-table index `brick + db`, index `local +
    /// dl` inside the brick. Table entries are ORed into `tiles`.
    ///
    /// # Safety
    /// As [`Kernel::new`]; the indices are clamped into the arrays here.
    #[inline]
    #[target_feature(enable = "avx2,fma,f16c")]
    unsafe fn corner(&self, brick: __m256i, local: __m256i, db: __m256i, dl: __m256i, tiles: &mut __m256i) -> __m256 {
        let t = _mm256_min_epi32(_mm256_add_epi32(brick, db), self.table_max);
        let e = _mm256_i32gather_epi32::<4>(self.table, t);
        *tiles = _mm256_or_si256(*tiles, e);
        // A tile entry (flag bit set) clamps to the last brick: a safe read, discarded.
        let b = _mm256_min_epu32(e, self.brick_max);
        let i = _mm256_add_epi32(_mm256_slli_epi32(b, 9), _mm256_add_epi32(local, dl));
        V::gather(self.voxels, self.len, i)
    }

    /// Trilinear values at 8 points `r` (index coordinates relative to the first voxel, in
    /// `[0, top]`, so truncation is floor), and the mask of lanes with a corner in a tile
    /// (their values are meaningless: redo them with the scalar lookup).
    ///
    /// # Safety
    /// As [`Kernel::new`].
    #[inline]
    #[target_feature(enable = "avx2,fma,f16c")]
    unsafe fn lookup(&self, rx: __m256, ry: __m256, rz: __m256) -> (__m256, __m256) {
        let (ix, iy, iz) = (
            _mm256_cvttps_epi32(rx),
            _mm256_cvttps_epi32(ry),
            _mm256_cvttps_epi32(rz),
        );
        let fx = _mm256_sub_ps(rx, _mm256_cvtepi32_ps(ix));
        let fy = _mm256_sub_ps(ry, _mm256_cvtepi32_ps(iy));
        let fz = _mm256_sub_ps(rz, _mm256_cvtepi32_ps(iz));
        let seven = self.seven;
        let (lx, ly, lz) = (
            _mm256_and_si256(ix, seven),
            _mm256_and_si256(iy, seven),
            _mm256_and_si256(iz, seven),
        );
        let brick = _mm256_add_epi32(
            _mm256_srli_epi32(ix, 3),
            _mm256_add_epi32(
                _mm256_mullo_epi32(_mm256_srli_epi32(iy, 3), self.stride_y),
                _mm256_mullo_epi32(_mm256_srli_epi32(iz, 3), self.stride_z),
            ),
        );
        let local = _mm256_add_epi32(lx, _mm256_add_epi32(_mm256_slli_epi32(ly, 3), _mm256_slli_epi32(lz, 6)));
        let (sx, sy, sz) = (
            _mm256_cmpeq_epi32(lx, seven),
            _mm256_cmpeq_epi32(ly, seven),
            _mm256_cmpeq_epi32(lz, seven),
        );
        let (bx, by, bz) = (
            _mm256_and_si256(sx, self.one),
            _mm256_and_si256(sy, self.stride_y),
            _mm256_and_si256(sz, self.stride_z),
        );
        let qx = _mm256_blendv_epi8(self.up[0], self.wrap[0], sx);
        let qy = _mm256_blendv_epi8(self.up[1], self.wrap[1], sy);
        let qz = _mm256_blendv_epi8(self.up[2], self.wrap[2], sz);
        let mut tiles = _mm256_setzero_si256();
        let z = _mm256_setzero_si256();
        let c000 = self.corner(brick, local, z, z, &mut tiles);
        let c100 = self.corner(brick, local, bx, qx, &mut tiles);
        let c010 = self.corner(brick, local, by, qy, &mut tiles);
        let c110 = self.corner(brick, local, add(bx, by), add(qx, qy), &mut tiles);
        let c001 = self.corner(brick, local, bz, qz, &mut tiles);
        let c101 = self.corner(brick, local, add(bx, bz), add(qx, qz), &mut tiles);
        let c011 = self.corner(brick, local, add(by, bz), add(qy, qz), &mut tiles);
        let c111 = self.corner(brick, local, add(add(bx, by), bz), add(add(qx, qy), qz), &mut tiles);
        let y0 = lerp(lerp(c000, c100, fx), lerp(c010, c110, fx), fy);
        let y1 = lerp(lerp(c001, c101, fx), lerp(c011, c111, fx), fy);
        (lerp(y0, y1, fz), _mm256_castsi256_ps(_mm256_srai_epi32(tiles, 31)))
    }
}

/// Lane-wise `a + b` of 32-bit integers.
#[inline]
#[target_feature(enable = "avx2,fma,f16c")]
unsafe fn add(a: __m256i, b: __m256i) -> __m256i {
    _mm256_add_epi32(a, b)
}

/// `a + (b - a) t`.
#[inline]
#[target_feature(enable = "avx2,fma,f16c")]
unsafe fn lerp(a: __m256, b: __m256, t: __m256) -> __m256 {
    _mm256_fmadd_ps(_mm256_sub_ps(b, a), t, a)
}

/// `min(max(v, 0), top)`.
#[inline]
#[target_feature(enable = "avx2,fma,f16c")]
unsafe fn clamp(v: __m256, top: f32) -> __m256 {
    _mm256_min_ps(_mm256_max_ps(v, _mm256_setzero_ps()), _mm256_set1_ps(top))
}

/// Sums the values at the points `a + d k` (index space relative to the first voxel, clamped
/// into `[0, top]`) for `k = lo, lo + 1, ..., hi - 1` in blocks of 8 (the last one partial),
/// starting from `sum`. Stops after a block that takes the sum above `stop`. Returns the sum
/// and the first step not taken (`hi` when it did not stop).
///
/// # Safety
/// The CPU must pass [`available`], `data` must be `grid.data` viewed as `V` (f32, or u16
/// for f16 voxels), and the grid must pass [`fits`].
#[allow(clippy::too_many_arguments)]
#[target_feature(enable = "avx2,fma,f16c")]
pub(super) unsafe fn sum_blocks<S: Voxel<Value = f32>, V: Lanes>(
    grid: &SparseGrid<S>,
    data: &[V],
    a: Vec3,
    d: Vec3,
    top: Vec3,
    lo: u32,
    hi: u32,
    stop: f32,
    mut sum: f32,
) -> (f32, u32) {
    let kernel = Kernel::new(grid, data);
    let lanes = _mm256_setr_ps(0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0);
    let mut k = lo;
    while k < hi {
        // The last block may be partial: its lanes past `hi` read clamped points and count 0.
        let active = _mm256_cmp_ps::<_CMP_LT_OQ>(lanes, _mm256_set1_ps((hi - k).min(8) as f32));
        let kf = _mm256_add_ps(_mm256_set1_ps(k as f32), lanes);
        let rx = clamp(_mm256_fmadd_ps(_mm256_set1_ps(d.x), kf, _mm256_set1_ps(a.x)), top.x);
        let ry = clamp(_mm256_fmadd_ps(_mm256_set1_ps(d.y), kf, _mm256_set1_ps(a.y)), top.y);
        let rz = clamp(_mm256_fmadd_ps(_mm256_set1_ps(d.z), kf, _mm256_set1_ps(a.z)), top.z);
        let (v, tiles) = kernel.lookup(rx, ry, rz);
        let tiles = _mm256_and_ps(active, tiles);
        sum += horizontal_sum(_mm256_and_ps(active, _mm256_andnot_ps(tiles, v)));
        let mut redo = _mm256_movemask_ps(tiles) as u32;
        while redo != 0 {
            let j = redo.trailing_zeros();
            redo &= redo - 1;
            let r = (a + d * (k + j) as f32).clamp(Vec3::ZERO, top);
            // SAFETY: clamped into [0, top], top just below `last` (a NaN clamps to 0).
            sum += unsafe { grid.sample_inside(r) };
        }
        k = hi.min(k + 8);
        if sum > stop {
            break;
        }
    }
    (sum, k)
}

/// The sum of the 8 lanes.
#[inline]
#[target_feature(enable = "avx2,fma,f16c")]
unsafe fn horizontal_sum(v: __m256) -> f32 {
    let s = _mm_add_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps::<1>(v));
    let s = _mm_add_ps(s, _mm_movehl_ps(s, s));
    _mm_cvtss_f32(_mm_add_ss(s, _mm_shuffle_ps::<1>(s, s)))
}
