//! The procedural environment maps (`tools/assets/make_env_map.py`, issue 14's example scenes): the
//! committed map reads back through the renderer's EXR reader, in the lat-long convention of
//! the environment light (docs/scene-format.md), the environment light sees its soft boxes in
//! the directions the script put them, and the map is exactly what its documented command
//! writes (run with `python3` when there is one; the script is standard library only).

use std::path::Path;
use std::process::Command;

use exr::prelude::FlatSamples;
use glam::Vec3;
use translucent::geometry::Ray;
use translucent::image::exr_io::{read_channels, Channel};
use translucent::prepare::Prepared;
use translucent::sampling::Pcg32;
use translucent::scene::load_scene;
use translucent::stats::Stats;

const STUDIO: &str = "volumes/studio_env.exr";

fn repo(p: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

/// `(width, height, [R, G, B] per texel row-major)` of a map, with its sample type's name.
fn read_map(path: &Path) -> (u32, u32, &'static str, Vec<[f32; 3]>) {
    let (meta, channels) = read_channels(path).unwrap_or_else(|e| panic!("{}: {e:#}", path.display()));
    let names: Vec<&str> = channels.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["B", "G", "R"], "{}", path.display());
    let (w, h) = (meta.window.width(), meta.window.height());
    assert_eq!(meta.display, (w, h), "a full image");
    let values = |c: &Channel| -> (&'static str, Vec<f32>) {
        match &c.1 {
            FlatSamples::F16(v) => ("half", v.iter().map(|x| x.to_f32()).collect()),
            FlatSamples::F32(v) => ("float", v.clone()),
            FlatSamples::U32(_) => panic!("{}: a u32 channel", path.display()),
        }
    };
    let (kind, b) = values(&channels[0]);
    let (_, g) = values(&channels[1]);
    let (_, r) = values(&channels[2]);
    let texels = (0..r.len()).map(|i| [r[i], g[i], b[i]]).collect();
    (w, h, kind, texels)
}

/// The texel holding direction `d` under the environment light's lat-long convention.
fn texel_of(d: [f32; 3], w: u32, h: u32) -> usize {
    let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    let (x, y, z) = (d[0] / n, d[1] / n, d[2] / n);
    let u = (0.5 + x.atan2(-z) / (2.0 * std::f32::consts::PI)).rem_euclid(1.0);
    let v = y.acos() / std::f32::consts::PI;
    let i = ((u * w as f32) as u32).min(w - 1);
    let j = ((v * h as f32) as u32).min(h - 1);
    (j * w + i) as usize
}

/// Azimuth and elevation (degrees; the script's: azimuth 0 along -Z, 90 along +X) to a direction.
fn az_el(az: f32, el: f32) -> [f32; 3] {
    let (a, e) = (az.to_radians(), el.to_radians());
    [e.cos() * a.sin(), e.sin(), -e.cos() * a.cos()]
}

#[test]
fn the_studio_map_reads_back_with_its_soft_boxes_where_the_lat_long_convention_puts_them() {
    let (w, h, kind, t) = read_map(&repo(STUDIO));
    assert_eq!((w, h, kind), (256, 128, "half"));
    let close = |a: [f32; 3], b: [f32; 3], tol: f32| (0..3).all(|k| (a[k] - b[k]).abs() <= tol * b[k].abs().max(0.01));
    // The boxes' centres: constant radiance plus the dim gradient behind (at most 0.028).
    let rim = t[texel_of(az_el(10.0, 40.0), w, h)];
    assert!(close(rim, [5.03, 4.63, 4.03], 0.02), "rim box {rim:?}");
    let fill = t[texel_of(az_el(100.0, 10.0), w, h)];
    assert!(close(fill, [1.12, 1.32, 1.62], 0.03), "fill box {fill:?}");
    let kicker = t[texel_of(az_el(-120.0, -5.0), w, h)];
    assert!(close(kicker, [2.01, 1.91, 1.81], 0.03), "kicker box {kicker:?}");
    // Mirrored in azimuth (a flipped u) or in elevation (a flipped v), there is no box.
    for (what, d) in [
        ("fill mirrored", az_el(-100.0, 10.0)),
        ("rim below", az_el(10.0, -40.0)),
    ] {
        let c = t[texel_of(d, w, h)];
        assert!(c.iter().all(|&x| x < 0.1), "{what}: {c:?}");
    }
    // The gradient: the floor at the nadir row, the ceiling at the zenith row, everywhere.
    for i in 0..w as usize {
        assert!(close(
            t[(h as usize - 1) * w as usize + i],
            [0.005, 0.0047, 0.0044],
            0.01
        ));
        assert!(close(t[i], [0.025, 0.025, 0.028], 0.01));
    }
    assert!(t.iter().flatten().all(|x| x.is_finite() && *x >= 0.0));
}

