//! Crops, tiles, merge, frames and the EXR header, through the built executable (issue 15, and
//! issue 16's header attributes). Images are tiny and procedural (`--cache off`) unless a test
//! is about caches.

use std::path::{Path, PathBuf};

use translucent::image::exr_header::{MetaValue, REC709_D65};
use translucent::image::exr_io::{read_channels, read_exr_meta};
use translucent::image::window::PixelWindow;

/// A small translucent sphere on a turntable of 4 frames, 12 x 10 pixels.
pub const TURNTABLE: &str = r#"
[camera]
position = [0.0, 0.4, 5.0]
look_at = [0.0, 0.0, 0.0]
fov = 30.0
resolution = [12, 10]

[camera.animation]
type = "turntable"
frames = 4

[render]
view_steps = 8
shadow_steps = 8
spp = 1
cache_resolution = 16
light_cache_resolution = 32

[[lights]]
type = "point"
position = [-3.0, 3.0, 4.0]
intensity = [14.0, 13.5, 12.5]

[materials.wax]
type = "translucent"
sigma_s = [2.2, 2.4, 2.6]
sigma_a = [0.05, 0.12, 0.3]
g = 0.4
eta = 1.4
# A smooth boundary, so the light cache serves (a rough one marches its lights).
roughness = 0.0
density = { type = "fbm", octaves = 3, frequency = 1.5, seed = 7, offset = 0.5, scale = 1.2, min = 0.05, max = 1.5 }

[[objects]]
type = "sphere"
radius = 1.0
material = "wax"

[[objects]]
type = "plane"
point = [0.0, -1.0, 0.0]
normal = [0.0, 1.0, 0.0]
material = "floor"

[materials.floor]
type = "diffuse"
albedo = [0.5, 0.5, 0.5]
"#;

use crate::util::{fails, ok};

fn setup() -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("s.toml");
    std::fs::write(&scene, TURNTABLE).unwrap();
    (dir, scene)
}

/// `render s.toml --cache off --no-png --reproducible -q` plus `extra`, into `out`.
fn render(dir: &Path, out: &str, extra: &[&str]) -> String {
    let mut args = vec![
        "render",
        "s.toml",
        "--cache",
        "off",
        "--light-cache",
        "off",
        "--no-png",
        "--reproducible",
        "-q",
        "-o",
        out,
    ];
    args.extend_from_slice(extra);
    ok(dir, &args)
}

#[test]
fn a_crop_holds_exactly_the_full_renders_pixels_in_its_data_window() {
    let (dir, _) = setup();
    let d = dir.path();
    render(d, "full.exr", &[]);
    render(d, "crop.exr", &["--crop", "3", "2", "11", "7"]);
    let (fm, full) = read_channels(&d.join("full.exr")).unwrap();
    let (cm, crop) = read_channels(&d.join("crop.exr")).unwrap();
    assert_eq!(cm.display, (12, 10));
    assert_eq!(cm.window, PixelWindow::crop(3, 2, 11, 7, 12, 10).unwrap());
    assert_eq!(fm.window, PixelWindow::full(12, 10));
    assert_eq!(full.len(), crop.len());
    for ((name, f), (cname, c)) in full.iter().zip(&crop) {
        assert_eq!(name, cname);
        let (f, c): (Vec<f32>, Vec<f32>) = (f.values_as_f32().collect(), c.values_as_f32().collect());
        for y in 2..7 {
            for x in 3..11 {
                let (a, b) = (f[y * 12 + x], c[(y - 2) * 8 + (x - 3)]);
                assert_eq!(a.to_bits(), b.to_bits(), "{name} at ({x}, {y})");
            }
        }
    }
    // The PNG of a crop is the window alone.
    ok(
        d,
        &[
            "render",
            "s.toml",
            "--cache",
            "off",
            "--light-cache",
            "off",
            "-q",
            "--crop",
            "3",
            "2",
            "11",
            "7",
            "-o",
            "crop.png",
        ],
    );
    let png = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(d.join("crop.png")).unwrap(),
    ));
    let info = png.read_info().unwrap();
    assert_eq!((info.info().width, info.info().height), (8, 5));
    // Crops off the image and bad tiles are refused before any work.
    let e = fails(d, &["render", "s.toml", "--crop", "0", "0", "13", "4", "-o", "x.exr"]);
    assert!(e.contains("--crop") && e.contains("X1 <= 12"), "{e}");
    let e = fails(d, &["render", "s.toml", "--tile", "4/4", "-o", "x.exr"]);
    assert!(e.contains("0-based"), "{e}");
    let e = fails(d, &["render", "s.toml", "--tile", "0/11", "-o", "x.exr"]);
    assert!(e.contains("N <= 10"), "{e}");
    assert!(
        !d.join("translucent-cache").exists(),
        "nothing baked for a refused flag"
    );
}

