//! OpenVDB grids as density and colour fields: a `.vdb` tree converted at load into our
//! [`SparseGrid`] (scene keys `density = { type = "vdb", ... }`, `colour = { type = "vdb", ... }`).
//!
//! # Tree to bricks
//! A VDB leaf and one of our bricks are both 8^3 voxels with voxel `(i, j, k)` at index point
//! `(i, j, k)`, and leaf origins are multiples of 8, so the brick table starts at the
//! smallest leaf or tile origin (a multiple of 8) and each leaf becomes one brick. Only the
//! order inside a brick differs: VDB's slot is `x << 6 | y << 3 | z` (z fastest), ours is x
//! fastest. A tile of level 1, 2 or 3 (8^3, 128^3, 4096^3 voxels) fills the table entries of
//! the bricks it covers with one tile value; coarse tiles are written first and leaves last,
//! so the finest node wins, as in [`crate::vdb::Tree::probe`]. The VDB background is
//! `tiles[0]`. Every value, active or not, is kept as stored, so `SparseGrid::value_at`
//! equals `VdbGrid::value_at` everywhere. The table is dense, so its size (the index box of
//! all leaves and tiles, in bricks) is bounded by [`MAX_TABLE_BRICKS`] with an error.
//!
//! # Transforms
//! A VDB file maps index to its world space with one of OpenVDB's linear maps (scale,
//! translation, or any invertible affine or unitary matrix). The field's [`Placement`] puts
//! that world in the object space of its object, `object = translate + R (scale * vdb_world)`
//! with `R = Rz Ry Rx` of `rotate` (degrees, the convention of mesh objects); the object's own
//! position (sphere centre, mesh or volume `translate`) composes on top as for every field.
//! The composed map becomes our [`GridTransform`]: its voxel sizes are the lengths of the
//! linear part's columns and, when the columns are not the object's axes (a rotated, sheared
//! or mirrored grid), their unit directions are kept as the transform's `axes`. A singular map
//! is refused. Axis-aligned results (to 1e-9) keep the lookup's diagonal fast path.

use std::path::Path;

use glam::{DMat3, DMat4, DQuat, DVec3, IVec3, UVec3, Vec3};

use super::grid::sparse::TILE_FLAG;
use super::grid::{GridTransform, SparseGrid, Voxel, BRICK_VOXELS};
use crate::vdb::{Transform, Tree, ValueType, VdbFile, VdbGrid, VdbValue};

/// Largest brick table a VDB grid may need (entries; 4 bytes each): a 2560^3-voxel index box.
pub const MAX_TABLE_BRICKS: u64 = 1 << 25;

/// Where a VDB grid's world space sits in the object space of its object:
/// `object = translate + R (scale * vdb_world)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    /// Uniform scale applied to the file's world coordinates, > 0.
    pub scale: f32,
    /// Rotation about x, then y, then z, degrees (applied after the scale).
    pub rotate_deg: Vec3,
    /// Object-space offset added last, scene units.
    pub translate: Vec3,
}

impl Default for Placement {
    fn default() -> Self {
        Placement {
            scale: 1.0,
            rotate_deg: Vec3::ZERO,
            translate: Vec3::ZERO,
        }
    }
}

impl Placement {
    /// The placement as a 4x4 matrix (f64).
    pub fn matrix(&self) -> DMat4 {
        let r = self.rotate_deg.as_dvec3() * (std::f64::consts::PI / 180.0);
        let rot = DQuat::from_rotation_z(r.z) * DQuat::from_rotation_y(r.y) * DQuat::from_rotation_x(r.x);
        DMat4::from_scale_rotation_translation(DVec3::splat(self.scale as f64), rot, self.translate.as_dvec3())
    }
}

