//! Command-line interface: one file per subcommand, each an `Args` struct and a `run`.
//!
//! Standard output is written with [`outln!`], which returns write errors instead of
//! panicking as `println!` does; `main` treats a broken pipe (`translucent info x | head -1`)
//! as a quiet, successful end of output, as ripgrep and the coreutils do. Standard error is
//! written with `errln!`, which ignores write errors (`eprintln!` panics on them).

/// `println!` that returns a write error (a closed pipe) from the enclosing function with `?`.
macro_rules! outln {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout(), $($t)*)?
    }};
}

/// `eprintln!` that never panics: a failed write to standard error (a full disk, a closed
/// descriptor, a pipe whose reader is gone) is ignored, since there is nowhere left to report
/// it, and must not turn a finished render into a panic (exit 101).
macro_rules! errln {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($t)*);
    }};
}

pub mod bake;
pub mod cache;
pub mod cache_args;
pub mod compare;
pub mod frame_pattern;
pub mod info;
pub mod merge;
pub mod preview;
pub mod progress;
pub mod render;

use std::path::Path;

use clap::{Parser, Subcommand};

use translucent::scene::{LoadedScene, SceneSource, DEFAULT_SCENE};

/// translucent: a CPU renderer for translucent materials.
#[derive(Debug, Parser)]
#[command(name = "translucent", version, about, long_about = None)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Render a scene (the built-in default scene when none is given) to EXR and PNG.
    Render(Box<render::RenderArgs>),
    /// Print a validated scene with every default filled in, and the estimated work.
    Info(info::InfoArgs),
    /// Bake every procedural density and colour field of a scene into cache grids.
    Bake(bake::BakeArgs),
    /// Compare two EXR images: RMSE, relative errors, PSNR, optional error heatmap.
    Compare(compare::CompareArgs),
    /// Join the EXR tiles of one image (`render --tile I/N` or `--crop`) into the full image.
    Merge(merge::MergeArgs),
    /// List or remove the cache files ($TRANSLUCENT_CACHE_DIR, else ./translucent-cache).
    Cache(cache::CacheArgs),
    /// Show a scene in a window (X11) as it renders, again after each save of its files; S
    /// writes the image as EXR, Esc or Q quits.
    Preview(preview::PreviewArgs),
}

/// Runs a parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Render(a) => render::run(*a),
        Command::Info(a) => info::run(a),
        Command::Bake(a) => bake::run(a),
        Command::Compare(a) => compare::run(a),
        Command::Cache(a) => cache::run(a),
        Command::Merge(a) => merge::run(a),
        Command::Preview(a) => preview::run(a),
    }
}

/// Loads the scene at `path`, or the built-in default scene when `path` is `None`.
pub fn load(path: Option<&Path>) -> anyhow::Result<LoadedScene> {
    Ok(source(path)?.build(None)?)
}

/// Reads and parses the scene at `path` (or the built-in default scene) for flags to edit
/// before its build.
pub fn source(path: Option<&Path>) -> anyhow::Result<SceneSource> {
    match path {
        Some(p) => Ok(SceneSource::read(p)?),
        None => Ok(SceneSource::parse("<built-in default scene>", DEFAULT_SCENE)?),
    }
}

/// True when `e` was caused by writing to a closed pipe (EPIPE): the reader stopped reading,
/// which is a normal end of output, not a failure.
pub fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

/// `1234567` as `1,234,567` (the library's, which `info`'s text uses too).
pub use translucent::info::thousands;