#[test]
fn merged_tiles_are_byte_identical_to_the_one_process_render() {
    let (dir, _) = setup();
    let d = dir.path();
    render(d, "full.exr", &[]);
    let mut tiles = Vec::new();
    for i in [2, 0, 3, 1] {
        let name = format!("t{i}.exr");
        render(d, &name, &["--tile", &format!("{i}/4")]);
        tiles.push(name);
    }
    let mut args: Vec<&str> = vec!["merge"];
    args.extend(tiles.iter().map(String::as_str));
    args.extend(["-o", "merged.exr"]);
    let msg = ok(d, &args);
    assert!(msg.contains("merged 4 tiles into 12 x 10"), "{msg}");
    let (a, b) = (
        std::fs::read(d.join("full.exr")).unwrap(),
        std::fs::read(d.join("merged.exr")).unwrap(),
    );
    assert!(a == b, "merged EXR differs from the one-process render");
    // The PNG beside it is the full render's PNG.
    ok(
        d,
        &[
            "render",
            "s.toml",
            "--cache",
            "off",
            "--light-cache",
            "off",
            "-q",
            "-o",
            "full.png",
        ],
    );
    assert_eq!(
        std::fs::read(d.join("full.png")).unwrap(),
        std::fs::read(d.join("merged.png")).unwrap()
    );

    // Refusals name the tile at fault.
    render(d, "other.exr", &["--tile", "1/4", "--spp", "2"]);
    let e = fails(d, &["merge", "t0.exr", "other.exr", "t2.exr", "t3.exr", "-o", "m.exr"]);
    assert!(e.contains("other.exr: a tile of another scene"), "{e}");
    render(d, "over.exr", &["--crop", "0", "4", "12", "6"]);
    let e = fails(
        d,
        &[
            "merge", "t0.exr", "t1.exr", "over.exr", "t2.exr", "t3.exr", "-o", "m.exr",
        ],
    );
    assert!(e.contains("overlap") && e.contains("over.exr"), "{e}");
    let e = fails(d, &["merge", "t0.exr", "t1.exr", "t3.exr", "-o", "m.exr"]);
    assert!(e.contains("uncovered") && e.contains("y = 5"), "{e}");
    assert!(!d.join("m.exr").exists());
}

