//! The sparse brick grid and its trilinear sampler (see the module docs of `field::grid` for
//! the layout and why). Index space; [`SparseGrid::sample`] takes object-space points.

use glam::{IVec3, Mat3, UVec3, Vec3};

use super::error::GridCheckError;
use super::majorant::MajorantGrid;
use super::transform::GridTransform;
use super::voxel::{Lerp, Voxel};
use super::{BRICK, BRICK_VOXELS};

/// Flag bit of a brick-table entry that names a tile instead of an allocated brick.
pub const TILE_FLAG: u32 = 1 << 31;

/// A sparse grid of `S` voxels: opaque, so the invariants [`SparseGrid::new`] checks once
/// (array lengths agree with the brick counts, every table entry names an existing brick or
/// tile, a background tile exists, values are finite) hold for its whole life, and the
/// lookups and the AVX2 march kernel trust them instead of re-checking.
#[derive(Clone, Debug, PartialEq)]
pub struct SparseGrid<S: Voxel> {
    /// Index space to object space.
    transform: GridTransform,
    /// Index of the first voxel of brick (0, 0, 0).
    index_min: IVec3,
    /// Bricks per axis.
    bricks: UVec3,
    /// One entry per brick, x fastest: an allocated brick's number, or `TILE_FLAG | tile`.
    table: Vec<u32>,
    /// Tile values; `tiles[0]` is the background (the value outside the grid).
    tiles: Vec<S>,
    /// Allocated bricks' voxels, 512 per brick, x fastest within a brick.
    data: Vec<S>,
    /// Per allocated brick: `CHANNELS` minima then `CHANNELS` maxima.
    ranges: Vec<f32>,
    /// Derived from `transform`: `1 / voxel_size`, so a lookup multiplies instead of divides.
    inv_voxel: Vec3,
    /// Derived: the object-to-index linear map of a grid whose axes are not the object's
    /// (rotated, sheared or mirrored); `None` for the axis-aligned fast path.
    to_index: Option<Mat3>,
    /// Derived: object-space position of voxel `index_min`.
    first: Vec3,
    /// Derived: voxel counts per axis minus one, as floats (lookups with all corners inside
    /// the grid have relative coordinates in `[0, last)`).
    last: Vec3,
    /// Derived: the largest stored value per channel (allocated bricks and tiles).
    max: [f32; 4],
    /// Derived: the arrays suit the 8-lane march kernel (`march_avx2`): at least one
    /// allocated brick, and table and voxel arrays addressable with 32-bit indices.
    vector_ok: bool,
    /// Derived on first use: the majorant grid of a density grid ([`Self::majorants`]).
    majorants: LazyMajorants,
}

/// A [`MajorantGrid`] built on first use. Derived data: it takes no part in equality and
/// prints as whether it is built.
#[derive(Clone, Default)]
struct LazyMajorants(std::sync::OnceLock<MajorantGrid>);

impl PartialEq for LazyMajorants {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl std::fmt::Debug for LazyMajorants {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "LazyMajorants({})",
            if self.0.get().is_some() { "built" } else { "not built" }
        )
    }
}

/// Parts of a [`SparseGrid`] that break its invariants (from a corrupt file or a buggy
/// writer): what [`SparseGrid::new`] refuses.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct InvalidGrid(String);

impl From<InvalidGrid> for String {
    fn from(e: InvalidGrid) -> String {
        e.0
    }
}

impl From<InvalidGrid> for GridCheckError {
    fn from(e: InvalidGrid) -> GridCheckError {
        GridCheckError(e.0)
    }
}

/// Index of voxel `(x, y, z)` inside a brick.
#[inline]
pub fn local_index(l: IVec3) -> usize {
    ((l.z * BRICK + l.y) * BRICK + l.x) as usize
}

