//! One error style (issues 10 and 23): library code returns typed errors; `anyhow` is used
//! only at the CLI edge, `src/cli/` and `src/main.rs` (the binary). This reads every Rust file
//! of the library (`src/` without the CLI, and the workspace crates under `crates/`) and fails
//! on any code line that uses `anyhow` (comments may name it), and on any public function
//! (`pub fn`; `pub(crate)` and narrower are internal) whose error type is a bare `String`.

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

/// The public functions of Rust source `text` that return `Result<_, String>`: each as its
/// line number and signature (from `pub fn` to the body's `{` or the declaration's `;`).
fn string_error_fns(text: &str) -> Vec<(usize, String)> {
    let mut found = Vec::new();
    let code: String = text
        .lines()
        .map(|l| if l.trim_start().starts_with("//") { "" } else { l })
        .collect::<Vec<_>>()
        .join("\n");
    let mut from = 0;
    while let Some(at) = code[from..].find("pub fn ") {
        let start = from + at;
        from = start + 7;
        // `pub fn` as a word (not `xpub fn`), so `pub(crate) fn` is never matched.
        if code[..start].ends_with(|c: char| c.is_alphanumeric() || c == '_') {
            continue;
        }
        let end = code[start..].find(['{', ';']).map_or(code.len(), |e| start + e);
        let sig: String = code[start..end].split_whitespace().collect::<Vec<_>>().join(" ");
        let Some((_, ret)) = sig.split_once(") -> ") else {
            continue;
        };
        let ret = ret.trim_end_matches(|c: char| c.is_whitespace() || c == ',');
        let ret = ret.split(" where ").next().unwrap_or(ret);
        if ret.contains("Result<") && ret.replace(' ', "").ends_with(",String>") {
            found.push((code[..start].matches('\n').count() + 1, sig));
        }
    }
    found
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
fn the_detector_sees_public_functions_that_return_string_errors() {
    let text = "pub fn a() -> Result<(), String> {}\n\
                pub(crate) fn b() -> Result<(), String> {}\n\
                fn c() -> Result<(), String> {}\n\
                // pub fn d() -> Result<(), String> {}\n\
                pub fn e(\n    x: u32,\n) -> std::result::Result<Vec<u8>, String> {}\n\
                pub fn f() -> Result<String, Error> {}\n\
                pub fn g<T>(t: T) -> Result<T, String>\nwhere\n    T: Copy,\n{}\n\
                pub fn h() -> Option<String> {}\n";
    let found: Vec<usize> = string_error_fns(text).iter().map(|f| f.0).collect();
    assert_eq!(found, [1, 5, 9], "{:?}", string_error_fns(text));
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
    let mut string_errors = Vec::new();
    for path in library {
        let text = std::fs::read_to_string(path).unwrap();
        for (line, sig) in string_error_fns(&text) {
            string_errors.push(format!("{}:{line}: {sig}", path.strip_prefix(root).unwrap().display()));
        }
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
    assert!(
        string_errors.is_empty(),
        "public library functions return `Result<_, String>` (return a typed error: a thiserror \
         enum or struct naming what failed):\n{}",
        string_errors.join("\n")
    );
}
