//! Tests of `majorant.rs`: every trilinear value inside a cell lies within its bounds (random
//! points, the last voxel layer of a brick included, axis-aligned and rotated grids, several
//! cell sizes), and the DDA covers the ray with each piece's cell.

use super::super::sparse::TILE_FLAG;
use super::super::{GridTransform, BRICK_VOXELS};
use super::*;
use crate::sampling::Pcg32;

/// A grid of 3 x 2 x 2 bricks: allocated bricks of random values whose scale differs by
/// brick (so a brick's own range misses its neighbour's larger values), one tile of 4.0,
/// and the background 0.25; voxel size 0.1, first voxel at `index_min` (-5, 0, 3).
fn test_grid(transform: GridTransform) -> SparseGrid<f32> {
    let mut rng = Pcg32::new(9, 1);
    let bricks = glam::UVec3::new(3, 2, 2);
    let n = (bricks.x * bricks.y * bricks.z) as usize;
    let (mut table, mut data, mut ranges) = (Vec::new(), Vec::new(), Vec::new());
    for b in 0..n {
        if b == 4 {
            table.push(TILE_FLAG | 1);
            continue;
        }
        table.push((data.len() / BRICK_VOXELS) as u32);
        let scale = 1.0 + 3.0 * (b % 3) as f32;
        let vals: Vec<f32> = (0..BRICK_VOXELS).map(|_| scale * rng.next_f32()).collect();
        ranges.push(vals.iter().copied().fold(f32::INFINITY, f32::min));
        ranges.push(vals.iter().copied().fold(f32::NEG_INFINITY, f32::max));
        data.extend(vals);
    }
    SparseGrid::new(
        transform,
        IVec3::new(-5, 0, 3),
        bricks,
        table,
        vec![0.25, 4.0],
        data,
        ranges,
    )
    .unwrap()
}

/// Random object-space points over the grid and a margin around it, half of them in the
/// last voxel layer of a brick along some axis (whose trilinear support is the next brick).
fn points(g: &SparseGrid<f32>, n: usize) -> Vec<Vec3> {
    let mut rng = Pcg32::new(3, 7);
    let dims = g.voxel_dims().as_vec3();
    (0..n)
        .map(|i| {
            let mut r = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * (dims + 6.0) - 3.0;
            if i % 2 == 0 {
                let a = i / 2 % 3;
                r[a] = 7.0 + 8.0 * (rng.next_f32() * 3.0).floor() + rng.next_f32();
            }
            g.transform().world_from_index(r + g.index_min().as_vec3())
        })
        .collect()
}

fn assert_bounds_hold(g: &SparseGrid<f32>) {
    // The grids' own cells, cells smaller than a brick, of no divisor of 8, and larger.
    for k in [CELL_VOXELS, 1, 3, 16] {
        let m = MajorantGrid::of_grid(g, k);
        let mut tight_max = 0.0f32;
        for p in points(g, 100_000) {
            let v = g.sample(p);
            let b = m.bounds_at(p);
            // Trilinear rounding may pass a corner value by an ulp or two.
            let eps = 1e-5 * b.max.abs().max(1.0);
            assert!(v <= b.max + eps && v >= b.min - eps, "k = {k}, {p}: {v} outside {b:?}");
            tight_max = tight_max.max(v / b.max);
        }
        assert!(tight_max > 0.9, "k = {k}: bounds far from the values: {tight_max}");
        // The global bounds are the grid's.
        assert_eq!(m.global().max, g.max_channel(0), "k = {k}");
    }
}

#[test]
fn cell_bounds_hold_for_every_trilinear_value() {
    assert_bounds_hold(&test_grid(GridTransform::uniform(0.1)));
}

#[test]
fn cell_bounds_hold_for_a_rotated_grid() {
    let mut t = GridTransform::uniform(0.1);
    let r = Mat3::from_rotation_y(0.7) * Mat3::from_rotation_x(-0.3);
    t.axes = Some([r.x_axis.to_array(), r.y_axis.to_array(), r.z_axis.to_array()]);
    t.origin = [0.3, -0.2, 0.5];
    assert_bounds_hold(&test_grid(t));
}

#[test]
fn a_brick_own_range_is_not_enough() {
    // What the support rule guards against: a point in the last voxel layer of brick 0
    // (scale 1) interpolates toward brick 1 (scale 4), above brick 0's own maximum.
    let g = test_grid(GridTransform::uniform(0.1));
    let own_max = g.ranges()[1];
    let mut rng = Pcg32::new(5, 5);
    let above = (0..1000).any(|_| {
        let r = Vec3::new(7.5 + 0.5 * rng.next_f32(), 8.0 * rng.next_f32(), 8.0 * rng.next_f32());
        g.sample_index(r + g.index_min().as_vec3()) > own_max
    });
    assert!(above);
}

#[test]
fn walk_covers_the_ray_with_each_pieces_cell() {
    let g = test_grid(GridTransform::uniform(0.1));
    let m = MajorantGrid::of_grid(&g, CELL_VOXELS);
    let mut rng = Pcg32::new(1, 2);
    for _ in 0..2000 {
        let o = points(&g, 1)[0] + Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) - 0.5;
        let mut v = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 2.0 - 1.0;
        if rng.next_f32() < 0.2 {
            v.y = 0.0;
        }
        let t_max = 3.0 * rng.next_f32();
        let mut t = 0.0;
        for s in m.walk(o, v, t_max) {
            assert!((s.t0 - t).abs() <= 1e-5 && s.t1 >= s.t0, "{s:?} after {t}");
            t = s.t1;
            if s.t1 - s.t0 > 1e-4 {
                let mid = o + v * (0.5 * (s.t0 + s.t1));
                assert_eq!(m.bounds_at(mid), s.bounds, "{s:?}");
            }
        }
        assert!((t - t_max).abs() <= 1e-5 * t_max.max(1.0), "ended at {t} of {t_max}");
    }
    let u = MajorantGrid::uniform(DensityBounds::point(2.0));
    let all: Vec<_> = u.walk(Vec3::ZERO, Vec3::X, 1.5).collect();
    assert_eq!(
        all,
        vec![MajorantSegment {
            t0: 0.0,
            t1: 1.5,
            bounds: DensityBounds::point(2.0)
        }]
    );
    assert_eq!(u.walk(Vec3::ZERO, Vec3::X, 0.0).count(), 0);
}
