//! Issue 27's tests of texture fields through the scene file: a checkerboard on an OBJ box's
//! face and on a sphere (lat-long) reads the right texels (sRGB decoded by the standard
//! formula), no seam on a UV-sphere mesh, an edited image re-bakes its cache, bad images and
//! meshes without UVs are clear errors naming the key, and the baked cache agrees with direct
//! evaluation within the colour cache's stated bound.

use std::f32::consts::PI;
use std::path::Path;

use glam::Vec3;

use crate::field::ColourField;
use crate::prepare::{prepare_fields, CacheMode, PrepareOptions};
use crate::scene::{parse_scene, LoadedScene};

/// Writes a `w x h` 8-bit RGB PNG, `texel(column, row from the top)`.
pub(crate) fn write_png(path: &Path, w: u32, h: u32, texel: impl Fn(u32, u32) -> [u8; 3]) {
    let mut data = Vec::new();
    for j in 0..h {
        for i in 0..w {
            data.extend(texel(i, j));
        }
    }
    let file = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    let mut enc = png::Encoder::new(file, w, h);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    enc.write_header().unwrap().write_image_data(&data).unwrap();
}

/// The standard sRGB decoding, written out here independently of the library's.
fn srgb(c: u8) -> f32 {
    let c = c as f64 / 255.0;
    (if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }) as f32
}

fn scene_with(object: &str, colour: &str) -> String {
    format!(
        "[camera]\nposition = [0, 0, 10]\n\n[materials.wax]\ntype = \"translucent\"\nsigma_a = [1, 1, 1]\n\
         sigma_s = [1, 1, 1]\ncolour = {colour}\n\n[[objects]]\n{object}\nmaterial = \"wax\"\n"
    )
}

fn parse_in(dir: &Path, src: &str) -> Result<LoadedScene, String> {
    parse_scene(&dir.join("s.toml").display().to_string(), src).map_err(|e| e.to_string())
}

const SPHERE: &str = "type = \"sphere\"\nradius = 1";

/// A box [0, 1] x [0, 1] x [-0.2, 0] whose top face (z = 0) has UVs (x, y); the other faces
/// read one UV.
const BOX_OBJ: &str = "v 0 0 -0.2\nv 1 0 -0.2\nv 1 1 -0.2\nv 0 1 -0.2\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n\
    vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 0.5 0.5\n\
    f 5/1 6/2 7/3 8/4\nf 1/5 4/5 3/5 2/5\nf 1/5 2/5 6/5 5/5\nf 4/5 8/5 7/5 3/5\nf 1/5 5/5 8/5 4/5\nf 2/5 3/5 7/5 6/5\n";

/// The checker's texel at column `i`, row `j` from the top: red alternates 0 and 200, green
/// and blue count the column and row (so a misplaced texel is seen).
fn checker(i: u32, j: u32) -> [u8; 3] {
    [if (i + j) % 2 == 0 { 0 } else { 200 }, (i * 30) as u8, (j * 60) as u8]
}

fn close(a: Vec3, b: Vec3, tol: f32) -> bool {
    (a - b).abs().max_element() <= tol
}

#[test]
fn checkerboard_on_an_obj_face_reads_its_texels_srgb_decoded() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("box.obj"), BOX_OBJ).unwrap();
    write_png(&dir.path().join("checker.png"), 4, 4, checker);
    let src = scene_with(
        "type = \"mesh\"\npath = \"box.obj\"",
        "{ type = \"texture\", path = \"checker.png\" }",
    );
    let loaded = parse_in(dir.path(), &src).unwrap();
    let colour = loaded.scene.objects()[0].medium().unwrap().colour();
    assert!(matches!(colour, ColourField::Texture(_)));
    for row in 0..4 {
        for col in 0..4 {
            // Texel centres in UV, v up: file row `row` is v = (3 - row + 0.5) / 4.
            let (u, v) = ((col as f32 + 0.5) / 4.0, (3.5 - row as f32) / 4.0);
            let got = colour.eval(Vec3::new(u, v, -0.01));
            let want = Vec3::from(checker(col, row).map(srgb));
            assert!(close(got, want, 1e-5), "texel ({col}, {row}): {got} vs {want}");
        }
    }
    // `encoding = "linear"` reads the stored values.
    let src = scene_with(
        "type = \"mesh\"\npath = \"box.obj\"",
        "{ type = \"texture\", path = \"checker.png\", encoding = \"linear\" }",
    );
    let loaded = parse_in(dir.path(), &src).unwrap();
    let got = loaded.scene.objects()[0]
        .medium()
        .unwrap()
        .colour()
        .eval(Vec3::new(0.375, 0.875, -0.01));
    assert!(close(got, Vec3::new(200.0, 30.0, 0.0) / 255.0, 1e-6), "{got}");
}

