//! Shading normals of triangle meshes: barycentric interpolation of per-corner normals, and
//! area-weighted vertex normals for models that ship none. World space, unit vectors.
//!
//! A shading normal only changes how a hit is lit and refracted (Fresnel, Snell, BRDFs, see
//! [`crate::integrator::shading`]); the geometric normal of the triangle still decides inside
//! and outside and the side rays are offset to. The interpolated normal is
//! `normalize(b0 n0 + b1 n1 + b2 n2)` (Phong 1975), flipped when needed to lie on the side of
//! the geometric normal, so the two never disagree about which side is out.
//!
//! Vertex normals for `smooth = true` are the normalised sums of the unnormalised face normals
//! `(p1 - p0) x (p2 - p0)` of the triangles around each vertex: each face weighted by twice
//! its area (Gouraud 1971 with area weights). They are computed in world space, after the
//! object transform, from the validated and consistently outward triangles, so non-uniform
//! scale and mirroring need no special care.

use glam::Vec3;

/// The shading normal at barycentrics `b` of a triangle with corner normals `corners` and
/// outward geometric normal `n`: the normalised interpolation, on `n`'s side. Falls back to
/// `n` where the interpolation vanishes or is perpendicular to `n` (corner normals that
/// cancel, or missing ones stored as zero).
#[inline]
pub fn interpolate(corners: &[Vec3; 3], b: [f32; 3], n: Vec3) -> Vec3 {
    let s = (corners[0] * b[0] + corners[1] * b[1] + corners[2] * b[2]).normalize_or_zero();
    let side = s.dot(n);
    // Below this cosine the shading normal lies in the tangent plane: no usable side.
    if side.abs() < 1e-6 {
        n
    } else if side < 0.0 {
        -s
    } else {
        s
    }
}

