//! The built `translucent` executable end to end, in a temporary folder: `render` writes a
//! readable EXR with its layers and a valid PNG and prints its summary; `info` prints the
//! validated scene with defaults and the work estimate; a bad scene fails cleanly.

use std::path::Path;
use std::process::{Command, Output};

use translucent::image::exr_io::read_exr;

const SCENE: &str = r#"# A small test scene.
[camera]
position = [0.0, 0.0, 4.0]
resolution = [16, 12]

[render]
view_steps = 8
shadow_steps = 8
spp = 1

[[lights]]
type = "point"
position = [2.0, 3.0, 3.0]
intensity = [20.0, 20.0, 20.0]

[materials.wax]
type = "translucent"
sigma_a = [0.1, 0.2, 0.4]
sigma_s = [2.0, 2.0, 2.0]
density = { type = "fbm", octaves = 2 }

[[objects]]
type = "sphere"
radius = 1.0
material = "wax"
"#;

fn translucent(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_translucent"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the binary runs")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

#[test]
fn render_writes_exr_with_layers_and_png() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("scene.toml"), SCENE).unwrap();
    let out = translucent(
        dir.path(),
        &[
            "render",
            "scene.toml",
            "-o",
            "out.exr",
            "--png",
            "out.png",
            "--threads",
            "2",
            "--stats",
            "--light-cache",
            "off",
        ],
    );
    let (stdout, stderr) = (text(&out.stdout), text(&out.stderr));
    assert!(out.status.success(), "exit {:?}\n{stderr}", out.status);
    assert!(stderr.contains("rendered 16x12 at 1 spp"), "{stderr}");
    assert!(stderr.contains("density evaluations per shaded point"), "{stderr}");
    assert!(stdout.contains("threads                      2"), "{stdout}");
    assert!(stdout.contains("non-finite samples dropped   0"), "{stdout}");
    // 8 view steps x (1 + 8 shadow steps x 1 light) + 1 entry sample: the fbm density is never
    // 0 and the medium is too thin to stop a march early.
    assert!(stdout.contains("(73.0 per shaded point)"), "{stdout}");

    let film = read_exr(&dir.path().join("out.exr")).unwrap();
    assert_eq!((film.width, film.height), (16, 12));
    let names: Vec<&str> = film.layers.iter().map(|(n, _)| n.as_str()).collect();
    for name in ["", "surface", "single", "other"] {
        assert!(names.contains(&name), "layer {name:?} missing from {names:?}");
    }
    assert!(film.layer("single").unwrap().iter().any(|p| p.max_element() > 0.0));
    // The combined image is the sum of the component layers.
    let comb = film.combined();
    let (surface, single, other) = (
        film.layer("surface").unwrap(),
        film.layer("single").unwrap(),
        film.layer("other").unwrap(),
    );
    for (i, c) in comb.iter().enumerate() {
        let sum = surface[i] + single[i] + other[i];
        assert!((*c - sum).abs().max_element() <= 1e-5 * (1.0 + sum.max_element()));
    }

    let file = std::fs::File::open(dir.path().join("out.png")).unwrap();
    let mut reader = png::Decoder::new(std::io::BufReader::new(file)).read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), (16, 12));
    assert_eq!(info.color_type, png::ColorType::Rgb);
    assert!(buf.iter().any(|&b| b > 0), "the PNG is black");
}