#[test]
fn checkerboard_on_a_sphere_reads_lat_long_texels() {
    let dir = tempfile::tempdir().unwrap();
    write_png(&dir.path().join("checker.png"), 8, 4, checker);
    let src = scene_with(SPHERE, "{ type = \"texture\", path = \"checker.png\" }");
    let loaded = parse_in(dir.path(), &src).unwrap();
    let colour = loaded.scene.objects()[0].medium().unwrap().colour();
    for row in 0..4 {
        for col in 0..8 {
            let (u, v) = ((col as f32 + 0.5) / 8.0, (3.5 - row as f32) / 4.0);
            let (phi, theta) = ((u - 0.5) * 2.0 * PI, (1.0 - v) * PI);
            let d = Vec3::new(theta.sin() * phi.sin(), theta.cos(), -theta.sin() * phi.cos());
            let want = Vec3::from(checker(col, row).map(srgb));
            for r in [0.99, 0.6] {
                let got = colour.eval(d * r);
                assert!(close(got, want, 1e-4), "texel ({col}, {row}) at r {r}: {got} vs {want}");
            }
        }
    }
}

/// A UV sphere as OBJ: positions welded (one vertex per ring and column, one per pole), UVs
/// per corner with the seam column written twice (u = 0 and u = 1).
fn uv_sphere_obj(n_phi: u32, n_theta: u32) -> String {
    let mut s = String::from("v 0 1 0\nv 0 -1 0\n");
    for t in 1..n_theta {
        let theta = PI * t as f32 / n_theta as f32;
        for k in 0..n_phi {
            let phi = 2.0 * PI * k as f32 / n_phi as f32 - PI;
            s += &format!(
                "v {} {} {}\n",
                theta.sin() * phi.sin(),
                theta.cos(),
                -theta.sin() * phi.cos()
            );
        }
    }
    for t in 0..=n_theta {
        for k in 0..=n_phi {
            s += &format!("vt {} {}\n", k as f32 / n_phi as f32, 1.0 - t as f32 / n_theta as f32);
        }
    }
    let pos = |t: u32, k: u32| match t {
        0 => 1,
        t if t == n_theta => 2,
        t => 3 + (t - 1) * n_phi + k % n_phi,
    };
    let uv = |t: u32, k: u32| 1 + t * (n_phi + 1) + k;
    for t in 0..n_theta {
        for k in 0..n_phi {
            let c = [(t, k), (t + 1, k), (t + 1, k + 1), (t, k + 1)];
            let corners: Vec<String> = c.iter().map(|&(a, b)| format!("{}/{}", pos(a, b), uv(a, b))).collect();
            if t == 0 {
                s += &format!("f {} {} {}\n", corners[0], corners[1], corners[2]);
            } else if t == n_theta - 1 {
                s += &format!("f {} {} {}\n", corners[0], corners[1], corners[3]);
            } else {
                s += &format!("f {}\n", corners.join(" "));
            }
        }
    }
    s
}

/// A rough texture: pseudo-random texels, so the columns either side of the seam
/// differ and a seam would show.
fn noise_texel(i: u32, j: u32) -> [u8; 3] {
    let h = (i.wrapping_mul(2_654_435_761) ^ j.wrapping_mul(40_503)).wrapping_mul(97);
    [(h >> 8) as u8, (h >> 16) as u8, (h >> 24) as u8]
}

