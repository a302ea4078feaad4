//! `translucent bake SCENE.toml [-o DIR] [--voxel-size H | --resolution N] [--half] [--format tcache|vdb]
//! [--no-light-cache]`: density and colour caches, then light caches (from the baked fields).

use std::path::PathBuf;
use translucent::scene::guard_rails::guard_rails;

use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use super::cache_args::{apply_overrides, CacheFlagNames};
use super::{source, thousands};
use translucent::prepare::dipole_cache::{self, DipoleReport};
use translucent::prepare::light_cache::{self, LightCacheKind, LightReport};
use translucent::prepare::ms_cache::{self, MsReport};
use translucent::prepare::vdb_files::write_object_files;
use translucent::prepare::{default_dir, prepare_fields, CacheMode, FieldReport, PrepareOptions};

/// Arguments of `translucent bake`.
#[derive(Debug, Args)]
pub struct BakeArgs {
    /// Scene file (TOML). Without one, the built-in default scene.
    pub scene: Option<PathBuf>,
    /// Output folder (default: $TRANSLUCENT_CACHE_DIR or ./translucent-cache, where
    /// `render --cache auto` looks).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Voxel edge length, scene units.
    #[arg(long, conflicts_with = "resolution")]
    pub voxel_size: Option<f32>,
    /// Voxels across each object's largest extent.
    #[arg(long)]
    pub resolution: Option<u32>,
    /// Store voxels as f16.
    #[arg(long)]
    pub half: bool,
    /// Worker threads (default: all cores).
    #[arg(short = 'j', long)]
    pub threads: Option<usize>,
    /// No progress bar.
    #[arg(short, long)]
    pub quiet: bool,
    /// Do not bake light caches (the density and colour caches only).
    #[arg(long)]
    pub no_light_cache: bool,
    /// Output format: `tcache` (translucent's caches, what `render` reads) or `vdb` (one
    /// OpenVDB file per object with grids `density` and `color`, for other tools).
    #[arg(long, value_enum, default_value_t = BakeFormat::Tcache)]
    pub format: BakeFormat,
}

/// File format of `translucent bake`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum BakeFormat {
    /// `.tcache` files named by their key, found by `render --cache auto|DIR`.
    Tcache,
    /// `.vdb` files, one per object.
    Vdb,
}

/// Runs `translucent bake`.
pub fn run(args: BakeArgs) -> anyhow::Result<()> {
    // A bad cap is refused before any work.
    translucent::prepare::cache_folder::cap_from_env()?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads.unwrap_or(0))
        .build()?;
    // Loading decodes VDB grids in parallel: on this pool, so --threads holds there too.
    let mut scene_source = source(args.scene.as_deref())?;
    let names = CacheFlagNames {
        voxel_size: "--voxel-size",
        resolution: "--resolution",
        half: "--half",
    };
    apply_overrides(&mut scene_source, &names, args.voxel_size, args.resolution, args.half);
    let loaded = pool.install(|| scene_source.build(None))?;
    for r in guard_rails(&loaded.desc, &loaded.scene) {
        errln!("warning: {r}");
    }
    let mut scene = loaded.scene;
    let dir = args.output.clone().unwrap_or_else(default_dir);
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr())
    };
    bar.set_style(
        ProgressStyle::with_template("{spinner} baking [{bar:40}] {percent:>3}% bricks {pos}/{len}")
            .expect("valid template")
            .progress_chars("=> "),
    );
    let progress = |done: u64, total: u64| {
        bar.set_length(total);
        bar.set_position(done);
    };
    let opts = PrepareOptions {
        cache: CacheMode::Dir(dir.clone()),
        force_bake: true,
        progress: Some(&progress),
        ..Default::default()
    };
    let start = std::time::Instant::now();
    let reports = pool.install(|| prepare_fields(&mut scene, &opts))?;
    bar.finish_and_clear();
    if reports.is_empty() {
        outln!("nothing to bake: the scene has no procedural density or colour field");
    }
    if args.format == BakeFormat::Vdb {
        for path in write_object_files(&scene, &reports, &dir)? {
            outln!("wrote {}", path.display());
        }
        // The caches were only the means: remove the .tcache files this bake wrote, and their
        // (released) lock files.
        // Files the scene names stay: they are what its renders read.
        for r in reports.iter().filter(|r| r.baked.is_some() && !r.named) {
            let _ = translucent::prepare::cache_folder::remove_cache_file(&r.path);
        }
    } else {
        for r in &reports {
            print_report(r)?;
        }
    }
    outln!(
        "baked {} field(s) into {} in {:.2} s",
        reports.len(),
        dir.display(),
        start.elapsed().as_secs_f64()
    );
    if args.format == BakeFormat::Tcache && !args.no_light_cache {
        let start = std::time::Instant::now();
        let mode = CacheMode::Dir(dir.clone());
        let (caches, lights) = pool.install(|| light_cache::apply(&scene, &mode, true, Some(&progress)))?;
        bar.finish_and_clear();
        for r in &lights {
            print_light_report(r)?;
        }
        outln!(
            "baked {} light cache(s) into {} in {:.2} s",
            lights.len(),
            dir.display(),
            start.elapsed().as_secs_f64()
        );
        let (_, multiple) = pool.install(|| ms_cache::apply(&scene, &caches, &mode, true, Some(&progress)))?;
        bar.finish_and_clear();
        for r in &multiple {
            print_ms_report(r, false)?;
        }
        let (_, dipoles) = pool.install(|| dipole_cache::apply(&scene, &mode, true))?;
        for r in &dipoles {
            print_dipole_report(r, false)?;
        }
    }
    super::cache::enforce_cap(&dir, args.quiet)?;
    Ok(())
}