#[test]
fn the_header_carries_windows_camera_settings_version_and_hash() {
    let (dir, _) = setup();
    let d = dir.path();
    ok(
        d,
        &[
            "render",
            "s.toml",
            "--cache",
            "off",
            "--light-cache",
            "off",
            "--no-png",
            "-q",
            "--tile",
            "1/2",
            "--frame",
            "2",
            "-o",
            "a.exr",
        ],
    );
    let m = read_exr_meta(&d.join("a.exr")).unwrap();
    assert_eq!(m.window, PixelWindow::tile(1, 2, 12, 10).unwrap());
    let header = exr::meta::MetaData::read_from_file(d.join("a.exr"), false).unwrap();
    let h = &header.headers[0];
    assert_eq!(h.shared_attributes.chromaticities, Some(REC709_D65));
    assert_eq!(
        h.own_attributes.software_name.as_ref().map(|t| t.to_string()),
        Some(format!("translucent {}", env!("CARGO_PKG_VERSION")))
    );
    // worldToCamera takes the frame's eye to the origin: frame 2 is a quarter turn.
    let v = m.world_to_camera.unwrap();
    let eye = glam::Vec3::new(5.0, 0.4, 0.0);
    assert!(translucent::camera::transform_point_row(&v, eye).length() < 1e-4);
    assert!(m.world_to_ndc.is_some());
    let text = |k: &str| m.text(k).unwrap_or_else(|| panic!("no {k}")).to_string();
    assert_eq!(text("version"), env!("CARGO_PKG_VERSION"));
    assert_eq!(text("integrator"), "fast");
    assert_eq!(text("seed"), "0");
    assert_eq!(text("viewSteps"), "8");
    assert_eq!(text("shadowSteps"), "8");
    assert_eq!(text("fieldCaches"), "off");
    assert_eq!(m.get("spp"), Some(&MetaValue::Int(1)));
    assert_eq!(m.get("frame"), Some(&MetaValue::Int(2)));
    assert!(matches!(m.get("renderTime"), Some(MetaValue::Double(t)) if *t > 0.0));
    assert_eq!(text("sceneHash").len(), 32);
    assert_eq!(m.get("sceneHashVersion"), Some(&MetaValue::Int(2)));
    assert_eq!(text("sampler"), "sobol");
    assert_eq!(text("viewSampling"), "mis");
    // The id mapping is written with the id AOV only.
    assert!(m.text("objectIds").is_none());
    render(d, "ids.exr", &["--aov", "id"]);
    let ids = read_exr_meta(&d.join("ids.exr")).unwrap();
    let ids = ids.text("objectIds").unwrap_or_else(|| panic!("no objectIds"));
    assert!(ids.starts_with("1=objects[0] "), "{ids}");

    // The hash covers the settings that change pixels and not the window or the output.
    let hash = |extra: &[&str]| {
        render(d, "h.exr", extra);
        read_exr_meta(&d.join("h.exr"))
            .unwrap()
            .text("sceneHash")
            .unwrap()
            .to_string()
    };
    let base = hash(&["--frame", "2"]);
    assert_eq!(base, text("sceneHash"), "window and wall time are not hashed");
    assert_eq!(base, hash(&["--frame", "2", "--crop", "1", "1", "3", "3", "-j", "1"]));
    // Nor the frame: every frame of one job has one hash (the header's `frame` tells them apart).
    assert_eq!(base, hash(&["--frame", "3"]));
    for extra in [
        &["--frame", "2", "--spp", "2"][..],
        &["--frame", "2", "--size", "12x11"],
        &["--frame", "2", "--integrator", "reference"],
    ] {
        assert_ne!(base, hash(extra), "{extra:?}");
    }
    // --reproducible leaves the wall time out: two runs give the same bytes.
    render(d, "r1.exr", &[]);
    render(d, "r2.exr", &[]);
    assert_eq!(
        std::fs::read(d.join("r1.exr")).unwrap(),
        std::fs::read(d.join("r2.exr")).unwrap()
    );
    assert_eq!(read_exr_meta(&d.join("r1.exr")).unwrap().get("renderTime"), None);
}

#[test]
fn frames_follow_the_animation_and_share_the_caches() {
    let (dir, _) = setup();
    let d = dir.path();
    let cached = |frame: &str, out: &str| {
        ok(
            d,
            &[
                "render",
                "s.toml",
                "--no-png",
                "--reproducible",
                "-q",
                "--frame",
                frame,
                "-o",
                out,
            ],
        )
    };
    let first = cached("1", "r.####.exr");
    assert!(first.contains("baked"), "{first}");
    let files = |d: &Path| std::fs::read_dir(d.join("translucent-cache")).unwrap().count();
    let baked = files(d);
    // A second frame (another camera) bakes nothing: the camera is in no cache key.
    let second = cached("2", "r.%04d.exr");
    assert!(!second.contains("baked"), "{second}");
    assert!(second.contains("from"), "{second}");
    assert_eq!(files(d), baked);
    // The turntable's frame 5 is frame 1 again; frame 2 is another picture.
    cached("5", "r.####.exr");
    let read = |n: &str| std::fs::read(d.join(n)).unwrap();
    let (f1, f2, f5) = (read("r.0001.exr"), read("r.0002.exr"), read("r.0005.exr"));
    let pixels = |n: &str| read_channels(&d.join(n)).unwrap().1;
    assert_eq!(pixels("r.0001.exr"), pixels("r.0005.exr"));
    assert_ne!(pixels("r.0001.exr"), pixels("r.0002.exr"));
    assert_ne!(f1, f5, "the frame number is in the header");
    assert_ne!(f1, f2);
    // A frame pattern needs --frame.
    let e = fails(d, &["render", "s.toml", "-o", "r.####.exr"]);
    assert!(e.contains("frame pattern") && e.contains("--frame"), "{e}");
}

