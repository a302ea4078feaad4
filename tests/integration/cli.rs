//! The built `translucent` executable end to end, in a temporary folder: `render` writes a
//! readable EXR with its layers and a valid PNG and prints its summary; `info` prints the
//! validated scene with defaults and the work estimate; a bad scene fails cleanly.

use std::path::Path;
use std::process::{Command, Output};

use crate::util::run;

use translucent::image::exr_io::read_exr;

const SCENE: &str = r#"# A small test scene.
[camera]
position = [0.0, 0.0, 4.0]
resolution = [16, 12]

[render]
view_steps = 8
shadow_steps = 8
spp = 1
# The paper's connection: one shadow march per light and step, one light-cache file per
# light, which these tests count (the exact connection's are in exact_connection.rs).
light_path = "straight"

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

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

#[test]
fn render_writes_exr_with_layers_and_png() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("scene.toml"), SCENE).unwrap();
    let out = run(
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
    // 8 view steps x (1 + 8 shadow steps x 1 light) + 1 entry sample, plus the point light's
    // 4 equiangular points x (1 + 8 shadow steps) (`view_sampling = "mis"`): the fbm density is
    // never 0 and the medium is too thin to stop a march early.
    assert!(stdout.contains("(109.0 per shaded point)"), "{stdout}");

    let film = read_exr(&dir.path().join("out.exr")).unwrap();
    assert_eq!((film.width, film.height), (16, 12));
    let names: Vec<&str> = film.layers.iter().map(|(n, _)| n.as_str()).collect();
    for name in ["", "surface", "single", "unscattered"] {
        assert!(names.contains(&name), "layer {name:?} missing from {names:?}");
    }
    assert!(film.layer("single").unwrap().iter().any(|p| p.max_element() > 0.0));
    // The combined image is the sum of the component layers.
    let comb = film.combined();
    let (surface, single, other) = (
        film.layer("surface").unwrap(),
        film.layer("single").unwrap(),
        film.layer("unscattered").unwrap(),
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
    let out = run(dir.path(), &["render", "scene.toml", "-o", "pic.exr", "--quiet"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(dir.path().join("pic.exr").is_file() && dir.path().join("pic.png").is_file());
}

#[test]
fn info_prints_the_validated_scene_and_the_work() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("scene.toml"), SCENE).unwrap();
    let out = run(dir.path(), &["info", "scene.toml"]);
    let stdout = text(&out.stdout);
    assert!(out.status.success(), "{}", text(&out.stderr));
    // Defaults the file does not give are filled in.
    for key in [
        "fov = 30.0",
        "eta = 1.3",
        "roughness = 0.3",
        "min_transmittance = 0.0001",
        "lacunarity = 2.0",
        "name = \"light0\"",
    ] {
        assert!(stdout.contains(key), "{key:?} missing from\n{stdout}");
    }
    assert!(stdout.contains("estimated work"), "{stdout}");
    // When the file gives no steps, the derived counts are shown (issue 26).
    let no_steps = SCENE.replace("view_steps = 8\nshadow_steps = 8\n", "");
    assert_ne!(no_steps, SCENE, "the steps' lines are not in the scene");
    std::fs::write(dir.path().join("plain.toml"), no_steps).unwrap();
    let plain = text(&run(dir.path(), &["info", "plain.toml"]).stdout);
    assert!(
        plain.contains("(derived: render.view_steps not given)")
            && plain.contains("(derived: render.shadow_steps not given)"),
        "{plain}"
    );
    // 1 entry sample + 8 view steps x (1 + 8 shadow steps x 1 light) + 4 equiangular points x
    // (1 + 8) of the point light = 109 per shaded point, what `render --stats` counts for the
    // same scene (render_writes_exr_with_layers_and_png); and the samplers are shown.
    assert!(stdout.contains(", 109 per shaded point"), "{stdout}");
    assert!(
        stdout.contains("sampler = \"sobol\"") && stdout.contains("view_sampling = \"mis\""),
        "{stdout}"
    );
    // Every default the docs list is shown, the cache resolution included.
    assert!(stdout.contains("cache_resolution = 192"), "{stdout}");
    // And a vdb field's `half` (default false).
    let out = run(Path::new(env!("CARGO_MANIFEST_DIR")), &["info", "volumes/cloud.toml"]);
    let cloud = text(&out.stdout);
    assert!(out.status.success() && cloud.contains("half = false"), "{cloud}");
}

/// `info`'s estimate and `render --stats` count the same evaluations per shaded point (issue
/// 16: they said 30,100 and 30,101): 100 view and 100 shadow steps (the defaults before the
/// derived counts of issue 26, whose shadow steps follow each ray), three lights, the paper's view
/// sampling (the transmittance strata alone), a thin fbm medium that is never 0 (constant
/// fields are not counted) and that no march leaves early.
#[test]
fn info_estimate_and_render_count_agree() {
    let dir = tempfile::tempdir().unwrap();
    let scene = SCENE
        .replace(
            "view_steps = 8\nshadow_steps = 8\n",
            "view_steps = 100\nshadow_steps = 100\nview_sampling = \"transmittance\"\n",
        )
        .replace(
            "density = { type = \"fbm\", octaves = 2 }",
            "eta = 1.0\ndensity = { type = \"fbm\", octaves = 2, offset = 0.5, scale = 0.01 }",
        )
        .replace("sigma_s = [2.0, 2.0, 2.0]", "sigma_s = [0.2, 0.2, 0.2]")
        .replace("resolution = [16, 12]", "resolution = [4, 4]")
        .replace("[[lights]]", "[[lights]]\ntype = \"point\"\nposition = [0.0, 3.0, 3.0]\nintensity = [1.0, 1.0, 1.0]\n\n[[lights]]\ntype = \"point\"\nposition = [-3.0, 0.0, 3.0]\nintensity = [1.0, 1.0, 1.0]\n\n[[lights]]");
    std::fs::write(dir.path().join("s.toml"), scene).unwrap();
    let info = text(&run(dir.path(), &["info", "s.toml"]).stdout);
    assert!(info.contains("lights               3"), "{info}");
    let estimate = info
        .split("per shaded point")
        .next()
        .and_then(|s| s.rsplit(", ").next())
        .unwrap()
        .trim()
        .to_string();
    let out = run(
        dir.path(),
        &[
            "render",
            "s.toml",
            "-o",
            "o.exr",
            "-q",
            "--stats",
            "--light-cache",
            "off",
            "--cache",
            "off",
        ],
    );
    let stats = text(&out.stdout);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let counted = stats
        .lines()
        .find(|l| l.starts_with("density evaluations"))
        .and_then(|l| l.split('(').nth(1))
        .and_then(|s| s.split(' ').next())
        .unwrap()
        .to_string();
    assert_eq!(estimate, "30101", "{info}");
    assert_eq!(counted, "30101.0", "{stats}");
}

/// The coefficients a preset or a look stands for are printed.
#[test]
fn info_prints_the_coefficients_a_look_inverts_to() {
    let dir = tempfile::tempdir().unwrap();
    let scene = SCENE.replace(
        "sigma_a = [0.1, 0.2, 0.4]\nsigma_s = [2.0, 2.0, 2.0]",
        "diffuse_reflectance = [0.8, 0.6, 0.4]\nmean_free_path = 0.2",
    );
    std::fs::write(dir.path().join("s.toml"), scene).unwrap();
    let out = run(dir.path(), &["info", "s.toml"]);
    let stdout = text(&out.stdout);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let line = stdout
        .lines()
        .find(|l| l.contains("diffuse_reflectance and mean_free_path invert to"))
        .unwrap_or_else(|| panic!("{stdout}"));
    let loaded = translucent::scene::load_scene(&dir.path().join("s.toml")).unwrap();
    let t = loaded.scene.materials[0].translucent().unwrap();
    let want = format!(
        "sigma_a = [{:.6}, {:.6}, {:.6}]",
        t.sigma_a().x,
        t.sigma_a().y,
        t.sigma_a().z
    );
    assert!(
        line.contains(&want) && line.contains("sigma_s = ["),
        "{line} lacks {want}"
    );
    assert!(t.sigma_a().x > 0.0 && t.sigma_s().x > t.sigma_a().x);
}

#[test]
fn a_bad_scene_fails_with_a_clear_message_and_no_panic() {
    let dir = tempfile::tempdir().unwrap();
    let bad = SCENE.replace("sigma_a = [0.1, 0.2, 0.4]", "sigma_a = [0.1, 0.2, 0.4]\ng = 1.5");
    std::fs::write(dir.path().join("bad.toml"), bad).unwrap();
    for cmd in ["render", "info"] {
        let out = run(
            dir.path(),
            &[cmd, "bad.toml", "-o", "x.exr"][..if cmd == "render" { 4 } else { 2 }],
        );
        let stderr = text(&out.stderr);
        assert!(!out.status.success());
        assert!(
            stderr.contains("bad.toml:22:1: materials.wax.g: must be in (-1, 1)"),
            "{stderr}"
        );
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
    assert!(!dir.path().join("x.exr").exists());
    let out = run(dir.path(), &["render", "missing.toml"]);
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
    crate::util::command(dir)
        .args(args)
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
        channels: Vec::new(),
    };
    let exr = dir.path().join("a.exr");
    translucent::image::exr_io::write_exr(&exr, &film).unwrap();
    let exr = exr.display().to_string();
    let out = into_closed_pipe(dir.path(), &["compare", &exr, &exr]);
    assert_eq!(out.status.code(), Some(0), "stderr: {}", text(&out.stderr));
    assert_eq!(text(&out.stderr), "");
}

/// The names in `dir`, sorted: what a command left there.
fn entries(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// True when the file at `path` starts with the PNG signature.
fn is_png(path: &Path) -> bool {
    std::fs::read(path).unwrap().starts_with(b"\x89PNG\r\n\x1a\n")
}

/// Issue 16, output item 1: `-o out.png` wrote the EXR into out.png and then the PNG over it
/// (the summary said `-> out.png, out.png`); the extension of `-o` now chooses the format.
#[test]
fn the_extension_of_o_chooses_the_output_format() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("scene.toml"), SCENE).unwrap();
    let fast = ["--cache", "off", "--light-cache", "off", "-q"];

    let out = run(
        dir.path(),
        &[&["render", "scene.toml", "-o", "only.png"][..], &fast].concat(),
    );
    let stderr = text(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.trim_end().ends_with("-> only.png"), "{stderr}");
    assert!(is_png(&dir.path().join("only.png")));
    assert_eq!(entries(dir.path()), ["only.png", "scene.toml"]);

    // `.exr` in any case: the EXR, and the PNG beside it.
    let out = run(
        dir.path(),
        &[&["render", "scene.toml", "-o", "pic.EXR"][..], &fast].concat(),
    );
    let stderr = text(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.trim_end().ends_with("-> pic.EXR, pic.png"), "{stderr}");
    assert_eq!(read_exr(&dir.path().join("pic.EXR")).unwrap().width, 16);
    assert!(is_png(&dir.path().join("pic.png")));
}

