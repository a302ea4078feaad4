//! What the built executable writes, and what it must never do while writing: replace
//! anything but a regular file (a FIFO, a device, a symbolic link), panic when standard error
//! cannot be written, leave killed writers' temporaries for ever, or find an unwritable
//! output folder only after the render.

use std::path::Path;
use std::process::{Command, Output};

/// A scene that renders in a moment (no fields to bake).
const SCENE: &str = r#"
[camera]
position = [0.0, 0.0, 4.0]
resolution = [8, 6]
[render]
view_steps = 4
shadow_steps = 4
spp = 1
[[lights]]
type = "point"
position = [2.0, 3.0, 3.0]
intensity = [20.0, 20.0, 20.0]
[materials.wax]
type = "translucent"
sigma_a = [0.1, 0.2, 0.4]
sigma_s = [2.0, 2.0, 2.0]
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

/// A folder holding `scene.toml` and its render `a.exr`.
fn rendered() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("scene.toml"), SCENE).unwrap();
    let out = translucent(
        dir.path(),
        &[
            "render",
            "scene.toml",
            "-o",
            "a.exr",
            "--no-png",
            "--cache",
            "off",
            "--light-cache",
            "off",
            "-q",
        ],
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    dir
}

/// Issue 25, item 3: `compare --heatmap PATH` renamed its PNG over whatever PATH was (run as
/// root it replaced a device node). A FIFO and a symbolic link are refused and left as they
/// were (the link's target too), by `compare --heatmap`, `render -o` and `merge -o`.
#[cfg(unix)]
#[test]
fn outputs_never_replace_a_fifo_or_a_symbolic_link() {
    let dir = rendered();
    let d = dir.path();
    let made = Command::new("mkfifo").arg(d.join("fifo.png")).status();
    let fifo = made.is_ok_and(|s| s.success());
    std::fs::write(d.join("target.png"), b"kept").unwrap();
    std::os::unix::fs::symlink("target.png", d.join("link.png")).unwrap();
    std::os::unix::fs::symlink("a.exr", d.join("link.exr")).unwrap();
    let mut cases: Vec<Vec<&str>> = vec![
        vec!["compare", "a.exr", "a.exr", "--heatmap", "link.png"],
        vec![
            "render",
            "scene.toml",
            "-o",
            "link.exr",
            "--no-png",
            "--cache",
            "off",
            "--light-cache",
            "off",
            "-q",
        ],
        vec![
            "render",
            "scene.toml",
            "-o",
            "link.png",
            "--cache",
            "off",
            "--light-cache",
            "off",
            "-q",
        ],
        vec!["merge", "a.exr", "-o", "link.exr"],
    ];
    if fifo {
        cases.push(vec!["compare", "a.exr", "a.exr", "--heatmap", "fifo.png"]);
        cases.push(vec![
            "render",
            "scene.toml",
            "-o",
            "fifo.png",
            "--cache",
            "off",
            "--light-cache",
            "off",
            "-q",
        ]);
    }
    let exr = std::fs::read(d.join("a.exr")).unwrap();
    for args in cases {
        let out = translucent(d, &args);
        let stderr = text(&out.stderr);
        assert!(!out.status.success(), "{args:?} succeeded");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        assert!(
            stderr.contains("symbolic link") || stderr.contains("not a regular file"),
            "{args:?}: {stderr}"
        );
        let link = |n: &str| std::fs::symlink_metadata(d.join(n)).unwrap().file_type().is_symlink();
        assert!(link("link.png") && link("link.exr"), "{args:?} replaced a link");
        assert_eq!(std::fs::read(d.join("target.png")).unwrap(), b"kept");
        assert_eq!(std::fs::read(d.join("a.exr")).unwrap(), exr);
        if fifo {
            use std::os::unix::fs::FileTypeExt;
            let t = std::fs::symlink_metadata(d.join("fifo.png")).unwrap().file_type();
            assert!(t.is_fifo(), "{args:?} replaced the FIFO");
        }
        let left: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.contains(".tmp-"))
            .collect();
        assert!(left.is_empty(), "{args:?} left {left:?}");
    }
}

/// Issue 25, item 8: `-o r.%065536d.exr` (or as many `#`) panicked in the formatter (exit
/// 101); a frame pattern wider than 64 digits is a usage error naming it, before any work.
#[test]
fn frame_patterns_of_65536_digits_are_refused_not_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("scene.toml"), SCENE).unwrap();
    let hashes = format!("r.{}.exr", "#".repeat(65_536));
    for o in ["r.%065536d.exr", "r.%0999999999999999999999999d.exr", hashes.as_str()] {
        let out = translucent(dir.path(), &["render", "scene.toml", "--frame", "3", "-o", o, "-q"]);
        let stderr = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{stderr}");
        assert!(
            stderr.contains("frame pattern") && stderr.contains("at most 64"),
            "{stderr}"
        );
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .flatten()
        .map(|e| e.file_name())
        .collect();
    assert_eq!(names.len(), 1, "nothing but the scene: {names:?}");
}

