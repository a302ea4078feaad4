//! `translucent render [SCENE.toml] [-o OUT.exr|OUT.png] [--png OUT.png] [--threads N] [--stats]
//! [--integrator fast|reference] [--max-scatter K] [--reference-lights connect|hit] [--aov Z,P,N,albedo,id,lights,cryptomatte]
//! [--crop X0 Y0 X1 Y1 | --tile I/N] [--frame K] [--reproducible]`.
//!
//! A crop or tile renders a window of the image ([`PixelWindow`]); every pixel equals the same
//! pixel of a full render. The EXR's header carries the windows, the camera matrices, the
//! render settings and the scene hash ([`translucent::render_header`]).
//!
//! Every flag is checked before any work, so a typo costs nothing: no cache is baked and no
//! pixel rendered before it is reported. The outputs ([`Outputs::from_args`]) and the flags
//! that are no scene key ([`check_flags`]) before the scene is read; those that stand for a
//! scene key (`--spp`, `--size`, `--exposure`, the cache flags, ...: [`edit_scene`]) edit its
//! description, and the build checks them with the file's ranges before it reads any file the
//! scene names, each error naming the flag. A
//! scene without lights or objects renders, with a warning ([`scene_warnings`]). Progress goes
//! to standard error ([`super::progress`]): a bar on a terminal, plain lines elsewhere.

use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::{Args, ValueEnum};

use super::cache_args::{apply_overrides, CacheOverrides, RENDER_FLAGS};
use super::frame_pattern;
use super::progress::RenderProgress;
use super::{source, thousands};
use translucent::image::exr_io::write_exr_meta;
use translucent::image::png_out::write_png;
use translucent::image::window::PixelWindow;
use translucent::integrator::Layers;
use translucent::prepare::light_cache::LightCacheKind;
use translucent::prepare::{default_dir, prepare, CacheMode, IntegratorKind, PrepareOptions};
use translucent::render::render_window;
use translucent::render_header::{exr_meta, scene_hash, RenderSetup};
use translucent::sampling::{SamplerKind, ViewSampling};
use translucent::scene::aov::AovSet;
use translucent::scene::ReferenceLights;
use translucent::scene::SceneSource;
use translucent::stats::Stats;