/// Issue 16, output items 1 and 2: an output the renderer cannot write as asked, or two flags
/// that contradict each other, are refused before the scene is even loaded: nothing is baked
/// (the default `--cache auto` would make ./translucent-cache) and nothing written.
#[test]
fn bad_output_flags_are_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("scene.toml"), SCENE).unwrap();
    let cases: [(&[&str], &str); 12] = [
        (&["-o", "out.jpg"], "-o out.jpg: expected OUT.exr"),
        (&["-o", "out"], "-o out: expected OUT.exr (the EXR, and a PNG beside it unless --no-png) or OUT.png (the PNG alone); it has no extension"),
        (&["-o", "out.exr.tmp"], "the extension .tmp is not an image format"),
        (&["--png", "out.jpg"], "--png out.jpg: must end in .png"),
        (&["--png", "out.exr"], "--png out.exr: must end in .png"),
        (&["--layers-png", "layers.tif"], "--layers-png layers.tif: must end in .png"),
        (&["-o", "out.png", "--png", "b.png"], "--png b.png: -o out.png already writes the PNG"),
        (&["-o", "out.png", "--no-png"], "--no-png: -o out.png writes only a PNG"),
        (&["--png", "a.png", "--no-png"], "--png a.png and --no-png contradict each other"),
        (&["--png", "x.png", "--layers-png", "x.png"], "--layers-png x.png is also the file of --png"),
        (&["-o", "out.png", "--layers-png", "./out.png"], "--layers-png ./out.png is also the file of -o"),
        (&["-o", "missing/out.exr"], "-o missing/out.exr: the folder missing does not exist"),
    ];
    for (flags, expected) in cases {
        let out = run(dir.path(), &[&["render", "scene.toml"][..], flags].concat());
        let stderr = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{flags:?}: {stderr}");
        assert!(stderr.contains(expected), "{flags:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
        assert_eq!(entries(dir.path()), ["scene.toml"], "{flags:?} left files behind");
    }
}

