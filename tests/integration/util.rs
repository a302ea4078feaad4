//! The one harness that starts the built binary (as ripgrep's `tests/util.rs`): in the test's
//! own folder, without the caller's `TRANSLUCENT_CACHE_DIR`, so the default cache is that
//! folder's `translucent-cache/` and no test reads or writes another's caches or the user's
//! (a test that wants another folder sets the variable on [`command`]).

use std::path::Path;
use std::process::{Command, Output};

/// The built `translucent`, to run in `dir` (see the module doc); add arguments and run.
pub fn command(dir: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_translucent"));
    c.current_dir(dir).env_remove("TRANSLUCENT_CACHE_DIR");
    c
}

/// Runs `translucent ARGS` in `dir`.
pub fn run(dir: &Path, args: &[&str]) -> Output {
    command(dir).args(args).output().expect("the binary runs")
}

/// Runs `translucent ARGS` in `dir`, which must succeed; its standard error.
pub fn ok(dir: &Path, args: &[&str]) -> String {
    let out = run(dir, args);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{args:?} failed: {err}");
    err
}

/// Runs `translucent ARGS` in `dir`, which must fail (without a panic); its standard error.
pub fn fails(dir: &Path, args: &[&str]) -> String {
    let out = run(dir, args);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!out.status.success(), "{args:?} should fail");
    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
    err
}
