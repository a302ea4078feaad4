//! Stanford PLY import (ASCII and binary, via the `ply-rs-bw` crate) into the same triangle
//! soup as [`super::obj`], in file coordinates; the object transform is applied afterwards.
//!
//! Read: the `vertex` element's `x`, `y`, `z` (any scalar type) and, when every vertex has
//! them, `nx`, `ny`, `nz` as shading normals; the `face` element's `vertex_indices` (or
//! `vertex_index`) lists, polygons triangulated as fans. Texture coordinates, when every vertex
//! has them, are the vertex's `u v` (else `s t`, else `texture_u texture_v`), copied to each
//! triangle corner (a PLY vertex has one UV, so a seam is split into two vertices by the
//! exporter). Other elements and properties (colours, edges) are ignored. Faces with fewer than three vertices are
//! skipped. Errors, never panics: a file the crate cannot parse (truncated, corrupt header,
//! counts larger than the data), missing coordinates, non-finite coordinates (reported by
//! [`super::mesh::Mesh`]), negative or out-of-range indices. `ply-rs-bw` was chosen over the
//! unmaintained `ply-rs` it forks (last release 2020): it is maintained, forbids unsafe code,
//! is fuzzed in its CI, and survived this module's corruption test without a panic. Each
//! vertex is held as a small property map while loading, so very large scans cost some
//! hundred bytes per vertex for the duration of the load.

use std::io::BufReader;
use std::path::Path;

use glam::{Vec2, Vec3};
use ply_rs_bw::parser::Parser;
use ply_rs_bw::ply::{DefaultElement, Property};

use super::mesh::{MeshData, MeshError};

/// Reads a PLY file into a soup in file coordinates. Errors name what is wrong (the caller
/// adds the file name).
pub fn load_ply(path: &Path) -> Result<MeshData, MeshError> {
    let file = std::fs::File::open(path).map_err(|e| format!("cannot open: {e}"))?;
    let mut reader = BufReader::new(file);
    // The crate reports bad input as errors; the unwind guard turns any panic it might still
    // have on a hostile file into an error too, since scene loading must never abort.
    let parsed = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        Parser::<DefaultElement>::new().read_ply(&mut reader)
    }))
    .map_err(|_| "the PLY parser failed on this file".to_string())?;
    let ply = parsed.map_err(|e| format!("not a valid PLY file: {}", one_line(&e.to_string())))?;
    let vertices = ply.payload.get("vertex").ok_or("the file has no vertex element")?;
    let faces = ply.payload.get("face").map(Vec::as_slice).unwrap_or(&[]);
    Ok(from_elements(vertices, faces)?)
}

/// The first line of a parser message, trimmed: `ply-rs-bw` appends the offending text and
/// its parser's debug output on further lines (3 to 7 in all), which do not belong in an
/// error message; the first line says what is wrong and on which line.
fn one_line(message: &str) -> String {
    let first = message
        .lines()
        .map(str::trim)
        .find(|l| !l.is_empty())
        .unwrap_or("unknown error");
    let mut s: String = first.chars().take(200).collect();
    if s.len() < first.len() {
        s.push_str("...");
    }
    s
}

/// A scalar property as f32.
fn scalar(e: &DefaultElement, key: &str) -> Option<f32> {
    e.get(key).and_then(Property::to_f32_lossy)
}