/// Issue 16, output item 2: a bad `--layers` name was rejected only after the render, and
/// `--layers` without `--layers-png` was ignored. Both are refused before any work: the cache
/// folder that the same command bakes into once its flags are right is never made.
#[test]
fn layers_flags_are_checked_before_the_render() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("scene.toml"), SCENE).unwrap();
    let small = ["--cache-resolution", "16", "--light-cache-resolution", "8", "-q"];
    let cases: [(&[&str], &str); 3] = [
        (
            &["--layers-png", "l.png", "--layers", "single,bogus"],
            "--layers: no layer \"bogus\"; the layers are combined, surface, single, multiple, unscattered",
        ),
        (
            &["--layers-png", "l.png", "--layers", "single,,combined"],
            "--layers: no layer \"\"",
        ),
        (
            &["--layers", "single,combined"],
            "--layers chooses the layers of --layers-png, which is not given",
        ),
    ];
    for (flags, expected) in cases {
        let out = run(dir.path(), &[&["render", "scene.toml"][..], flags, &small].concat());
        let stderr = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{flags:?}: {stderr}");
        assert!(stderr.contains(expected), "{flags:?}: {stderr}");
        assert_eq!(entries(dir.path()), ["scene.toml"], "{flags:?}: work was done");
    }
    // The same command with good layers bakes its caches, renders and writes the strip.
    let out = run(
        dir.path(),
        &[
            &[
                "render",
                "scene.toml",
                "--layers-png",
                "l.png",
                "--layers",
                // `other`, the old name of `unscattered`, is still accepted.
                "single,combined,other",
            ][..],
            &small,
        ]
        .concat(),
    );
    let stderr = text(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.trim_end().ends_with("-> render.exr, render.png, l.png"),
        "{stderr}"
    );
    assert!(std::fs::read_dir(dir.path().join("translucent-cache")).unwrap().count() > 0);
    let file = std::fs::File::open(dir.path().join("l.png")).unwrap();
    let info = png::Decoder::new(std::io::BufReader::new(file)).read_info().unwrap();
    // Three 16-pixel layers and the 2-pixel gaps between them.
    assert_eq!((info.info().width, info.info().height), (52, 12));
}