/// Arguments of `translucent render`.
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// Scene file (TOML). Without one, the built-in default scene is rendered.
    pub scene: Option<PathBuf>,
    /// Output image, its format from its extension: `OUT.exr` writes the EXR (linear, with
    /// layers) and a PNG beside it (unless --no-png); `OUT.png` writes only the PNG (sRGB).
    /// Any other extension is refused.
    #[arg(short, long, default_value = "render.exr")]
    pub output: PathBuf,
    /// PNG output (sRGB, must end in .png) beside an `-o OUT.exr`; defaults to the EXR path
    /// with a .png extension.
    #[arg(long)]
    pub png: Option<PathBuf>,
    /// Do not write a PNG (with `-o OUT.exr` only).
    #[arg(long)]
    pub no_png: bool,
    /// Also write the named layers side by side as one sRGB PNG (must end in .png), e.g.
    /// `--layers-png layers.png --layers single,multiple,combined`.
    #[arg(long)]
    pub layers_png: Option<PathBuf>,
    /// Layers for `--layers-png` (an error without it), comma separated, from `combined` (the
    /// full image), `surface`, `single`, `multiple`, `unscattered` (`other` is its old name).
    /// Default:
    /// surface,single,multiple,combined.
    #[arg(long, value_delimiter = ',')]
    pub layers: Option<Vec<String>>,
    /// Optional EXR outputs beside the beauty and alpha `A`, comma separated (added to the
    /// scene's `render.aovs`): `Z` (camera depth), `P` (world position), `N` (world normal),
    /// `albedo`, `id` (object ids), `lights` (one layer per light and `background`),
    /// `cryptomatte` (object and material mattes), or `all`.
    /// See docs/layers.md.
    #[arg(long, value_delimiter = ',', value_name = "AOVS")]
    pub aov: Option<Vec<String>>,
    /// Worker threads (default: all cores).
    #[arg(short = 'j', long)]
    pub threads: Option<usize>,
    /// Print detailed statistics.
    #[arg(long)]
    pub stats: bool,
    /// Override the scene's samples per pixel.
    // (Hyphen values allowed so that `--spp -64` is refused naming the flag, not read as `-6`.)
    #[arg(long, allow_hyphen_values = true)]
    pub spp: Option<u32>,
    /// Adaptive sampling (render.noise_target): a pixel stops taking samples once the relative
    /// standard error of its luminance is at most E (e.g. 0.01); --spp is then the most a
    /// pixel takes. 0 turns it off.
    #[arg(long, value_name = "E", allow_hyphen_values = true)]
    pub noise_target: Option<f32>,
    /// Stop after about S seconds of rendering: the first pass always completes, then no
    /// pixel starts more samples past the limit (the image is written as it is).
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    pub time_limit: Option<f64>,
    /// Write the outputs after every pass of a progressive render (atomically: a reader sees
    /// the previous pass's file or this one's), so a viewer or a farm can watch the frame.
    #[arg(long)]
    pub checkpoint: bool,
    /// Override the scene's sampler (render.sampler): `sobol` or `independent`.
    #[arg(long, value_enum)]
    pub sampler: Option<SamplerArg>,
    /// Override the scene's view sampling (render.view_sampling): `mis` or `transmittance`.
    #[arg(long, value_enum)]
    pub view_sampling: Option<ViewSamplingArg>,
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
    /// No progress: neither the bar (on a terminal) nor the progress lines (otherwise).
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
    /// With `--integrator reference`: how scattering points in media reach lights (overrides
    /// render.reference_lights): `connect` (next-event estimation through the light
    /// connection) or `hit` (only the lights a path hits once out of the medium: area and
    /// environment lights).
    #[arg(long, value_enum)]
    pub reference_lights: Option<ReferenceLightsArg>,
    /// Render only the pixels X0 <= x < X1, Y0 <= y < Y1 (full-image coordinates, (0, 0) the
    /// top-left pixel). The EXR holds the window as its data window within the full display
    /// window; the PNG is the window alone.
    #[arg(long, num_args = 4, value_names = ["X0", "Y0", "X1", "Y1"], conflicts_with = "tile")]
    pub crop: Option<Vec<u32>>,
    /// Render tile I of N (0-based): the full width and rows floor(I*H/N) <= y <
    /// floor((I+1)*H/N), so tiles 0..N-1 cover the image once. `translucent merge` joins them.
    #[arg(long, value_name = "I/N", value_parser = parse_tile)]
    pub tile: Option<(u32, u32)>,
    /// Render frame K of the camera animation (`[camera.animation]`; a static camera is the
    /// same in every frame). `-o`, `--png` and `--layers-png` may hold a frame pattern: a run
    /// of `#` (`render.####.exr` gives `render.0007.exr` for K = 7) or `%d` / `%0Nd`.
    #[arg(long, value_name = "K", allow_hyphen_values = true)]
    pub frame: Option<i64>,
    /// Leave the wall time out of the EXR header, so the file's bytes depend only on the scene
    /// and settings (two runs, or merged tiles and a one-process render, are byte-identical).
    #[arg(long)]
    pub reproducible: bool,
}

/// `I/N` of `--tile`.
fn parse_tile(s: &str) -> Result<(u32, u32), String> {
    let (i, n) = s
        .split_once('/')
        .ok_or_else(|| format!("expected I/N (tile I of N, 0-based), got {s:?}"))?;
    let i: u32 = i.trim().parse().map_err(|_| format!("bad tile index in {s:?}"))?;
    let n: u32 = n.trim().parse().map_err(|_| format!("bad tile count in {s:?}"))?;
    if n == 0 || i >= n {
        return Err(format!("tile {i}/{n}: expected 0 <= I < N (tiles are 0-based)"));
    }
    Ok((i, n))
}