impl<S: Voxel> SparseGrid<S> {
    /// A grid from its parts, checked once (see [`SparseGrid`]): the transform finite with
    /// voxel sizes > 0, one table entry per brick, each naming an existing brick or tile, a
    /// background tile (`tiles[0]`), whole bricks of voxels, `2 * CHANNELS` range values per
    /// brick, every value finite. Whether the ranges match their voxels ([`Self::check_ranges`])
    /// and the values suit a role ([`Self::check_values`]) are separate checks, for files.
    pub fn new(
        transform: GridTransform,
        index_min: IVec3,
        bricks: UVec3,
        table: Vec<u32>,
        tiles: Vec<S>,
        data: Vec<S>,
        ranges: Vec<f32>,
    ) -> Result<Self, InvalidGrid> {
        validate::<S>(&transform, bricks, &table, &tiles, &data, &ranges).map_err(InvalidGrid)?;
        let inv_voxel = Vec3::ONE / Vec3::from_array(transform.voxel_size);
        let to_index = transform.axes.map(|_| transform.inverse_linear());
        let first = transform.world_from_index(index_min.as_vec3());
        let last = Self::lookup_bound(bricks);
        let n = S::CHANNELS;
        let mut max = [f32::NEG_INFINITY; 4];
        for r in ranges.chunks_exact(2 * n) {
            for c in 0..n {
                max[c] = max[c].max(r[n + c]);
            }
        }
        for t in &tiles {
            let v = S::channels(t.load());
            for c in 0..n {
                max[c] = max[c].max(v[c]);
            }
        }
        let vector_ok = !table.is_empty()
            && table.len() < i32::MAX as usize
            && data.len() >= BRICK_VOXELS
            && data.len() < i32::MAX as usize;
        Ok(SparseGrid {
            max,
            transform,
            index_min,
            bricks,
            table,
            tiles,
            data,
            ranges,
            inv_voxel,
            to_index,
            first,
            last,
            vector_ok,
            majorants: LazyMajorants::default(),
        })
    }

    /// This grid with other per-brick ranges (tests that write files with wrong ranges).
    #[cfg(test)]
    pub(crate) fn with_ranges(self, ranges: Vec<f32>) -> Self {
        let SparseGrid {
            transform,
            index_min,
            bricks,
            table,
            tiles,
            data,
            ..
        } = self;
        Self::new(transform, index_min, bricks, table, tiles, data, ranges).expect("valid parts")
    }

    /// Index space to object space.
    #[inline]
    pub fn transform(&self) -> GridTransform {
        self.transform
    }

    /// Index of the first voxel of brick (0, 0, 0).
    #[inline]
    pub fn index_min(&self) -> IVec3 {
        self.index_min
    }

    /// Bricks per axis.
    #[inline]
    pub fn bricks(&self) -> UVec3 {
        self.bricks
    }

    /// The brick table: one entry per brick, x fastest, an allocated brick's number or
    /// `TILE_FLAG | tile`.
    #[inline]
    pub fn table(&self) -> &[u32] {
        &self.table
    }

    /// Tile values; `tiles()[0]` is the background.
    #[inline]
    pub fn tiles(&self) -> &[S] {
        &self.tiles
    }

    /// Allocated bricks' voxels, 512 per brick, x fastest within a brick.
    #[inline]
    pub fn data(&self) -> &[S] {
        &self.data
    }

    /// Per allocated brick: `CHANNELS` minima then `CHANNELS` maxima.
    #[inline]
    pub fn ranges(&self) -> &[f32] {
        &self.ranges
    }

    /// Voxel counts per axis minus one, as floats: lookups whose 8 corners are inside the
    /// grid have relative coordinates in `[0, last)`.
    #[inline(always)]
    pub(super) fn last(&self) -> Vec3 {
        self.last
    }

    /// True when the arrays suit the 8-lane march kernel (see the `vector_ok` field).
    #[inline]
    pub(super) fn vector_ok(&self) -> bool {
        self.vector_ok
    }

    /// The bound `last` of lookups whose 8 corners are inside a table of `bricks` bricks:
    /// voxel counts minus one, capped at 2^24 so that coordinates below it convert exactly
    /// and safely to i32 (wider grids answer beyond the cap through the checked path).
    pub(super) fn lookup_bound(bricks: UVec3) -> Vec3 {
        ((bricks.as_u64vec3() * BRICK as u64).as_vec3() - Vec3::ONE).min(Vec3::splat(16_777_216.0))
    }

    /// The background value.
    #[inline]
    pub fn background(&self) -> S::Value {
        self.tiles[0].load()
    }