/// Our grid transform for VDB transform `t` under `placement`: any invertible linear map plus
/// translation; axis-aligned when the composed map's columns lie along the object axes.
pub fn grid_transform(t: &Transform, placement: &Placement) -> Result<GridTransform, String> {
    let m = placement.matrix() * t.world_from_index();
    let cols = [m.x_axis.truncate(), m.y_axis.truncate(), m.z_axis.truncate()];
    let voxel = DVec3::new(cols[0].length(), cols[1].length(), cols[2].length());
    let det = DMat3::from_cols(cols[0], cols[1], cols[2]).determinant();
    let spans = voxel.min_element() > 0.0 && det.abs() > 1e-9 * voxel.x * voxel.y * voxel.z;
    if !spans {
        return Err(format!(
            "the grid's transform ({}) is singular (it flattens the index space)",
            t.describe()
        ));
    }
    let axes = cols.map(|c| c / c.length());
    let aligned = axes
        .iter()
        .enumerate()
        .all(|(i, a)| (0..3).all(|j| (a[j] - if i == j { 1.0 } else { 0.0 }).abs() <= 1e-9));
    let g = GridTransform {
        origin: m.w_axis.truncate().as_vec3().to_array(),
        voxel_size: voxel.as_vec3().to_array(),
        axes: (!aligned).then(|| axes.map(|a| a.as_vec3().to_array())),
    };
    if !g.is_valid() {
        return Err(format!(
            "the grid's transform ({}) gives voxel size {} in f32",
            t.describe(),
            voxel.as_vec3()
        ));
    }
    Ok(g)
}

/// Converts a VDB tree into a sparse grid with `transform`, each value through `conv`. The
/// result is validated (finite values, consistent table).
pub fn tree_to_sparse<T: VdbValue, S: Voxel>(
    tree: &Tree<T>,
    transform: GridTransform,
    conv: impl Fn(T) -> S::Value,
) -> Result<SparseGrid<S>, String> {
    // Index box of all nodes, in i64 so root tiles near the i32 limits cannot overflow.
    let mut lo = glam::I64Vec3::splat(i64::MAX);
    let mut hi = glam::I64Vec3::splat(i64::MIN);
    for l in &tree.leaves {
        lo = lo.min(l.origin.as_i64vec3());
        hi = hi.max(l.origin.as_i64vec3() + 8);
    }
    for t in &tree.tiles {
        lo = lo.min(t.origin.as_i64vec3());
        hi = hi.max(t.origin.as_i64vec3() + t.edge());
    }
    if lo.x > hi.x {
        // Nothing but the background: one background brick.
        lo = glam::I64Vec3::ZERO;
        hi = glam::I64Vec3::splat(8);
    }
    let nb = (hi - lo) / 8;
    // Saturating: root tiles far apart can span 2^33 bricks per axis.
    let n_table = (nb.x as u64).saturating_mul(nb.y as u64).saturating_mul(nb.z as u64);
    if n_table > MAX_TABLE_BRICKS || lo.min_element() < i32::MIN as i64 || hi.max_element() > i32::MAX as i64 {
        return Err(format!(
            "the grid's nodes span {} x {} x {} voxels ({n_table} bricks of 8^3), more than the {MAX_TABLE_BRICKS} \
             bricks a dense brick table may hold; crop the grid to its active region (large tiles far apart)",
            nb.x * 8,
            nb.y * 8,
            nb.z * 8
        ));
    }
    let index_min = lo.as_ivec3();
    let bricks = nb.as_uvec3();
    let mut table = vec![TILE_FLAG; n_table as usize];
    let mut tiles = vec![S::store(conv(tree.background))];
    let at = |b: UVec3| ((b.z * bricks.y + b.y) * bricks.x + b.x) as usize;
    // `tree.tiles` is sorted by level (fine first); fill coarse levels first so finer ones win.
    for t in tree.tiles.iter().rev() {
        let id = tiles.len() as u32;
        if id >= TILE_FLAG {
            return Err("the grid has more than 2^31 tiles".into());
        }
        tiles.push(S::store(conv(t.value)));
        let b0 = ((t.origin - index_min) / 8).as_uvec3();
        let n = (t.edge() / 8) as u32;
        for z in b0.z..b0.z + n {
            for y in b0.y..b0.y + n {
                for x in b0.x..b0.x + n {
                    table[at(UVec3::new(x, y, z))] = TILE_FLAG | id;
                }
            }
        }
    }
    let mut data = Vec::with_capacity(tree.leaves.len() * BRICK_VOXELS);
    let mut ranges = Vec::with_capacity(tree.leaves.len() * 2 * S::CHANNELS);
    for (i, l) in tree.leaves.iter().enumerate() {
        table[at(((l.origin - index_min) / 8).as_uvec3())] = i as u32;
        let start = data.len();
        for z in 0..8 {
            for y in 0..8 {
                for x in 0..8 {
                    data.push(S::store(conv(l.values[x << 6 | y << 3 | z])));
                }
            }
        }
        let (mut mn, mut mx) = ([f32::INFINITY; 4], [f32::NEG_INFINITY; 4]);
        for v in &data[start..] {
            let c = S::channels(v.load());
            for k in 0..S::CHANNELS {
                mn[k] = mn[k].min(c[k]);
                mx[k] = mx[k].max(c[k]);
            }
        }
        ranges.extend_from_slice(&mn[..S::CHANNELS]);
        ranges.extend_from_slice(&mx[..S::CHANNELS]);
    }
    let g = SparseGrid::new(transform, index_min, bricks, table, tiles, data, ranges);
    g.validate()?;
    Ok(g)
}

