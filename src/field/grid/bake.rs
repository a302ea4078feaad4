//! Baking: evaluate a field once at every needed index point, in parallel, into a
//! [`SparseGrid`].
//!
//! A brick is *needed* when the object can hold a point whose trilinear lookup reads one of
//! the brick's voxels: the 8 corners of a lookup lie within one voxel of it, so the brick's
//! voxel box grown by one voxel on every side must overlap the object. The overlap test is the
//! caller's (`needed`), conservative for each shape; bricks that fail it are background.
//! Bricks whose 512 stored values are all equal become tiles.

use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use glam::{IVec3, UVec3, Vec3};
use rayon::prelude::*;

use super::error::{CacheError, CacheResult, GridCheckError};
use super::sparse::{SparseGrid, TILE_FLAG};
use super::transform::GridTransform;
use super::voxel::Voxel;
use super::{BRICK, BRICK_VOXELS};
use crate::geometry::Aabb;

/// What a bake did.
#[derive(Clone, Copy, Debug, Default)]
pub struct BakeStats {
    /// Field evaluations made (one per voxel of each needed brick).
    pub evaluations: u64,
    /// Bricks in the table.
    pub table_bricks: u64,
    /// Bricks allocated (values vary).
    pub allocated_bricks: u64,
    /// Needed bricks stored as a tile (constant).
    pub tile_bricks: u64,
    /// Wall time, seconds.
    pub seconds: f64,
}

/// Largest number of bricks a bake may create (the table is dense: bound its size).
pub const MAX_TABLE_BRICKS: u64 = 1 << 24;

/// The index range `[index_min, index_min + dims)` covering object-space `bounds` at voxel
/// size `h`, with one voxel of margin on every side.
pub fn index_range(bounds: &Aabb, h: f32) -> (IVec3, UVec3) {
    let lo = (bounds.min / h).floor().as_ivec3() - IVec3::ONE;
    let hi = (bounds.max / h).ceil().as_ivec3() + IVec3::ONE;
    let dims = (hi - lo + IVec3::ONE).as_uvec3();
    (lo, dims)
}

/// Checks that `grid` has the layout that [`bake`] over object-space `bounds` at voxel size
/// `h` with `background` gives: its transform, first index, brick counts and background tile.
/// A cache's key determines these (bounds and `h` follow from its shape and resolution), so a
/// file whose checksums hold but whose layout differs was not baked for that key (a forged or
/// buggy writer's file): the error names the first field that differs, with both values.
pub fn check_layout<S: Voxel>(
    grid: &SparseGrid<S>,
    bounds: &Aabb,
    h: f32,
    background: S::Value,
) -> Result<(), GridCheckError> {
    let transform = GridTransform::uniform(h);
    if grid.transform() != transform {
        return Err(format!(
            "transform: the file's {:?} is not the key's {:?}",
            grid.transform(),
            transform
        )
        .into());
    }
    let (index_min, dims) = index_range(bounds, h);
    if grid.index_min() != index_min {
        return Err(format!(
            "index_min: the file's {} is not the key's {index_min}",
            grid.index_min()
        )
        .into());
    }
    let bricks = (dims + UVec3::splat(BRICK as u32 - 1)) / BRICK as u32;
    if grid.bricks() != bricks {
        return Err(format!("bricks: the file's {} is not the key's {bricks}", grid.bricks()).into());
    }
    let expected = S::store(background);
    if bytemuck::bytes_of(&grid.tiles()[0]) != bytemuck::bytes_of(&expected) {
        return Err(format!(
            "background: the file's {:?} is not the key's {:?}",
            grid.tiles()[0],
            expected
        )
        .into());
    }
    Ok(())
}

enum Baked<S> {
    Background,
    Tile(S),
    Brick(Vec<S>),
}

