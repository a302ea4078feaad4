//! Points spread over a mesh's surface by area, each standing for a patch of it (for point
//! clouds over the surface, such as the dipole's irradiance samples). World space.

use glam::Vec3;

use super::mesh::Mesh;

/// A point on the surface standing for a patch of it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfacePoint {
    /// Position, world space.
    pub p: Vec3,
    /// Outward geometric unit normal.
    pub n: Vec3,
    /// Shading normal ([`Mesh::shading_normal`]), on `n`'s side.
    pub ns: Vec3,
    /// Area the point stands for, scene units squared.
    pub area: f32,
}

impl Mesh {
    /// Total surface area, scene units squared.
    pub fn area(&self) -> f32 {
        (0..self.triangle_count()).map(|i| self.triangle_area(i)).sum()
    }

    /// Area of triangle `i`.
    pub fn triangle_area(&self, i: usize) -> f32 {
        let [a, b, c] = self.triangle(i);
        0.5 * (b - a).cross(c - a).length()
    }

    /// `n` points spread over the surface with density proportional to area, each standing
    /// for `area / n` (for point clouds over the surface, such as the dipole's irradiance
    /// samples). Deterministic: triangle choice by the inverse area CDF at `(k + 1/2) / n`,
    /// position inside it by the `R2` low-discrepancy sequence (Roberts 2018) folded into
    /// the triangle. Normals are the outward geometric ones, with the shading normals beside.
    pub fn surface_points(&self, n: u32) -> Vec<SurfacePoint> {
        let mut cdf = Vec::with_capacity(self.triangle_count());
        let mut total = 0.0f64;
        for i in 0..self.triangle_count() {
            total += self.triangle_area(i) as f64;
            cdf.push(total);
        }
        let weight = (total / n.max(1) as f64) as f32;
        // R2: fractional parts of k (1/g, 1/g^2), g the plastic number.
        let g = 1.324_717_957_244_746_f64;
        let (a1, a2) = (1.0 / g, 1.0 / (g * g));
        (0..n)
            .map(|k| {
                let target = (k as f64 + 0.5) / n as f64 * total;
                let i = cdf.partition_point(|&c| c < target).min(cdf.len() - 1);
                let (mut u, mut v) = (
                    (0.5 + a1 * k as f64).fract() as f32,
                    (0.5 + a2 * k as f64).fract() as f32,
                );
                if u + v > 1.0 {
                    (u, v) = (1.0 - u, 1.0 - v);
                }
                let [a, b, c] = self.triangle(i);
                SurfacePoint {
                    p: a + (b - a) * u + (c - a) * v,
                    n: self.geometric_normal(i),
                    ns: self.shading_normal(i, [1.0 - u - v, u, v]),
                    area: weight,
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::tessellate::{cuboid, icosphere};

    fn build(data: crate::geometry::mesh::MeshData) -> Mesh {
        Mesh::new(data, Vec3::ZERO).unwrap().0
    }

    /// Surface points: their areas add up to the mesh's area (4 pi r^2 in the limit for an
    /// icosphere), they lie on the surface, each triangle gets a share in proportion to its
    /// area, and their mean is the centre of a symmetric mesh.
    #[test]
    fn surface_points_are_spread_by_area() {
        let m = build(cuboid(Vec3::new(-2.0, -0.5, -0.5), Vec3::new(2.0, 0.5, 0.5)));
        let n = 18_000;
        let pts = m.surface_points(n);
        let total: f32 = pts.iter().map(|p| p.area).sum();
        assert!((total - m.area()).abs() < 1e-3 * m.area() && (m.area() - 18.0).abs() < 1e-4);
        let mean = pts.iter().map(|p| p.p).sum::<Vec3>() / n as f32;
        assert!(mean.length() < 1e-2, "{mean}");
        // The two 1 x 1 end faces hold 2/18 of the area.
        let ends = pts.iter().filter(|p| p.n.x.abs() > 0.5).count();
        assert!((ends as f32 / n as f32 - 2.0 / 18.0).abs() < 1e-3, "{ends}");
        for p in &pts {
            let q = p.p.abs();
            let on_face = (q.x - 2.0).abs() < 1e-5 || (q.y - 0.5).abs() < 1e-5 || (q.z - 0.5).abs() < 1e-5;
            assert!(
                on_face && q.x <= 2.0 + 1e-5 && q.y <= 0.5 + 1e-5 && q.z <= 0.5 + 1e-5,
                "{p:?}"
            );
        }
        let sphere = build(icosphere(1.0, 4));
        let a = sphere.surface_points(1000).iter().map(|p| p.area).sum::<f32>();
        assert!(
            (a - 4.0 * std::f32::consts::PI).abs() < 0.01 * 4.0 * std::f32::consts::PI,
            "{a}"
        );
    }
}