#[test]
fn the_environment_light_sees_the_studio_boxes_where_the_script_put_them() {
    let dir = tempfile::tempdir().unwrap();
    let map = repo(STUDIO);
    let src = format!(
        "[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\nresolution = [4, 4]\n\
         [[lights]]\ntype = \"environment\"\nmap = {:?}\n\
         [materials.grey]\ntype = \"diffuse\"\nalbedo = [0.5, 0.5, 0.5]\n\
         [[objects]]\ntype = \"sphere\"\ncentre = [0, -100, 0]\nradius = 1\nmaterial = \"grey\"\n",
        map.to_str().unwrap()
    );
    std::fs::write(dir.path().join("s.toml"), src).unwrap();
    let scene = load_scene(&dir.path().join("s.toml"))
        .unwrap_or_else(|e| panic!("{e:#}"))
        .scene;
    let p = Prepared::procedural(scene);
    let mut rng = Pcg32::new(1, 1);
    let mut seen = |az: f32, el: f32| {
        let [x, y, z] = az_el(az, el);
        let l = p
            .trace(
                &Ray::new(Vec3::ZERO, Vec3::new(x, y, z)),
                &mut rng,
                &mut Stats::default(),
            )
            .other;
        [l.x, l.y, l.z]
    };
    let near = |a: [f32; 3], b: [f32; 3]| (0..3).all(|k| (a[k] - b[k]).abs() <= 0.03 * b[k]);
    let (rim, fill, kicker) = (seen(10.0, 40.0), seen(100.0, 10.0), seen(-120.0, -5.0));
    assert!(near(rim, [5.03, 4.63, 4.03]), "rim {rim:?}");
    assert!(near(fill, [1.12, 1.32, 1.62]), "fill {fill:?}");
    assert!(near(kicker, [2.01, 1.91, 1.81]), "kicker {kicker:?}");
    for (az, el) in [(-100.0, 10.0), (10.0, -40.0), (180.0, 0.0)] {
        let c = seen(az, el);
        assert!(
            c.iter().all(|&x| x < 0.05),
            "no box at azimuth {az}, elevation {el}: {c:?}"
        );
    }
}

#[test]
fn the_committed_maps_are_what_make_env_map_py_writes() {
    let Ok(st) = Command::new("python3").arg("--version").output() else {
        println!("note: python3 is absent; skipping the check that the script writes the committed map");
        return;
    };
    assert!(st.status.success());
    let dir = tempfile::tempdir().unwrap();
    let script = repo("tools/assets/make_env_map.py");
    let make = |args: &[&str]| {
        let out = Command::new("python3")
            .arg(&script)
            .args(args)
            .current_dir(dir.path())
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    };
    // The committed map, from the command in its scene files and the script's docstring.
    make(&["studio", "studio.exr"]);
    let (w, h, kind, made) = read_map(&dir.path().join("studio.exr"));
    let (cw, ch, ckind, committed) = read_map(&repo(STUDIO));
    assert_eq!((w, h, kind), (cw, ch, ckind));
    assert!(
        made == committed,
        "volumes/studio_env.exr is not what `make_env_map.py studio` writes"
    );
    // The other encodings hold the same texels: FLOAT uncompressed, and HALF ZIP (rounded).
    make(&["studio", "f.exr", "--size", "32x16", "--float", "--no-zip"]);
    make(&["studio", "h.exr", "--size", "32x16"]);
    make(&["sky", "sky.exr", "--size", "128x64", "--float"]);
    let (fw, fh, fkind, f) = read_map(&dir.path().join("f.exr"));
    let (_, _, hkind, half) = read_map(&dir.path().join("h.exr"));
    assert_eq!((fw, fh, fkind, hkind), (32, 16, "float", "half"));
    for (a, b) in f.iter().flatten().zip(half.iter().flatten()) {
        assert_eq!(half::f16::from_f32(*a).to_f32(), *b);
    }
    // The sky: its sun (power in one texel) is the brightest texel, where the convention puts it.
    let (sw, sh, _, sky) = read_map(&dir.path().join("sky.exr"));
    let brightest = (0..sky.len()).max_by(|&a, &b| sky[a][1].total_cmp(&sky[b][1])).unwrap();
    assert_eq!(brightest, texel_of(az_el(60.0, 35.0), sw, sh));
    assert!(sky.iter().flatten().all(|x| x.is_finite() && *x >= 0.0));
}
