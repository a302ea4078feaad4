//! A dense 3D array with the same index convention and trilinear sampler: the speed limit of a
//! grid lookup (benchmarks) and a simple reference for the sparse grid (tests).

use glam::{IVec3, UVec3, Vec3};

use super::sparse::{trilinear, trilinear_from};
use super::transform::GridTransform;

/// Dense f32 voxels over `[index_min, index_min + dims)`, x fastest.
#[derive(Clone, Debug)]
pub struct DenseGrid {
    /// Index space to object space.
    pub transform: GridTransform,
    /// First voxel's index.
    pub index_min: IVec3,
    /// Voxels per axis.
    pub dims: UVec3,
    /// Values.
    pub data: Vec<f32>,
    /// Value outside.
    pub background: f32,
}

impl DenseGrid {
    /// Fills the grid by evaluating `f` at each index point.
    pub fn from_fn(
        transform: GridTransform,
        index_min: IVec3,
        dims: UVec3,
        background: f32,
        f: impl Fn(Vec3) -> f32,
    ) -> Self {
        let mut data = Vec::with_capacity((dims.x * dims.y * dims.z) as usize);
        for z in 0..dims.z as i32 {
            for y in 0..dims.y as i32 {
                for x in 0..dims.x as i32 {
                    data.push(f(
                        transform.world_from_index((index_min + IVec3::new(x, y, z)).as_vec3())
                    ));
                }
            }
        }
        DenseGrid {
            transform,
            index_min,
            dims,
            data,
            background,
        }
    }

    /// The value of voxel `ijk`.
    #[inline]
    pub fn value_at(&self, ijk: IVec3) -> f32 {
        let r = ijk - self.index_min;
        let d = self.dims.as_ivec3();
        if r.cmplt(IVec3::ZERO).any() || r.cmpge(d).any() {
            return self.background;
        }
        self.data[((r.z * d.y + r.y) * d.x + r.x) as usize]
    }

    /// Trilinear interpolation at object-space point `p`.
    #[inline]
    pub fn sample(&self, p: Vec3) -> f32 {
        let u = self.transform.index_from_world(p);
        let f = u.floor();
        let t = u - f;
        let r = f.as_ivec3() - self.index_min;
        let d = self.dims.as_ivec3();
        if r.cmpge(IVec3::ZERO).all() && (r + 1).cmplt(d).all() {
            let base = ((r.z * d.y + r.y) * d.x + r.x) as usize;
            let (sx, sy) = (d.x as usize, (d.x * d.y) as usize);
            let v = &self.data;
            return trilinear(
                [
                    v[base],
                    v[base + 1],
                    v[base + sx],
                    v[base + sx + 1],
                    v[base + sy],
                    v[base + sy + 1],
                    v[base + sy + sx],
                    v[base + sy + sx + 1],
                ],
                t,
            );
        }
        let i = f.as_ivec3();
        trilinear_from(|v| self.value_at(v), i, t)
    }
}
