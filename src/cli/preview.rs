//! `translucent preview SCENE.toml [-o SNAPSHOT.exr] [--spp N] [--size WxH] [--threads N]
//! [--cache auto|off|DIR] [--light-cache auto|off|DIR]`: a window that shows the scene as it
//! renders and starts again when the scene or a file it reads is saved.
//!
//! The window is minifb's over X11 (libX11 loaded at run time); the logic is the library's
//! [`translucent::preview`]: a first image at 1/16 (from 256 x 256 pixels) and 1/4 of the
//! resolution and 1 spp, then 1 spp, then the progressive passes up to `render.spp`, rendered
//! on a thread of its own. The
//! files are polled every [`translucent::preview::watch::POLL_MS`] ms; a change, once a poll
//! finds the files settled ([`translucent::preview::watch::Debounce`]: a save in several steps
//! is one reload), restarts the render (the caches are keyed
//! on content, so only what the edit touched is baked again), and a save that leaves the
//! scene invalid prints the error and keeps the last image. Keys: `S` writes the image shown
//! as an EXR (atomically, `-o`, default `preview.exr`) with the header `render` writes and the
//! stage shown (`translucent::preview::snapshot`), `Esc` or `Q` quits.
//!
//! Standard error says when each image came: `preview: first image after 0.42 s`, and after an
//! edit `preview: updated image 0.61 s after the save` (from the file's modification time to
//! the frame handed to the window: the latency BENCHMARKS.md records).
//!
//! Without a display (`DISPLAY` unset or empty, or no X server answering there) it says so
//! in one line and exits with an error before any work.

#[cfg(feature = "preview")]
use std::path::Path;
use std::path::PathBuf;

use clap::Args;

#[cfg(feature = "preview")]
use translucent::preview::watch::POLL_MS;

/// Arguments of `translucent preview`.
#[derive(Debug, Args)]
pub struct PreviewArgs {
    /// Scene file (TOML).
    pub scene: PathBuf,
    /// Where `S` writes the image shown (EXR, linear, with its layers), atomically.
    #[arg(short, long, default_value = "preview.exr")]
    pub output: PathBuf,
    /// Override the scene's samples per pixel (the last pass's).
    #[arg(long, allow_hyphen_values = true)]
    pub spp: Option<u32>,
    /// Override the scene's image size, e.g. 320x240.
    #[arg(long, value_parser = super::render::parse_resolution)]
    pub size: Option<(u32, u32)>,
    /// Render threads (default: all cores).
    #[arg(short = 'j', long)]
    pub threads: Option<usize>,
    /// Density and colour caches: `auto`, `off` or a folder (as `render --cache`).
    #[arg(long, default_value = "auto")]
    pub cache: String,
    /// Light caches: `auto`, `off` or a folder (as `render --light-cache`).
    #[arg(long, default_value = "auto")]
    pub light_cache: String,
}

/// The X display to open: `DISPLAY`, or an error naming what is missing.
#[cfg(feature = "preview")]
pub fn display() -> anyhow::Result<String> {
    match std::env::var("DISPLAY") {
        Ok(d) if !d.trim().is_empty() => Ok(d),
        Ok(_) | Err(std::env::VarError::NotPresent) => anyhow::bail!(
            "no X display: DISPLAY is not set; `translucent preview` opens an X11 window (run it in an X \
             session, over ssh -X, or under Xvfb: xvfb-run translucent preview SCENE.toml); `translucent \
             render` needs no display"
        ),
        Err(std::env::VarError::NotUnicode(_)) => anyhow::bail!("no X display: DISPLAY is not valid text"),
    }
}

/// The scene's flags that stand for keys, for each load.
#[cfg(feature = "preview")]
#[derive(Clone, Debug)]
struct Edits {
    spp: Option<u32>,
    size: Option<(u32, u32)>,
}

#[cfg(feature = "preview")]
impl Edits {
    fn apply(&self, source: &mut translucent::scene::SceneSource) {
        if let Some(spp) = self.spp {
            source.edit(&format!("--spp {spp}"), "render.spp", |d| d.render.spp = spp);
        }
        if let Some((w, h)) = self.size {
            source.edit(&format!("--size {w}x{h}"), "camera.resolution", |d| {
                d.camera.resolution = [w, h]
            });
        }
    }
}

/// Reads, edits, builds and prepares the scene: one load of the preview.
#[cfg(feature = "preview")]
fn load(
    scene: &Path,
    edits: &Edits,
    cache: &str,
    light_cache: &str,
) -> anyhow::Result<translucent::preview::worker::Loaded> {
    use translucent::prepare::{prepare, IntegratorKind, PrepareOptions};
    let mut source = translucent::scene::SceneSource::read(scene)?;
    edits.apply(&mut source);
    let loaded = source.build(None)?;
    anyhow::ensure!(
        loaded.scene.settings.reference_lights == translucent::scene::ReferenceLights::Connect,
        "{}: render.reference_lights = \"hit\" is a mode of the reference integrator; the preview \
         renders with the fast integrator",
        scene.display()
    );
    let files = translucent::preview::watch::input_files(scene, &loaded.desc);
    // The header `render` writes for this scene, flags and cache switches, for `S`.
    let setup = translucent::render_header::RenderSetup {
        integrator: IntegratorKind::Fast,
        field_caches: !matches!(super::render::cache_mode(cache), translucent::prepare::CacheMode::Off),
        light_caches: !matches!(
            super::render::cache_mode(light_cache),
            translucent::prepare::CacheMode::Off
        ),
        frame: None,
    };
    let hash = translucent::render_header::scene_hash(&loaded.fingerprint, &setup);
    let c = &loaded.scene.camera;
    let header = translucent::render_header::exr_meta(
        &loaded.scene,
        &setup,
        &hash,
        translucent::render::PixelWindow::full(c.width, c.height),
        None,
    );
    let opts = PrepareOptions {
        cache: super::render::cache_mode(cache),
        force_bake: false,
        progress: None,
        integrator: IntegratorKind::Fast,
        light_cache: super::render::cache_mode(light_cache),
    };
    let prepared = prepare(loaded.scene, &opts)?;
    let summary = translucent::preview::prepare_summary(&prepared);
    Ok(translucent::preview::worker::Loaded {
        prepared,
        files,
        summary,
        header: Some(std::sync::Arc::new(header)),
    })
}

/// Runs `translucent preview`.
#[cfg(not(feature = "preview"))]
pub fn run(_args: PreviewArgs) -> anyhow::Result<()> {
    anyhow::bail!("this translucent was built without the `preview` feature (cargo build --features preview)")
}

/// Runs `translucent preview`.
#[cfg(feature = "preview")]
pub fn run(args: PreviewArgs) -> anyhow::Result<()> {
    window::run(args)
}

#[cfg(feature = "preview")]
#[path = "preview_window.rs"]
mod window;
