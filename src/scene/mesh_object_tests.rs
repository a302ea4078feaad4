//! Tests of the mesh object's build ([`super`]): paths relative to the scene file, the
//! transform, malformed and corrupted files, closedness, shading normals, PLY beside OBJ,
//! degenerate triangles, bounds on coordinates, and the example mesh scenes.

use crate::geometry::tessellate::{cuboid, to_obj};
use crate::geometry::Shape;
use crate::scene::error::SceneError;
use crate::scene::{load_scene, parse_scene, LoadedScene};
use glam::Vec3;
use std::path::Path;

fn scene(obj_line: &str, material: &str) -> String {
    format!(
        "[camera]\nposition = [0, 0, 10]\n\n[materials.wax]\ntype = \"translucent\"\nsigma_a = [1, 1, 1]\nsigma_s = [1, 1, 1]\n\n\
         [materials.white]\ntype = \"diffuse\"\nalbedo = [0.8, 0.8, 0.8]\n\n[[objects]]\ntype = \"mesh\"\n{obj_line}\nmaterial = \"{material}\"\n"
    )
}

fn write(dir: &Path, name: &str, text: &str) {
    std::fs::write(dir.join(name), text).unwrap();
}

/// Parses the scene as if it were the file `s.toml` in `dir`.
fn parse_in(dir: &Path, src: &str) -> Result<LoadedScene, SceneError> {
    parse_scene(&dir.join("s.toml").display().to_string(), src)
}

