//! One error style (issue 10): library code returns typed errors; `anyhow` is used only at the
//! CLI edge, `src/cli/` and `src/main.rs` (the binary). This reads every Rust file of the
//! library (`src/` without the CLI, and the workspace crates under `crates/`) and fails on
//! any code line that uses `anyhow` (comments may name it).

use std::path::{Path, PathBuf};

/// True when a line of Rust code (not a comment) uses the `anyhow` crate.
fn uses_anyhow(line: &str) -> bool {
    let code = line.trim_start();
    if code.starts_with("//") {
        return false;
    }
    let code = code.split("//").next().unwrap_or("");
    ["anyhow::", "anyhow!", "use anyhow", "extern crate anyhow", "anyhow ::"]
        .iter()
        .any(|p| code.contains(p))
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
        let path = entry.unwrap().path();
        if path.is_dir() {
            if path.file_name().is_some_and(|n| n == "target") {
                continue;
            }
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

#[test]
fn the_detector_sees_every_form_of_use_and_skips_comments() {
    for used in [
        "use anyhow::Context;",
        "pub fn f() -> anyhow::Result<()> {",
        "    anyhow::bail!(\"x\");",
        "    return Err(anyhow!(\"x\"));",
        "let x = 1; use anyhow::Result; // not a comment before it",
    ] {
        assert!(uses_anyhow(used), "{used}");
    }
    for comment in [
        "/// what `anyhow`'s `{:#}` prints",
        "// anyhow::Result was used here",
        "let anyhow_free = 1;",
    ] {
        assert!(!uses_anyhow(comment), "{comment}");
    }
}

#[test]
fn library_code_does_not_use_anyhow() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    rust_files(&root.join("src"), &mut files);
    rust_files(&root.join("crates"), &mut files);
    let cli = root.join("src/cli");
    let main = root.join("src/main.rs");
    let library: Vec<&PathBuf> = files.iter().filter(|p| !p.starts_with(&cli) && **p != main).collect();
    // The walk reaches the library (so the check cannot pass on an empty list).
    for must in [
        "src/lib.rs",
        "src/prepare/mod.rs",
        "src/image/exr_io.rs",
        "src/scene/build.rs",
    ] {
        assert!(library.iter().any(|p| p.ends_with(must)), "{must} not scanned");
    }
    let mut found = Vec::new();
    for path in library {
        let text = std::fs::read_to_string(path).unwrap();
        for (i, line) in text.lines().enumerate() {
            if uses_anyhow(line) {
                found.push(format!(
                    "{}:{}: {}",
                    path.strip_prefix(root).unwrap().display(),
                    i + 1,
                    line.trim()
                ));
            }
        }
    }
    assert!(
        found.is_empty(),
        "library code uses anyhow (return a typed error; anyhow belongs to src/cli and src/main.rs):\n{}",
        found.join("\n")
    );
}