/// Prints what happened to a dipole cloud's irradiance points: on stderr (`render`) or stdout
/// (`bake`).
pub fn print_dipole_report(r: &DipoleReport, stderr: bool) -> std::io::Result<()> {
    let what = format!("dipole cloud of object {} ({} points)", r.object, r.points);
    let line = match r.computed_seconds {
        Some(s) => {
            let verb = if r.rebake_reason.is_some() {
                "re-computed"
            } else {
                "computed"
            };
            format!(
                "{what}: {verb} into {} ({s:.2} s){}",
                written_to(&r.path),
                unusable_because(&r.rebake_reason)
            )
        }
        None => format!("{what}: from {}", r.path.display()),
    };
    print_report_line(&line, stderr)
}

/// Prints what happened to a multiple-scattering cache: on stderr (`render`) or stdout
/// (`bake`).
pub fn print_ms_report(r: &MsReport, stderr: bool) -> std::io::Result<()> {
    let s = r.settings;
    let what = format!(
        "multiple-scattering cache of object {} ({} voxels across, {} paths per voxel, band {})",
        r.object, s.resolution, s.paths, s.order
    );
    let line = match &r.baked {
        Some(b) => {
            let verb = if r.rebake_reason.is_some() { "re-baked" } else { "baked" };
            format!(
                "{what}: {verb} into {} ({:.2} s, {} voxels, {:.1} MB in memory){}",
                written_to(&r.path),
                b.seconds,
                b.evaluations,
                r.memory_bytes as f64 / 1e6,
                unusable_because(&r.rebake_reason)
            )
        }
        None => format!("{what}: from {}", r.path.display()),
    };
    print_report_line(&line, stderr)
}

/// Where a cache computed now went: its file, or memory (an empty path).
fn written_to(path: &std::path::Path) -> String {
    if path.as_os_str().is_empty() {
        "memory (--light-cache off: not written)".to_string()
    } else {
        path.display().to_string()
    }
}

/// The report's tail naming why an earlier file was not used (empty when there was none).
fn unusable_because(reason: &Option<String>) -> String {
    reason
        .as_ref()
        .map(|w| format!(": previous file unusable: {w}"))
        .unwrap_or_default()
}

/// One report line on stderr (`render`) or stdout (`bake`).
fn print_report_line(line: &str, stderr: bool) -> std::io::Result<()> {
    if stderr {
        errln!("{line}");
    } else {
        outln!("{line}");
    }
    Ok(())
}