/// Builds the soup from parsed `vertex` and `face` elements.
fn from_elements(vertices: &[DefaultElement], faces: &[DefaultElement]) -> Result<MeshData, String> {
    let mut positions = Vec::with_capacity(vertices.len());
    let mut vn = Vec::with_capacity(vertices.len());
    let mut has_normals = !vertices.is_empty();
    let mut vt = Vec::with_capacity(vertices.len());
    let mut has_uvs = !vertices.is_empty();
    for (i, v) in vertices.iter().enumerate() {
        let (Some(x), Some(y), Some(z)) = (scalar(v, "x"), scalar(v, "y"), scalar(v, "z")) else {
            return Err(format!("vertex {} has no numeric x, y and z", i + 1));
        };
        positions.push(Vec3::new(x, y, z));
        match (scalar(v, "nx"), scalar(v, "ny"), scalar(v, "nz")) {
            (Some(a), Some(b), Some(c)) if has_normals => vn.push(Vec3::new(a, b, c)),
            _ => has_normals = false,
        }
        if has_uvs {
            match texture_coordinate(v) {
                Some(uv) => vt.push(uv),
                None => has_uvs = false,
            }
        }
    }
    let nv = positions.len();
    let mut triangles = Vec::new();
    for (k, f) in faces.iter().enumerate() {
        let list = f
            .get("vertex_indices")
            .or_else(|| f.get("vertex_index"))
            .ok_or_else(|| format!("face {} has no vertex_indices list", k + 1))?;
        let idx = list
            .to_u32_list()
            .ok_or_else(|| format!("face {} has a negative or non-integer vertex index", k + 1))?;
        if let Some(&bad) = idx.iter().find(|&&i| i as usize >= nv) {
            return Err(format!(
                "face {} uses vertex {} but there are only {nv} vertices",
                k + 1,
                bad as u64 + 1
            ));
        }
        for j in 1..idx.len().saturating_sub(1) {
            triangles.push([idx[0], idx[j], idx[j + 1]]);
        }
    }
    if triangles.is_empty() {
        return Err("the file has no faces".into());
    }
    let normals = has_normals.then(|| {
        triangles
            .iter()
            .map(|t| {
                t.map(|i| vn[i as usize])
                    .map(|n| if n.is_finite() { n } else { Vec3::ZERO })
            })
            .collect()
    });
    let uvs = has_uvs.then(|| triangles.iter().map(|t| t.map(|i| vt[i as usize])).collect());
    Ok(MeshData {
        positions,
        triangles,
        normals,
        uvs,
    })
}