/// Bakes `eval` over object-space `bounds` at voxel size `h`.
///
/// `needed(box)` must return true whenever the object overlaps the object-space `box`.
/// `progress(done, total)` is called as bricks finish.
pub fn bake<S: Voxel>(
    bounds: &Aabb,
    h: f32,
    background: S::Value,
    eval: impl Fn(Vec3) -> S::Value + Sync,
    needed: impl Fn(&Aabb) -> bool + Sync,
    progress: Option<&(dyn Fn(u64, u64) + Sync)>,
) -> CacheResult<(SparseGrid<S>, BakeStats)> {
    let start = Instant::now();
    if !(h.is_finite() && h > 0.0) {
        return Err(CacheError::Unsupported(format!("voxel size must be > 0, got {h}")));
    }
    let transform = GridTransform::uniform(h);
    let (index_min, dims) = index_range(bounds, h);
    let bricks = (dims + UVec3::splat(BRICK as u32 - 1)) / BRICK as u32;
    let n_table = bricks.x as u64 * bricks.y as u64 * bricks.z as u64;
    if n_table > MAX_TABLE_BRICKS {
        return Err(CacheError::Unsupported(format!(
            "a grid of {}x{}x{} voxels is too large for a cache ({} bricks, at most {MAX_TABLE_BRICKS}); use a larger voxel size",
            dims.x, dims.y, dims.z, n_table
        )));
    }
    // First voxel of brick `b` and the object-space box its lookups reach.
    let brick_at = |b: u64| {
        let bi = IVec3::new(
            (b % bricks.x as u64) as i32,
            ((b / bricks.x as u64) % bricks.y as u64) as i32,
            (b / (bricks.x as u64 * bricks.y as u64)) as i32,
        );
        let lo = index_min + bi * BRICK;
        let reach = Aabb::new(
            transform.world_from_index((lo - IVec3::ONE).as_vec3()),
            transform.world_from_index((lo + IVec3::splat(BRICK)).as_vec3()),
        );
        (lo, reach)
    };
    // Memory is bounded before it is taken (issue 12, item 5): each needed brick holds its
    // voxels twice (baked, then in the final array), each table brick about 48 bytes of
    // bookkeeping. Only when the worst case (every brick needed) exceeds the memory available
    // are the needed bricks counted, which costs little next to evaluating them.
    let per_brick = 2 * (BRICK_VOXELS * std::mem::size_of::<S>()) as u64;
    let table_bytes = n_table * 48;
    if crate::memory::available_bytes().is_some_and(|a| n_table * per_brick + table_bytes > a) {
        let needed_bricks = (0..n_table).into_par_iter().filter(|&b| needed(&brick_at(b).1)).count() as u64;
        crate::memory::ensure_fits(
            &format!(
                "baking a {}x{}x{}-voxel cache ({needed_bricks} bricks)",
                dims.x, dims.y, dims.z
            ),
            needed_bricks * per_brick + table_bytes,
            |f| format!("a voxel size of at least {:.3e} would fit", h / f.cbrt() as f32),
        )?;
    }
    let done = AtomicU64::new(0);
    let baked: Vec<Baked<S>> = (0..n_table)
        .into_par_iter()
        .map(|b| {
            let (lo, reach) = brick_at(b);
            let result = if !needed(&reach) {
                Baked::Background
            } else {
                let mut values = Vec::with_capacity(BRICK_VOXELS);
                for z in 0..BRICK {
                    for y in 0..BRICK {
                        for x in 0..BRICK {
                            let p = transform.world_from_index((lo + IVec3::new(x, y, z)).as_vec3());
                            values.push(S::store(eval(p)));
                        }
                    }
                }
                if values.iter().all(|v| *v == values[0]) {
                    Baked::Tile(values[0])
                } else {
                    Baked::Brick(values)
                }
            };
            let n = done.fetch_add(1, Ordering::Relaxed) + 1;
            if let Some(p) = progress {
                if n % 64 == 0 || n == n_table {
                    p(n, n_table);
                }
            }
            result
        })
        .collect();

    let mut stats = BakeStats {
        table_bricks: n_table,
        ..Default::default()
    };
    let mut tiles = vec![S::store(background)];
    let mut tile_ids: HashMap<Vec<u8>, u32> = HashMap::new();
    tile_ids.insert(bytemuck::bytes_of(&tiles[0]).to_vec(), 0);
    // Allocated bricks are stored in Morton (Z-curve) order of their brick coordinates, not in
    // table order: a ray then walks through memory that is close in all three directions, so
    // neighbouring bricks share pages and cache sets (table order puts z-neighbours
    // nx * ny bricks apart).
    let coord = |b: u64| {
        UVec3::new(
            (b % bricks.x as u64) as u32,
            ((b / bricks.x as u64) % bricks.y as u64) as u32,
            (b / (bricks.x as u64 * bricks.y as u64)) as u32,
        )
    };
    let mut order: Vec<u64> = (0..n_table)
        .filter(|&b| matches!(baked[b as usize], Baked::Brick(_)))
        .collect();
    order.sort_by_key(|&b| morton3(coord(b)));
    let mut slot = vec![u32::MAX; n_table as usize];
    for (i, &b) in order.iter().enumerate() {
        slot[b as usize] = i as u32;
    }
    let mut table = Vec::with_capacity(n_table as usize);
    for (b, baked_brick) in baked.iter().enumerate() {
        table.push(match baked_brick {
            Baked::Background => TILE_FLAG,
            Baked::Tile(v) => {
                stats.evaluations += BRICK_VOXELS as u64;
                stats.tile_bricks += 1;
                let id = *tile_ids.entry(bytemuck::bytes_of(v).to_vec()).or_insert_with(|| {
                    tiles.push(*v);
                    (tiles.len() - 1) as u32
                });
                TILE_FLAG | id
            }
            Baked::Brick(_) => slot[b],
        });
    }
    let mut data = Vec::with_capacity(order.len() * BRICK_VOXELS);
    let mut ranges = Vec::with_capacity(order.len() * 2 * S::CHANNELS);
    for &b in &order {
        let Baked::Brick(values) = &baked[b as usize] else {
            unreachable!("order holds allocated bricks")
        };
        stats.evaluations += BRICK_VOXELS as u64;
        stats.allocated_bricks += 1;
        let n = S::CHANNELS;
        let mut lo = [f32::INFINITY; 4];
        let mut hi = [f32::NEG_INFINITY; 4];
        for v in values {
            let c = S::channels(v.load());
            for i in 0..n {
                lo[i] = lo[i].min(c[i]);
                hi[i] = hi[i].max(c[i]);
            }
        }
        ranges.extend_from_slice(&lo[..n]);
        ranges.extend_from_slice(&hi[..n]);
        data.extend_from_slice(values);
    }
    stats.seconds = start.elapsed().as_secs_f64();
    // A field that evaluates to NaN or infinity somewhere gives an invalid grid: refused here.
    let grid = SparseGrid::new(transform, index_min, bricks, table, tiles, data, ranges)
        .map_err(|e| CacheError::Unsupported(format!("the baked field is not a valid cache: {e}")))?;
    Ok((grid, stats))
}