/// Prints what a light-cache bake produced.
pub fn print_light_report(r: &LightReport) -> std::io::Result<()> {
    match r.kind {
        LightCacheKind::MarchedExact => {
            outln!(
                "light {} over object {}: no cache, marched: the exact connection through a refractive boundary is not cached",
                r.light,
                r.object
            );
            return Ok(());
        }
        LightCacheKind::MarchedRough => {
            outln!(
                "light {} over object {}: no cache, marched: an area or environment light's connection through a rough refractive boundary is not cached",
                r.light,
                r.object
            );
            return Ok(());
        }
        LightCacheKind::MarchedFlagged { fraction } => {
            outln!(
                "light {} over object {}: baked into {}, not used: {:.0} % of its cells are above the {:.0} % interpolation error bound (at most {:.0} %), marched",
                r.light,
                r.object,
                r.path.display(),
                100.0 * fraction,
                100.0 * translucent::integrator::light_cache::CELL_ERROR_BOUND,
                100.0 * translucent::prepare::light_cache::MAX_FLAGGED_FRACTION
            );
            return Ok(());
        }
        LightCacheKind::Marched { choice } => {
            outln!(
                "light {} over object {}: no cache, marched with render.light_samples shadow rays per view step",
                r.light,
                r.object
            );
            if let Some(c) = choice {
                outln!(
                    "  SH rule        source half-angle {:.1} deg, g = {}: {}",
                    c.theta.to_degrees(),
                    c.g,
                    c.why_marched(&translucent::integrator::sh_light_cache::ShSettings::default())
                );
            }
            return Ok(());
        }
        LightCacheKind::Sh { settings, choice } => {
            outln!(
                "light {} over object {}: SH light cache (band {}, {} grids, first {})",
                r.light,
                r.object,
                settings.order,
                settings.grids(),
                r.path.display()
            );
            outln!(
                "  SH rule        source half-angle {:.1} deg, g = {}: predicted truncation error {:.1} % (bound {:.0} %)",
                choice.theta.to_degrees(),
                choice.g,
                100.0 * choice.predicted_error,
                100.0 * settings.max_error
            );
        }
        LightCacheKind::Delta => outln!("light {} over object {}: {}", r.light, r.object, r.path.display()),
    }
    outln!(
        "  grid           {} x {} x {} voxels, {} allocated bricks ({} voxels of 4 channels)",
        r.dims[0],
        r.dims[1],
        r.dims[2],
        thousands(r.allocated_bricks as u64),
        thousands(r.allocated_bricks as u64 * 512)
    );
    outln!(
        "  bytes          {} on disk, {} in memory",
        thousands(r.file_bytes),
        thousands(r.memory_bytes as u64)
    );
    if matches!(r.kind, LightCacheKind::Delta | LightCacheKind::Sh { .. }) && r.flagged_cells == 0 {
        outln!(
            "  computed       none: no cell's estimated interpolation error is above {:.0} % (over a mesh no cell is estimated: the corner-spread test decides per lookup)",
            100.0 * translucent::integrator::light_cache::CELL_ERROR_BOUND
        );
    } else if matches!(r.kind, LightCacheKind::Delta | LightCacheKind::Sh { .. }) {
        outln!(
            "  computed       {} cells ({:.2} % of the {} cells lookups reach) whose estimated interpolation error is above {:.0} %: lookups there compute the connection",
            thousands(r.flagged_cells),
            100.0 * r.flagged_cells as f64 / r.reached_cells.max(1) as f64,
            thousands(r.reached_cells),
            100.0 * translucent::integrator::light_cache::CELL_ERROR_BOUND
        );
    }
    if let Some(s) = &r.baked {
        let per_voxel = match r.kind {
            LightCacheKind::Sh { settings, .. } => settings.samples,
            _ => 1,
        };
        outln!(
            "  bake           {:.3} s, {} voxels ({:.2} M voxels/s), {per_voxel} marched light connection(s) each",
            s.seconds,
            thousands(s.evaluations),
            s.evaluations as f64 / s.seconds.max(1e-9) / 1e6
        );
    }
    Ok(())
}

/// Prints what a bake produced.
pub fn print_report(r: &FieldReport) -> std::io::Result<()> {
    let voxels = r.allocated_bricks as u64 * 512;
    outln!(
        "object {} ({}), {}: {}",
        r.object,
        r.material,
        r.role.name(),
        r.path.display()
    );
    outln!(
        "  grid           {} x {} x {} voxels, {} bricks of 8^3",
        r.dims[0],
        r.dims[1],
        r.dims[2],
        thousands(r.table_bricks as u64)
    );
    outln!(
        "  allocated      {} bricks ({} voxels), {} constant tiles, {} background",
        thousands(r.allocated_bricks as u64),
        thousands(voxels),
        thousands(r.tile_bricks as u64),
        thousands((r.table_bricks - r.allocated_bricks - r.tile_bricks) as u64)
    );
    outln!(
        "  bytes          {} on disk, {} in memory ({} payload, sparse overhead {:.2} %)",
        thousands(r.file_bytes),
        thousands(r.memory_bytes as u64),
        thousands(r.payload_bytes as u64),
        if r.payload_bytes > 0 {
            (r.memory_bytes as f64 / r.payload_bytes as f64 - 1.0) * 100.0
        } else {
            0.0
        }
    );
    match &r.baked {
        Some(s) => outln!(
            "  bake           {:.3} s, {} evaluations ({:.1} M voxels/s)",
            s.seconds,
            thousands(s.evaluations),
            s.evaluations as f64 / s.seconds.max(1e-9) / 1e6
        ),
        None => outln!("  loaded from disk"),
    }
    Ok(())
}