/// The `--sampler` values (see `translucent::sampling::SamplerKind`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum SamplerArg {
    /// Owen-scrambled Sobol points.
    Sobol,
    /// Independent values from each pixel's PCG32 stream.
    Independent,
}

/// The `--view-sampling` values (see `translucent::sampling::ViewSampling`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ViewSamplingArg {
    /// View-transmittance strata and equiangular samples toward point lights, by MIS.
    Mis,
    /// View-transmittance strata alone.
    Transmittance,
}

/// The `--integrator` values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum IntegratorArg {
    /// Single scattering by marching, plus the dipole.
    Fast,
    /// Brute-force volumetric path tracing.
    Reference,
}

/// The `--reference-lights` values (see `translucent::scene::ReferenceLights`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ReferenceLightsArg {
    /// Next-event estimation through the light connection.
    Connect,
    /// Lights count where the path hits them.
    Hit,
}

/// The `--layers` of `--layers-png` when none are given.
const DEFAULT_LAYERS: [&str; 4] = ["surface", "single", "multiple", "combined"];

/// The files a render writes, decided from the flags alone (before any work).
#[derive(Debug, PartialEq)]
pub struct Outputs {
    /// The EXR (`-o OUT.exr`).
    pub exr: Option<PathBuf>,
    /// The PNG of the combined image.
    pub png: Option<PathBuf>,
    /// `--layers-png` and its layers, as [`Film::layer`](translucent::image::film::Film::layer)
    /// names them (`""` for `combined`).
    pub layers_png: Option<(PathBuf, Vec<String>)>,
}

/// True when `path` ends in `.ext`, in any case (`OUT.EXR` is an EXR).
fn has_extension(path: &Path, ext: &str) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case(ext))
}

/// Refuses an output whose folder does not exist or takes no new file (read-only), or that
/// names something other than a regular file (a folder, a device, a symbolic link: the rule
/// of [`translucent::image::atomic_file`]), which would otherwise fail only after the render.
fn check_folder(flag: &str, path: &Path) -> anyhow::Result<()> {
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    anyhow::ensure!(
        dir.is_dir(),
        "{flag} {}: the folder {} does not exist",
        path.display(),
        dir.display()
    );
    translucent::image::atomic_file::check_writable(path).map_err(|e| anyhow::anyhow!("{flag}: {e}"))?;
    Ok(())
}

/// True when `a` and `b` name the same file as written (`x.png` and `./x.png`); links and
/// `..` are not resolved, as the files need not exist yet.
fn same_file(a: &Path, b: &Path) -> bool {
    fn parts(p: &Path) -> Vec<std::path::Component<'_>> {
        p.components().filter(|c| *c != std::path::Component::CurDir).collect()
    }
    parts(a) == parts(b)
}

