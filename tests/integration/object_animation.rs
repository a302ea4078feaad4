//! Object and light animation through the built executable (issue 31): a turntable's frame K
//! is the object turned by K steps, the field caches of every frame are one bake, and light
//! caches re-bake for a moved light and only then.

use std::path::Path;

use exr::prelude::FlatSamples;
use translucent::image::exr_io::read_channels;

use crate::util::ok;

/// A fbm-density translucent block on a turntable of 8 frames under a fixed camera and light;
/// `ANIMATION` is replaced by the object's animation table (or nothing) and `ROTATE` by its
/// `rotate` key.
const BLOCK: &str = r#"
[camera]
position = [0.0, 0.8, 4.0]
look_at = [0.0, 0.0, 0.0]
fov = 30.0
resolution = [16, 12]

[render]
view_steps = 8
shadow_steps = 8
spp = 2
cache_resolution = 16
light_cache_resolution = 8

[[lights]]
type = "point"
position = [-3.0, 3.0, 4.0]
intensity = [14.0, 13.5, 12.5]
LIGHT_ANIMATION

[materials.wax]
type = "translucent"
sigma_s = [2.2, 2.4, 2.6]
sigma_a = [0.05, 0.12, 0.3]
g = 0.4
eta = 1.4
density = { type = "fbm", octaves = 3, frequency = 1.5, seed = 7, offset = 0.5, scale = 1.2, min = 0.05, max = 1.5 }

[[objects]]
type = "mesh"
name = "block"
path = "block.obj"
smooth = false
translate = [0.1, 0.3, -0.7]
rotate = ROTATE
material = "wax"
ANIMATION
"#;

const TURNTABLE: &str = "[objects.animation]\ntype = \"turntable\"\nframes = 8\n";

fn write_scene(d: &Path, name: &str, rotate: &str, animation: &str, light_animation: &str) {
    let src = BLOCK
        .replace("ROTATE", rotate)
        .replace("LIGHT_ANIMATION", light_animation)
        .replace("ANIMATION", animation);
    std::fs::write(d.join(name), src).unwrap();
    let block = Path::new(env!("CARGO_MANIFEST_DIR")).join("volumes/block.obj");
    std::fs::copy(block, d.join("block.obj")).unwrap();
}

/// `render SCENE` (with `extra`) into `out`; its standard error.
fn render(d: &Path, scene: &str, out: &str, extra: &[&str]) -> String {
    let mut args = vec!["render", scene, "--no-png", "--reproducible", "-o", out];
    args.extend_from_slice(extra);
    ok(d, &args)
}

/// The R, G, B values of every pixel of an EXR's beauty.
fn beauty(path: &Path) -> Vec<f32> {
    let (_, channels) = read_channels(path).unwrap();
    let mut out = Vec::new();
    for name in ["R", "G", "B"] {
        let (_, samples) = channels.iter().find(|(n, _)| n == name).unwrap();
        match samples {
            FlatSamples::F16(v) => out.extend(v.iter().map(|x| x.to_f32())),
            FlatSamples::F32(v) => out.extend_from_slice(v),
            FlatSamples::U32(_) => panic!("a u32 beauty channel"),
        }
    }
    out
}

/// The mean absolute difference of two images over the mean of the first.
fn relative_difference(a: &[f32], b: &[f32]) -> f32 {
    let mean = a.iter().sum::<f32>() / a.len() as f32;
    let diff = a.iter().zip(b).map(|(x, y)| (x - y).abs()).sum::<f32>() / a.len() as f32;
    diff / mean
}