/// A vertex's texture coordinates under the names exporters use: `u v`, `s t`, `texture_u
/// texture_v`.
fn texture_coordinate(v: &DefaultElement) -> Option<Vec2> {
    [("u", "v"), ("s", "t"), ("texture_u", "texture_v")]
        .iter()
        .find_map(|(a, b)| Some(Vec2::new(scalar(v, a)?, scalar(v, b)?)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::mesh::Mesh;

    const QUADS: [[u32; 4]; 6] = [
        [0, 4, 6, 2],
        [1, 3, 7, 5],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 2, 3, 1],
        [4, 5, 7, 6],
    ];

    fn corner(i: u32) -> Vec3 {
        Vec3::new((i & 1) as f32, ((i >> 1) & 1) as f32, ((i >> 2) & 1) as f32)
    }

    /// The unit cube as ASCII PLY with normals (`nx ny nz` pointing away from its centre).
    fn ascii_cube() -> String {
        let mut s = String::from(
            "ply\nformat ascii 1.0\ncomment unit cube\nelement vertex 8\nproperty float x\nproperty float y\n\
             property float z\nproperty float nx\nproperty float ny\nproperty float nz\nproperty uchar red\n\
             element face 6\nproperty list uchar int vertex_indices\nend_header\n",
        );
        for i in 0..8 {
            let p = corner(i);
            let n = (p - 0.5).normalize();
            s += &format!("{} {} {} {} {} {} 200\n", p.x, p.y, p.z, n.x, n.y, n.z);
        }
        for q in QUADS {
            s += &format!("4 {} {} {} {}\n", q[0], q[1], q[2], q[3]);
        }
        s
    }

    /// The unit cube as binary little-endian PLY, double coordinates, uint indices.
    fn binary_cube() -> Vec<u8> {
        let mut b = b"ply\nformat binary_little_endian 1.0\nelement vertex 8\nproperty double x\n\
                      property double y\nproperty double z\nelement face 6\n\
                      property list uchar uint vertex_indices\nend_header\n"
            .to_vec();
        for i in 0..8 {
            let p = corner(i);
            for c in [p.x, p.y, p.z] {
                b.extend((c as f64).to_le_bytes());
            }
        }
        for q in QUADS {
            b.push(4);
            for i in q {
                b.extend(i.to_le_bytes());
            }
        }
        b
    }

    fn load_bytes(bytes: &[u8]) -> Result<MeshData, MeshError> {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.ply");
        std::fs::write(&path, bytes).unwrap();
        load_ply(&path)
    }

    #[test]
    fn reads_ascii_with_normals_and_binary_without() {
        let a = load_bytes(ascii_cube().as_bytes()).unwrap();
        assert_eq!((a.positions.len(), a.triangles.len()), (8, 12));
        let ns = a.normals.as_ref().unwrap();
        assert!((ns[0][0] - (corner(0) - 0.5).normalize()).length() < 1e-6);
        let b = load_bytes(&binary_cube()).unwrap();
        assert_eq!(b.positions, a.positions);
        assert_eq!(b.triangles, a.triangles);
        assert!(b.normals.is_none());
        // A closed, outward cube of volume 1.
        let (m, report) = Mesh::new(b, Vec3::ZERO).unwrap();
        assert!(m.is_closed() && !report.flipped);
        assert!(m.contains(Vec3::splat(0.5)) && !m.contains(Vec3::splat(1.5)));
    }

    /// `u v` and `s t` are read per vertex and copied to the corners; without them, none.
    #[test]
    fn reads_texture_coordinates_under_either_name() {
        for (a, b) in [("u", "v"), ("s", "t")] {
            let text = format!(
                "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
                 property float {a}\nproperty float {b}\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n\
                 0 0 0 0.1 0.2\n1 0 0 0.9 0.2\n0 1 0 0.1 0.8\n3 0 1 2\n"
            );
            let data = load_bytes(text.as_bytes()).unwrap();
            let uv = data.uvs.unwrap()[0];
            assert_eq!(uv, [Vec2::new(0.1, 0.2), Vec2::new(0.9, 0.2), Vec2::new(0.1, 0.8)]);
        }
        assert!(load_bytes(ascii_cube().as_bytes()).unwrap().uvs.is_none());
    }

    #[test]
    fn bad_files_give_clear_errors() {
        let e = load_ply(Path::new("/nonexistent/x.ply")).unwrap_err().0;
        assert!(e.contains("cannot open"), "{e}");
        let bad_index = ascii_cube().replace("4 0 4 6 2", "4 0 4 6 9");
        let e = load_bytes(bad_index.as_bytes()).unwrap_err().0;
        assert!(e.contains("face 1") && e.contains("vertex 10"), "{e}");
        let negative = ascii_cube().replace("4 0 4 6 2", "4 0 4 6 -2");
        assert!(load_bytes(negative.as_bytes()).unwrap_err().0.contains("negative"));
        let no_faces = ascii_cube().replace("element face 6", "element face 0");
        let cut = &no_faces[..no_faces.find("4 0 4").unwrap()];
        assert!(load_bytes(cut.as_bytes()).unwrap_err().0.contains("no faces"));
        let no_z = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n0 0\n";
        assert!(load_bytes(no_z.as_bytes())
            .unwrap_err()
            .0
            .contains("no numeric x, y and z"));
        let e = load_bytes(b"not a ply file\n").unwrap_err().0;
        assert!(e.contains("not a valid PLY"), "{e}");
        // The header promises more vertices than the data holds.
        let short = ascii_cube().replace("element vertex 8", "element vertex 4000000000");
        assert!(load_bytes(short.as_bytes()).is_err());
    }

    /// Issue 12, item 8: a parse error is one line (the crate's message spans 3 to 7 lines with
    /// the offending text and its parser's debug output). Smallest input: a bad number.
    #[test]
    fn parse_errors_are_one_line() {
        let bad = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\nzz\n";
        let e = load_bytes(bad.as_bytes()).unwrap_err().0;
        assert!(e.starts_with("not a valid PLY file: "), "{e}");
        assert!(!e.contains('\n') && !e.contains('\t'), "{e:?}");
        assert_eq!(one_line("first\n\tString: 'x'\n\tError: Debug"), "first");
    }

    /// Randomly corrupted PLY files, ASCII and binary (bytes replaced by PLY punctuation,
    /// header words and random bytes, files cut short), load or fail with an error, never
    /// panic; whatever loads also passes or fails mesh validation without panicking.
    #[test]
    fn corrupted_files_never_panic() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("fuzz.ply");
        let alphabet = b"0123456789 -+.eE\nplyformatelementpropertylistuchar\x00\xff\x7f";
        let mut rng = crate::sampling::Pcg32::new(31, 7);
        for base in [ascii_cube().into_bytes(), binary_cube()] {
            for k in 0..400 {
                let mut bytes = base.clone();
                for _ in 0..1 + k % 6 {
                    let i = rng.next_u32() as usize % bytes.len();
                    bytes[i] = if k % 2 == 0 {
                        alphabet[rng.next_u32() as usize % alphabet.len()]
                    } else {
                        rng.next_u32() as u8
                    };
                }
                if k % 4 == 0 {
                    bytes.truncate(rng.next_u32() as usize % bytes.len());
                }
                std::fs::write(&path, &bytes).unwrap();
                if let Ok(data) = load_ply(&path) {
                    let _ = Mesh::new(data, Vec3::ZERO);
                }
            }
        }
    }
}