impl Outputs {
    /// The outputs of `args`, or an error naming the flag at fault: `-o` must end in `.exr` or
    /// `.png`, `--png` and `--layers-png` in `.png`; `--layers` needs `--layers-png` and known
    /// layer names; two outputs may not be the same file.
    pub fn from_args(args: &RenderArgs) -> anyhow::Result<Outputs> {
        let o = &args.output;
        let (exr, png) = if has_extension(o, "exr") {
            if let Some(p) = &args.png {
                anyhow::ensure!(!args.no_png, "--png {} and --no-png contradict each other", p.display());
            }
            let png = (!args.no_png).then(|| args.png.clone().unwrap_or_else(|| o.with_extension("png")));
            (Some(o.clone()), png)
        } else if has_extension(o, "png") {
            // A PNG alone: the EXR is not written, rather than written under a PNG's name.
            if let Some(p) = &args.png {
                anyhow::bail!(
                    "--png {}: -o {} already writes the PNG (and no EXR); use -o OUT.exr --png OUT.png for both",
                    p.display(),
                    o.display()
                );
            }
            anyhow::ensure!(
                !args.no_png,
                "--no-png: -o {} writes only a PNG, so nothing would be written; use -o OUT.exr --no-png for the EXR alone",
                o.display()
            );
            (None, Some(o.clone()))
        } else {
            anyhow::bail!(
                "-o {}: expected OUT.exr (the EXR, and a PNG beside it unless --no-png) or OUT.png (the PNG alone); {}",
                o.display(),
                match o.extension() {
                    Some(e) => format!(
                        "the extension .{} is not an image format translucent writes",
                        e.to_string_lossy()
                    ),
                    None => "it has no extension".to_string(),
                }
            )
        };
        if let Some(p) = &args.png {
            anyhow::ensure!(has_extension(p, "png"), "--png {}: must end in .png", p.display());
        }
        let layers_png = match (&args.layers_png, &args.layers) {
            (None, Some(_)) => anyhow::bail!(
                "--layers chooses the layers of --layers-png, which is not given; add --layers-png OUT.png"
            ),
            (None, None) => None,
            (Some(p), layers) => {
                anyhow::ensure!(
                    has_extension(p, "png"),
                    "--layers-png {}: must end in .png",
                    p.display()
                );
                let names: Vec<String> = match layers {
                    Some(l) => l.clone(),
                    None => DEFAULT_LAYERS.iter().map(|s| s.to_string()).collect(),
                };
                let known: Vec<&str> = std::iter::once("combined").chain(Layers::NAMES).collect();
                let mut film_names = Vec::with_capacity(names.len());
                for n in &names {
                    // The layer's name before it was renamed (Nuke's catch-all layer is `other`).
                    let n = &if n == Layers::OLD_OTHER {
                        Layers::NAMES[3].to_string()
                    } else {
                        n.clone()
                    };
                    anyhow::ensure!(
                        known.contains(&n.as_str()),
                        "--layers: no layer {n:?}; the layers are {}",
                        known.join(", ")
                    );
                    film_names.push(if n == "combined" { String::new() } else { n.clone() });
                }
                Some((p.clone(), film_names))
            }
        };
        let outputs = Outputs { exr, png, layers_png };
        let files = outputs.files();
        for (i, (flag, path)) in files.iter().enumerate() {
            check_folder(flag, path)?;
            if let Some((other, _)) = files[..i].iter().find(|(_, p)| same_file(p, path)) {
                anyhow::bail!(
                    "{flag} {} is also the file of {other}; give each output its own file",
                    path.display()
                );
            }
        }
        Ok(outputs)
    }

    /// Every file to write, with the flag that names it, in the order they are written.
    pub fn files(&self) -> Vec<(&'static str, &Path)> {
        let mut files = Vec::new();
        if let Some(p) = &self.exr {
            files.push(("-o", p.as_path()));
        }
        if let Some(p) = &self.png {
            // `-o OUT.png`, `--png` or the default beside the EXR.
            files.push((if self.exr.is_some() { "--png" } else { "-o" }, p.as_path()));
        }
        if let Some((p, _)) = &self.layers_png {
            files.push(("--layers-png", p.as_path()));
        }
        files
    }
}

/// The AOVs `--aov` asks for (none without it).
fn aov_set(args: &RenderArgs) -> anyhow::Result<AovSet> {
    match &args.aov {
        Some(names) => AovSet::parse(names).map_err(|e| anyhow::anyhow!("--aov: {e}")),
        None => Ok(AovSet::default()),
    }
}

