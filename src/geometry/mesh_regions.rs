//! Region queries of a mesh for the baked density cache: does a box hold any point of the
//! solid, and a hash of the mesh's object-space geometry for cache keys. World space unless
//! stated.
//!
//! A box holds part of a closed solid when a triangle crosses it or, failing that, when the
//! box lies wholly inside (then its centre is inside). Triangle-box overlap is the
//! separating-axis test of Akenine-Moller (2001, "Fast 3D Triangle-Box Overlap Testing"):
//! the three box axes, the triangle normal and the nine edge cross products; the support
//! radius is grown by a relative `1e-5` so that rounding can only keep a box, never drop one.

use glam::Vec3;
use xxhash_rust::xxh3::Xxh3;

use super::aabb::Aabb;
use super::mesh::{Mesh, MeshData};

/// Relative growth of the separating-axis support radius (conservative against rounding).
const SAT_SLACK: f32 = 1e-5;

/// True unless an axis separates the triangle `v` from the box `c +- h`.
fn triangle_overlaps_box(v: [Vec3; 3], c: Vec3, h: Vec3) -> bool {
    let v = v.map(|p| p - c);
    let e = [v[1] - v[0], v[2] - v[1], v[0] - v[2]];
    let separated = |axis: Vec3| {
        if axis.length_squared() == 0.0 {
            return false;
        }
        let p = v.map(|q| q.dot(axis));
        let r = h.dot(axis.abs()) * (1.0 + SAT_SLACK) + SAT_SLACK * p.iter().fold(0.0f32, |m, x| m.max(x.abs()));
        p[0].min(p[1]).min(p[2]) > r || p[0].max(p[1]).max(p[2]) < -r
    };
    if [Vec3::X, Vec3::Y, Vec3::Z].into_iter().any(separated) {
        return false;
    }
    if separated(e[0].cross(e[1])) {
        return false;
    }
    for a in [Vec3::X, Vec3::Y, Vec3::Z] {
        for f in e {
            if separated(a.cross(f)) {
                return false;
            }
        }
    }
    true
}

impl Mesh {
    /// Conservative overlap of the solid (closed mesh) or the surface (open mesh) with the
    /// world-space box `b`: false only when no point of it lies in the box.
    pub fn overlaps_box(&self, b: &Aabb) -> bool {
        let mb = self.bounds();
        if b.min.cmpgt(mb.max).any() || b.max.cmplt(mb.min).any() {
            return false;
        }
        let (c, h) = ((b.min + b.max) * 0.5, (b.max - b.min) * 0.5);
        let crosses = (0..self.triangle_count()).any(|i| {
            let t = self.triangle(i);
            let (lo, hi) = (t[0].min(t[1]).min(t[2]), t[0].max(t[1]).max(t[2]));
            !(lo.cmpgt(b.max).any() || hi.cmplt(b.min).any()) && triangle_overlaps_box(t, c, h)
        });
        crosses || self.contains(c)
    }

    /// A 64-bit key of the geometry in object space, for cache keys: the one given with
    /// [`Mesh::set_object_key`] (the scene builder hashes the file's vertices with the rotation
    /// and scale, so only `translate` may change without a rebake), else a hash of the
    /// vertices relative to [`Mesh::origin`] in triangle order.
    pub fn object_space_hash(&self) -> u64 {
        if let Some(k) = self.object_key() {
            return k;
        }
        let o = self.origin();
        let positions: Vec<Vec3> = (0..self.triangle_count())
            .flat_map(|i| self.triangle(i))
            .map(|p| p - o)
            .collect();
        let triangles: Vec<[u32; 3]> = (0..self.triangle_count() as u32)
            .map(|i| [3 * i, 3 * i + 1, 3 * i + 2])
            .collect();
        hash_mesh_data(
            &MeshData {
                positions,
                triangles,
                normals: None,
                uvs: None,
            },
            &[],
        )
    }
}