/// The turntable's frame 4 is the block written with `rotate` turned three steps of 45
/// degrees, within rounding (the render of a static block so placed); frame 1 is another
/// picture; and frames after the first bake no field cache, nor does the static block (its
/// fields live in the model's space, as the turning one's). With light caches off, nothing at
/// all is baked after frame 1.
#[test]
fn a_turntable_frame_is_the_object_turned_and_bakes_nothing_after_the_first() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_scene(d, "turn.toml", "[0.0, 0.0, 0.0]", TURNTABLE, "");
    write_scene(d, "still.toml", "[0.0, 135.0, 0.0]", "", "");
    let off = ["--light-cache", "off"];
    let first = render(d, "turn.toml", "f1.exr", &off);
    assert!(first.contains("baked density"), "{first}");
    let files = || std::fs::read_dir(d.join("translucent-cache")).unwrap().count();
    let after_first = files();
    for k in ["2", "4", "8", "9"] {
        let out = render(
            d,
            "turn.toml",
            &format!("f{k}.exr"),
            &["--frame", k, "--light-cache", "off"],
        );
        assert!(!out.contains("baked"), "frame {k}: {out}");
        assert!(out.contains("density of wax from"), "frame {k}: {out}");
    }
    let still = render(d, "still.toml", "still.exr", &off);
    assert!(!still.contains("baked"), "{still}");
    assert_eq!(files(), after_first);
    let (f1, f4, f9, s) = (
        beauty(&d.join("f1.exr")),
        beauty(&d.join("f4.exr")),
        beauty(&d.join("f9.exr")),
        beauty(&d.join("still.exr")),
    );
    // Frame 9 is a whole turn: the written block, as frame 1 (and a render without --frame).
    assert_eq!(f9, f1);
    let same = relative_difference(&s, &f4);
    let other = relative_difference(&s, &f1);
    assert!(same < 1e-3, "frame 4 against the block turned 135 degrees: {same}");
    assert!(
        other > 20.0 * same.max(1e-4),
        "frame 1 against it: {other} (frame 4: {same})"
    );
}

/// Light caches are keyed by the poses: a keyframed light that moves between frames 1 and 3
/// re-bakes its cache at frame 3 (not its object's field cache), a repeated frame and a frame
/// with the same pose (held after the last key) bake nothing, and frame 1 again finds its
/// first file. A turning object re-bakes the light's cache per distinct pose too.
#[test]
fn a_moved_light_rebakes_its_cache_and_an_unmoved_scene_does_not() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let keys = "[lights.animation]\ntype = \"keyframes\"\n\
                [[lights.animation.keys]]\nframe = 1\n\
                [[lights.animation.keys]]\nframe = 3\nposition = [3.0, 3.0, 4.0]\n";
    write_scene(d, "s.toml", "[0.0, 0.0, 0.0]", "", keys);
    let baked_light = |out: &str| out.lines().filter(|l| l.starts_with("light cache: baked")).count();
    let f1 = render(d, "s.toml", "a.exr", &["--frame", "1"]);
    assert_eq!(baked_light(&f1), 1, "{f1}");
    let again = render(d, "s.toml", "a.exr", &["--frame", "1"]);
    assert!(!again.contains("baked"), "{again}");
    let f3 = render(d, "s.toml", "b.exr", &["--frame", "3"]);
    assert_eq!(baked_light(&f3), 1, "{f3}");
    assert!(f3.contains("density of wax from"), "{f3}");
    let held = render(d, "s.toml", "c.exr", &["--frame", "7"]);
    assert!(!held.contains("baked"), "{held}");
    assert_eq!(beauty(&d.join("b.exr")), beauty(&d.join("c.exr")));
    let back = render(d, "s.toml", "a.exr", &["--frame", "1"]);
    assert!(!back.contains("baked"), "{back}");
    // The turning block: its light cache follows the pose, each distinct pose once.
    write_scene(d, "t.toml", "[0.0, 0.0, 0.0]", TURNTABLE, "");
    let t2 = render(d, "t.toml", "t.exr", &["--frame", "2"]);
    assert_eq!(baked_light(&t2), 1, "{t2}");
    assert!(!t2.contains("baked density"), "{t2}");
    let t10 = render(d, "t.toml", "t.exr", &["--frame", "10"]);
    assert!(!t10.contains("baked"), "frame 10 is frame 2's pose: {t10}");
}