fn error(dir: &Path, obj_line: &str, material: &str) -> String {
    match parse_in(dir, &scene(obj_line, material)) {
        Ok(_) => panic!("expected an error for {obj_line}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn loads_relative_to_the_scene_file_with_transform() {
    let dir = tempfile::tempdir().unwrap();
    let sub = dir.path().join("models");
    std::fs::create_dir(&sub).unwrap();
    write(
        &sub,
        "box.obj",
        &to_obj(&cuboid(Vec3::splat(-0.5), Vec3::splat(0.5)), "unit box"),
    );
    let line = "path = \"models/box.obj\"\ntranslate = [1, 2, 3]\nrotate = [0, 0, 90]\nscale = [2, 1, 1]";
    std::fs::write(dir.path().join("s.toml"), scene(line, "wax")).unwrap();
    let loaded = load_scene(&dir.path().join("s.toml")).unwrap();
    let shape = &loaded.scene.objects[0].shape;
    let Shape::Mesh(m) = shape else { panic!("not a mesh") };
    // x scaled to [-1, 1], then rotated onto y, then moved.
    let b = m.bounds();
    assert!((b.min - Vec3::new(0.5, 1.0, 2.5)).length() < 1e-5, "{b:?}");
    assert!((b.max - Vec3::new(1.5, 3.0, 3.5)).length() < 1e-5, "{b:?}");
    assert_eq!(shape.object_origin(), Vec3::new(1.0, 2.0, 3.0));
    assert!(shape.contains(Vec3::new(1.0, 2.0, 3.0)) && shape.is_closed());
    // The cache key ignores the placement (the fields follow it), translation and rotation.
    let key = |line: &str| {
        parse_in(dir.path(), &scene(line, "wax")).unwrap().scene.objects[0]
            .shape
            .key_params()
    };
    let at = |t: &str, r: &str| key(&format!("path = \"models/box.obj\"\ntranslate = {t}\nrotate = {r}"));
    assert_eq!(at("[0, 0, 0]", "[0, 0, 10]"), at("[5, 1, 2]", "[0, 0, 10]"));
    assert_eq!(at("[0, 0, 0]", "[0, 0, 10]"), at("[0, 0, 0]", "[0, 0, 20]"));
    // A uniform scale is one number.
    let line = "path = \"models/box.obj\"\nscale = 3";
    assert!(parse_in(dir.path(), &scene(line, "wax")).is_ok());
    // A mirroring scale reverses the winding; the mesh is flipped back to outward normals.
    let line = "path = \"models/box.obj\"\nscale = [-1, 1, 1]";
    let loaded = parse_in(dir.path(), &scene(line, "wax")).unwrap();
    let shape = &loaded.scene.objects[0].shape;
    let ray = crate::geometry::Ray::new(Vec3::new(0.0, 0.0, 5.0), Vec3::NEG_Z);
    assert!(shape.intersect(&ray, 0.0, f32::INFINITY).unwrap().n.z > 0.99);
    assert!(shape.contains(Vec3::ZERO));
}

#[test]
fn malformed_files_give_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path();
    let e = error(p, "path = \"missing.obj\"", "wax");
    assert!(
        e.contains("objects[0].path") && e.contains("missing.obj") && e.contains("cannot open"),
        "{e}"
    );
    write(p, "bad_index.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n");
    let e = error(p, "path = \"bad_index.obj\"", "white");
    assert!(e.contains("bad_index.obj") && e.contains("out of bounds"), "{e}");
    write(p, "nan.obj", "v 0 0 0\nv NaN 0 0\nv 0 1 0\nf 1 2 3\n");
    let e = error(p, "path = \"nan.obj\"", "white");
    assert!(
        e.contains("nan.obj") && e.contains("vertex 2") && e.contains("non-finite"),
        "{e}"
    );
    write(p, "flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n");
    let e = error(p, "path = \"flat.obj\"", "white");
    assert!(e.contains("non-zero area"), "{e}");
    write(p, "empty.obj", "# nothing\n");
    let e = error(p, "path = \"empty.obj\"", "white");
    assert!(e.contains("no faces"), "{e}");
    write(p, "garbage.obj", "v 0 0\nf a b c\n\u{0}\u{1}");
    let _ = error(p, "path = \"garbage.obj\"", "white");
    let e = error(p, "path = \"\"", "white");
    assert!(e.contains("must name an OBJ file"), "{e}");
    let e = error(p, "path = \"flat.obj\"\nscale = [1, 0, 1]", "white");
    assert!(e.contains("objects[0].scale") && e.contains("non-zero"), "{e}");
}

#[test]
fn open_mesh_is_refused_as_translucent_but_allowed_as_opaque() {
    let dir = tempfile::tempdir().unwrap();
    let mut open = cuboid(Vec3::ZERO, Vec3::ONE);
    open.triangles.pop();
    write(dir.path(), "open.obj", &to_obj(&open, "box missing a triangle"));
    let e = error(dir.path(), "path = \"open.obj\"", "wax");
    assert!(
        e.contains("open.obj") && e.contains("must be closed") && e.contains("shared by 1"),
        "{e}"
    );
    assert!(parse_in(dir.path(), &scene("path = \"open.obj\"", "white")).is_ok());
}

/// The `smooth` key: absent keeps the file's `vn` (else flat), `true` computes vertex
/// normals for a file without them, `false` shades flat even with them. The geometry, and
/// so the geometric normal and the hit distance, never changes.
#[test]
fn smooth_key_chooses_the_shading_normals() {
    let dir = tempfile::tempdir().unwrap();
    let data = crate::geometry::tessellate::icosphere(1.0, 2);
    write(dir.path(), "plain.obj", &to_obj(&data, "icosphere without normals"));
    let mut with_vn = String::new();
    for p in &data.positions {
        with_vn.push_str(&format!("v {} {} {}\nvn {} {} {}\n", p.x, p.y, p.z, p.x, p.y, p.z));
    }
    for t in &data.triangles {
        let [a, b, c] = t.map(|i| i + 1);
        with_vn.push_str(&format!("f {a}//{a} {b}//{b} {c}//{c}\n"));
    }
    write(dir.path(), "vn.obj", &with_vn);
    let ray = crate::geometry::Ray::new(Vec3::new(0.3, 0.2, 5.0), Vec3::NEG_Z);
    let hit = |line: &str| {
        let loaded = parse_in(dir.path(), &scene(line, "wax")).unwrap_or_else(|e| panic!("{e}"));
        loaded.scene.objects[0]
            .shape
            .intersect(&ray, 0.0, f32::INFINITY)
            .unwrap()
    };
    let flat = hit("path = \"plain.obj\"");
    assert_eq!(flat.ns, flat.n);
    let computed = hit("path = \"plain.obj\"\nsmooth = true");
    let from_file = hit("path = \"vn.obj\"");
    let forced_flat = hit("path = \"vn.obj\"\nsmooth = false");
    let truth = ray.at(flat.t).normalize();
    for h in [computed, from_file, forced_flat] {
        assert_eq!((h.t, h.n), (flat.t, flat.n));
    }
    assert_eq!(forced_flat.ns, forced_flat.n);
    assert!(computed.ns.angle_between(truth) < 0.5 * flat.n.angle_between(truth));
    assert!(from_file.ns.angle_between(truth) < 0.5 * flat.n.angle_between(truth));
    assert_eq!(hit("path = \"vn.obj\"\nsmooth = true").ns, from_file.ns);
}

/// A `.ply` path is read as PLY (here a binary cube written by hand), with the same
/// transform, closedness check and errors as OBJ.
#[test]
fn ply_models_load_like_obj() {
    let dir = tempfile::tempdir().unwrap();
    let box_data = cuboid(Vec3::splat(-0.5), Vec3::splat(0.5));
    let mut b = format!(
        "ply\nformat binary_little_endian 1.0\nelement vertex {}\nproperty float x\nproperty float y\n\
         property float z\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n",
        box_data.positions.len(),
        box_data.triangles.len()
    )
    .into_bytes();
    for p in &box_data.positions {
        for c in p.to_array() {
            b.extend(c.to_le_bytes());
        }
    }
    for t in &box_data.triangles {
        b.push(3);
        for i in t {
            b.extend((*i as i32).to_le_bytes());
        }
    }
    std::fs::write(dir.path().join("box.PLY"), &b).unwrap();
    let loaded = parse_in(dir.path(), &scene("path = \"box.PLY\"\nscale = [2, 1, 1]", "wax")).unwrap();
    let shape = &loaded.scene.objects[0].shape;
    assert!(shape.is_closed() && shape.contains(Vec3::new(0.9, 0.0, 0.0)));
    assert!((shape.bounds().unwrap().max - Vec3::new(1.0, 0.5, 0.5)).length() < 1e-6);
    b.truncate(b.len() - 5);
    std::fs::write(dir.path().join("cut.ply"), &b).unwrap();
    let e = error(dir.path(), "path = \"cut.ply\"", "wax");
    assert!(
        e.contains("objects[0].path") && e.contains("cut.ply") && e.contains("PLY"),
        "{e}"
    );
}

#[test]
fn zero_area_triangles_are_dropped() {
    let dir = tempfile::tempdir().unwrap();
    let mut data = cuboid(Vec3::ZERO, Vec3::ONE);
    data.triangles.push([0, 0, 1]);
    write(
        dir.path(),
        "sliver.obj",
        &to_obj(&data, "box plus a degenerate triangle"),
    );
    let loaded = parse_in(dir.path(), &scene("path = \"sliver.obj\"", "wax")).unwrap();
    let Shape::Mesh(m) = &loaded.scene.objects[0].shape else {
        panic!()
    };
    assert_eq!(m.triangle_count(), 12);
}

/// The example scenes of `volumes/` load, and every translucent mesh in them is closed.
#[test]
fn example_mesh_scenes_load() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("volumes");
    for name in ["bunny.toml", "torus.toml", "leaf.toml", "two_objects.toml"] {
        let loaded = load_scene(&dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e:#}"));
        let meshes = loaded
            .scene
            .objects
            .iter()
            .filter(|o| matches!(o.shape, Shape::Mesh(_)));
        for o in meshes {
            if loaded.scene.materials[o.material].translucent().is_some() {
                assert!(o.shape.is_closed(), "{name}");
            }
        }
    }
}

/// Randomly corrupted OBJ files (bytes replaced by OBJ punctuation, digits and garbage,
/// lines cut) load or fail with an error, never panic.
#[test]
fn corrupted_files_never_panic() {
    let dir = tempfile::tempdir().unwrap();
    let base = to_obj(&cuboid(Vec3::ZERO, Vec3::ONE), "box").into_bytes();
    let alphabet = b"0123456789 -+.eE/\nfvn#\x00\xff";
    let mut rng = crate::sampling::Pcg32::new(77, 1);
    for k in 0..300 {
        let mut bytes = base.clone();
        for _ in 0..1 + k % 8 {
            let i = rng.next_u32() as usize % bytes.len();
            bytes[i] = alphabet[rng.next_u32() as usize % alphabet.len()];
        }
        if k % 5 == 0 {
            bytes.truncate(rng.next_u32() as usize % bytes.len());
        }
        std::fs::write(dir.path().join("fuzz.obj"), &bytes).unwrap();
        for material in ["wax", "white"] {
            let _ = parse_in(dir.path(), &scene("path = \"fuzz.obj\"", material));
        }
    }
}

/// Issue 12, item 3: a vertex or a translation near f32::MAX panicked in the BVH build;
/// both are refused by the coordinate bound, naming the key.
#[test]
fn huge_vertices_and_translations_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "huge.obj", "v 0 0 0\nv 1 0 0\nv 3e38 1 0\nf 1 2 3\n");
    let e = error(dir.path(), "path = \"huge.obj\"", "white");
    assert!(e.contains("objects[0].path") && e.contains("coordinate bound"), "{e}");
    write(dir.path(), "tri.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    let e = error(dir.path(), "path = \"tri.obj\"\ntranslate = [3e38, 0, 0]", "white");
    assert!(
        e.contains("objects[0].translate") && e.contains("coordinate bound"),
        "{e}"
    );
    let e = error(dir.path(), "path = \"tri.obj\"\nscale = 1e30", "white");
    assert!(e.contains("objects[0].scale"), "{e}");
}