    /// Number of allocated bricks.
    pub fn allocated_bricks(&self) -> usize {
        self.data.len() / BRICK_VOXELS
    }

    /// Number of tiles that are not the background.
    pub fn tile_bricks(&self) -> usize {
        self.table
            .iter()
            .filter(|&&e| e & TILE_FLAG != 0 && e != TILE_FLAG)
            .count()
    }

    /// Voxel counts per axis covered by the brick table.
    pub fn voxel_dims(&self) -> UVec3 {
        self.bricks * BRICK as u32
    }

    /// Bytes held in memory by the grid's arrays.
    pub fn memory_bytes(&self) -> usize {
        self.table.len() * 4 + (self.tiles.len() + self.data.len()) * std::mem::size_of::<S>() + self.ranges.len() * 4
    }

    /// Bytes of the allocated voxel payload alone.
    pub fn payload_bytes(&self) -> usize {
        self.data.len() * std::mem::size_of::<S>()
    }

    #[inline]
    fn entry(&self, b: IVec3) -> u32 {
        let n = self.bricks.as_ivec3();
        self.table[((b.z * n.y + b.y) * n.x + b.x) as usize]
    }

    /// The stored value of voxel `ijk` (background outside the grid).
    #[inline]
    pub fn value_at(&self, ijk: IVec3) -> S::Value {
        let r = ijk - self.index_min;
        let dims = self.voxel_dims().as_ivec3();
        if r.cmplt(IVec3::ZERO).any() || r.cmpge(dims).any() {
            return self.background();
        }
        let e = self.entry(r >> 3);
        if e & TILE_FLAG != 0 {
            self.tiles[(e & !TILE_FLAG) as usize].load()
        } else {
            self.data[e as usize * BRICK_VOXELS + local_index(r & 7)].load()
        }
    }

    /// Whether voxel `ijk` lies outside the grid or in a brick that holds the background
    /// tile: one the bake did not evaluate (outside every lookup's reach) or that evaluated
    /// to the background everywhere.
    #[inline]
    pub fn is_background_at(&self, ijk: IVec3) -> bool {
        let r = ijk - self.index_min;
        let dims = self.voxel_dims().as_ivec3();
        r.cmplt(IVec3::ZERO).any() || r.cmpge(dims).any() || self.entry(r >> 3) == TILE_FLAG
    }

    /// The value of voxel `local` in the brick with table entry `e`.
    #[inline(always)]
    fn fetch(&self, e: u32, local: UVec3) -> S::Value {
        if e & TILE_FLAG != 0 {
            self.tiles[(e & !TILE_FLAG) as usize].load()
        } else {
            self.data[e as usize * BRICK_VOXELS + ((local.z * 8 + local.y) * 8 + local.x) as usize].load()
        }
    }

    #[inline(always)]
    fn entry_u(&self, b: UVec3) -> u32 {
        let (nx, ny) = (self.bricks.x as usize, self.bricks.y as usize);
        self.table[(b.z as usize * ny + b.y as usize) * nx + b.x as usize]
    }

    /// True when all 8 trilinear corners of relative coordinates `r` are inside the grid
    /// (`r` in `[0, last)`), so the unchecked lookup [`Self::sample_inside`] applies.
    #[inline(always)]
    pub(super) fn corners_inside(&self, r: Vec3) -> bool {
        r.cmpge(Vec3::ZERO).all() && r.cmplt(self.last).all()
    }

    /// Trilinear interpolation at fractional coordinates `r` relative to voxel `index_min`.
    #[inline(always)]
    pub(super) fn sample_relative(&self, r: Vec3) -> S::Value {
        if !self.corners_inside(r) {
            // Some corner lies outside the grid: per-corner lookups with the background.
            let f = r.floor();
            return trilinear_from(|v| self.value_at(v), f.as_ivec3() + self.index_min, r - f);
        }
        // SAFETY: `corners_inside(r)` holds: `r` is in `[0, last)`.
        unsafe { self.sample_inside(r) }
    }