/// A hash of a soup's positions and triangles (bit patterns) and of `extra` numbers (such as
/// a transform's rotation and scale).
pub fn hash_mesh_data(data: &MeshData, extra: &[f32]) -> u64 {
    let mut hasher = Xxh3::new();
    for p in &data.positions {
        for x in p.to_array() {
            hasher.update(&x.to_bits().to_le_bytes());
        }
    }
    for t in &data.triangles {
        for i in t {
            hasher.update(&i.to_le_bytes());
        }
    }
    for x in extra {
        hasher.update(&x.to_bits().to_le_bytes());
    }
    hasher.digest()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::tessellate::{icosphere, torus};

    fn build(data: MeshData, origin: Vec3) -> Mesh {
        Mesh::new(data, origin).unwrap().0
    }

    fn cube(c: Vec3, h: f32) -> Aabb {
        Aabb::new(c - Vec3::splat(h), c + Vec3::splat(h))
    }

    #[test]
    fn boxes_inside_across_and_outside_the_solid() {
        let ring = build(torus(2.0, 0.5, 48, 24), Vec3::ZERO);
        // Wholly inside the tube, across its surface, in the hole, beyond the rim.
        assert!(ring.overlaps_box(&cube(Vec3::new(2.0, 0.0, 0.0), 0.1)));
        assert!(ring.overlaps_box(&cube(Vec3::new(2.5, 0.0, 0.0), 0.1)));
        assert!(!ring.overlaps_box(&cube(Vec3::ZERO, 1.0)));
        assert!(!ring.overlaps_box(&cube(Vec3::new(2.0, 0.0, 0.8), 0.2)));
        assert!(!ring.overlaps_box(&cube(Vec3::new(9.0, 0.0, 0.0), 1.0)));
        // A box enclosing the whole solid.
        assert!(ring.overlaps_box(&cube(Vec3::ZERO, 5.0)));
    }

    /// Against the exact answer for a sphere: a box overlaps the (inscribed) icosphere only if
    /// it overlaps the sphere, and every box that holds a point well inside the icosphere
    /// (its inradius) overlaps.
    #[test]
    fn overlap_is_conservative_against_the_sphere() {
        let m = build(icosphere(1.0, 3), Vec3::ZERO);
        let inradius = 0.995;
        let mut rng = crate::sampling::Pcg32::new(3, 3);
        for _ in 0..2000 {
            let c = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 3.0 - 1.5;
            let b = cube(c, 0.05 + 0.2 * rng.next_f32());
            let closest = Vec3::ZERO.clamp(b.min, b.max).length();
            let got = m.overlaps_box(&b);
            if closest < inradius {
                assert!(got, "{b:?}");
            }
            if closest > 1.0 {
                assert!(!got, "{b:?}");
            }
        }
    }

    #[test]
    fn key_is_the_given_one_or_a_hash_of_the_object_space_geometry() {
        let a = build(torus(2.0, 0.5, 16, 8), Vec3::ZERO);
        let mut b = build(torus(2.0, 0.5, 16, 8), Vec3::ZERO);
        let c = build(torus(2.0, 0.5, 16, 9), Vec3::ZERO);
        assert_eq!(a.object_space_hash(), b.object_space_hash());
        assert_ne!(a.object_space_hash(), c.object_space_hash());
        b.set_object_key(7);
        assert_eq!(b.object_space_hash(), 7);
        let d = torus(2.0, 0.5, 16, 8);
        assert_ne!(hash_mesh_data(&d, &[1.0]), hash_mesh_data(&d, &[2.0]));
    }

    /// The baked cache allocates bricks only where the bunny is: far fewer than its bounding
    /// box holds, and every lookup inside the bunny reads stored values (a linear field is
    /// reproduced exactly by trilinear interpolation, so any lookup touching a background
    /// brick would show).
    #[test]
    fn cache_bricks_follow_the_bunny() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("volumes/bunny.obj");
        let data = crate::geometry::obj::load_obj(&path).unwrap();
        let m = build(data, Vec3::ZERO);
        let b = m.bounds();
        let h = b.extent().max_element() / 96.0;
        let f = |p: Vec3| 1.0 + 0.1 * p.x + 0.05 * p.y;
        let (grid, stats) =
            crate::field::grid::bake::bake::<f32>(&b, h, 0.0, f, |bx| m.overlaps_box(bx), None).unwrap();
        let needed = stats.allocated_bricks + stats.tile_bricks;
        assert!(
            needed * 2 < stats.table_bricks,
            "{needed} of {} bricks",
            stats.table_bricks
        );
        let mut rng = crate::sampling::Pcg32::new(4, 1);
        let mut checked = 0;
        while checked < 2000 {
            let p = b.min + Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * b.extent();
            if m.contains(p) {
                assert!((grid.sample(p) - f(p)).abs() < 1e-4, "{p}");
                checked += 1;
            }
        }
    }
}