/// Runs `translucent args` in `dir` with standard error on `/dev/full`: every write to it
/// fails with ENOSPC (not EPIPE).
#[cfg(target_os = "linux")]
fn stderr_full(dir: &Path, args: &[&str]) -> Output {
    let full = std::fs::OpenOptions::new().write(true).open("/dev/full").unwrap();
    Command::new(env!("CARGO_BIN_EXE_translucent"))
        .args(args)
        .current_dir(dir)
        .stderr(std::process::Stdio::from(full))
        .output()
        .unwrap()
}

/// Issue 25, item 6: with standard error full, `render` exited 101 before rendering (a panic
/// in `eprintln!`) and `merge` after writing. Both now finish their work and exit 0 (and a
/// failing command still exits 2, its message lost).
#[cfg(target_os = "linux")]
#[test]
fn a_full_standard_error_is_no_panic() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("scene.toml"), SCENE).unwrap();
    // Progress lines, cache lines, the summary: every kind of standard-error output.
    let out = stderr_full(
        d,
        &[
            "render",
            "scene.toml",
            "-o",
            "a.exr",
            "--cache",
            "auto",
            "--light-cache",
            "off",
        ],
    );
    assert_eq!(out.status.code(), Some(0), "render: {:?}", out.status);
    assert!(d.join("a.exr").is_file() && d.join("a.png").is_file());
    let out = stderr_full(d, &["merge", "a.exr", "-o", "m.exr"]);
    assert_eq!(out.status.code(), Some(0), "merge: {:?}", out.status);
    assert!(d.join("m.exr").is_file());
    let out = stderr_full(d, &["render", "missing.toml"]);
    assert_eq!(out.status.code(), Some(2), "a failure: {:?}", out.status);
}

/// Issue 25, item 12: a killed render or merge left `.NAME.tmp-PID` beside its output for
/// ever. Its writer gone (the temporary's lock free), the next write of NAME removes it.
#[test]
fn a_killed_writers_temporaries_are_removed_by_the_next_write() {
    let dir = rendered();
    let d = dir.path();
    let stale = [".a.exr.tmp-999999991", ".a.png.tmp-999999992", ".m.exr.tmp-999999993"];
    for s in stale {
        std::fs::write(d.join(s), b"partial").unwrap();
    }
    let fast = ["--cache", "off", "--light-cache", "off", "-q"];
    let out = translucent(d, &[&["render", "scene.toml", "-o", "a.exr"][..], &fast].concat());
    assert!(out.status.success(), "{}", text(&out.stderr));
    let out = translucent(d, &["merge", "a.exr", "-o", "m.exr", "--no-png"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    for s in stale {
        assert!(!d.join(s).exists(), "{s} left behind");
    }
}

/// Issue 25, item 13: an unwritable output folder was found only after the whole render
/// (a missing one before it); `merge -o A.exr` replaced its own input tile A. Both are
/// refused before any work, and A is left as it was.
#[cfg(target_os = "linux")]
#[test]
fn unwritable_folders_and_a_merge_onto_its_own_tile_are_refused_first() {
    let dir = rendered();
    let d = dir.path();
    let fast = ["--cache", "off", "--light-cache", "off"];
    // /proc takes no new file, even for root (permissions would not stop root).
    let out = translucent(
        d,
        &[&["render", "scene.toml", "-o", "/proc/out.exr"][..], &fast].concat(),
    );
    let stderr = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("cannot write in the folder /proc"), "{stderr}");
    assert!(!stderr.contains("rendered"), "refused after the render: {stderr}");
    let exr = std::fs::read(d.join("a.exr")).unwrap();
    for args in [
        &["merge", "a.exr", "-o", "a.exr", "--no-png"][..],
        &["merge", "a.exr", "-o", "./a.exr", "--no-png"],
        &["merge", "a.exr", "-o", "b.exr", "--png", "a.exr"],
    ] {
        let out = translucent(d, args);
        let stderr = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(
            stderr.contains("is also the tile a.exr") || stderr.contains("must end in .png"),
            "{args:?}: {stderr}"
        );
        assert_eq!(
            std::fs::read(d.join("a.exr")).unwrap(),
            exr,
            "{args:?} replaced its tile"
        );
    }
    let out = translucent(d, &["merge", "a.exr", "-o", "/proc/m.exr", "--no-png"]);
    assert!(
        text(&out.stderr).contains("cannot write in the folder /proc"),
        "{}",
        text(&out.stderr)
    );
}
