//! Topology checks of a triangle soup: closedness, consistent orientation, signed volume.
//! Indices are 0-based in code and reported 1-based, as OBJ files number vertices.

use std::collections::HashMap;

use glam::Vec3;

/// `None` when every undirected edge is used exactly once in each direction; otherwise a
/// description of the first offending edge (1-based vertex numbers, as in OBJ files).
pub(super) fn topology_problem(tris: &[[u32; 3]]) -> Option<String> {
    let mut directed: HashMap<(u32, u32), u32> = HashMap::with_capacity(tris.len() * 3);
    for t in tris {
        for k in 0..3 {
            *directed.entry((t[k], t[(k + 1) % 3])).or_default() += 1;
        }
    }
    let mut edges: Vec<(&(u32, u32), &u32)> = directed.iter().collect();
    edges.sort_unstable();
    for (&(a, b), &n) in edges {
        let back = directed.get(&(b, a)).copied().unwrap_or(0);
        let shared = n + back;
        if shared != 2 {
            return Some(format!(
                "edge between vertices {} and {} is shared by {shared} triangle(s), not 2 (the mesh is not closed)",
                a as u64 + 1,
                b as u64 + 1
            ));
        }
        if n != 1 {
            return Some(format!(
                "edge between vertices {} and {} is used twice in the same direction (inconsistent triangle orientation)",
                a as u64 + 1,
                b as u64 + 1
            ));
        }
    }
    None
}

/// Signed volume by the divergence theorem: positive for outward winding.
pub(super) fn signed_volume(p: &[Vec3], tris: &[[u32; 3]]) -> f64 {
    tris.iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| p[i as usize].as_dvec3());
            a.dot(b.cross(c)) / 6.0
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::tessellate::{cuboid, icosphere, torus};

    #[test]
    fn closed_solids_pass_and_their_volume_is_positive() {
        let b = cuboid(Vec3::ZERO, Vec3::new(2.0, 3.0, 4.0));
        assert!(topology_problem(&b.triangles).is_none());
        assert!((signed_volume(&b.positions, &b.triangles) - 24.0).abs() < 1e-9);
        let t = torus(2.0, 0.5, 16, 8);
        assert!(topology_problem(&t.triangles).is_none() && signed_volume(&t.positions, &t.triangles) > 0.0);
        let mut s = icosphere(1.0, 1);
        for tri in &mut s.triangles {
            tri.swap(1, 2);
        }
        assert!(topology_problem(&s.triangles).is_none() && signed_volume(&s.positions, &s.triangles) < 0.0);
    }

    #[test]
    fn open_and_non_manifold_edges_are_reported() {
        // Two boxes touching along one edge, (1,1,0)-(1,1,1): vertices 3 and 7 of the first,
        // 0 and 4 of the second. Four triangles then use that edge.
        let a = cuboid(Vec3::ZERO, Vec3::ONE);
        let b = cuboid(Vec3::new(1.0, 1.0, 0.0), Vec3::new(2.0, 2.0, 1.0));
        let base = a.positions.len() as u32;
        let remap = |i: u32| match i {
            0 => 3,
            4 => 7,
            i => base + i,
        };
        let mut tris = a.triangles.clone();
        tris.extend(b.triangles.iter().map(|t| t.map(remap)));
        let problem = topology_problem(&tris).unwrap();
        assert!(
            problem.contains("shared by 4") && problem.contains("4 and 8"),
            "{problem}"
        );
        let mut open = a.triangles.clone();
        open.pop();
        assert!(topology_problem(&open).unwrap().contains("shared by 1"));
    }
}