#[test]
fn no_seam_line_across_the_uv_seam_of_a_sphere_mesh() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("ball.obj"), uv_sphere_obj(32, 16)).unwrap();
    let (w, h) = (16u32, 8u32);
    write_png(&dir.path().join("noise.png"), w, h, noise_texel);
    let field = |wrap: &str| {
        let src = scene_with(
            "type = \"mesh\"\npath = \"ball.obj\"",
            &format!("{{ type = \"texture\", path = \"noise.png\", encoding = \"linear\", wrap = \"{wrap}\" }}"),
        );
        parse_in(dir.path(), &src).unwrap().scene.objects()[0]
            .medium()
            .unwrap()
            .colour()
            .clone()
    };
    let (repeat, clamp) = (field("repeat"), field("clamp"));
    // The largest difference of two neighbouring texels (rows and columns, the seam's pair
    // included): bilinear filtering changes by at most that per texel moved.
    let t = |i: u32, j: u32| Vec3::from(noise_texel(i % w, j.min(h - 1)).map(|c| c as f32 / 255.0));
    let mut step = 0.0f32;
    for j in 0..h {
        for i in 0..w {
            step = step.max((t(i, j) - t(i + 1, j)).abs().max_element());
            step = step.max((t(i, j) - t(i, j + 1)).abs().max_element());
        }
    }
    let loaded = parse_in(
        dir.path(),
        &scene_with("type = \"mesh\"\npath = \"ball.obj\"", "{ type = \"constant\" }"),
    )
    .unwrap();
    let crate::geometry::Shape::Mesh(mesh) = loaded.scene.objects()[0].shape() else {
        panic!("not a mesh")
    };
    let surface = crate::scene::texture_field::mesh_surface(mesh);
    let uv_at = |p: Vec3| {
        let n = surface.closest(p);
        surface.uv(n.triangle, n.bary).unwrap()
    };
    let delta = 1e-3f32;
    for k in 1..15 {
        let theta = PI * k as f32 / 16.0 + 0.01;
        // The seam is at phi = +-pi (the +Z side); points either side at depth 0.05.
        let at = |phi: f32| Vec3::new(theta.sin() * phi.sin(), theta.cos(), -theta.sin() * phi.cos()) * 0.95;
        let (a, b) = (at(PI - delta), at(-PI + delta));
        // Bilinear filtering changes by at most `step` per texel moved along either axis; the
        // two points' UVs, u taken across the seam (modulo 1), give the filter's bound.
        let (ua, ub) = (uv_at(a), uv_at(b));
        let du = (ua.x - ub.x).rem_euclid(1.0);
        let du = du.min(1.0 - du);
        assert!(du < 0.01, "the nearest points straddle the seam: {ua} {ub}");
        let bound = step * (du * w as f32 + (ua.y - ub.y).abs() * h as f32) + 1e-5;
        let jump = (repeat.eval(a) - repeat.eval(b)).abs().max_element();
        assert!(
            jump <= bound,
            "seam jump {jump} above the filter's bound {bound} at theta {theta}"
        );
    }
    // Clamped, the two sides read the image's first and last columns: the seam shows, so the
    // test above can fail.
    let theta = PI * 0.5 + 0.01;
    let at = |phi: f32| Vec3::new(theta.sin() * phi.sin(), theta.cos(), -theta.sin() * phi.cos()) * 0.95;
    let clamped = (clamp.eval(at(PI - delta)) - clamp.eval(at(-PI + delta)))
        .abs()
        .max_element();
    assert!(clamped > 0.05, "clamped wrap shows the seam: {clamped}");
}

#[test]
fn editing_the_image_rebakes_its_cache() {
    let dir = tempfile::tempdir().unwrap();
    let cache = dir.path().join("cache");
    let png = dir.path().join("checker.png");
    write_png(&png, 8, 4, checker);
    let src = scene_with(SPHERE, "{ type = \"texture\", path = \"checker.png\" }");
    let opts = PrepareOptions {
        cache: CacheMode::Dir(cache.clone()),
        ..Default::default()
    };
    let bake = || {
        let mut l = parse_in(dir.path(), &src).unwrap();
        let reports = prepare_fields(&mut l.scene, &opts).unwrap();
        let colour: Vec<_> = reports.iter().filter(|r| r.role.name() == "colour").collect();
        assert_eq!(colour.len(), 1);
        (colour[0].path.clone(), colour[0].baked.is_some(), l.fingerprint.hash())
    };
    let (first, baked, hash) = bake();
    assert!(baked);
    let (again, baked_again, hash_again) = bake();
    assert_eq!((again.clone(), baked_again, hash_again), (first.clone(), false, hash));
    // One texel edited: a new key, a new bake, a new scene hash.
    write_png(&png, 8, 4, |i, j| {
        if (i, j) == (3, 2) {
            [255, 255, 255]
        } else {
            checker(i, j)
        }
    });
    let (edited, baked_edited, hash_edited) = bake();
    assert!(baked_edited && edited != first && hash_edited != hash);
}