/// The smallest and largest channel value anywhere in a grid (bricks and tiles).
fn value_range<S: Voxel>(g: &SparseGrid<S>) -> (f32, f32) {
    let n = S::CHANNELS;
    let mut r = (f32::INFINITY, f32::NEG_INFINITY);
    for b in g.ranges.chunks_exact(2 * n) {
        for k in 0..n {
            r = (r.0.min(b[k]), r.1.max(b[n + k]));
        }
    }
    for t in &g.tiles {
        for c in &S::channels(t.load())[..n] {
            r = (r.0.min(*c), r.1.max(*c));
        }
    }
    r
}

fn find_grid<'a>(file: &'a VdbFile, path: &Path, name: &str, want: ValueType) -> Result<&'a VdbGrid, String> {
    let Some(g) = file.grid(name) else {
        let mut names: Vec<String> = file
            .grids
            .iter()
            .map(|g| format!("{:?} ({})", g.name, type_word(g.value_type())))
            .collect();
        names.extend(
            file.skipped
                .iter()
                .map(|s| format!("{:?} ({}, unsupported)", s.name, s.grid_type)),
        );
        let present = if names.is_empty() {
            "it holds no grids".to_string()
        } else {
            format!("it holds {}", names.join(", "))
        };
        return Err(format!("{} has no grid named {name:?}; {present}", path.display()));
    };
    if g.value_type() != want {
        return Err(format!(
            "grid {name:?} of {} holds {} values; this field needs a {} grid",
            path.display(),
            type_word(g.value_type()),
            type_word(want)
        ));
    }
    Ok(g)
}

fn type_word(t: ValueType) -> &'static str {
    match t {
        ValueType::Float => "float",
        ValueType::Vec3 => "vec3s",
    }
}

/// A field load error: the scene key it belongs to (`"path"` for an unreadable or corrupt
/// file, `"grid"` for a missing or unusable grid) and the message.
pub type LoadError = (&'static str, String);

fn read_file(path: &Path) -> Result<VdbFile, LoadError> {
    VdbFile::read(path).map_err(|e| ("path", crate::error::chain(&e)))
}

fn grid_err(name: &str) -> impl Fn(String) -> LoadError + '_ {
    move |e| ("grid", format!("grid {name:?}: {e}"))
}

