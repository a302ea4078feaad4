//! `translucent render [SCENE.toml] [-o OUT.exr] [--png OUT.png] [--threads N] [--stats]
//! [--integrator fast|reference] [--max-scatter K]`.

use std::path::PathBuf;

use anyhow::Context;
use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use super::cache_args::{apply_overrides, CacheOverrides};
use super::{load, thousands};
use translucent::image::exr_io::write_exr;
use translucent::image::png_out::write_png;
use translucent::prepare::{default_dir, prepare, CacheMode, IntegratorKind, PrepareOptions};
use translucent::render::render;
use translucent::stats::Stats;

/// Arguments of `translucent render`.
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// Scene file (TOML). Without one, the built-in default scene is rendered.
    pub scene: Option<PathBuf>,
    /// EXR output (linear, with layers).
    #[arg(short, long, default_value = "render.exr")]
    pub output: PathBuf,
    /// PNG output (sRGB); defaults to the EXR path with a .png extension.
    #[arg(long)]
    pub png: Option<PathBuf>,
    /// Do not write a PNG.
    #[arg(long)]
    pub no_png: bool,
    /// Also write the named layers side by side as one sRGB PNG, e.g.
    /// `--layers-png layers.png --layers single,multiple,combined`.
    #[arg(long)]
    pub layers_png: Option<PathBuf>,
    /// Layers for `--layers-png`, comma separated (`combined` is the full image).
    #[arg(long, default_value = "surface,single,multiple,combined", value_delimiter = ',')]
    pub layers: Vec<String>,
    /// Worker threads (default: all cores).
    #[arg(short = 'j', long)]
    pub threads: Option<usize>,
    /// Print detailed statistics.
    #[arg(long)]
    pub stats: bool,
    /// Override the scene's samples per pixel.
    #[arg(long)]
    pub spp: Option<u32>,
    /// Override the scene's PNG exposure, stops.
    #[arg(long, allow_hyphen_values = true)]
    pub exposure: Option<f32>,
    /// Override the scene's image size, e.g. 320x240.
    #[arg(long, value_parser = parse_resolution)]
    pub size: Option<(u32, u32)>,
    /// Density and colour caches: `auto` (use matching caches in $TRANSLUCENT_CACHE_DIR or
    /// ./translucent-cache, baking missing ones), `off` (evaluate noise procedurally) or a folder.
    #[arg(long, default_value = "auto")]
    pub cache: String,
    /// Light caches (what each light delivers to each translucent object, baked once): `auto`
    /// (the folder of --cache auto, baking missing or stale ones), `off` (march every shadow
    /// ray) or a folder. Fast integrator only.
    #[arg(long, default_value = "auto")]
    pub light_cache: String,
    /// Voxels across each translucent object for light caches (overrides
    /// render.light_cache_resolution).
    #[arg(long)]
    pub light_cache_resolution: Option<u32>,
    /// Cache grid overrides.
    #[command(flatten)]
    pub cache_overrides: CacheOverrides,
    /// No progress bar.
    #[arg(short, long)]
    pub quiet: bool,
    /// `fast`: single scattering by marching plus the dipole; `reference`: the brute-force
    /// Monte Carlo volumetric path tracer that checks it (slow; raise --spp).
    #[arg(long, value_enum, default_value = "fast")]
    pub integrator: IntegratorArg,
    /// With `--integrator reference`: at most K scattering events per path (1 gives the
    /// single-scattering integrator's quantity). Default: unlimited.
    #[arg(long, value_name = "K")]
    pub max_scatter: Option<u32>,
}

/// The `--integrator` values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum IntegratorArg {
    /// Single scattering by marching, plus the dipole.
    Fast,
    /// Brute-force volumetric path tracing.
    Reference,
}

fn integrator(args: &RenderArgs) -> anyhow::Result<IntegratorKind> {
    match (args.integrator, args.max_scatter) {
        (IntegratorArg::Fast, None) => Ok(IntegratorKind::Fast),
        (IntegratorArg::Fast, Some(_)) => anyhow::bail!("--max-scatter needs --integrator reference"),
        (IntegratorArg::Reference, Some(0)) => anyhow::bail!("--max-scatter must be at least 1"),
        (IntegratorArg::Reference, k) => Ok(IntegratorKind::Reference {
            max_scatter: k.unwrap_or(u32::MAX),
        }),
    }
}