/// Puts `--frame`'s number into the frame patterns of the output paths (see
/// [`super::frame_pattern`]); a pattern without `--frame` is refused.
fn expand_frame_patterns(args: &mut RenderArgs) -> anyhow::Result<()> {
    let frame = args.frame;
    let expand = |flag: &str, p: &mut PathBuf| -> anyhow::Result<()> {
        match (frame_pattern::expand(p, frame.unwrap_or(0))?, frame) {
            (Some(_), None) => anyhow::bail!(
                "{flag} {}: has a frame pattern (# or %d) but no --frame K was given",
                p.display()
            ),
            (Some(e), Some(_)) => *p = e,
            (None, _) => {}
        }
        Ok(())
    };
    expand("-o", &mut args.output)?;
    if let Some(p) = args.png.as_mut() {
        expand("--png", p)?;
    }
    if let Some(p) = args.layers_png.as_mut() {
        expand("--layers-png", p)?;
    }
    Ok(())
}

/// The flags that are no scene key, checked before the scene is read (the ones that are,
/// [`edit_scene`]'s, are checked by its build with the file's ranges).
fn check_flags(args: &RenderArgs) -> anyhow::Result<()> {
    aov_set(args)?;
    if let Some(t) = args.time_limit {
        anyhow::ensure!(
            t.is_finite() && t > 0.0 && t <= 1e9,
            "--time-limit: must be a number of seconds in (0, 1e9], got {t}"
        );
    }
    Ok(())
}

/// Puts the flags that stand for scene keys into the description, for its build to check
/// (each error names its flag).
fn edit_scene(source: &mut SceneSource, args: &RenderArgs) {
    if let Some(spp) = args.spp {
        source.edit(&format!("--spp {spp}"), "render.spp", |d| d.render.spp = spp);
    }
    if let Some(e) = args.exposure {
        source.edit(&format!("--exposure {e}"), "render.exposure", |d| d.render.exposure = e);
    }
    if let Some(e) = args.noise_target {
        source.edit(&format!("--noise-target {e}"), "render.noise_target", |d| {
            d.render.noise_target = e
        });
    }
    if let Some(k) = args.sampler {
        let kind = match k {
            SamplerArg::Sobol => SamplerKind::Sobol,
            SamplerArg::Independent => SamplerKind::Independent,
        };
        source.edit("--sampler", "render.sampler", |d| d.render.sampler = kind);
    }
    if let Some(v) = args.view_sampling {
        let sampling = match v {
            ViewSamplingArg::Mis => ViewSampling::Mis,
            ViewSamplingArg::Transmittance => ViewSampling::Transmittance,
        };
        source.edit("--view-sampling", "render.view_sampling", |d| {
            d.render.view_sampling = sampling
        });
    }
    if let Some(names) = &args.aov {
        source.edit(&format!("--aov {}", names.join(",")), "render.aovs", |d| {
            d.render.aovs.extend(names.iter().cloned())
        });
    }
    if let Some((w, h)) = args.size {
        source.edit(&format!("--size {w}x{h}"), "camera.resolution", |d| {
            d.camera.resolution = [w, h]
        });
    }
    let o = &args.cache_overrides;
    apply_overrides(
        source,
        &RENDER_FLAGS,
        o.cache_voxel_size,
        o.cache_resolution,
        o.cache_half,
    );
    if let Some(r) = args.reference_lights {
        let lights = match r {
            ReferenceLightsArg::Connect => ReferenceLights::Connect,
            ReferenceLightsArg::Hit => ReferenceLights::Hit,
        };
        source.edit("--reference-lights", "render.reference_lights", |d| {
            d.render.reference_lights = lights
        });
    }
    if let Some(n) = args.light_cache_resolution {
        source.edit(
            &format!("--light-cache-resolution {n}"),
            "render.light_cache_resolution",
            |d| d.render.light_cache_resolution = n,
        );
    }
}

