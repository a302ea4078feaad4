//! Closed, outward-wound triangle meshes of simple solids: an icosphere, a torus, a box.
//! Object space, scene units. Used by tests, benchmarks and the `tools/` OBJ generators.
//!
//! Every vertex lies exactly on the analytic surface (up to f32 rounding), so the mesh is the
//! inscribed polyhedron: its largest distance from the surface shrinks by about 4x per
//! icosphere subdivision and quadratically with the torus segment counts.

use std::collections::HashMap;

use glam::Vec3;

use super::mesh::MeshData;

/// An icosphere of `radius` around the origin: an icosahedron subdivided `level` times (each
/// level splits every triangle into four), vertices projected onto the sphere.
/// `20 * 4^level` triangles.
pub fn icosphere(radius: f32, level: u32) -> MeshData {
    let phi = (1.0 + 5f32.sqrt()) / 2.0;
    let mut p: Vec<Vec3> = [
        (-1.0, phi, 0.0),
        (1.0, phi, 0.0),
        (-1.0, -phi, 0.0),
        (1.0, -phi, 0.0),
        (0.0, -1.0, phi),
        (0.0, 1.0, phi),
        (0.0, -1.0, -phi),
        (0.0, 1.0, -phi),
        (phi, 0.0, -1.0),
        (phi, 0.0, 1.0),
        (-phi, 0.0, -1.0),
        (-phi, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| Vec3::new(x, y, z).normalize())
    .collect();
    let mut t: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..level {
        let mut mid: HashMap<(u32, u32), u32> = HashMap::new();
        let mut midpoint = |a: u32, b: u32, p: &mut Vec<Vec3>| {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                p.push((p[a as usize] + p[b as usize]).normalize());
                p.len() as u32 - 1
            })
        };
        let mut next = Vec::with_capacity(t.len() * 4);
        for &[a, b, c] in &t {
            let ab = midpoint(a, b, &mut p);
            let bc = midpoint(b, c, &mut p);
            let ca = midpoint(c, a, &mut p);
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        t = next;
    }
    MeshData {
        positions: p.into_iter().map(|v| v * radius).collect(),
        triangles: t,
        normals: None,
        uvs: None,
    }
}

/// A torus around the z axis: tube centre circle of radius `major` in the z = 0 plane, tube
/// radius `minor`; `n_major` segments around z, `n_minor` around the tube. Vertices of ring
/// `i` lie in the half-plane at angle `2 pi i / n_major` from +x.
pub fn torus(major: f32, minor: f32, n_major: u32, n_minor: u32) -> MeshData {
    let (nu, nv) = (n_major.max(3), n_minor.max(3));
    let tau = std::f32::consts::TAU;
    let mut positions = Vec::with_capacity((nu * nv) as usize);
    for i in 0..nu {
        let (su, cu) = (tau * i as f32 / nu as f32).sin_cos();
        for j in 0..nv {
            let (sv, cv) = (tau * j as f32 / nv as f32).sin_cos();
            let r = major + minor * cv;
            positions.push(Vec3::new(r * cu, r * su, minor * sv));
        }
    }
    let id = |i: u32, j: u32| (i % nu) * nv + (j % nv);
    let mut triangles = Vec::with_capacity((2 * nu * nv) as usize);
    for i in 0..nu {
        for j in 0..nv {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            triangles.push([a, b, c]);
            triangles.push([a, c, d]);
        }
    }
    MeshData {
        positions,
        triangles,
        normals: None,
        uvs: None,
    }
}

/// The box `[min, max]`, two triangles per face.
pub fn cuboid(min: Vec3, max: Vec3) -> MeshData {
    let c = |i: u32| {
        Vec3::new(
            if i & 1 == 0 { min.x } else { max.x },
            if i & 2 == 0 { min.y } else { max.y },
            if i & 4 == 0 { min.z } else { max.z },
        )
    };
    let positions = (0..8).map(c).collect();
    // Quads wound counter-clockwise seen from outside.
    let quads = [
        [0, 4, 6, 2], // -x
        [1, 3, 7, 5], // +x
        [0, 1, 5, 4], // -y
        [2, 6, 7, 3], // +y
        [0, 2, 3, 1], // -z
        [4, 5, 7, 6], // +z
    ];
    let triangles = quads.iter().flat_map(|&[a, b, c, d]| [[a, b, c], [a, c, d]]).collect();
    MeshData {
        positions,
        triangles,
        normals: None,
        uvs: None,
    }
}

/// The mesh as Wavefront OBJ text (1-based indices), for tools and test fixtures.
pub fn to_obj(mesh: &MeshData, comment: &str) -> String {
    let mut s = String::new();
    for line in comment.lines() {
        s.push_str(&format!("# {line}\n"));
    }
    for p in &mesh.positions {
        s.push_str(&format!("v {} {} {}\n", p.x, p.y, p.z));
    }
    for t in &mesh.triangles {
        s.push_str(&format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1));
    }
    s
}