/// Interleaves the low 10 bits of x, y, z (Morton code; 1024 bricks per axis at most, far
/// beyond [`MAX_TABLE_BRICKS`]'s cube root of 256).
fn morton3(c: UVec3) -> u32 {
    fn spread(mut v: u32) -> u32 {
        v &= 0x3ff;
        v = (v | (v << 16)) & 0x0300_00ff;
        v = (v | (v << 8)) & 0x0300_f00f;
        v = (v | (v << 4)) & 0x030c_30c3;
        (v | (v << 2)) & 0x0924_9249
    }
    spread(c.x) | (spread(c.y) << 1) | (spread(c.z) << 2)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ball(r: f32) -> impl Fn(&Aabb) -> bool + Sync {
        move |b: &Aabb| {
            let closest = Vec3::ZERO.clamp(b.min, b.max);
            closest.length() <= r
        }
    }

    #[test]
    fn morton_codes_interleave_bits() {
        assert_eq!(morton3(UVec3::new(1, 0, 0)), 1);
        assert_eq!(morton3(UVec3::new(0, 1, 0)), 2);
        assert_eq!(morton3(UVec3::new(0, 0, 1)), 4);
        assert_eq!(morton3(UVec3::new(3, 3, 3)), 63);
        assert_eq!(morton3(UVec3::splat(1023)), (1 << 30) - 1);
    }

    #[test]
    fn linear_field_is_reproduced_exactly_inside() {
        let f = |p: Vec3| 0.3 + 1.5 * p.x - 0.7 * p.y + 2.25 * p.z;
        let bounds = Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0));
        let (g, _) = bake::<f32>(&bounds, 0.05, 0.0, f, ball(1.0), None).unwrap();

        let mut rng = crate::sampling::Pcg32::new(11, 0);
        let mut worst = 0.0f32;
        let mut n = 0;
        while n < 100_000 {
            let p = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 2.0 - 1.0;
            if p.length() >= 1.0 {
                continue;
            }
            n += 1;
            worst = worst.max((g.sample(p) - f(p)).abs());
        }
        assert!(worst < 1e-5, "max error {worst}");
    }

    #[test]
    fn bricks_outside_the_object_and_constant_bricks_are_not_allocated() {
        let bounds = Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0));
        // Constant where x < 0, varying where x > 0.
        let f = |p: Vec3| p.x.max(0.0);
        let (g, s) = bake::<f32>(&bounds, 1.0 / 32.0, 0.0, f, ball(1.0), None).unwrap();
        let total = s.table_bricks;
        assert!(s.allocated_bricks < total / 2, "{s:?}");
        assert!(s.tile_bricks > 0);
        assert_eq!(g.allocated_bricks() as u64, s.allocated_bricks);
        // Bricks beyond the ball (corners of the box) hold the background.
        assert_eq!(g.value_at(IVec3::splat(31)), 0.0);
        // The per-brick ranges bound every stored value, and the bound is attained.
        let stored_max = g
            .data()
            .iter()
            .chain(g.tiles())
            .copied()
            .fold(f32::NEG_INFINITY, f32::max);
        assert_eq!(g.max_channel(0), stored_max);
        for (b, r) in g.ranges().chunks_exact(2).enumerate() {
            let vals = &g.data()[b * 512..(b + 1) * 512];
            assert!(vals.iter().all(|v| *v >= r[0] && *v <= r[1]));
        }
    }

    #[test]
    fn half_storage_rounds_to_f16_precision() {
        let bounds = Aabb::new(Vec3::splat(-0.5), Vec3::splat(0.5));
        let f = |p: Vec3| 0.5 + 0.4 * (7.0 * p.x).sin();
        let (g, _) = bake::<half::f16>(&bounds, 0.02, 0.0, f, ball(0.5), None).unwrap();
        let v = g.value_at(IVec3::new(3, 2, 1));
        let exact = f(g.transform().world_from_index(Vec3::new(3.0, 2.0, 1.0)));
        assert!((v - exact).abs() < 1e-3 && v != exact);
    }

    #[test]
    fn rgb_grids_interpolate_per_channel() {
        let bounds = Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0));
        let f = |p: Vec3| Vec3::new(p.x, 2.0 * p.y, 0.5 - p.z);
        let (g, _) = bake::<[f32; 3]>(&bounds, 0.1, Vec3::ZERO, f, ball(1.0), None).unwrap();
        let p = Vec3::new(0.123, -0.456, 0.31);
        assert!((g.sample(p) - f(p)).length() < 1e-5);
    }
}