#[test]
fn bad_images_and_meshes_without_uvs_are_errors_naming_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let colour = |file: &str| format!("{{ type = \"texture\", path = \"{file}\" }}");
    let e = parse_in(dir.path(), &scene_with(SPHERE, &colour("missing.png"))).unwrap_err();
    assert!(
        e.contains("materials.wax.colour.path") && e.contains("missing.png"),
        "{e}"
    );
    std::fs::write(dir.path().join("corrupt.png"), b"\x89PNG\r\n\x1a\nnot really").unwrap();
    let e = parse_in(dir.path(), &scene_with(SPHERE, &colour("corrupt.png"))).unwrap_err();
    assert!(
        e.contains("materials.wax.colour.path") && e.contains("not a valid PNG"),
        "{e}"
    );
    std::fs::write(dir.path().join("bad.exr"), b"v/1\x01 garbage").unwrap();
    let e = parse_in(dir.path(), &scene_with(SPHERE, &colour("bad.exr"))).unwrap_err();
    assert!(e.contains("materials.wax.colour.path") && e.contains("bad.exr"), "{e}");
    // A header claiming 100000 x 100000 texels, refused before its pixels are allocated.
    huge_header_png(&dir.path().join("huge.png"));
    let e = parse_in(dir.path(), &scene_with(SPHERE, &colour("huge.png"))).unwrap_err();
    assert!(
        e.contains("100000 x 100000") && e.contains("materials.wax.colour.path"),
        "{e}"
    );
    // A mesh without UVs under mapping = "uv"; triplanar reads it.
    let plain = crate::geometry::tessellate::to_obj(&crate::geometry::tessellate::icosphere(1.0, 1), "no uvs");
    std::fs::write(dir.path().join("plain.obj"), plain).unwrap();
    write_png(&dir.path().join("checker.png"), 8, 4, checker);
    let mesh = "type = \"mesh\"\npath = \"plain.obj\"";
    let e = parse_in(dir.path(), &scene_with(mesh, &colour("checker.png"))).unwrap_err();
    assert!(
        e.contains("objects[0].path") && e.contains("no texture coordinates") && e.contains("materials.wax.colour"),
        "{e}"
    );
    let tri = "{ type = \"texture\", path = \"checker.png\", mapping = \"triplanar\" }";
    assert!(parse_in(dir.path(), &scene_with(mesh, tri)).is_ok());
}

/// A PNG of only a signature and an IHDR chunk claiming 100000 x 100000 RGB texels.
pub(crate) fn huge_header_png(path: &Path) {
    let mut ihdr = b"IHDR".to_vec();
    ihdr.extend(100_000u32.to_be_bytes());
    ihdr.extend(100_000u32.to_be_bytes());
    ihdr.extend([8, 2, 0, 0, 0]);
    let crc = crc32(&ihdr);
    let mut bytes = b"\x89PNG\r\n\x1a\n".to_vec();
    bytes.extend(13u32.to_be_bytes());
    bytes.extend(&ihdr);
    bytes.extend(crc.to_be_bytes());
    std::fs::write(path, bytes).unwrap();
}

/// The CRC-32 of PNG chunks (ISO 3309), bit by bit.
fn crc32(data: &[u8]) -> u32 {
    let mut c = 0xffff_ffffu32;
    for &b in data {
        c ^= b as u32;
        for _ in 0..8 {
            c = if c & 1 != 0 { 0xedb8_8320 ^ (c >> 1) } else { c >> 1 };
        }
    }
    !c
}

/// The baked colour cache of a textured sphere against direct evaluation of the field it
/// baked (the same footprint), in the shell 0.5 < r < 0.97 away from the pole axis (where
/// the nearest points of all directions, or all u of the map, meet and the field has no
/// limit): within the colour
/// cache's stated bound (tests/integration/cache.rs: mean < 2e-3, max < 1e-2 per channel).
#[test]
fn cached_texture_matches_direct_evaluation_within_the_colour_bound() {
    let dir = tempfile::tempdir().unwrap();
    // A smooth image: 64 x 32 texels of low-frequency waves, sRGB encoded; every channel's
    // variation along u vanishes at the poles (sin y), as on any lat-long map of a smooth
    // colour on the sphere (a top row that varies is a discontinuity of the sphere's colour).
    write_png(&dir.path().join("waves.png"), 64, 32, |i, j| {
        let (x, y) = (i as f32 / 64.0 * 2.0 * PI, j as f32 / 32.0 * PI);
        let f = |a: f32| ((0.5 + 0.4 * a) * 255.0) as u8;
        [f((2.0 * x).sin() * y.sin()), f((3.0 * y).cos()), f(x.cos() * y.sin())]
    });
    let src = scene_with(SPHERE, "{ type = \"texture\", path = \"waves.png\" }");
    let mut l = parse_in(dir.path(), &src).unwrap();
    let opts = PrepareOptions {
        cache: CacheMode::Dir(dir.path().join("cache")),
        ..Default::default()
    };
    let h = crate::prepare::field_cache::voxel_size(&l.scene.settings.cache, l.scene.objects()[0].shape());
    let mut direct = l.scene.objects()[0].medium().unwrap().clone();
    direct.set_texture_footprint(h);
    prepare_fields(&mut l.scene, &opts).unwrap();
    let cached = l.scene.objects()[0].medium().unwrap().colour();
    assert!(matches!(cached, ColourField::Grid(_) | ColourField::GridHalf(_)));
    let mut rng = crate::sampling::Pcg32::new(27, 1);
    let (mut sum, mut max, mut n) = (0.0f64, 0.0f32, 0);
    while n < 20_000 {
        let p = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 2.0 - 1.0;
        // Within two voxels of the pole axis every u meets: the field is discontinuous there
        // (the image's outer rows vary along u) and no interpolation can follow it.
        if !(0.5..0.97).contains(&p.length()) || Vec3::new(p.x, 0.0, p.z).length() < 2.0 * h {
            continue;
        }
        let e = (cached.eval(p) - direct.colour().eval(p)).abs();
        sum += e.element_sum() as f64 / 3.0;
        max = max.max(e.max_element());
        n += 1;
    }
    let mean = sum / n as f64;
    assert!(mean < 2e-3 && max < 1e-2, "mean {mean:.3e}, max {max:.3e}");
}

