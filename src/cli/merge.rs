//! `translucent merge TILES... -o FULL.exr [--png FULL.png | --no-png] [--exposure E]`: joins
//! the EXR tiles of one image ([`translucent::image::tile_merge`]) and writes the full EXR
//! and, as `render` does, a PNG beside it (or only the PNG for `-o FULL.png`).
//!
//! Every channel of the tiles is carried over as stored, whatever its name or type. The PNG is
//! the combined image (`R`, `G`, `B`) at the exposure the tiles' header records
//! (`translucent/exposure`) unless `--exposure` is given.

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use exr::prelude::FlatSamples;

use translucent::image::exr_header::MetaValue;
use translucent::image::exr_io::{read_channels, write_channels, Channel};
use translucent::image::png_out::write_png;
use translucent::image::tile_merge::{merge_tiles, Tile};
use translucent::spectrum::Rgb;

/// Arguments of `translucent merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The tiles (EXR files of `render --tile I/N` or `--crop`), in any order.
    #[arg(required = true)]
    pub tiles: Vec<PathBuf>,
    /// The merged image: `FULL.exr` writes the EXR and a PNG beside it (unless --no-png);
    /// `FULL.png` writes only the PNG.
    #[arg(short, long)]
    pub output: PathBuf,
    /// PNG output beside an `-o FULL.exr`; defaults to the EXR path with a .png extension.
    #[arg(long)]
    pub png: Option<PathBuf>,
    /// Do not write a PNG (with `-o FULL.exr` only).
    #[arg(long)]
    pub no_png: bool,
    /// PNG exposure, stops (default: the tiles' `translucent/exposure`, else 0).
    #[arg(long, allow_hyphen_values = true)]
    pub exposure: Option<f32>,
}

fn is_ext(p: &std::path::Path, ext: &str) -> bool {
    p.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case(ext))
}

/// The EXR and PNG to write, from the flags alone.
fn outputs(args: &MergeArgs) -> anyhow::Result<(Option<PathBuf>, Option<PathBuf>)> {
    let o = &args.output;
    if is_ext(o, "exr") {
        anyhow::ensure!(
            !(args.no_png && args.png.is_some()),
            "--png and --no-png contradict each other"
        );
        if let Some(p) = &args.png {
            anyhow::ensure!(is_ext(p, "png"), "--png {}: must end in .png", p.display());
        }
        let png = (!args.no_png).then(|| args.png.clone().unwrap_or_else(|| o.with_extension("png")));
        Ok((Some(o.clone()), png))
    } else if is_ext(o, "png") {
        anyhow::ensure!(
            args.png.is_none() && !args.no_png,
            "-o {} writes only the PNG; use -o FULL.exr with --png or --no-png",
            o.display()
        );
        Ok((None, Some(o.clone())))
    } else {
        anyhow::bail!("-o {}: expected FULL.exr or FULL.png", o.display())
    }
}

fn as_f32(channels: &[Channel], name: &str) -> Option<Vec<f32>> {
    channels.iter().find(|(n, _)| n == name).map(|(_, s)| match s {
        FlatSamples::F16(v) => v.iter().map(|x| x.to_f32()).collect(),
        FlatSamples::F32(v) => v.clone(),
        FlatSamples::U32(v) => v.iter().map(|&x| x as f32).collect(),
    })
}

/// Refuses an output that is one of the tiles (the merge would replace its own input: `merge
/// A.exr B.exr -o A.exr`), compared as files (links and `..` resolved), and an output that
/// cannot be written ([`translucent::image::atomic_file::check_writable`]), before any tile is
/// read.
fn check_outputs(tiles: &[PathBuf], outputs: &[&PathBuf]) -> anyhow::Result<()> {
    for o in outputs {
        translucent::image::atomic_file::check_writable(o).map_err(|e| anyhow::anyhow!("{}: {e}", o.display()))?;
        if let Ok(out) = std::fs::canonicalize(o) {
            if let Some(t) = tiles.iter().find(|t| std::fs::canonicalize(t).is_ok_and(|t| t == out)) {
                anyhow::bail!(
                    "{} is also the tile {}; a merge must not replace its own input",
                    o.display(),
                    t.display()
                );
            }
        }
    }
    Ok(())
}

/// Runs `translucent merge`.
pub fn run(args: MergeArgs) -> anyhow::Result<()> {
    let (exr, png) = outputs(&args)?;
    check_outputs(&args.tiles, &exr.iter().chain(png.iter()).collect::<Vec<_>>())?;
    if let Some(e) = args.exposure {
        anyhow::ensure!(e.is_finite(), "--exposure must be finite");
    }
    let tiles = args
        .tiles
        .iter()
        .map(|p| {
            let (meta, channels) = read_channels(p)?;
            Ok(Tile {
                name: p.display().to_string(),
                meta,
                channels,
            })
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    let (meta, channels) = merge_tiles(&tiles)?;
    let (w, h) = meta.display;
    let exposure = args.exposure.unwrap_or(match meta.get("exposure") {
        Some(MetaValue::Double(e)) => *e as f32,
        _ => 0.0,
    });
    let rgb = match &png {
        Some(_) => {
            let (Some(r), Some(g), Some(b)) = (as_f32(&channels, "R"), as_f32(&channels, "G"), as_f32(&channels, "B"))
            else {
                anyhow::bail!("the tiles have no R, G, B channels for a PNG; use -o FULL.exr --no-png");
            };
            Some((0..r.len()).map(|i| Rgb::new(r[i], g[i], b[i])).collect::<Vec<_>>())
        }
        None => None,
    };
    if let Some(path) = &exr {
        write_channels(path, &meta, channels).with_context(|| format!("merging into {}", path.display()))?;
    }
    if let (Some(path), Some(px)) = (&png, rgb) {
        write_png(path, w, h, &px, exposure)?;
    }
    errln!(
        "merged {} tiles into {w} x {h} -> {}",
        tiles.len(),
        exr.iter()
            .chain(png.iter())
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    Ok(())
}