    /// The voxel below `r` and the fractional offset from it.
    ///
    /// # Safety
    /// `r` must be in `[0, last)` ([`Self::corners_inside`]): finite and below 2^24 (`last` is
    /// capped there in `new`), where truncation toward zero is in i32's range and is floor.
    /// Skipping the NaN and saturation handling of `as` saves a third of the instructions of
    /// a lookup.
    #[inline(always)]
    unsafe fn split(&self, r: Vec3) -> (UVec3, Vec3) {
        debug_assert!(self.corners_inside(r), "{r}");
        // SAFETY: the caller guarantees `r` in `[0, last)` (see above).
        let ri = unsafe { IVec3::new(r.x.to_int_unchecked(), r.y.to_int_unchecked(), r.z.to_int_unchecked()) };
        (ri.as_uvec3(), r - ri.as_vec3())
    }

    /// [`Self::sample_relative`] for `r` in `[0, last)`: all 8 corners inside the grid.
    ///
    /// # Safety
    /// `r` must be in `[0, last)`, as for [`Self::split`]; callers clamp into `[0, top()]`
    /// or check [`Self::corners_inside`].
    #[inline(always)]
    pub(super) unsafe fn sample_inside(&self, r: Vec3) -> S::Value {
        // SAFETY: the caller guarantees `r` in `[0, last)`.
        let (ri, t) = unsafe { self.split(r) };
        match self.gather(ri) {
            Gathered::Tile(v) => v,
            Gathered::Corners(c) => trilinear(c, t),
        }
    }

    /// The first corner (index space) of the cell that the lookup at object-space point `p`
    /// interpolates in.
    #[inline(always)]
    pub fn cell_of(&self, p: Vec3) -> IVec3 {
        self.relative(p).floor().as_ivec3() + self.index_min
    }

    /// The 8 corner values of the lookup at object-space point `p` (ordered as
    /// [`trilinear`] takes them, background outside the grid) and the fractional offset
    /// within their cell: what a caller needs that interpolates them itself or looks at their
    /// spread (a light cache's edge test).
    #[inline(always)]
    pub fn corners(&self, p: Vec3) -> ([S::Value; 8], Vec3) {
        let r = self.relative(p);
        if !self.corners_inside(r) {
            let f = r.floor();
            return (corners_from(|v| self.value_at(v), f.as_ivec3() + self.index_min), r - f);
        }
        // SAFETY: `corners_inside(r)` holds, checked just above.
        let (ri, t) = unsafe { self.split(r) };
        match self.gather(ri) {
            Gathered::Tile(v) => ([v; 8], t),
            Gathered::Corners(c) => (c, t),
        }
    }

    /// The corners of the lookup whose first corner is voxel `ri` (relative to `index_min`;
    /// all 8 inside the grid): one tile value when they all lie in a tile brick.
    #[inline(always)]
    fn gather(&self, ri: UVec3) -> Gathered<S::Value> {
        let local = ri & 7;
        let b = ri >> 3;
        if local.cmplt(UVec3::splat(7)).all() {
            // All 8 corners in one brick: one table read, 8 loads at fixed offsets.
            let e = self.entry_u(b);
            if e & TILE_FLAG != 0 {
                return Gathered::Tile(self.tiles[(e & !TILE_FLAG) as usize].load());
            }
            let base = e as usize * BRICK_VOXELS + local_index(local.as_ivec3());
            let d = &self.data[base..base + 74];
            return Gathered::Corners([d[0], d[1], d[8], d[9], d[64], d[65], d[72], d[73]].map(Voxel::load));
        }
        // The corners straddle a brick face: per axis, the second corner is in the next brick
        // exactly when the first is the brick's last voxel.
        let step = local.cmpeq(UVec3::splat(7));
        let b1 = b + UVec3::select(step, UVec3::ONE, UVec3::ZERO);
        let l1 = (local + UVec3::ONE) & 7;
        let pick = |dx: bool, dy: bool, dz: bool| {
            let bb = UVec3::new(
                if dx { b1.x } else { b.x },
                if dy { b1.y } else { b.y },
                if dz { b1.z } else { b.z },
            );
            let ll = UVec3::new(
                if dx { l1.x } else { local.x },
                if dy { l1.y } else { local.y },
                if dz { l1.z } else { local.z },
            );
            self.fetch(self.entry_u(bb), ll)
        };
        Gathered::Corners([
            pick(false, false, false),
            pick(true, false, false),
            pick(false, true, false),
            pick(true, true, false),
            pick(false, false, true),
            pick(true, false, true),
            pick(false, true, true),
            pick(true, true, true),
        ])
    }