fn integrator(args: &RenderArgs) -> anyhow::Result<IntegratorKind> {
    if let (IntegratorArg::Fast, Some(_)) = (args.integrator, args.reference_lights) {
        anyhow::bail!("--reference-lights needs --integrator reference");
    }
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
pub(super) fn cache_mode(arg: &str) -> CacheMode {
    match arg {
        "off" => CacheMode::Off,
        "auto" => CacheMode::Dir(default_dir()),
        dir => CacheMode::Dir(PathBuf::from(dir)),
    }
}

/// `WxH` of `--size`; the range is the scene's `camera.resolution`'s, checked by the build.
pub(super) fn parse_resolution(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("expected WIDTHxHEIGHT, got {s:?}"))?;
    let w: u32 = w.trim().parse().map_err(|_| format!("bad width in {s:?}"))?;
    let h: u32 = h.trim().parse().map_err(|_| format!("bad height in {s:?}"))?;
    Ok((w, h))
}

/// Warnings about a scene that renders but not as meant: without lights or without objects
/// the image is black (or the background alone), which a render farm would otherwise deliver
/// without a word.
pub fn scene_warnings(scene: &translucent::scene::Scene) -> Vec<String> {
    let black = scene.settings.background.max_element() <= 0.0;
    let mut warnings = Vec::new();
    if scene.lights.is_empty() {
        warnings.push(if black {
            "the scene has no [[lights]] and render.background is black: the image will be black".to_string()
        } else {
            "the scene has no [[lights]]: only render.background lights it".to_string()
        });
    }
    let environment = scene.lights.iter().any(|l| l.environment().is_some());
    if scene.objects().is_empty() && environment {
        warnings.push("the scene has no [[objects]]: the image will be the environment light alone".to_string());
    } else if scene.objects().is_empty() {
        warnings.push(format!(
            "the scene has no [[objects]]: the image will be render.background alone{}",
            if black { " (black)" } else { "" }
        ));
    }
    warnings
}