/// Area-weighted unit vertex normals, returned per triangle corner (parallel to
/// `triangles`). A vertex whose faces cancel (an open, inconsistently wound surface) gets a
/// zero normal, which [`interpolate`] ignores.
pub fn area_weighted(positions: &[Vec3], triangles: &[[u32; 3]]) -> Vec<[Vec3; 3]> {
    let mut sum = vec![Vec3::ZERO; positions.len()];
    for t in triangles {
        let [a, b, c] = t.map(|i| positions[i as usize]);
        let face = (b - a).cross(c - a);
        for &i in t {
            sum[i as usize] += face;
        }
    }
    let unit: Vec<Vec3> = sum.into_iter().map(Vec3::normalize_or_zero).collect();
    triangles.iter().map(|t| t.map(|i| unit[i as usize])).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::mesh::Mesh;
    use crate::geometry::obj::Transform;
    use crate::geometry::tessellate::{cuboid, icosphere};
    use crate::geometry::Ray;
    use crate::sampling::Pcg32;

    fn unit(rng: &mut Pcg32) -> Vec3 {
        loop {
            let v = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 2.0 - 1.0;
            if v.length_squared() > 1e-3 && v.length_squared() <= 1.0 {
                return v.normalize();
            }
        }
    }

    /// At a vertex the shading normal is that corner's normal; inside the triangle it is the
    /// normalised linear blend of the corners (so along any line it points like the linear
    /// interpolation of the end points' unnormalised blends); always on the geometric side.
    #[test]
    fn exact_at_vertices_and_linear_inside() {
        let mut rng = Pcg32::new(4, 2);
        let n = Vec3::Z;
        for _ in 0..500 {
            let corners = [0; 3].map(|_| (unit(&mut rng) + n * 1.5).normalize());
            for (k, c) in corners.iter().enumerate() {
                let mut b = [0.0; 3];
                b[k] = 1.0;
                assert!((interpolate(&corners, b, n) - *c).length() < 1e-6);
            }
            let (u, v) = (rng.next_f32() * 0.5, rng.next_f32() * 0.5);
            let b = [1.0 - u - v, u, v];
            let lin = corners[0] * b[0] + corners[1] * b[1] + corners[2] * b[2];
            let s = interpolate(&corners, b, n);
            assert!((s.length() - 1.0).abs() < 1e-5 && s.cross(lin).length() < 1e-5 * lin.length());
            // Linearity of the unnormalised blend: the midpoint of two points blends halfway.
            let b2 = [v, 1.0 - u - v, u];
            let mid = [0, 1, 2].map(|i| 0.5 * (b[i] + b2[i]));
            let lin2 = corners[0] * b2[0] + corners[1] * b2[1] + corners[2] * b2[2];
            let want = ((lin + lin2) * 0.5).normalize();
            assert!((interpolate(&corners, mid, n) - want).length() < 1e-5);
        }
        // Corner normals on the far side are flipped to the geometric side; cancelling ones
        // give the geometric normal.
        let down = [Vec3::NEG_Z; 3];
        assert_eq!(interpolate(&down, [0.2, 0.3, 0.5], n), Vec3::Z);
        let cancel = [Vec3::X, Vec3::NEG_X, Vec3::ZERO];
        assert_eq!(interpolate(&cancel, [0.5, 0.5, 0.0], n), n);
    }

    /// Area-weighted vertex normals of an icosphere are radial to within the facet angle, and
    /// exactly radial at the icosahedron's 12 original (5-fold symmetric) vertices.
    #[test]
    fn icosphere_vertex_normals_are_radial() {
        let data = icosphere(2.0, 3);
        let corners = area_weighted(&data.positions, &data.triangles);
        for (t, c) in data.triangles.iter().zip(&corners) {
            for (&i, n) in t.iter().zip(c) {
                let radial = data.positions[i as usize].normalize();
                let tol = if i < 12 { 1e-5 } else { 2e-3 };
                assert!(n.dot(radial) > 1.0 - tol, "vertex {i}: {n} vs {radial}");
            }
        }
    }

    /// Non-uniform scale: an icosphere scaled by `s` is an inscribed ellipsoid
    /// `sum (x_i / s_i)^2 = 1`, whose outward normal is `normalize(x / s^2)`. File normals
    /// (the unit sphere's, radial) carried by the inverse transpose equal it exactly at the
    /// vertices, and smooth normals computed after the transform approach it; hits on the mesh
    /// get shading normals within the facet error of the analytic one, while flat (geometric)
    /// normals are much farther off.
    #[test]
    fn non_uniform_scale_gives_the_ellipsoid_normal() {
        let s = Vec3::new(3.0, 1.0, 0.5);
        let t = Transform {
            scale: s,
            rotate_deg: Vec3::new(20.0, -35.0, 50.0),
            translate: Vec3::new(1.0, -2.0, 0.5),
        };
        let world = t.world_from_object();
        let object = world.inverse();
        // world = T + R S f for file point f; the normal of the ellipsoid at R S f is
        // R (f / s) = M S^-1 (f / s), with M = R S the linear part.
        let rot = glam::Mat3::from(world.matrix3) * glam::Mat3::from_diagonal(s.recip());
        let analytic = |p_world: Vec3| (rot * (object.transform_point3(p_world) / s)).normalize();
        let mut file = icosphere(1.0, 4);
        file.normals = Some(
            file.triangles
                .iter()
                .map(|tri| tri.map(|i| file.positions[i as usize]))
                .collect(),
        );
        let world_data = t.apply(file);
        for (tri, c) in world_data.triangles.iter().zip(world_data.normals.as_ref().unwrap()) {
            for (&i, n) in tri.iter().zip(c) {
                let want = analytic(world_data.positions[i as usize]);
                assert!((*n - want).length() < 1e-4, "{n} vs {want}");
            }
        }
        let centre = t.translate;
        let (from_file, _) = Mesh::new(world_data.clone(), centre).unwrap();
        let mut smooth = Mesh::new(world_data.clone(), centre).unwrap().0;
        smooth.smooth_normals();
        let mut rng = Pcg32::new(8, 8);
        let (mut err_file, mut err_smooth, mut err_flat) = (0.0f32, 0.0f32, 0.0f32);
        for _ in 0..400 {
            let d = unit(&mut rng);
            let ray = Ray::new(centre - d * 10.0, d);
            let h = from_file.intersect(&ray, 0.0, f32::INFINITY).unwrap();
            let want = analytic(ray.at(h.t));
            let hs = smooth.intersect(&ray, 0.0, f32::INFINITY).unwrap();
            assert_eq!(h.t, hs.t);
            assert!(h.ns.dot(h.n) > 0.0 && hs.ns.dot(hs.n) > 0.0);
            err_file = err_file.max(h.ns.angle_between(want));
            err_smooth = err_smooth.max(hs.ns.angle_between(want));
            err_flat = err_flat.max(h.n.angle_between(want));
        }
        // Level 4 facets span about 0.06 rad on the unit sphere, stretched up to 6x by the
        // scale ratio: flat normals are off by a good part of that, interpolated ones by
        // far less.
        assert!(err_file < 0.25 * err_flat, "file {err_file} vs flat {err_flat}");
        assert!(err_smooth < 0.5 * err_flat, "smooth {err_smooth} vs flat {err_flat}");
    }

    /// Smooth normals follow a mirroring scale and the winding repair: still outward.
    #[test]
    fn smooth_normals_point_out_after_a_mirror() {
        let t = Transform {
            scale: Vec3::new(-1.0, 2.0, 1.0),
            ..Default::default()
        };
        let (mut m, report) = Mesh::new(t.apply(icosphere(1.0, 2)), Vec3::ZERO).unwrap();
        assert!(report.flipped);
        m.smooth_normals();
        let mut rng = Pcg32::new(1, 5);
        for _ in 0..200 {
            let d = unit(&mut rng);
            let h = m.intersect(&Ray::new(-d * 5.0, d), 0.0, f32::INFINITY).unwrap();
            assert!(h.ns.dot(-d) > 0.0 || h.n.dot(-d) <= 0.3, "{h:?}");
            assert!(h.ns.dot(h.n) > 0.0);
        }
        // A box's smooth normals are the corner diagonals (creases are rounded: documented).
        let (mut b, _) = Mesh::new(cuboid(Vec3::splat(-1.0), Vec3::ONE), Vec3::ZERO).unwrap();
        b.smooth_normals();
        let h = b
            .intersect(&Ray::new(Vec3::new(0.999, 0.999, 5.0), Vec3::NEG_Z), 0.0, f32::INFINITY)
            .unwrap();
        assert!(h.ns.x > 0.3 && h.ns.y > 0.3 && h.n == Vec3::Z, "{h:?}");
    }
}