/// Loads float grid `name` of the `.vdb` file at `path` as a density grid. Densities must be
/// finite and >= 0 (a level set's negative inside is refused: convert it to a fog volume).
pub fn load_density(path: &Path, name: &str, placement: &Placement) -> Result<SparseGrid<f32>, LoadError> {
    let file = read_file(path)?;
    let g = find_grid(&file, path, name, ValueType::Float).map_err(|e| ("grid", e))?;
    let tree = g.float_tree().ok_or_else(|| ("grid", "not a float grid".to_string()))?;
    let t = grid_transform(&g.transform, placement).map_err(grid_err(name))?;
    let grid = tree_to_sparse::<f32, f32>(tree, t, |v| v).map_err(grid_err(name))?;
    let (lo, _) = value_range(&grid);
    if lo < 0.0 {
        return Err(grid_err(name)(format!(
            "has negative values (down to {lo}; class {}); densities must be >= 0 \
             (a level set must be converted to a fog volume first)",
            g.grid_class.as_str()
        )));
    }
    Ok(grid)
}

/// Loads vec3s grid `name` of the `.vdb` file at `path` as a colour grid (values in [0, 1]).
pub fn load_colour(path: &Path, name: &str, placement: &Placement) -> Result<SparseGrid<[f32; 3]>, LoadError> {
    let file = read_file(path)?;
    let g = find_grid(&file, path, name, ValueType::Vec3).map_err(|e| ("grid", e))?;
    let tree = g.vec3_tree().ok_or_else(|| ("grid", "not a vec3s grid".to_string()))?;
    let t = grid_transform(&g.transform, placement).map_err(grid_err(name))?;
    let grid = tree_to_sparse::<Vec3, [f32; 3]>(tree, t, |v| v).map_err(grid_err(name))?;
    let (lo, hi) = value_range(&grid);
    if lo < 0.0 || hi > 1.0 {
        return Err(grid_err(name)(format!(
            "has values in [{lo}, {hi}]; colours (albedo tints) must be in [0, 1]"
        )));
    }
    Ok(grid)
}