/// Runs `translucent render`.
pub fn run(mut args: RenderArgs) -> anyhow::Result<()> {
    // Every flag first: nothing is loaded, baked or rendered with a bad one.
    expand_frame_patterns(&mut args)?;
    let outputs = Outputs::from_args(&args)?;
    check_flags(&args)?;
    anyhow::ensure!(
        args.aov.is_none() || outputs.exr.is_some(),
        "--aov: AOVs are EXR channels, and -o {} writes only a PNG; use -o OUT.exr",
        args.output.display()
    );
    let integrator = integrator(&args)?;
    // A bad cap is refused before any work, as a bad flag is.
    translucent::prepare::cache_folder::cap_from_env()?;

    let threads = args.threads.unwrap_or(0);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("cannot start worker threads")?;
    let mut scene_source = source(args.scene.as_deref())?;
    edit_scene(&mut scene_source, &args);
    // Loading decodes VDB grids in parallel: on the render's pool, so --threads holds there too.
    let loaded = pool.install(|| scene_source.build(args.frame))?;
    let rails = translucent::scene::guard_rails::guard_rails(&loaded.desc, &loaded.scene);
    let scene = loaded.scene;
    anyhow::ensure!(
        integrator != IntegratorKind::Fast || scene.settings.reference_lights == ReferenceLights::Connect,
        "{}: render.reference_lights = \"hit\" is a mode of the reference integrator; render with \
         --integrator reference (the fast integrator connects to lights)",
        args.scene
            .as_deref()
            .map_or("<built-in default scene>".into(), |p| p.display().to_string())
    );
    let (w, h) = (scene.camera.width, scene.camera.height);
    let window = match (&args.crop, args.tile) {
        (Some(c), _) => PixelWindow::crop(c[0], c[1], c[2], c[3], w, h).context("--crop")?,
        (None, Some((i, n))) => PixelWindow::tile(i, n, w, h).context("--tile")?,
        (None, None) => PixelWindow::full(w, h),
    };
    for w in scene_warnings(&scene) {
        errln!("warning: {w}");
    }
    for r in rails {
        errln!("warning: {r}");
    }
    let (w, h) = (window.width(), window.height());
    translucent::memory::ensure_fits(
        &format!("a {w} x {h} render"),
        translucent::image::film::estimated_peak_bytes(w, h, scene.settings.aovs.channel_count(scene.lights.len())),
        |f| {
            let s = f.sqrt();
            format!(
                "at most about {} x {} pixels would fit (--size or camera.resolution)",
                (w as f64 * s) as u64,
                (h as f64 * s) as u64
            )
        },
    )?;
    let opts = PrepareOptions {
        cache: cache_mode(&args.cache),
        force_bake: false,
        progress: None,
        integrator,
        light_cache: cache_mode(&args.light_cache),
    };
    let setup = RenderSetup {
        integrator,
        field_caches: !matches!(opts.cache, CacheMode::Off),
        light_caches: !matches!(opts.light_cache, CacheMode::Off),
        frame: args.frame,
    };
    let hash = scene_hash(&loaded.fingerprint, &setup);
    let prepared = pool.install(|| prepare(scene, &opts))?;
    // Past the cap, least recently used caches go, now that this render's are in place.
    let mut dirs = Vec::new();
    for mode in [&opts.cache, &opts.light_cache] {
        if let CacheMode::Dir(d) = mode {
            if !dirs.contains(&d) {
                dirs.push(d);
            }
        }
    }
    for d in dirs {
        super::cache::enforce_cap(d, args.quiet)?;
    }
    let scene = prepared.scene();
    for r in prepared.field_reports() {
        match (&r.baked, &r.rebake_reason) {
            (Some(s), reason) => errln!(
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
            (None, _) => errln!("cache: {} of {} from {}", r.role.name(), r.material, r.path.display()),
        }
    }
    for r in prepared.light_reports() {
        if let LightCacheKind::MarchedFlagged { fraction } = r.kind {
            errln!(
                "light cache: not used for light {} over object {}: {:.0} % of its cells are above the {:.0} % interpolation error bound; marched",
                r.light,
                r.object,
                100.0 * fraction,
                100.0 * translucent::integrator::light_cache::CELL_ERROR_BOUND
            );
            continue;
        }
        if r.kind == LightCacheKind::MarchedRough {
            eprintln!(
                "light cache: none for light {} over object {}: marched, an area or environment light's connection through a rough refractive boundary is not cached",
                r.light, r.object
            );
            continue;
        }
        if r.kind == LightCacheKind::MarchedExact {
            eprintln!(
                "light cache: none for light {} over object {}: marched, the exact connection through a refractive boundary is not cached",
                r.light, r.object
            );
            continue;
        }
        if let LightCacheKind::Marched { choice } = r.kind {
            errln!(
                "light cache: none for light {} over object {}: marched with {} shadow ray(s) per view step{}",
                r.light,
                r.object,
                scene.settings.light_samples,
                choice
                    .map(|c| format!(
                        " ({})",
                        c.why_marched(&translucent::integrator::sh_light_cache::ShSettings::default())
                    ))
                    .unwrap_or_default()
            );
            continue;
        }
        let what = if matches!(r.kind, LightCacheKind::Sh { .. }) {
            "SH light cache"
        } else {
            "light cache"
        };
        match (&r.baked, &r.rebake_reason) {
            (Some(s), reason) => errln!(
                "{what}: {} light {} over object {} into {} ({:.2} s, {} voxels/s){}",
                if reason.is_some() { "re-baked" } else { "baked" },
                r.light,
                r.object,
                r.path.display(),
                s.seconds,
                rate(s.evaluations as f64 / s.seconds.max(1e-9)),
                reason
                    .as_ref()
                    .map(|w| format!(": previous file unusable: {w}"))
                    .unwrap_or_default()
            ),
            (None, _) => errln!(
                "{what}: light {} over object {} from {}",
                r.light,
                r.object,
                r.path.display()
            ),
        }
    }
    for r in prepared.ms_reports() {
        super::bake::print_ms_report(r, true)?;
    }
    for r in prepared.dipole_reports() {
        super::bake::print_dipole_report(r, true)?;
    }

    let write = |film: &translucent::image::film::Film, elapsed: std::time::Duration| -> anyhow::Result<()> {
        if let Some(exr) = &outputs.exr {
            let elapsed = (!args.reproducible).then_some(elapsed);
            write_exr_meta(exr, film, &exr_meta(scene, &setup, &hash, window, elapsed))?;
        }
        if let Some(png) = &outputs.png {
            write_png(png, film.width, film.height, film.combined(), scene.settings.exposure)?;
        }
        if let Some((path, names)) = &outputs.layers_png {
            let names: Vec<&str> = names.iter().map(String::as_str).collect();
            let (w, h, strip) = film.side_by_side(&names)?;
            write_png(path, w, h, &strip, scene.settings.exposure)?;
        }
        Ok(())
    };
    let progressive = scene.settings.noise_target > 0.0 || args.time_limit.is_some() || args.checkpoint;
    let out = if progressive {
        let limits = translucent::progressive::Limits {
            time: args.time_limit.map(std::time::Duration::from_secs_f64),
            cancel: None,
        };
        let mut failed = None;
        let mut on_pass = |pass: &translucent::progressive::Pass| {
            if !args.quiet {
                errln!(
                    "pass {}: {} of {} pixels still sampling, {:.2} s{}",
                    pass.number,
                    thousands(pass.active),
                    thousands(pass.pixels),
                    pass.elapsed.as_secs_f64(),
                    if pass.timed_out { " (time limit reached)" } else { "" }
                );
            }
            if args.checkpoint && failed.is_none() {
                let mut film = pass.film();
                translucent::progressive::add_sample_counts(&mut film, &pass.samples(), scene.settings.noise_target);
                if let Err(e) = write(&film, pass.elapsed) {
                    failed = Some(e);
                }
            }
        };
        let p = pool.install(|| translucent::progressive::render_progressive(&prepared, window, limits, &mut on_pass));
        if let Some(e) = failed {
            return Err(e.context("writing a checkpoint"));
        }
        let (min, max, sum) = p
            .samples
            .iter()
            .fold((u32::MAX, 0, 0u64), |(a, b, s), &n| (a.min(n), b.max(n), s + n as u64));
        errln!(
            "progressive: {} passes, samples per pixel {} to {} (mean {:.1}){}",
            p.passes,
            min,
            max,
            sum as f64 / p.samples.len().max(1) as f64,
            if p.timed_out { ", stopped by --time-limit" } else { "" }
        );
        let mut out = p.output;
        translucent::progressive::add_sample_counts(&mut out.film, &p.samples, scene.settings.noise_target);
        out
    } else {
        let bar = RenderProgress::new(window.height() as u64, args.quiet);
        let progress = |done: u64, _total: u64| bar.rows_done(done);
        let out = pool.install(|| render_window(&prepared, window, Some(&progress)));
        bar.finish();
        out
    };
    // With --checkpoint the last pass's outputs are the final ones (the same film): written.
    if !(progressive && args.checkpoint) {
        write(&out.film, out.elapsed)?;
    }
    let s = &out.stats;
    errln!(
        "rendered {}x{} at {} spp in {:.2} s: {} shaded points, {:.0} density evaluations per shaded point ({} noise evaluations, {} cache lookups in all) -> {}",
        out.film.width,
        out.film.height,
        scene.settings.spp,
        out.elapsed.as_secs_f64(),
        thousands(s.shaded_points),
        s.density_evals_per_shaded_point(),
        thousands(s.noise_evals),
        thousands(s.cache_lookups),
        outputs
            .files()
            .iter()
            .map(|(_, p)| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", "),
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
        "light-cache lookups          {} ({:.1} per shaded point; {} in cells above the error bound, computed)",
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

/// A rate for humans: `1.2 M` or, below a million (an SH bake's 64 connections per voxel),
/// `15.3 k`.
fn rate(per_second: f64) -> String {
    if per_second >= 1e6 {
        format!("{:.1} M", per_second / 1e6)
    } else {
        format!("{:.1} k", per_second / 1e3)
    }
}