    /// Trilinear interpolation at fractional index coordinates `u`.
    #[inline]
    pub fn sample_index(&self, u: Vec3) -> S::Value {
        self.sample_relative(u - self.index_min.as_vec3())
    }

    /// Trilinear interpolation at object-space point `p`.
    #[inline(always)]
    pub fn sample(&self, p: Vec3) -> S::Value {
        self.sample_relative(self.relative(p))
    }

    /// Index coordinates of object-space point `p`, relative to voxel `index_min`.
    #[inline(always)]
    pub(super) fn relative(&self, p: Vec3) -> Vec3 {
        match &self.to_index {
            None => (p - self.first) * self.inv_voxel,
            Some(m) => *m * (p - self.first),
        }
    }

    /// The largest relative coordinates a lookup's clamp may give: just below `last`.
    #[inline]
    pub(super) fn top(&self) -> Vec3 {
        self.last.to_array().map(super::march::just_below).into()
    }

    /// Index displacement of object-space displacement `v`.
    #[inline(always)]
    pub(super) fn relative_dir(&self, v: Vec3) -> Vec3 {
        match &self.to_index {
            None => v * self.inv_voxel,
            Some(m) => *m * v,
        }
    }

    /// The largest value of channel `c` anywhere in the grid (allocated bricks and tiles).
    pub fn max_channel(&self, c: usize) -> f32 {
        self.max[c]
    }

    /// The linear part of [`Self::relative`]: relative index displacement per object-space unit.
    pub(super) fn relative_linear(&self) -> Mat3 {
        self.to_index.unwrap_or(Mat3::from_diagonal(self.inv_voxel))
    }

    /// Object-space position of voxel `index_min` (where relative coordinates are 0).
    pub(super) fn first(&self) -> Vec3 {
        self.first
    }
}

impl<S: Voxel<Value = f32>> SparseGrid<S> {
    /// The majorant grid of this (density) grid, built on the first call
    /// ([`MajorantGrid::of_grid`]) and kept with the grid.
    pub fn majorants(&self) -> &MajorantGrid {
        self.majorants
            .0
            .get_or_init(|| MajorantGrid::of_grid(self, super::majorant::CELL_VOXELS))
    }
}

impl<S: Voxel> SparseGrid<S> {
    /// Checks that each allocated brick's stored range is exactly the min and max per channel
    /// of its voxels (as every writer computes it), so skipping and majorants built on the
    /// ranges are sound. (The array lengths are [`Self::new`]'s.)
    pub fn check_ranges(&self) -> Result<(), GridCheckError> {
        let n = S::CHANNELS;
        for (b, (voxels, r)) in self
            .data
            .chunks_exact(BRICK_VOXELS)
            .zip(self.ranges.chunks_exact(2 * n))
            .enumerate()
        {
            let mut lo = [f32::INFINITY; 4];
            let mut hi = [f32::NEG_INFINITY; 4];
            for v in voxels {
                let c = S::channels(v.load());
                for i in 0..n {
                    lo[i] = lo[i].min(c[i]);
                    hi[i] = hi[i].max(c[i]);
                }
            }
            // Bit equality: a NaN range never matches.
            let same = (0..n).all(|i| r[i].to_bits() == lo[i].to_bits() && r[n + i].to_bits() == hi[i].to_bits());
            if !same {
                return Err(format!(
                    "brick {b}'s stored range {:?}..{:?} is not its voxels' {:?}..{:?}",
                    &r[..n],
                    &r[n..],
                    &lo[..n],
                    &hi[..n]
                )
                .into());
            }
        }
        Ok(())
    }

    /// Checks that every stored value (tiles and voxels, each channel) lies in `[lo, hi]`:
    /// the role's bounds, which the generic [`Self::new`] does not know.
    pub fn check_values(&self, lo: f32, hi: f32) -> Result<(), GridCheckError> {
        self.check_channels(&[lo; 4], &[hi; 4])
    }