/// Issue 16, output item 3: a scene without lights, or without objects, rendered black with
/// exit 0 and no word. It still renders (exit 0), with a warning on standard error.
#[test]
fn a_scene_without_lights_or_objects_renders_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let light = "[[lights]]\ntype = \"point\"\nposition = [2.0, 3.0, 3.0]\nintensity = [20.0, 20.0, 20.0]\n";
    let object = "[[objects]]\ntype = \"sphere\"\nradius = 1.0\nmaterial = \"wax\"\n";
    assert!(SCENE.contains(light) && SCENE.contains(object));
    // Derived steps: the scene's 8 and 8 are too sparse for its medium, a guard rail's warning.
    let steps = "view_steps = 8\nshadow_steps = 8\n";
    assert!(SCENE.contains(steps));
    let scene = SCENE.replace(steps, "");
    let scenes = [
        ("lit.toml", scene.clone(), None),
        (
            "dark.toml",
            scene.replace(light, ""),
            Some("warning: the scene has no [[lights]] and render.background is black: the image will be black"),
        ),
        (
            "grey.toml",
            scene
                .replace(light, "")
                .replace("spp = 1\n", "spp = 1\nbackground = [0.5, 0.5, 0.5]\n"),
            Some("warning: the scene has no [[lights]]: only render.background lights it"),
        ),
        (
            "empty.toml",
            scene.replace(object, ""),
            Some("warning: the scene has no [[objects]]: the image will be render.background alone (black)"),
        ),
    ];
    for (name, src, warning) in scenes {
        std::fs::write(dir.path().join(name), src).unwrap();
        let exr = name.replace(".toml", ".exr");
        let out = run(
            dir.path(),
            &[
                "render",
                name,
                "-o",
                &exr,
                "--no-png",
                "--cache",
                "off",
                "--light-cache",
                "off",
                "-q",
            ],
        );
        let stderr = text(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{name}: {stderr}");
        let film = read_exr(&dir.path().join(&exr)).unwrap();
        let lit = film.combined().iter().any(|p| p.max_element() > 0.0);
        match warning {
            None => assert!(!stderr.contains("warning") && lit, "{name}: {stderr}"),
            Some(w) => {
                assert!(stderr.contains(w), "{name}: {stderr}");
                assert_eq!(stderr.matches("warning:").count(), 1, "{name}: {stderr}");
                assert_eq!(lit, name == "grey.toml", "{name}");
            }
        }
    }
}