/// Mean and max absolute error of a baked density map against direct evaluation of the
/// field it baked, on the object `object` (radius 1 at the origin), in the shell
/// 0.5 < r < 0.95 away from the pole axis.
fn density_map_errors(object: &str) -> (f64, f32) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("ball.obj"), uv_sphere_obj(48, 24)).unwrap();
    write_png(&dir.path().join("bumps.png"), 64, 32, |i, j| {
        let (x, y) = (i as f32 / 64.0 * 2.0 * PI, j as f32 / 32.0 * PI);
        let g = ((0.5 + 0.4 * (3.0 * x).sin() * y.sin()) * 255.0) as u8;
        [g, g, g]
    });
    let src = format!(
        "[camera]\nposition = [0, 0, 10]\n\n[materials.wax]\ntype = \"translucent\"\nsigma_a = [1, 1, 1]\n\
         sigma_s = [1, 1, 1]\ndensity = {{ type = \"texture\", path = \"bumps.png\", scale = 1.5, fade_depth = 0.4, interior = 0.2 }}\n\n\
         [[objects]]\n{object}\nmaterial = \"wax\"\n"
    );
    let mut l = parse_in(dir.path(), &src).unwrap();
    let opts = PrepareOptions {
        cache: CacheMode::Dir(dir.path().join("cache")),
        ..Default::default()
    };
    let h = crate::prepare::field_cache::voxel_size(&l.scene.settings.cache, l.scene.objects()[0].shape());
    let mut direct = l.scene.objects()[0].medium().unwrap().clone();
    direct.set_texture_footprint(h);
    let reports = prepare_fields(&mut l.scene, &opts).unwrap();
    assert!(reports.iter().any(|r| r.role.name() == "density" && r.baked.is_some()));
    let cached = l.scene.objects()[0].medium().unwrap().density();
    let mut rng = crate::sampling::Pcg32::new(27, 2);
    let (mut sum, mut max, mut n) = (0.0f64, 0.0f32, 0);
    while n < 20_000 {
        let p = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 2.0 - 1.0;
        if !(0.5..0.95).contains(&p.length()) || Vec3::new(p.x, 0.0, p.z).length() < 2.0 * h {
            continue;
        }
        let e = (cached.eval(p) - direct.density().eval(p)).abs();
        sum += e as f64;
        max = max.max(e);
        n += 1;
    }
    (sum / n as f64, max)
}

/// A density map (with a fade below the surface) baked and read back: on the analytic sphere
/// within the density cache's stated bound (tests/integration/cache.rs: mean < 3e-3, max <
/// 2e-2). On a faceted mesh (a 48 x 24 UV sphere, nearest points by the closest-point query)
/// the mean holds; the max does not: inside a polyhedron the nearest point jumps across the
/// planes that bisect neighbouring facets (by about depth times the angle between them), so
/// the field has small jumps there that a trilinear cache smooths over a voxel.
#[test]
fn cached_density_map_matches_direct_evaluation_within_the_density_bound() {
    let (mean, max) = density_map_errors(SPHERE);
    assert!(mean < 3e-3 && max < 2e-2, "sphere: mean {mean:.3e}, max {max:.3e}");
    let (mean, max) = density_map_errors("type = \"mesh\"\npath = \"ball.obj\"");
    assert!(mean < 3e-3 && max < 0.1, "mesh: mean {mean:.3e}, max {max:.3e}");
}
