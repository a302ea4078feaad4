//! Writing a baked or imported density grid as a Mitsuba 3 `gridvolume` file, for the peer
//! comparisons with Mitsuba (`tools/compare/mitsuba_compare.sh`,
//! `tools/compare/mitsuba_full_transport.sh`). Shared by the examples through `#[path]`.

use translucent::field::grid::{SparseGrid, Voxel};

/// Writes `grid` as a Mitsuba 3 `gridvolume` file (`src/render/volumegrid.cpp`): "VOL", version
/// byte 3, i32 encoding 1 (f32), i32 x/y/z resolution, i32 channels 1, six f32 bounding-box
/// values (min xyz, max xyz), then the f32 voxels, x fastest, then y, then z; little endian.
///
/// Every stored voxel is written (the whole brick table, `index_min .. index_min + dims`).
/// Voxel centres: translucent puts voxel `(i, j, k)` at index point `(i, j, k)`, i.e. at
/// `first + i h` (`first` = object position of voxel `index_min`); Mitsuba's trilinear
/// texture puts voxel `i` of `n` at `(i + 0.5) / n` of its `[0, 1]` box. With the box
/// `[first - h / 2, first + (n - 1/2) h]` (the voxel centres' hull grown by half a voxel),
/// `min + (i + 0.5) / n * n h = first + i h`: the two lookups agree everywhere, edges included
/// (both clamp to the edge voxel outside the centres' hull). The box is the file's bounding
/// box; Mitsuba ignores it unless `use_grid_bbox` is set, so `tools/compare/mitsuba_compare.py` passes
/// it as the volume's `to_world` itself. Axis-aligned grids only (baked caches are).
pub fn write_mitsuba_vol<S: Voxel<Value = f32>>(path: &std::path::Path, grid: &SparseGrid<S>) -> anyhow::Result<()> {
    anyhow::ensure!(
        grid.transform().axes.is_none(),
        "only axis-aligned grids map to a gridvolume box"
    );
    let dims = grid.voxel_dims();
    let h = glam::Vec3::from_array(grid.transform().voxel_size);
    let first = grid.transform().world_from_index(grid.index_min().as_vec3());
    let lo = first - 0.5 * h;
    let hi = first + (dims.as_vec3() - 0.5) * h;
    let mut bytes = b"VOL\x03".to_vec();
    for v in [1, dims.x as i32, dims.y as i32, dims.z as i32, 1] {
        bytes.extend_from_slice(&v.to_le_bytes());
    }
    for v in lo.to_array().into_iter().chain(hi.to_array()) {
        bytes.extend_from_slice(&v.to_le_bytes());
    }
    for k in 0..dims.z as i32 {
        for j in 0..dims.y as i32 {
            for i in 0..dims.x as i32 {
                let v = grid.value_at(grid.index_min() + glam::IVec3::new(i, j, k));
                bytes.extend_from_slice(&v.to_le_bytes());
            }
        }
    }
    std::fs::write(path, bytes)?;
    Ok(())
}
