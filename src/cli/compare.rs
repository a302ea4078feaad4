//! `translucent compare A.exr B.exr [--heatmap OUT.png]`: error metrics of A against B.

use std::path::PathBuf;

use anyhow::{ensure, Context};
use clap::Args;

use translucent::image::exr_io::read_exr;
use translucent::image::metrics::{compare, heatmap};
use translucent::image::png_out::write_png;

/// Arguments of `translucent compare`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// The image under test.
    pub a: PathBuf,
    /// The reference image.
    pub b: PathBuf,
    /// Write a false-colour picture of the difference.
    #[arg(long)]
    pub heatmap: Option<PathBuf>,
    /// Compare this layer (e.g. `single`) instead of the combined image (`unscattered` and
    /// `other`, its name before issue 31, stand for each other).
    #[arg(long, default_value = "")]
    pub layer: String,
}

/// Layer `name` of `film`; `unscattered` and its old name `other` stand for each other, so a
/// render from before the rename compares with one from after it.
fn layer<'f>(film: &'f translucent::image::Film, name: &str) -> Option<&'f [translucent::spectrum::Rgb]> {
    use translucent::integrator::Layers;
    let (new, old) = (Layers::NAMES[3], Layers::OLD_OTHER);
    film.layer(name).or_else(|| match name {
        n if n == new => film.layer(old),
        n if n == old => film.layer(new),
        _ => None,
    })
}

/// Runs `translucent compare`.
pub fn run(args: CompareArgs) -> anyhow::Result<()> {
    let a = read_exr(&args.a)?;
    let b = read_exr(&args.b)?;
    ensure!(
        (a.width, a.height) == (b.width, b.height),
        "{} is {}x{} but {} is {}x{}",
        args.a.display(),
        a.width,
        a.height,
        args.b.display(),
        b.width,
        b.height
    );
    let la = layer(&a, &args.layer).with_context(|| format!("{} has no layer {:?}", args.a.display(), args.layer))?;
    let lb = layer(&b, &args.layer).with_context(|| format!("{} has no layer {:?}", args.b.display(), args.layer))?;
    let e = compare(la, lb);
    outln!("rmse           {:.6e}", e.rmse);
    outln!("relative rmse  {:.4} %", e.relative_rmse * 100.0);
    outln!(
        "trimmed rel.   {:.4} % (relative rmse without the {} % of pixels with the largest errors)",
        e.trimmed_relative_rmse * 100.0,
        translucent::image::metrics::TRIM * 100.0
    );
    outln!("relmse         {:.6e}", e.rel_mse);
    outln!("max abs error  {:.6e}", e.max_abs);
    outln!("max rel error  {:.4} %", e.max_rel * 100.0);
    outln!("psnr           {:.2} dB", e.psnr);
    // The first check of a renderer against another: the image means' ratio (all channels).
    let sum = |l: &[translucent::spectrum::Rgb]| l.iter().map(|c| (c.x + c.y + c.z) as f64).sum::<f64>();
    let (sa, sb) = (sum(la), sum(lb));
    if sb > 0.0 {
        outln!("mean ratio     {:.5} (mean of A over mean of B)", sa / sb);
    }
    if let Some(path) = &args.heatmap {
        let (map, max) = heatmap(la, lb);
        write_png(path, a.width, a.height, &map, 0.0)?;
        outln!(
            "heatmap        {} (white = {:.3e} luminance difference)",
            path.display(),
            max
        );
    }
    Ok(())
}
