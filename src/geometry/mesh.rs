//! Triangle meshes: world-space vertices, a BVH, closest hit, and the inside test. World
//! space, scene units.
//!
//! A [`Mesh`] is built from a triangle soup ([`MeshData`]) that is already in world space
//! (the loader applies the object's transform first). Construction validates and repairs:
//! - non-finite vertex coordinates, coordinates beyond `geometry::MAX_COORD` (they overflow the
//!   BVH build) and out-of-range indices are errors;
//! - triangles whose geometric normal cannot be computed (zero area, repeated vertex) are
//!   dropped and counted in [`MeshReport::dropped_degenerate`] (a documented fallback: they
//!   bound no volume and no ray can hit them);
//! - topology is checked: the mesh is *closed* when every undirected edge is shared by exactly
//!   two triangles that use it in opposite directions (consistent orientation). A closed mesh
//!   with negative signed volume (inward winding) has all its triangles flipped, so hits always
//!   report the outward geometric normal. A mesh that is not closed can still be opaque; the
//!   scene builder refuses it as a translucent object with [`Mesh::topology_problem`].
//!
//! Hits report the geometric normal (from the winding) for inside/outside decisions and a
//! shading normal interpolated from per-corner normals (the file's, or area-weighted vertex
//! normals from [`Mesh::smooth_normals`]); see [`super::shading_normals`].
//! Texture coordinates (OBJ `vt`, PLY `u v`), when the file has them, are kept per triangle
//! corner like the normals (flipped with them), so a seam keeps each side's UVs
//! ([`Mesh::corner_uvs`]). Hits do not interpolate them: texture fields read a point's UV at
//! its nearest surface point ([`super::closest_point::Surface`]) and are baked into caches, so
//! no lookup needs a hit's UV, and a ray hit costs one triangle test more only for the
//! barycentrics of shading normals.
//! The inside test casts rays in three fixed, irrational directions and counts signed
//! crossings (the winding number along each ray); a ray through an edge or vertex may count
//! one crossing twice, so the majority of the three votes decides.

use glam::{Vec2, Vec3};

use super::aabb::Aabb;
use super::bvh::Bvh;
use super::frame::FieldFrame;
use super::mesh_topology::{signed_volume, topology_problem};
use super::ray::Ray;
use super::shading_normals::{area_weighted, interpolate};
use super::shape::SurfaceHit;
use super::triangle::RayTri;

/// Why a mesh cannot be built or read: a bad vertex or index, a degenerate soup, or a file
/// that is not a valid OBJ or PLY. The message names the vertex, face or problem; the caller
/// adds the file name.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct MeshError(pub String);

impl From<String> for MeshError {
    fn from(s: String) -> Self {
        MeshError(s)
    }
}

impl From<&str> for MeshError {
    fn from(s: &str) -> Self {
        MeshError(s.to_string())
    }
}

/// A triangle soup in world space, before validation.
#[derive(Clone, Debug, Default)]
pub struct MeshData {
    /// Vertex positions.
    pub positions: Vec<Vec3>,
    /// Triangles as indices into `positions`.
    pub triangles: Vec<[u32; 3]>,
    /// Optional shading normals per triangle corner (parallel to `triangles`).
    pub normals: Option<Vec<[Vec3; 3]>>,
    /// Optional texture coordinates per triangle corner (parallel to `triangles`): per corner,
    /// not per welded vertex, so a UV seam (one position, two UVs) keeps both sides' values.
    pub uvs: Option<Vec<[Vec2; 3]>>,
}

/// What construction repaired.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MeshReport {
    /// Zero-area triangles dropped.
    pub dropped_degenerate: usize,
    /// True when the winding was inward and every triangle was flipped.
    pub flipped: bool,
}

/// A detailed mesh hit.
#[derive(Clone, Copy, Debug)]
pub struct MeshHit {
    /// Ray parameter.
    pub t: f32,
    /// Outward geometric unit normal.
    pub n: Vec3,
    /// Shading normal (interpolated file normals, else `n`), oriented to `n`'s side.
    pub ns: Vec3,
    /// Index of the triangle hit.
    pub triangle: usize,
}

