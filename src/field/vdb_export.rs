//! Baked caches as OpenVDB grids (`translucent bake --format vdb`): the inverse of
//! [`super::vdb_import`].
//!
//! When the grid's bricks are aligned to multiples of 8 (grids imported from VDB), each
//! allocated brick becomes a leaf (values reordered from our x-fastest layout to VDB's
//! z-fastest slots) and each constant brick that is not the background a level-1 tile; baked
//! caches start their bricks at the object's bounds, so their voxels are regrouped into
//! aligned leaves instead (constant bricks then become leaves too). Either way the index of
//! every voxel is kept, the background `tiles[0]` becomes the VDB background, and voxels and
//! bricks equal to the background are left out, as OpenVDB's `prune` would. A voxel is active when its value differs from the
//! background (a fog volume's convention), so every voxel keeps its value and the reference
//! library's active bounding box is the field's support. The grid transform becomes a
//! `UniformScaleTranslateMap` (equal voxel sizes) or a `ScaleTranslateMap` (an `AffineMap`
//! for a grid with its own axes, as imported from a rotated VDB) in the grid's own space;
//! [`density_grid_placed`] and [`colour_grid_placed`] put it in world space with the object's
//! placement and keep only the voxels inside the object (`translucent bake --format vdb`,
//! [`crate::prepare::vdb_files`]).

use glam::{Affine3A, IVec3, Vec3};

use super::grid::sparse::TILE_FLAG;
use super::grid::{GridTransform, SparseGrid, Voxel, BRICK_VOXELS};
use crate::vdb::{GridTree, Leaf, Tile, Transform, Tree, VdbGrid, VdbValue};

/// The VDB map of a grid transform: an `AffineMap` for a grid with its own axes (rotated,
/// sheared or mirrored), a scale-translate map otherwise.
pub fn vdb_transform(t: &GridTransform) -> Transform {
    let scale = Vec3::from_array(t.voxel_size).as_dvec3();
    let translation = Vec3::from_array(t.origin).as_dvec3();
    if t.axes.is_some() {
        let l = t.linear().as_dmat3();
        return Transform::Affine {
            world_from_index: glam::DMat4::from_cols(
                l.x_axis.extend(0.0),
                l.y_axis.extend(0.0),
                l.z_axis.extend(0.0),
                translation.extend(1.0),
            ),
        };
    }
    if scale.x == scale.y && scale.y == scale.z {
        Transform::UniformScaleTranslate { scale, translation }
    } else {
        Transform::ScaleTranslate { scale, translation }
    }
}

/// The VDB map of grid transform `t` (index to object space) placed in the world by
/// `world_from_object`: a scale-translate map for a translation, an `AffineMap` otherwise.
pub fn vdb_transform_placed(t: &GridTransform, world_from_object: Affine3A) -> Transform {
    if world_from_object.matrix3 == glam::Mat3A::IDENTITY {
        let origin = Vec3::from_array(t.origin) + Vec3::from(world_from_object.translation);
        return vdb_transform(&GridTransform {
            origin: origin.to_array(),
            ..*t
        });
    }
    let l = (glam::Mat3::from(world_from_object.matrix3) * t.linear()).as_dmat3();
    let translation = world_from_object
        .transform_point3(Vec3::from_array(t.origin))
        .as_dvec3();
    Transform::Affine {
        world_from_index: glam::DMat4::from_cols(
            l.x_axis.extend(0.0),
            l.y_axis.extend(0.0),
            l.z_axis.extend(0.0),
            translation.extend(1.0),
        ),
    }
}

/// The VDB tree holding the values of `g`, each through `conv`.
pub fn sparse_to_tree<S: Voxel, T: VdbValue>(g: &SparseGrid<S>, conv: impl Fn(S::Value) -> T) -> Tree<T> {
    sparse_to_tree_where(g, conv, None)
}

/// [`sparse_to_tree`] keeping only the voxels for which `keep` (of the voxel's index) holds;
/// the others are the background, inactive.
pub fn sparse_to_tree_where<S: Voxel, T: VdbValue>(
    g: &SparseGrid<S>,
    conv: impl Fn(S::Value) -> T,
    keep: Option<&dyn Fn(IVec3) -> bool>,
) -> Tree<T> {
    let bg_stored = g.tiles()[0];
    let background = conv(bg_stored.load());
    let n = g.bricks().as_ivec3();
    if g.index_min() & 7 != IVec3::ZERO || keep.is_some() {
        // Bricks of a baked cache start at the object's bounds, not at multiples of 8 (and a
        // kept subset is no whole brick): gather the voxels that differ from the background
        // into aligned leaves instead.
        let mut voxels = Vec::new();
        for (i, &e) in g.table().iter().enumerate() {
            let i = i as i32;
            let origin = g.index_min() + IVec3::new(i % n.x, (i / n.x) % n.y, i / (n.x * n.y)) * 8;
            for k in 0..BRICK_VOXELS as i32 {
                let l = IVec3::new(k & 7, k >> 3 & 7, k >> 6);
                let v = if e & TILE_FLAG != 0 {
                    g.tiles()[(e & !TILE_FLAG) as usize]
                } else {
                    g.data()[e as usize * BRICK_VOXELS + k as usize]
                };
                if v != bg_stored && keep.is_none_or(|keep| keep(origin + l)) {
                    voxels.push((origin + l, conv(v.load())));
                }
            }
        }
        return Tree::from_active_voxels(background, voxels);
    }
    let mut leaves = Vec::new();
    let mut tiles = Vec::new();
    for (i, &e) in g.table().iter().enumerate() {
        let i = i as i32;
        let origin = g.index_min() + IVec3::new(i % n.x, (i / n.x) % n.y, i / (n.x * n.y)) * 8;
        if e & TILE_FLAG != 0 {
            let v = g.tiles()[(e & !TILE_FLAG) as usize];
            if v != bg_stored {
                tiles.push(Tile {
                    origin,
                    level: 1,
                    value: conv(v.load()),
                    active: true,
                });
            }
            continue;
        }
        let vox = &g.data()[e as usize * BRICK_VOXELS..(e as usize + 1) * BRICK_VOXELS];
        if vox.iter().all(|v| *v == bg_stored) {
            continue;
        }
        let mut values = Box::new([background; 512]);
        let mut value_mask = [0u64; 8];
        for (k, v) in vox.iter().enumerate() {
            // Ours: x fastest; VDB's slot: x << 6 | y << 3 | z.
            let slot = (k & 7) << 6 | (k >> 3 & 7) << 3 | k >> 6;
            values[slot] = conv(v.load());
            if *v != bg_stored {
                value_mask[slot / 64] |= 1 << (slot % 64);
            }
        }
        leaves.push(Leaf {
            origin,
            values,
            value_mask,
        });
    }
    // Brick origins are distinct multiples of 8 and level-1 tiles are brick-sized, so the
    // nodes never overlap and `Tree::new` cannot fail.
    Tree::new(background, leaves, tiles).expect("bricks map to distinct aligned nodes")
}