    /// Checks that channel `c` of every stored value (tiles and voxels) lies in
    /// `[lo[c], hi[c]]`: bounds per channel role, such as a light cache's density integral
    /// (any finite number) beside its transmission factors (in [0, 1]).
    pub fn check_channels(&self, lo: &[f32; 4], hi: &[f32; 4]) -> Result<(), GridCheckError> {
        let n = S::CHANNELS;
        let outside = |v: &S| {
            let c = S::channels(v.load());
            (0..n).find(|&i| !(lo[i]..=hi[i]).contains(&c[i]))
        };
        let say = |what: String, v: &S, i: usize| {
            format!(
                "{what} holds {:?}, channel {i} outside [{}, {}]",
                &S::channels(v.load())[..n],
                lo[i],
                hi[i]
            )
        };
        for (t, v) in self.tiles.iter().enumerate() {
            if let Some(i) = outside(v) {
                return Err(say(format!("tile {t}"), v, i).into());
            }
        }
        for (k, v) in self.data.iter().enumerate() {
            if let Some(i) = outside(v) {
                return Err(say(format!("brick {}", k / BRICK_VOXELS), v, i).into());
            }
        }
        Ok(())
    }
}

/// The checks of [`SparseGrid::new`] on its parts.
fn validate<S: Voxel>(
    transform: &GridTransform,
    bricks: UVec3,
    table: &[u32],
    tiles: &[S],
    data: &[S],
    ranges: &[f32],
) -> Result<(), String> {
    if !transform.is_valid() {
        return Err("the grid transform has a non-finite entry or a voxel size <= 0".into());
    }
    let n_table = bricks.x as u64 * bricks.y as u64 * bricks.z as u64;
    if n_table != table.len() as u64 {
        return Err(format!("brick table has {} entries, expected {n_table}", table.len()));
    }
    if tiles.is_empty() {
        return Err("the grid has no background tile".into());
    }
    if data.len() % BRICK_VOXELS != 0 {
        return Err("brick data is not a whole number of bricks".into());
    }
    let n_bricks = data.len() / BRICK_VOXELS;
    if ranges.len() != n_bricks * 2 * S::CHANNELS {
        return Err("per-brick ranges do not match the brick count".into());
    }
    for &e in table {
        let ok = if e & TILE_FLAG != 0 {
            ((e & !TILE_FLAG) as usize) < tiles.len()
        } else {
            (e as usize) < n_bricks
        };
        if !ok {
            return Err(format!("brick table entry {e:#x} points outside the grid's arrays"));
        }
    }
    if !all_finite::<S>(tiles) || !all_finite::<S>(data) {
        return Err("the grid holds non-finite values".into());
    }
    Ok(())
}

/// True when no channel of any voxel is NaN or infinite. Works on the bit patterns (exponent
/// all ones), which vectorises, so validating a loaded cache costs little next to reading it.
fn all_finite<S: Voxel>(values: &[S]) -> bool {
    if S::CHANNEL_BYTES == 4 {
        let bits: &[u32] = bytemuck::cast_slice(values);
        bits.iter().fold(true, |ok, b| ok & (b & 0x7f80_0000 != 0x7f80_0000))
    } else {
        let bits: &[u16] = bytemuck::cast_slice(values);
        bits.iter().fold(true, |ok, b| ok & (b & 0x7c00 != 0x7c00))
    }
}

/// The corners of a lookup gathered by [`SparseGrid::gather`].
enum Gathered<V> {
    /// All 8 in one tile: that value.
    Tile(V),
    /// The 8 corner values.
    Corners([V; 8]),
}

/// The 8 corners `i + (0|1, 0|1, 0|1)` from a per-voxel lookup `value_at`, in [`trilinear`]'s
/// order.
#[inline]
fn corners_from<V>(value_at: impl Fn(IVec3) -> V, i: IVec3) -> [V; 8] {
    let c = |dx, dy, dz| value_at(i + IVec3::new(dx, dy, dz));
    [
        c(0, 0, 0),
        c(1, 0, 0),
        c(0, 1, 0),
        c(1, 1, 0),
        c(0, 0, 1),
        c(1, 0, 1),
        c(0, 1, 1),
        c(1, 1, 1),
    ]
}