/// Moves the display window of the EXR at `path` by `dx` pixels in x (its `displayWindow`
/// box2i, edited in place: same size, the data window left where it was).
fn shift_display_window(path: &Path, dx: i32) {
    let mut bytes = std::fs::read(path).unwrap();
    let tag = b"displayWindow\0box2i\0";
    let at = bytes
        .windows(tag.len())
        .position(|w| w == tag)
        .expect("a displayWindow")
        + tag.len()
        + 4;
    for off in [at, at + 8] {
        let v = i32::from_le_bytes(bytes[off..off + 4].try_into().unwrap()) + dx;
        bytes[off..off + 4].copy_from_slice(&v.to_le_bytes());
    }
    std::fs::write(path, bytes).unwrap();
}

/// Issue 25, item 4: a tile whose data window starts left of (or above) its display window
/// was clamped to the corner and merged (82 fuzz cases), misplacing its pixels. It is refused,
/// naming the tile and the windows; the unshifted tiles still merge.
#[test]
fn a_tile_whose_data_window_starts_outside_the_display_window_is_refused() {
    let (dir, _) = setup();
    let d = dir.path();
    render(d, "t0.exr", &["--tile", "0/2"]);
    render(d, "t1.exr", &["--tile", "1/2"]);
    ok(d, &["merge", "t0.exr", "t1.exr", "-o", "good.exr", "--no-png"]);
    shift_display_window(&d.join("t0.exr"), 2);
    let e = fails(d, &["merge", "t0.exr", "t1.exr", "-o", "bad.exr", "--no-png"]);
    assert!(
        e.contains("t0.exr") && e.contains("left of or above its display window"),
        "{e}"
    );
    assert!(!d.join("bad.exr").exists());
    assert!(
        read_exr_meta(&d.join("t0.exr")).is_err(),
        "the header reader refuses it too"
    );
}

#[test]
fn tiles_and_frames_share_the_dipole_cloud() {
    let (dir, scene) = setup();
    let d = dir.path();
    let text = std::fs::read_to_string(&scene).unwrap();
    let from = "eta = 1.4\n";
    assert!(text.contains(from), "the turntable has no {from:?}");
    let text = text.replacen(from, "eta = 1.4\nmultiple_scattering = \"dipole\"\n", 1);
    std::fs::write(&scene, text.replacen("spp = 1\n", "spp = 1\ndipole_points = 3000\n", 1)).unwrap();
    let cached = |extra: &[&str], out: &str| {
        let mut args = vec!["render", "s.toml", "--no-png", "--reproducible", "-q", "-o", out];
        args.extend_from_slice(extra);
        ok(d, &args)
    };
    let first = cached(&["--tile", "0/2"], "t0.exr");
    assert!(
        first.contains("dipole cloud of object 0 (3000 points): computed into"),
        "{first}"
    );
    // The other tile, and another frame (another camera), read the cloud's powers.
    for (extra, out) in [(&["--tile", "1/2"][..], "t1.exr"), (&["--frame", "2"][..], "f2.exr")] {
        let err = cached(extra, out);
        assert!(err.contains("dipole cloud of object 0 (3000 points): from"), "{err}");
        assert!(!err.contains("computed"), "{err}");
    }
    ok(d, &["merge", "t0.exr", "t1.exr", "-o", "merged.exr"]);
    cached(&[], "whole.exr");
    let pixels = |n: &str| read_channels(&d.join(n)).unwrap().1;
    assert_eq!(pixels("merged.exr"), pixels("whole.exr"));
    // Without the light-cache folder the cloud is computed in memory.
    let err = cached(&["--light-cache", "off"], "off.exr");
    assert!(err.contains("computed into memory"), "{err}");
}