/// Inclusive index bounds of the voxels whose value differs from the background (where the
/// field is not the background), `None` when there are none.
pub fn support<S: Voxel>(g: &SparseGrid<S>) -> Option<(IVec3, IVec3)> {
    let bg = g.tiles[0];
    let mut b: Option<(IVec3, IVec3)> = None;
    let mut add = |lo: IVec3, hi: IVec3| b = Some(b.map_or((lo, hi), |(a, c)| (a.min(lo), c.max(hi))));
    let n = g.bricks.as_ivec3();
    for (i, &e) in g.table.iter().enumerate() {
        let i = i as i32;
        let base = g.index_min + IVec3::new(i % n.x, (i / n.x) % n.y, i / (n.x * n.y)) * 8;
        if e & TILE_FLAG != 0 {
            if g.tiles[(e & !TILE_FLAG) as usize] != bg {
                add(base, base + IVec3::splat(7));
            }
            continue;
        }
        let vox = &g.data[e as usize * BRICK_VOXELS..(e as usize + 1) * BRICK_VOXELS];
        for (k, v) in vox.iter().enumerate() {
            if *v != bg {
                let k = k as i32;
                let p = base + IVec3::new(k & 7, (k >> 3) & 7, k >> 6);
                add(p, p);
            }
        }
    }
    b
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vdb::{Leaf, Tile};

    fn leaf(origin: IVec3, f: impl Fn(IVec3) -> f32) -> Leaf<f32> {
        let mut values = Box::new([0.0f32; 512]);
        for (n, v) in values.iter_mut().enumerate() {
            *v = f(origin + IVec3::new((n >> 6) as i32, (n >> 3 & 7) as i32, (n & 7) as i32));
        }
        Leaf {
            origin,
            values,
            value_mask: [u64::MAX; 8],
        }
    }

    #[test]
    fn converted_grid_has_the_trees_value_at_every_voxel() {
        let f = |p: IVec3| (p.x * 3 + p.y * 5 + p.z * 7) as f32 * 0.01 + 1.0;
        let leaves = vec![leaf(IVec3::new(-8, 0, 16), f), leaf(IVec3::new(120, 8, 0), f)];
        let tiles = vec![
            Tile {
                origin: IVec3::new(128, 0, 0),
                level: 2,
                value: 2.0,
                active: true,
            },
            Tile {
                origin: IVec3::new(136, 0, 0),
                level: 1,
                value: 3.0,
                active: true,
            },
            Tile {
                origin: IVec3::new(0, 0, 0),
                level: 1,
                value: 4.0,
                active: false,
            },
        ];
        let tree = Tree::new(0.5f32, leaves, tiles).unwrap();
        let g = tree_to_sparse::<f32, f32>(&tree, GridTransform::uniform(1.0), |v| v).unwrap();
        assert_eq!(g.index_min, IVec3::new(-8, 0, 0));
        for z in -10..140 {
            for (x, y) in [
                (-9, 3),
                (-8, 0),
                (-1, 7),
                (0, 5),
                (7, 7),
                (121, 9),
                (130, 4),
                (137, 1),
                (300, 0),
            ] {
                let p = IVec3::new(x, y, z);
                assert_eq!(g.value_at(p), tree.value_at(p), "{p}");
            }
        }
        assert_eq!(support(&g).map(|b| b.0), Some(IVec3::new(-8, 0, 0)));
    }

    #[test]
    fn transforms_compose_with_the_placement_rotated_or_not() {
        let p = Placement {
            scale: 2.0,
            rotate_deg: Vec3::ZERO,
            translate: Vec3::new(-1.0, 0.0, 0.5),
        };
        let rotated = Placement {
            rotate_deg: Vec3::new(30.0, -45.0, 10.0),
            ..p
        };
        let shear = glam::DMat4::from_cols(
            glam::DVec4::new(0.1, 0.0, 0.0, 0.0),
            glam::DVec4::new(0.05, 0.1, 0.0, 0.0),
            glam::DVec4::new(0.0, 0.02, -0.1, 0.0),
            glam::DVec4::new(0.3, -0.2, 1.0, 1.0),
        );
        let cases = [
            Transform::ScaleTranslate {
                scale: DVec3::new(0.5, 0.25, 2.0),
                translation: DVec3::new(1.0, 2.0, 3.0),
            },
            Transform::Unitary {
                world_from_index: glam::DMat4::from_rotation_z(0.3),
            },
            Transform::Affine {
                world_from_index: shear,
            },
        ];
        for (n, t) in cases.iter().enumerate() {
            for pl in [p, rotated] {
                let g = grid_transform(t, &pl).unwrap();
                let ijk = DVec3::new(3.0, -2.0, 5.0);
                let expect = pl.matrix().transform_point3(t.index_to_world(ijk));
                assert!((g.world_from_index(ijk.as_vec3()).as_dvec3() - expect).length() < 1e-5);
                // Only the plain scale map placed without rotation stays axis-aligned.
                assert_eq!(g.axes.is_none(), n == 0 && pl.rotate_deg == Vec3::ZERO, "case {n}");
            }
        }
        let diag = Transform::Affine {
            world_from_index: glam::DMat4::from_scale(DVec3::splat(0.1)),
        };
        let g = grid_transform(&diag, &Placement::default()).unwrap();
        assert_eq!((g.voxel_size, g.axes), ([0.1; 3], None));
        let flat = Transform::Affine {
            world_from_index: glam::DMat4::from_scale(DVec3::new(0.1, 0.0, 0.1)),
        };
        assert!(grid_transform(&flat, &p).unwrap_err().contains("singular"));
    }

    #[test]
    fn huge_sparse_grids_are_refused() {
        let tiles = vec![
            Tile {
                origin: IVec3::ZERO,
                level: 3,
                value: 1.0f32,
                active: true,
            },
            Tile {
                origin: IVec3::splat(4096 * 4),
                level: 3,
                value: 1.0,
                active: true,
            },
            Tile {
                origin: IVec3::splat(i32::MIN),
                level: 3,
                value: 1.0,
                active: true,
            },
        ];
        let tree = Tree::new(0.0f32, vec![], tiles).unwrap();
        let e = tree_to_sparse::<f32, f32>(&tree, GridTransform::uniform(1.0), |v| v).unwrap_err();
        assert!(e.contains("brick table"), "{e}");
    }
}