/// A validated triangle mesh with its BVH.
pub struct Mesh {
    positions: Vec<Vec3>,
    triangles: Vec<[u32; 3]>,
    normals: Option<Vec<[Vec3; 3]>>,
    uvs: Option<Vec<[Vec2; 3]>>,
    geometric: Vec<Vec3>,
    bvh: Bvh,
    bounds: Aabb,
    origin: Vec3,
    frame: FieldFrame,
    object_bounds: Aabb,
    topology_problem: Option<String>,
    object_key: Option<u64>,
}

impl std::fmt::Debug for Mesh {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Mesh")
            .field("vertices", &self.positions.len())
            .field("triangles", &self.triangles.len())
            .field("closed", &self.is_closed())
            .field("bounds", &self.bounds)
            .finish()
    }
}

/// Directions of the inside test's rays: not parallel to any axis or simple diagonal, so
/// axis-aligned models (boxes, slabs) are not met edge-on.
const INSIDE_DIRS: [Vec3; 3] = [
    Vec3::new(0.573_462_1, 0.619_039_4, 0.536_539_7),
    Vec3::new(-0.700_140_9, 0.140_028_2, 0.700_140_9),
    Vec3::new(0.154_303_4, -0.771_517_1, -0.617_213_7),
];

impl Mesh {
    /// Validates `data` and builds the BVH. `origin` is the object-space origin for fields.
    pub fn new(data: MeshData, origin: Vec3) -> Result<(Mesh, MeshReport), MeshError> {
        let MeshData {
            positions,
            triangles,
            normals,
            uvs,
        } = data;
        if let Some((i, p)) = positions.iter().enumerate().find(|(_, p)| !p.is_finite()) {
            return Err(format!("vertex {} has a non-finite coordinate {p}", i + 1).into());
        }
        // Finite but huge coordinates overflow the BVH build's arithmetic (obvhs panics with
        // an index out of bounds), so the scene's coordinate bound holds here too.
        if let Some((i, p)) = positions
            .iter()
            .enumerate()
            .find(|(_, p)| p.abs().max_element() > super::MAX_COORD)
        {
            return Err(format!(
                "vertex {} lies at {p}, outside ±{:e} scene units (the documented coordinate bound)",
                i + 1,
                super::MAX_COORD
            )
            .into());
        }
        if let Some(ns) = &normals {
            if ns.len() != triangles.len() {
                return Err("normals do not match the triangles".into());
            }
        }
        if let Some(uv) = &uvs {
            if uv.len() != triangles.len() {
                return Err("texture coordinates do not match the triangles".into());
            }
            if let Some(k) = uv.iter().position(|c| c.iter().any(|t| !t.is_finite())) {
                return Err(format!("triangle {} has a non-finite texture coordinate", k + 1).into());
            }
        }
        let nv = positions.len();
        let mut report = MeshReport::default();
        let mut tris = Vec::with_capacity(triangles.len());
        let mut corner_normals = normals.as_ref().map(|_| Vec::with_capacity(triangles.len()));
        let mut corner_uvs = uvs.as_ref().map(|_| Vec::with_capacity(triangles.len()));
        for (k, t) in triangles.iter().enumerate() {
            if let Some(&i) = t.iter().find(|&&i| i as usize >= nv) {
                return Err(format!(
                    "triangle {} uses vertex {} but there are only {nv} vertices",
                    k + 1,
                    i as u64 + 1
                )
                .into());
            }
            let [a, b, c] = t.map(|i| positions[i as usize]);
            if (b - a).cross(c - a).normalize_or_zero() == Vec3::ZERO {
                report.dropped_degenerate += 1;
                continue;
            }
            tris.push(*t);
            if let (Some(out), Some(ns)) = (corner_normals.as_mut(), normals.as_ref()) {
                out.push(ns[k]);
            }
            if let (Some(out), Some(uv)) = (corner_uvs.as_mut(), uvs.as_ref()) {
                out.push(uv[k]);
            }
        }
        if tris.is_empty() {
            return Err("the mesh has no triangle of non-zero area".into());
        }
        let topology_problem = topology_problem(&tris);
        if topology_problem.is_none() && signed_volume(&positions, &tris) < 0.0 {
            for t in &mut tris {
                t.swap(1, 2);
            }
            if let Some(ns) = corner_normals.as_mut() {
                for n in ns.iter_mut() {
                    n.swap(1, 2);
                }
            }
            if let Some(uv) = corner_uvs.as_mut() {
                for c in uv.iter_mut() {
                    c.swap(1, 2);
                }
            }
            report.flipped = true;
        }
        let geometric: Vec<Vec3> = tris
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| positions[i as usize]);
                (b - a).cross(c - a).normalize()
            })
            .collect();
        let boxes: Vec<Aabb> = tris
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| positions[i as usize]);
                Aabb::new(a.min(b).min(c), a.max(b).max(c))
            })
            .collect();
        let bounds = boxes
            .iter()
            .fold(boxes[0], |acc, b| Aabb::new(acc.min.min(b.min), acc.max.max(b.max)));
        let bvh = Bvh::build(&boxes);
        let mesh = Mesh {
            positions,
            triangles: tris,
            normals: corner_normals,
            uvs: corner_uvs,
            geometric,
            bvh,
            bounds,
            origin,
            frame: FieldFrame::Translate(origin),
            object_bounds: bounds.translated(-origin),
            topology_problem,
            object_key: None,
        };
        Ok((mesh, report))
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    /// The vertices of triangle `i`.
    #[inline]
    pub fn triangle(&self, i: usize) -> [Vec3; 3] {
        self.triangles[i].map(|k| self.positions[k as usize])
    }

    /// True when every edge is shared by exactly two consistently oriented triangles.
    pub fn is_closed(&self) -> bool {
        self.topology_problem.is_none()
    }

    /// Why the mesh is not closed, if it is not.
    pub fn topology_problem(&self) -> Option<&str> {
        self.topology_problem.as_deref()
    }

    /// World-space bounds.
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// Sets the key that [`Mesh::object_space_hash`] returns (cache keys).
    pub fn set_object_key(&mut self, key: u64) {
        self.object_key = Some(key);
    }

    /// The key set by [`Mesh::set_object_key`], if any.
    pub fn object_key(&self) -> Option<u64> {
        self.object_key
    }

    /// The world position of the object's `translate` (see [`super::Shape::object_origin`]).
    pub fn origin(&self) -> Vec3 {
        self.origin
    }

    /// Places the fields in the model's own space (the object's transform, inverted), whose
    /// vertices (the model file's) have bounds `file_bounds`; by default the fields live in
    /// world space moved to [`Mesh::origin`]. The file's bounds, not the world vertices mapped
    /// back, so that every placement of a model gives the same bounds to the bit (and so the
    /// same cache key and grid): a translated mesh's too, whose world vertices moved back
    /// can differ from the file's in the last bit, which moved a cache's first brick and so
    /// re-baked the field cache of a turntable's first frame (issue 31).
    pub fn set_field_frame(&mut self, frame: FieldFrame, file_bounds: Aabb) {
        self.frame = frame;
        self.object_bounds = file_bounds;
    }

    /// The map from world space to the space of the mesh's fields.
    pub fn field_frame(&self) -> FieldFrame {
        self.frame
    }

    /// Bounds of the vertices in field space.
    pub fn object_bounds(&self) -> Aabb {
        self.object_bounds
    }

    /// Outward geometric unit normal of triangle `i`.
    #[inline]
    pub fn geometric_normal(&self, i: usize) -> Vec3 {
        self.geometric[i]
    }

    /// The closest hit with `t_min < t < t_max`, with shading normal and triangle.
    pub fn intersect_detailed(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<MeshHit> {
        let rt = RayTri::new(ray.o, ray.d);
        let (tri, t) = self.bvh.closest(ray.o, ray.d, t_max, |i, tm| {
            let [a, b, c] = self.triangle(i);
            rt.intersect(a, b, c, tm).map(|h| h.t).filter(|&t| t > t_min)
        })?;
        let n = self.geometric[tri];
        let ns = if self.normals.is_some() {
            let [a, b, c] = self.triangle(tri);
            // The same test again, without the t bounds, for the barycentrics only (the BVH
            // closure keeps t alone so the traversal stays lean for flat meshes).
            let bary = rt.intersect(a, b, c, f32::INFINITY).map_or([1.0 / 3.0; 3], |h| h.b);
            self.shading_normal(tri, bary)
        } else {
            n
        };
        Some(MeshHit {
            t,
            n,
            ns,
            triangle: tri,
        })
    }

    /// The closest hit with `t_min < t < t_max`: outward geometric and shading normals.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<SurfaceHit> {
        self.intersect_detailed(ray, t_min, t_max).map(|h| SurfaceHit {
            t: h.t,
            n: h.n,
            ns: h.ns,
        })
    }

    /// The shading normal of triangle `i` at barycentrics `b` (weights of its three vertices):
    /// interpolated corner normals on the geometric normal's side, or the geometric normal.
    #[inline]
    pub fn shading_normal(&self, i: usize, b: [f32; 3]) -> Vec3 {
        let n = self.geometric[i];
        match &self.normals {
            Some(corners) => interpolate(&corners[i], b, n),
            None => n,
        }
    }

    /// True when the mesh has texture coordinates (OBJ `vt`, PLY `u v` or `s t`).
    pub fn has_uvs(&self) -> bool {
        self.uvs.is_some()
    }

    /// The corner texture coordinates of every triangle (parallel to [`Mesh::triangle`]).
    pub fn corner_uvs(&self) -> Option<&[[Vec2; 3]]> {
        self.uvs.as_deref()
    }

    /// True when the mesh has shading normals (from the file or [`Mesh::smooth_normals`]).
    pub fn has_shading_normals(&self) -> bool {
        self.normals.is_some()
    }

    /// A 64-bit hash of the shading normals' bit patterns (corner by corner, in triangle
    /// order), `None` without them: for light-cache keys, since the shading normal changes
    /// the Fresnel factor where a shadow ray crosses the boundary.
    pub fn shading_normals_hash(&self) -> Option<u64> {
        let corners = self.normals.as_ref()?;
        let mut h = xxhash_rust::xxh3::Xxh3::new();
        for n in corners.iter().flatten() {
            for x in n.to_array() {
                h.update(&x.to_bits().to_le_bytes());
            }
        }
        Some(h.digest())
    }

    /// Replaces the shading normals by area-weighted vertex normals of the validated (and, if
    /// need be, flipped) triangles: see [`super::shading_normals::area_weighted`].
    pub fn smooth_normals(&mut self) {
        self.normals = Some(area_weighted(&self.positions, &self.triangles));
    }

    /// Drops the shading normals: hits report the geometric normal as shading normal.
    pub fn flat_normals(&mut self) {
        self.normals = None;
    }

    /// True when some triangle is hit with `t_min < t < t_max` (shadow rays).
    pub fn occluded(&self, ray: &Ray, t_min: f32, t_max: f32) -> bool {
        let rt = RayTri::new(ray.o, ray.d);
        self.bvh.any(ray.o, ray.d, t_max, |i, tm| {
            let [a, b, c] = self.triangle(i);
            rt.intersect(a, b, c, tm).map(|h| h.t).filter(|&t| t > t_min)
        })
    }

    /// The winding number of the mesh around `p` along unit direction `d`: exits minus entries
    /// of the ray from `p`.
    fn winding_along(&self, p: Vec3, d: Vec3) -> i32 {
        let rt = RayTri::new(p, d);
        let mut w = 0;
        self.bvh.for_each_candidate(p, d, f32::INFINITY, |i| {
            let [a, b, c] = self.triangle(i);
            if rt.intersect(a, b, c, f32::INFINITY).is_some() {
                w += if self.geometric[i].dot(d) > 0.0 { 1 } else { -1 };
            }
        });
        w
    }

    /// True when `p` is inside the closed mesh (always false for an open mesh).
    pub fn contains(&self, p: Vec3) -> bool {
        if !self.is_closed() || !self.bounds.contains(p) {
            return false;
        }
        let votes = INSIDE_DIRS.iter().filter(|&&d| self.winding_along(p, d) > 0).count();
        votes >= 2
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::ray::offset_origin;
    use crate::geometry::tessellate::{cuboid, icosphere, torus};
    use crate::sampling::Pcg32;

    fn build(data: MeshData) -> Mesh {
        Mesh::new(data, Vec3::ZERO).unwrap().0
    }

    fn random_dir(rng: &mut Pcg32) -> Vec3 {
        loop {
            let v = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 2.0 - 1.0;
            if v.length_squared() > 1e-4 && v.length_squared() <= 1.0 {
                return v.normalize();
            }
        }
    }

    /// Issue 12, item 3 (found by the long fuzz run): a finite vertex near f32::MAX made
    /// the BVH build panic (index out of bounds inside obvhs); it is an error naming the
    /// vertex.
    #[test]
    fn huge_finite_vertices_are_refused_not_a_bvh_panic() {
        let data = |x: f32| MeshData {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::new(x, 1.0, 0.0)],
            triangles: vec![[0, 1, 2]],
            normals: None,
            uvs: None,
        };
        let e = Mesh::new(data(3e38), Vec3::ZERO).unwrap_err().0;
        assert!(e.contains("vertex 3") && e.contains("coordinate bound"), "{e}");
        assert!(Mesh::new(data(1e6), Vec3::ZERO).is_ok());
    }

    #[test]
    fn generated_solids_are_closed_and_outward() {
        for data in [
            icosphere(1.0, 2),
            torus(2.0, 0.5, 24, 12),
            cuboid(Vec3::splat(-1.0), Vec3::ONE),
        ] {
            let (m, report) = Mesh::new(data, Vec3::ZERO).unwrap();
            assert!(m.is_closed(), "{:?}", m.topology_problem());
            assert_eq!(report, MeshReport::default());
        }
    }

    #[test]
    fn inward_winding_is_flipped_and_hits_report_outward_normals() {
        let mut data = icosphere(1.0, 1);
        for t in &mut data.triangles {
            t.swap(0, 1);
        }
        let (m, report) = Mesh::new(data, Vec3::ZERO).unwrap();
        assert!(report.flipped);
        let h = m.intersect(&Ray::new(Vec3::new(0.0, 0.0, 5.0), Vec3::NEG_Z), 0.0, f32::INFINITY);
        assert!(h.unwrap().n.z > 0.9);
    }

    #[test]
    fn open_and_misoriented_meshes_are_not_closed() {
        let mut open = cuboid(Vec3::ZERO, Vec3::ONE);
        open.triangles.pop();
        let m = build(open);
        assert!(!m.is_closed() && m.topology_problem().unwrap().contains("not closed"));
        assert!(!m.contains(Vec3::splat(0.5)));
        let mut twisted = cuboid(Vec3::ZERO, Vec3::ONE);
        twisted.triangles[0].swap(1, 2);
        let m = build(twisted);
        assert!(m.topology_problem().unwrap().contains("orientation"));
    }

    #[test]
    fn degenerate_triangles_are_dropped_and_bad_input_is_an_error() {
        let mut data = cuboid(Vec3::ZERO, Vec3::ONE);
        data.positions.push(Vec3::new(0.5, 0.0, 0.0));
        let mid = data.positions.len() as u32 - 1;
        // Collinear vertices and a repeated index: both zero area.
        data.triangles.push([0, mid, 1]);
        data.triangles.push([2, 2, 3]);
        let (m, report) = Mesh::new(data, Vec3::ZERO).unwrap();
        assert_eq!(report.dropped_degenerate, 2);
        assert!(m.is_closed());

        let mut bad = cuboid(Vec3::ZERO, Vec3::ONE);
        bad.triangles.push([0, 1, 99]);
        assert!(Mesh::new(bad, Vec3::ZERO).unwrap_err().0.contains("vertex 100"));
        let mut nan = cuboid(Vec3::ZERO, Vec3::ONE);
        nan.positions[3].y = f32::NAN;
        assert!(Mesh::new(nan, Vec3::ZERO).unwrap_err().0.contains("vertex 4"));
        let flat = MeshData {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::X * 2.0],
            triangles: vec![[0, 1, 2]],
            normals: None,
            uvs: None,
        };
        assert!(Mesh::new(flat, Vec3::ZERO).is_err());
    }

    /// Mesh hits equal a brute-force loop over its triangles (a torus: non-convex, so rays
    /// meet up to four surfaces).
    #[test]
    fn mesh_hit_equals_brute_force() {
        let m = build(torus(1.5, 0.6, 40, 16));
        let mut rng = Pcg32::new(4, 4);
        for _ in 0..2000 {
            let o = random_dir(&mut rng) * 4.0 * rng.next_f32();
            let d = random_dir(&mut rng);
            let rt = RayTri::new(o, d);
            let brute = (0..m.triangle_count())
                .filter_map(|i| {
                    let [a, b, c] = m.triangle(i);
                    rt.intersect(a, b, c, f32::INFINITY).map(|h| h.t)
                })
                .min_by(f32::total_cmp);
            let fast = m.intersect(&Ray::new(o, d), 0.0, f32::INFINITY).map(|h| h.t);
            assert_eq!(brute, fast);
        }
    }

    /// The inside test against the convex polyhedron's half-space test, at random points and
    /// at points 1e-4 inside and outside face centres.
    #[test]
    fn contains_matches_half_spaces_even_near_the_surface() {
        let m = build(icosphere(1.0, 2));
        let inside_all = |p: Vec3| {
            (0..m.triangle_count()).all(|i| {
                let [a, _, _] = m.triangle(i);
                (p - a).dot(m.geometric[i]) < 0.0
            })
        };
        let mut rng = Pcg32::new(8, 2);
        for _ in 0..3000 {
            let p = random_dir(&mut rng) * 1.2 * rng.next_f32().cbrt();
            assert_eq!(m.contains(p), inside_all(p), "{p}");
        }
        for i in 0..m.triangle_count() {
            let [a, b, c] = m.triangle(i);
            let centre = (a + b + c) / 3.0;
            let n = m.geometric[i];
            assert!(m.contains(centre - n * 1e-4), "face {i}");
            assert!(!m.contains(centre + n * 1e-4), "face {i}");
        }
    }

    #[test]
    fn contains_a_torus_tube_but_not_its_hole() {
        let (big, small) = (2.0, 0.5);
        let m = build(torus(big, small, 64, 32));
        // Inscribed polygons lie within minor * (1 - cos(pi / 32)) of the true tube, and the
        // ring of tubes within about the same: test points farther than 0.01 from the surface.
        let mut rng = Pcg32::new(2, 9);
        for _ in 0..3000 {
            let p = Vec3::new(
                rng.next_f32() * 6.0 - 3.0,
                rng.next_f32() * 6.0 - 3.0,
                rng.next_f32() * 2.0 - 1.0,
            );
            let q = Vec3::new(p.x.hypot(p.y) - big, 0.0, p.z).length() - small;
            if q.abs() > 0.01 {
                assert_eq!(m.contains(p), q < 0.0, "{p}");
            }
        }
        assert!(!m.contains(Vec3::ZERO));
    }

    /// Robust offsetting: a ray leaving the outside of a convex mesh (origin offset with
    /// [`offset_origin`]) from any point, including edges and vertices, at any angle down to
    /// grazing, hits nothing; one going inside from a face interior reaches the far side.
    #[test]
    fn rays_leaving_the_surface_do_not_rehit_it() {
        let m = build(icosphere(3.0, 2));
        let mut rng = Pcg32::new(6, 6);
        for k in 0..20_000 {
            let i = (rng.next_f32() * m.triangle_count() as f32) as usize % m.triangle_count();
            let [a, b, c] = m.triangle(i);
            let n = m.geometric[i];
            // Barycentrics: a third of the points on an edge, a sixth on a vertex.
            let (mut u, mut v) = (rng.next_f32(), rng.next_f32());
            if u + v > 1.0 {
                (u, v) = (1.0 - u, 1.0 - v);
            }
            match k % 6 {
                0 | 1 => v = 1.0 - u,
                2 => (u, v) = (0.0, 0.0),
                _ => {}
            }
            let p = a + (b - a) * u + (c - a) * v;
            let mut d = random_dir(&mut rng);
            if k % 3 == 0 {
                d = ((d - n * d.dot(n)).normalize() + n * 1e-4 * d.dot(n).signum()).normalize();
            }
            let o = offset_origin(p, n, d);
            let hit = m.intersect(&Ray::new(o, d), 0.0, f32::INFINITY);
            if d.dot(n) > 0.0 {
                assert!(hit.is_none(), "outward ray from {p} along {d} hit {hit:?}");
            } else if u > 0.05 && v > 0.05 && u + v < 0.95 {
                let h = hit.expect("an inward ray must find the exit");
                assert!(h.n.dot(d) > 0.0 && h.t > 1e-3, "{h:?}");
            }
        }
    }

    /// Watertightness of the whole mesh: rays from far away aimed at vertices and edge
    /// midpoints of a closed mesh always hit it, and rays from inside always find an exit.
    #[test]
    fn closed_mesh_does_not_leak() {
        let m = build(torus(1.5, 0.6, 30, 12));
        let mut rng = Pcg32::new(1, 3);
        for i in 0..m.triangle_count() {
            let [a, b, _] = m.triangle(i);
            for target in [a, (a + b) * 0.5] {
                // Within 17 degrees of the inward normal: the ray crosses every triangle at
                // the target instead of grazing a silhouette (where a near-miss is correct).
                let d = (-m.geometric[i] + random_dir(&mut rng) * 0.3).normalize();
                let o = target - d * 5.0;
                assert!(
                    m.intersect(&Ray::new(o, d), 0.0, f32::INFINITY).is_some(),
                    "leak at {target}"
                );
                let inside = target + (Vec3::new(target.x, target.y, 0.0).normalize() * 1.5 - target) * 0.1;
                let e = m.intersect(&Ray::new(inside, random_dir(&mut rng)), 0.0, f32::INFINITY);
                assert!(e.is_some_and(|h| h.t > 0.0));
            }
        }
    }

    /// Shading normals interpolate the file's corner normals: on an icosphere whose corner
    /// normals are the sphere's, the shading normal at a hit is closer to the true sphere
    /// normal than the facet's geometric normal, and on the same side.
    #[test]
    fn shading_normals_interpolate_corner_normals() {
        let mut data = icosphere(1.0, 1);
        data.normals = Some(
            data.triangles
                .iter()
                .map(|t| t.map(|i| data.positions[i as usize].normalize()))
                .collect(),
        );
        let m = build(data);
        let mut rng = Pcg32::new(5, 1);
        for _ in 0..200 {
            let d = random_dir(&mut rng);
            let h = m
                .intersect_detailed(&Ray::new(-d * 3.0, d), 0.0, f32::INFINITY)
                .unwrap();
            let truth = (-d * 3.0 + d * h.t).normalize();
            assert!(h.ns.dot(h.n) > 0.0);
            assert!(h.ns.dot(truth) >= h.n.dot(truth) - 1e-6, "{h:?}");
            assert_eq!(m.intersect(&Ray::new(-d * 3.0, d), 0.0, f32::INFINITY).unwrap().t, h.t);
        }
    }
}