/// `auto`, `off` or a folder, as `--cache` and `--light-cache` take them.
fn cache_mode(arg: &str) -> CacheMode {
    match arg {
        "off" => CacheMode::Off,
        "auto" => CacheMode::Dir(default_dir()),
        dir => CacheMode::Dir(PathBuf::from(dir)),
    }
}

fn parse_resolution(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("expected WIDTHxHEIGHT, got {s:?}"))?;
    let w: u32 = w.trim().parse().map_err(|_| format!("bad width in {s:?}"))?;
    let h: u32 = h.trim().parse().map_err(|_| format!("bad height in {s:?}"))?;
    if w == 0
        || h == 0
        || w > translucent::scene::build::MAX_RESOLUTION
        || h > translucent::scene::build::MAX_RESOLUTION
    {
        return Err(format!(
            "resolution must be between 1 and {} per side",
            translucent::scene::build::MAX_RESOLUTION
        ));
    }
    Ok((w, h))
}

/// Runs `translucent render`.
pub fn run(args: RenderArgs) -> anyhow::Result<()> {
    let integrator = integrator(&args)?;
    let threads = args.threads.unwrap_or(0);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("cannot start worker threads")?;
    // Loading decodes VDB grids in parallel: on the render's pool, so --threads holds there too.
    let loaded = pool.install(|| load(args.scene.as_deref()))?;
    let mut scene = loaded.scene;
    if let Some(spp) = args.spp {
        anyhow::ensure!(spp > 0, "--spp must be at least 1");
        scene.settings.spp = spp;
    }
    if let Some(e) = args.exposure {
        anyhow::ensure!(e.is_finite(), "--exposure must be finite");
        scene.settings.exposure = e;
    }
    if let Some((w, h)) = args.size {
        let c = &loaded.desc.camera;
        scene.camera = translucent::camera::Camera::new(c.position.into(), c.look_at.into(), c.up.into(), c.fov, w, h);
    }
    let (w, h) = (scene.camera.width, scene.camera.height);
    translucent::memory::ensure_fits(
        &format!("a {w} x {h} render"),
        translucent::image::film::estimated_peak_bytes(w, h),
        |f| {
            let s = f.sqrt();
            format!(
                "at most about {} x {} pixels would fit (--size or camera.resolution)",
                (w as f64 * s) as u64,
                (h as f64 * s) as u64
            )
        },
    )?;
    let o = &args.cache_overrides;
    apply_overrides(&mut scene, o.cache_voxel_size, o.cache_resolution, o.cache_half)?;
    if let Some(n) = args.light_cache_resolution {
        let range = translucent::scene::LIGHT_CACHE_RESOLUTIONS;
        anyhow::ensure!(
            range.contains(&n),
            "--light-cache-resolution must be in [{}, {}], got {n}",
            range.start(),
            range.end()
        );
        scene.settings.light_cache_resolution = n;
    }
    let opts = PrepareOptions {
        cache: cache_mode(&args.cache),
        force_bake: false,
        progress: None,
        integrator,
        light_cache: cache_mode(&args.light_cache),
    };
    let prepared = pool.install(|| prepare(scene, &opts))?;
    let scene = prepared.scene();
    for r in prepared.field_reports() {
        match (&r.baked, &r.rebake_reason) {
            (Some(s), reason) => eprintln!(
                "{}: baked {} of {} into {} ({:.2} s){}",
                if reason.is_some() { "re-baked" } else { "cache" },
                r.role.name(),
                r.material,
                r.path.display(),
                s.seconds,
                reason
                    .as_ref()
                    .map(|w| format!(": previous file unusable: {w}"))
                    .unwrap_or_default()
            ),
            (None, _) => eprintln!("cache: {} of {} from {}", r.role.name(), r.material, r.path.display()),
        }
    }
    for r in prepared.light_reports() {
        match (&r.baked, &r.rebake_reason) {
            (Some(s), reason) => eprintln!(
                "light cache: {} light {} over object {} into {} ({:.2} s, {:.1} M voxels/s){}",
                if reason.is_some() { "re-baked" } else { "baked" },
                r.light,
                r.object,
                r.path.display(),
                s.seconds,
                s.evaluations as f64 / s.seconds.max(1e-9) / 1e6,
                reason
                    .as_ref()
                    .map(|w| format!(": previous file unusable: {w}"))
                    .unwrap_or_default()
            ),
            (None, _) => eprintln!(
                "light cache: light {} over object {} from {}",
                r.light,
                r.object,
                r.path.display()
            ),
        }
    }

    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        let b = ProgressBar::with_draw_target(Some(scene.camera.height as u64), ProgressDrawTarget::stderr());
        b.set_style(
            ProgressStyle::with_template(
                "{spinner} rendering [{bar:40}] {percent:>3}% rows {pos}/{len}, {elapsed} elapsed, ~{eta} left",
            )
            .expect("valid template")
            .progress_chars("=> "),
        );
        b
    };
    let progress = |done: u64, _total: u64| bar.set_position(done);
    let out = pool.install(|| render(&prepared, Some(&progress)));
    bar.finish_and_clear();

    write_exr(&args.output, &out.film)?;
    let png = if args.no_png {
        None
    } else {
        Some(args.png.clone().unwrap_or_else(|| args.output.with_extension("png")))
    };
    if let Some(png) = &png {
        write_png(
            png,
            out.film.width,
            out.film.height,
            out.film.combined(),
            scene.settings.exposure,
        )?;
    }
    if let Some(path) = &args.layers_png {
        let names: Vec<&str> = args
            .layers
            .iter()
            .map(|l| if l == "combined" { "" } else { l.as_str() })
            .collect();
        let (w, h, strip) = out.film.side_by_side(&names)?;
        write_png(path, w, h, &strip, scene.settings.exposure)?;
    }
    let s = &out.stats;
    eprintln!(
        "rendered {}x{} at {} spp in {:.2} s: {} shaded points, {:.0} density evaluations per shaded point ({} noise evaluations, {} cache lookups in all) -> {}{}",
        out.film.width,
        out.film.height,
        scene.settings.spp,
        out.elapsed.as_secs_f64(),
        thousands(s.shaded_points),
        s.density_evals_per_shaded_point(),
        thousands(s.noise_evals),
        thousands(s.cache_lookups),
        args.output.display(),
        png.map(|p| format!(", {}", p.display())).unwrap_or_default(),
    );
    if args.stats {
        print_stats(s, out.elapsed.as_secs_f64(), pool.current_num_threads())?;
    }
    Ok(())
}