#[test]
fn render_defaults_the_png_path_next_to_the_exr() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("scene.toml"), SCENE).unwrap();
    let out = translucent(dir.path(), &["render", "scene.toml", "-o", "pic.exr", "--quiet"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(dir.path().join("pic.exr").is_file() && dir.path().join("pic.png").is_file());
}

#[test]
fn info_prints_the_validated_scene_and_the_work() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("scene.toml"), SCENE).unwrap();
    let out = translucent(dir.path(), &["info", "scene.toml"]);
    let stdout = text(&out.stdout);
    assert!(out.status.success(), "{}", text(&out.stderr));
    // Defaults the file does not give are filled in.
    for key in [
        "fov = 30.0",
        "eta = 1.3",
        "roughness = 0.3",
        "min_transmittance = 0.0001",
        "lacunarity = 2.0",
    ] {
        assert!(stdout.contains(key), "{key:?} missing from\n{stdout}");
    }
    assert!(stdout.contains("estimated work"), "{stdout}");
    // The default step counts are shown when the file gives no steps.
    let no_steps = SCENE.replace("view_steps = 8\nshadow_steps = 8\n", "");
    std::fs::write(dir.path().join("plain.toml"), no_steps).unwrap();
    let plain = text(&translucent(dir.path(), &["info", "plain.toml"]).stdout);
    assert!(
        plain.contains("view_steps = 100") && plain.contains("shadow_steps = 100"),
        "{plain}"
    );
    // 8 view steps x (1 + 8 shadow steps x 1 light) = 72 per shaded point.
    assert!(stdout.contains("72 per shaded point"), "{stdout}");
}

#[test]
fn a_bad_scene_fails_with_a_clear_message_and_no_panic() {
    let dir = tempfile::tempdir().unwrap();
    let bad = SCENE.replace("sigma_a = [0.1, 0.2, 0.4]", "sigma_a = [0.1, 0.2, 0.4]\ng = 1.5");
    std::fs::write(dir.path().join("bad.toml"), bad).unwrap();
    for cmd in ["render", "info"] {
        let out = translucent(
            dir.path(),
            &[cmd, "bad.toml", "-o", "x.exr"][..if cmd == "render" { 4 } else { 2 }],
        );
        let stderr = text(&out.stderr);
        assert!(!out.status.success());
        assert!(
            stderr.contains("bad.toml:19:1: materials.wax.g: must be in (-1, 1)"),
            "{stderr}"
        );
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
    assert!(!dir.path().join("x.exr").exists());
    let out = translucent(dir.path(), &["render", "missing.toml"]);
    let stderr = text(&out.stderr);
    assert!(
        !out.status.success() && stderr.contains("missing.toml") && !stderr.contains("panicked"),
        "{stderr}"
    );
}

/// Runs `translucent args` in `dir` with standard output a pipe whose reader is already
/// closed (what `| head -1` leaves after its first line): every write fails with EPIPE.
/// (The pipe is the standard input of a `true` that has exited, its only reader:
/// `std::io::pipe` would need Rust 1.87.)
#[cfg(unix)]
fn into_closed_pipe(dir: &Path, args: &[&str]) -> Output {
    let mut sink = Command::new("true")
        .stdin(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let writer = sink.stdin.take().unwrap();
    sink.wait().unwrap();
    Command::new(env!("CARGO_BIN_EXE_translucent"))
        .args(args)
        .current_dir(dir)
        .stdout(std::process::Stdio::from(writer))
        .output()
        .unwrap()
}

/// Issue 12, item 4: `translucent info volumes/cloud.vdb | head -1` exited 101 (a panic in
/// `println!`); a closed pipe is a quiet, successful end of output, for `info` and `compare`.
#[cfg(unix)]
#[test]
fn a_closed_pipe_ends_output_quietly_and_successfully() {
    let dir = tempfile::tempdir().unwrap();
    let vdb = concat!(env!("CARGO_MANIFEST_DIR"), "/volumes/cloud.vdb");
    let out = into_closed_pipe(dir.path(), &["info", vdb]);
    assert_eq!(out.status.code(), Some(0), "stderr: {}", text(&out.stderr));
    assert_eq!(text(&out.stderr), "", "not quiet");

    let film = translucent::image::film::Film {
        width: 1,
        height: 1,
        layers: vec![(String::new(), vec![translucent::spectrum::Rgb::ONE])],
    };
    let exr = dir.path().join("a.exr");
    translucent::image::exr_io::write_exr(&exr, &film).unwrap();
    let exr = exr.display().to_string();
    let out = into_closed_pipe(dir.path(), &["compare", &exr, &exr]);
    assert_eq!(out.status.code(), Some(0), "stderr: {}", text(&out.stderr));
    assert_eq!(text(&out.stderr), "");
}