/// A density grid as a VDB fog volume named `name`.
pub fn density_grid<S: Voxel<Value = f32>>(name: &str, g: &SparseGrid<S>) -> VdbGrid {
    let tree = sparse_to_tree(g, |v| v);
    VdbGrid::new(name, vdb_transform(&g.transform()), GridTree::Float(tree.into()))
}

/// A density grid as a VDB fog volume named `name` in world space (`world_from_object`),
/// with only the voxels `keep` accepts (the object's inside: see [`sparse_to_tree_where`]).
pub fn density_grid_placed<S: Voxel<Value = f32>>(
    name: &str,
    g: &SparseGrid<S>,
    world_from_object: Affine3A,
    keep: &dyn Fn(IVec3) -> bool,
) -> VdbGrid {
    let tree = sparse_to_tree_where(g, |v| v, Some(keep));
    placed(name, g, world_from_object, GridTree::Float(tree.into()))
}

/// A colour grid as a VDB vec3s fog volume named `name`, placed and kept as in
/// [`density_grid_placed`].
pub fn colour_grid_placed<S: Voxel<Value = Vec3>>(
    name: &str,
    g: &SparseGrid<S>,
    world_from_object: Affine3A,
    keep: &dyn Fn(IVec3) -> bool,
) -> VdbGrid {
    let tree = sparse_to_tree_where(g, |v| v, Some(keep));
    placed(name, g, world_from_object, GridTree::Vec3(tree.into()))
}

/// The VDB grid `name` holding `tree`, with `g`'s map placed by `world_from_object`.
fn placed<S: Voxel>(name: &str, g: &SparseGrid<S>, world_from_object: Affine3A, tree: GridTree) -> VdbGrid {
    VdbGrid::new(name, vdb_transform_placed(&g.transform(), world_from_object), tree)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::vdb_import::{grid_transform, tree_to_sparse, Placement};
    use glam::UVec3;

    #[test]
    fn export_then_import_gives_the_same_grid_values() {
        // Two bricks (a ramp and a constant tile) and the background, aligned or not.
        for index_min in [IVec3::new(-8, 0, 8), IVec3::new(-13, 3, 1)] {
            let f = |k: usize| 0.25 + k as f32 / 512.0;
            let data: Vec<f32> = (0..512).map(f).collect();
            let g = SparseGrid::new(
                GridTransform::scale_translate(Vec3::new(-1.0, 0.5, 2.0), Vec3::splat(0.125)),
                index_min,
                UVec3::new(3, 1, 1),
                vec![0, TILE_FLAG | 1, TILE_FLAG],
                vec![0.0, 0.75],
                data,
                vec![0.25, f(511)],
            )
            .unwrap();
            let v = density_grid("density", &g);
            let tree = v.float_tree().unwrap();
            let t = grid_transform(&v.transform, &Placement::default()).unwrap();
            assert_eq!(t, g.transform());
            // A rotated, mirrored grid's transform goes out as an affine map and comes back.
            let axes = glam::Mat3::from_rotation_y(0.7) * glam::Mat3::from_diagonal(Vec3::new(1.0, -1.0, 1.0));
            let rotated = GridTransform {
                axes: Some(axes.to_cols_array_2d()),
                ..g.transform()
            };
            let back = grid_transform(&vdb_transform(&rotated), &Placement::default()).unwrap();
            let ijk = Vec3::new(3.0, -2.0, 7.0);
            assert!((back.world_from_index(ijk) - rotated.world_from_index(ijk)).length() < 1e-5);
            assert!(back.axes.is_some());
            let back = tree_to_sparse::<f32, f32>(tree, t, |v| v).unwrap();
            for z in -2..20 {
                for y in -1..12 {
                    for x in -16..20 {
                        let p = IVec3::new(x, y, z);
                        assert_eq!(back.value_at(p), g.value_at(p), "{p}");
                        assert_eq!(tree.probe(p), (g.value_at(p), g.value_at(p) != 0.0), "{p}");
                    }
                }
            }
        }
    }
}