/// Issue 16, output item 4: the progress bar is drawn only on a terminal, so a farm's log got
/// no progress at all. Off a terminal (the test's pipe) plain lines come instead; `-q` has none.
#[test]
fn progress_lines_are_written_off_a_terminal_and_not_with_q() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("scene.toml"), SCENE).unwrap();
    let args = [
        "render",
        "scene.toml",
        "--cache",
        "off",
        "--light-cache",
        "off",
        "--no-png",
    ];
    let out = run(dir.path(), &args);
    let stderr = text(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let lines: Vec<&str> = stderr.lines().filter(|l| l.starts_with("rendering: rows ")).collect();
    // 12 rows: one line per row that starts a new tenth of them, the last one at 100 %.
    assert!((2..=12).contains(&lines.len()), "{stderr}");
    let last = lines.last().unwrap();
    assert!(last.starts_with("rendering: rows 12/12 (100%), "), "{stderr}");
    assert!(last.contains(" elapsed, ~") && last.ends_with(" left"), "{stderr}");
    // Nothing a terminal would need: no carriage returns, no escape sequences.
    assert!(!stderr.contains('\r') && !stderr.contains('\x1b'), "{stderr:?}");

    let quiet = run(dir.path(), &[&args[..], &["-q"]].concat());
    let stderr = text(&quiet.stderr);
    assert!(quiet.status.success(), "{stderr}");
    assert!(!stderr.contains("rendering:"), "{stderr}");
    assert!(stderr.contains("rendered 16x12"), "{stderr}");
}

/// The `.tcache` files left in `dir`, sorted.
fn cache_files(dir: &Path) -> Vec<String> {
    entries(dir).into_iter().filter(|n| n.ends_with(".tcache")).collect()
}