fn print_stats(s: &Stats, secs: f64, threads: usize) -> std::io::Result<()> {
    let per_point = |n: u64| {
        if s.shaded_points == 0 {
            0.0
        } else {
            n as f64 / s.shaded_points as f64
        }
    };
    outln!("threads                      {threads}");
    outln!("camera samples               {}", thousands(s.camera_samples));
    outln!("shaded points                {}", thousands(s.shaded_points));
    outln!(
        "density evaluations          {} ({:.1} per shaded point)",
        thousands(s.density_evals),
        per_point(s.density_evals)
    );
    outln!(
        "noise evaluations            {} ({:.1} per shaded point)",
        thousands(s.noise_evals),
        per_point(s.noise_evals)
    );
    outln!(
        "cache lookups                {} ({:.1} per shaded point)",
        thousands(s.cache_lookups),
        per_point(s.cache_lookups)
    );
    outln!(
        "shadow marches               {} ({:.1} per shaded point)",
        thousands(s.shadow_marches),
        per_point(s.shadow_marches)
    );
    outln!(
        "light-cache lookups          {} ({:.1} per shaded point; {} at edges, computed exactly)",
        thousands(s.light_cache_lookups),
        per_point(s.light_cache_lookups),
        thousands(s.light_cache_exact)
    );
    outln!("non-finite samples dropped   {}", s.nonfinite_samples);
    if s.shaded_points > 0 {
        outln!(
            "time per shaded point        {:.2} us (wall, all threads)",
            secs * 1e6 / s.shaded_points as f64
        );
    }
    Ok(())
}