/// Trilinear interpolation at `i + t` from a per-voxel lookup `value_at` (the slow path of a
/// grid lookup: each corner fetched on its own, background outside).
#[inline]
pub fn trilinear_from<V: Lerp>(value_at: impl Fn(IVec3) -> V, i: IVec3, t: Vec3) -> V {
    trilinear(corners_from(value_at, i), t)
}

/// Trilinear interpolation of corners ordered (x fastest) `c000, c100, c010, c110, c001, ...`.
#[inline]
pub fn trilinear<V: Lerp>(c: [V; 8], t: Vec3) -> V {
    let x00 = V::lerp(c[0], c[1], t.x);
    let x10 = V::lerp(c[2], c[3], t.x);
    let x01 = V::lerp(c[4], c[5], t.x);
    let x11 = V::lerp(c[6], c[7], t.x);
    V::lerp(V::lerp(x00, x10, t.y), V::lerp(x01, x11, t.y), t.z)
}

#[cfg(test)]
mod tests {
    use super::*;
    use half::f16;

    /// One allocated brick of `v` with voxel `bad` set to `odd`, its table entry `entry`.
    fn one_brick<S: Voxel>(v: S, bad: usize, odd: S, entry: u32) -> Result<SparseGrid<S>, String> {
        let mut data = vec![v; BRICK_VOXELS];
        data[bad] = odd;
        let g = SparseGrid::new(
            GridTransform::uniform(1.0),
            IVec3::ZERO,
            UVec3::ONE,
            vec![entry],
            vec![v],
            data,
            vec![0.0; 2 * S::CHANNELS],
        )?;
        Ok(g)
    }

    #[test]
    fn new_rejects_non_finite_values_and_bad_entries() {
        assert!(one_brick(1.0f32, 0, 1.0, 0).is_ok());
        assert!(one_brick(1.0f32, 77, f32::NAN, 0).unwrap_err().contains("non-finite"));
        assert!(one_brick(f16::ONE, 5, f16::INFINITY, 0).is_err());
        assert!(one_brick(1.0f32, 0, 1.0, 3).unwrap_err().contains("outside"));
        assert!(one_brick(1.0f32, 0, 1.0, TILE_FLAG | 1)
            .unwrap_err()
            .contains("outside"));
        let short = SparseGrid::new(
            GridTransform::uniform(1.0),
            IVec3::ZERO,
            UVec3::new(2, 1, 1),
            vec![TILE_FLAG],
            vec![0.0f32],
            vec![],
            vec![],
        );
        assert!(short.unwrap_err().to_string().contains("expected 2"));
        // No allocated brick: valid, but not for the 8-lane kernel.
        let tiles_only = SparseGrid::new(
            GridTransform::uniform(1.0),
            IVec3::ZERO,
            UVec3::ONE,
            vec![TILE_FLAG],
            vec![0.0f32],
            vec![],
            vec![],
        )
        .unwrap();
        assert!(!tiles_only.vector_ok() && one_brick(1.0f32, 0, 1.0, 0).unwrap().vector_ok());
    }

    #[test]
    fn lookups_straddling_bricks_match_per_corner_interpolation() {
        // Two bricks along x with a linear ramp: lookups across the face interpolate exactly.
        let f = |i: IVec3| i.x as f32 * 0.5 + i.y as f32 - 0.25 * i.z as f32;
        let mut data = Vec::new();
        for b in 0..2 {
            for z in 0..8 {
                for y in 0..8 {
                    for x in 0..8 {
                        data.push(f(IVec3::new(b * 8 + x, y, z)));
                    }
                }
            }
        }
        let g = SparseGrid::new(
            GridTransform::uniform(1.0),
            IVec3::ZERO,
            UVec3::new(2, 1, 1),
            vec![0, 1],
            vec![0.0],
            data,
            vec![0.0; 4],
        )
        .unwrap();
        for u in [
            Vec3::new(7.5, 3.25, 2.5),
            Vec3::new(7.9, 6.99, 6.5),
            Vec3::new(7.0, 2.0, 6.9),
        ] {
            let expect = u.x * 0.5 + u.y - 0.25 * u.z;
            assert!((g.sample_index(u) - expect).abs() < 1e-5, "{u}");
        }
    }
}