/// Issue 16, caches: the hash-named cache files said nothing of themselves and could only be
/// removed by hand. `cache list` tells what each is; `cache clean` removes all of them or the
/// old ones, in the folder given, else `$TRANSLUCENT_CACHE_DIR`, else ./translucent-cache.
#[test]
fn cache_list_and_clean_show_and_remove_the_cache_files() {
    let dir = tempfile::tempdir().unwrap();
    let cache = dir.path().join("translucent-cache");
    std::fs::write(dir.path().join("scene.toml"), SCENE).unwrap();
    let out = run(dir.path(), &["cache", "list"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert_eq!(
        text(&out.stdout),
        "translucent-cache: no cache folder (nothing cached yet)\n"
    );

    // The scene's fbm density and its one light over the sphere: two cache files.
    let small = [
        "--cache-resolution",
        "16",
        "--light-cache-resolution",
        "8",
        "-q",
        "--no-png",
    ];
    let out = run(dir.path(), &[&["render", "scene.toml"][..], &small].concat());
    assert!(out.status.success(), "{}", text(&out.stderr));
    let files = cache_files(&cache);
    assert_eq!(files.len(), 2, "{files:?}");
    std::fs::write(cache.join("junk.tcache"), b"not a cache").unwrap();
    std::fs::write(cache.join("notes.txt"), b"kept").unwrap();

    let out = run(dir.path(), &["cache", "list"]);
    let stdout = text(&out.stdout);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let lines: Vec<&str> = stdout.lines().collect();
    assert!(lines[0].starts_with("translucent-cache: 3 cache files, "), "{stdout}");
    assert_eq!(lines.len(), 4, "{stdout}");
    let line_of = |kind: &str| {
        let found: Vec<&&str> = lines[1..].iter().filter(|l| l.contains(kind)).collect();
        assert_eq!(found.len(), 1, "{kind:?} in\n{stdout}");
        found[0].to_string()
    };
    let field = line_of("  field density  ");
    let light = line_of("  light  ");
    let junk = line_of("unreadable: ");
    assert!(
        junk.starts_with("junk.tcache  unreadable: ") && junk.contains("not a translucent cache file"),
        "{junk}"
    );
    for (line, baked_for) in [
        (&field, "baked for scene scene.toml, objects[0] (wax)"),
        (&light, "baked for scene scene.toml, objects[0] (wax), light light0"),
    ] {
        let name = line.split_whitespace().next().unwrap();
        assert!(files.iter().any(|f| f == name), "{line}");
        assert!(line.contains(" kB  used 20") || line.contains(" MB  used 20"), "{line}");
        // Issue 31: what each file was baked for.
        assert!(line.ends_with(&format!(" UTC  {baked_for}")), "{line}");
    }
    assert!(junk.ends_with(" UTC  baked for -"), "{junk}");
    assert!(lines[0].ends_with("; no cap (TRANSLUCENT_CACHE_MAX unset)"), "{stdout}");

    // Age the light cache by ten days: `--older-than 5` removes it alone.
    let light_name = light.split_whitespace().next().unwrap().to_string();
    let ten_days = std::time::Duration::from_secs(10 * 86_400);
    std::fs::File::options()
        .write(true)
        .open(cache.join(&light_name))
        .unwrap()
        .set_modified(std::time::SystemTime::now() - ten_days)
        .unwrap();
    let out = run(dir.path(), &["cache", "clean", "--older-than", "5"]);
    let stdout = text(&out.stdout);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(stdout.contains("removed 1 cache file ("), "{stdout}");
    assert!(stdout.contains("kept 2"), "{stdout}");
    let left = cache_files(&cache);
    assert_eq!(left.len(), 2, "{left:?}");
    assert!(!left.contains(&light_name), "{left:?}");

    let out = run(dir.path(), &["cache", "clean", "--older-than", "NaN"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        text(&out.stderr).contains("--older-than must be a number of days"),
        "{}",
        text(&out.stderr)
    );

    // $TRANSLUCENT_CACHE_DIR moves the default folder: cleaning it leaves this one alone...
    let elsewhere = crate::util::command(dir.path())
        .args(["cache", "clean"])
        .env("TRANSLUCENT_CACHE_DIR", dir.path().join("elsewhere"))
        .output()
        .unwrap();
    assert!(elsewhere.status.success(), "{}", text(&elsewhere.stderr));
    assert!(
        text(&elsewhere.stdout).starts_with(&format!("{}: no cache folder", dir.path().join("elsewhere").display()))
    );
    assert_eq!(cache_files(&cache).len(), 2);
    // ...and a folder named on the command line is cleaned of every cache file, only those.
    let out = run(dir.path(), &["cache", "clean", "translucent-cache"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(
        text(&out.stdout).contains("removed 2 cache files"),
        "{}",
        text(&out.stdout)
    );
    assert!(cache_files(&cache).is_empty());
    assert!(cache.join("notes.txt").is_file());
    // Issue 31: the lock files went with their caches.
    assert_eq!(entries(&cache), ["notes.txt"]);
}

/// Issue 31: `TRANSLUCENT_CACHE_MAX` caps the cache folder. A bad value is refused before any
/// work; past the cap a render evicts the least recently used files once its own are in place
/// (here a cap below one file's size evicts both of this render's), lock files with them.
#[test]
fn the_cache_cap_evicts_after_a_render_and_a_bad_cap_is_refused_first() {
    let dir = tempfile::tempdir().unwrap();
    let cache = dir.path().join("translucent-cache");
    std::fs::write(dir.path().join("scene.toml"), SCENE).unwrap();
    let small = ["--cache-resolution", "16", "--light-cache-resolution", "8", "--no-png"];
    let render = |cap: &str| {
        crate::util::command(dir.path())
            .args([&["render", "scene.toml"][..], &small].concat())
            .env("TRANSLUCENT_CACHE_MAX", cap)
            .output()
            .unwrap()
    };
    let out = render("lots");
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
    assert!(
        text(&out.stderr).contains("TRANSLUCENT_CACHE_MAX=\"lots\""),
        "{}",
        text(&out.stderr)
    );
    assert_eq!(entries(dir.path()), ["scene.toml"], "work was done");

    // A cap far above: nothing evicted, nothing said.
    let out = render("1G");
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(!text(&out.stderr).contains("evicted"), "{}", text(&out.stderr));
    assert_eq!(cache_files(&cache).len(), 2);
    let out = render("1k");
    let stderr = text(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains("cache: evicted 2 least recently used files ("),
        "{stderr}"
    );
    assert!(stderr.contains("TRANSLUCENT_CACHE_MAX = 1.0 kB"), "{stderr}");
    assert!(entries(&cache).is_empty(), "{:?}", entries(&cache));
}
