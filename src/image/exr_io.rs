//! OpenEXR output and input through the `exr` crate.
//!
//! A render is written as one single-part scanline file (readable by every OpenEXR version,
//! Nuke, Houdini, Blender) with 32-bit float channels: `R`, `G`, `B` for the combined image
//! and `<layer>.R`, `<layer>.G`, `<layer>.B` for each component layer (the OpenEXR layer
//! naming convention), ZIP compressed (lossless).
//!
//! Reading checks the size the header claims before the `exr` crate allocates it (the crate
//! allocates a whole image before reading a byte of it, so a 297-byte file claiming
//! 46341 x 46341 pixels took 8.6 GB): each part's chunk offset table must fit in the file,
//! its decoded samples may be at most [`MAX_EXR_EXPANSION`] times the file's length, and
//! the decoded image must fit in the memory available ([`crate::memory`]).

use std::path::Path;

use anyhow::{bail, Context};
use exr::prelude::*;

use super::film::Film;
use crate::spectrum::Rgb;

fn channel_name(layer: &str, c: &str) -> String {
    if layer.is_empty() {
        c.to_string()
    } else {
        format!("{layer}.{c}")
    }
}

/// Writes every layer of `film`.
pub fn write_exr(path: &Path, film: &Film) -> anyhow::Result<()> {
    let mut channels = Vec::new();
    for (name, pixels) in &film.layers {
        for (ci, c) in ["R", "G", "B"].iter().enumerate() {
            let samples: Vec<f32> = pixels.iter().map(|p| p[ci]).collect();
            channels.push(AnyChannel::new(
                channel_name(name, c).as_str(),
                FlatSamples::F32(samples),
            ));
        }
    }
    let layer = Layer::new(
        (film.width as usize, film.height as usize),
        LayerAttributes::default(),
        Encoding::SMALL_LOSSLESS,
        AnyChannels::sort(SmallVec::from_vec(channels)),
    );
    Image::from_layer(layer)
        .write()
        .to_file(path)
        .with_context(|| format!("cannot write EXR {}", path.display()))?;
    Ok(())
}

/// Largest accepted ratio of decoded sample bytes to file bytes: above deflate's maximum
/// compression (about 1032:1, the best any EXR compression achieves on a constant image:
/// ZIP and PXR24 are deflate, RLE is at most 64:1, PIZ's run codes at most about 450:1).
pub const MAX_EXR_EXPANSION: u64 = 2048;

/// Checks the sizes the header of the EXR at `path` claims against the file's length and
/// the memory available, before anything is allocated for the pixels.
fn check_claimed_size(path: &Path) -> anyhow::Result<()> {
    let p = path.display();
    let file_len = std::fs::metadata(path)
        .with_context(|| format!("cannot read EXR {p}"))?
        .len();
    let meta = exr::meta::MetaData::read_from_file(path, false).with_context(|| format!("cannot read EXR {p}"))?;
    let mut total: u64 = 0;
    for (i, h) in meta.headers.iter().enumerate() {
        let (w, ht) = (h.layer_size.width() as u64, h.layer_size.height() as u64);
        let claimed = w
            .checked_mul(ht)
            .and_then(|n| n.checked_mul(h.channels.bytes_per_pixel as u64));
        let Some(claimed) = claimed else {
            bail!("{p}: corrupt EXR (part {i} claims {w} x {ht} pixels, more than any file can hold)");
        };
        if (h.chunk_count as u64).saturating_mul(8) > file_len {
            bail!(
                "{p}: corrupt or truncated EXR (part {i} claims {w} x {ht} pixels in {} chunks; the file's {file_len} bytes cannot hold even their offset table)",
                h.chunk_count
            );
        }
        if claimed > file_len.saturating_mul(MAX_EXR_EXPANSION) {
            bail!(
                "{p}: corrupt EXR (part {i} claims {w} x {ht} pixels, {claimed} bytes of samples, more than {MAX_EXR_EXPANSION} times the file's {file_len} bytes)"
            );
        }
        // Decoded samples, their f32 copies and the film.
        let channels = h.channels.list.len() as u64;
        total = total.saturating_add(w.saturating_mul(ht).saturating_mul(channels).saturating_mul(4 * 3));
    }
    crate::memory::ensure_fits(&format!("reading {p}"), total, |_| {
        "the image is too large for this machine".into()
    })?;
    Ok(())
}

/// Reads an EXR written by [`write_exr`] or any RGB EXR: the first part's `R`, `G`, `B` become
/// the combined layer and `<layer>.R/G/B` triples become named layers.
pub fn read_exr(path: &Path) -> anyhow::Result<Film> {
    check_claimed_size(path)?;
    let image = read_all_flat_layers_from_file(path).with_context(|| format!("cannot read EXR {}", path.display()))?;
    let Some(layer) = image.layer_data.first() else {
        bail!("{}: the EXR file has no image part", path.display());
    };
    let (w, h) = (layer.size.width(), layer.size.height());
    let find = |name: &str| -> Option<Vec<f32>> {
        layer
            .channel_data
            .list
            .iter()
            .find(|c| c.name.to_string() == name)
            .map(|c| c.sample_data.values_as_f32().collect())
    };
    let mut prefixes: Vec<String> = vec![String::new()];
    for c in &layer.channel_data.list {
        let n = c.name.to_string();
        if let Some(prefix) = n.strip_suffix(".R") {
            prefixes.push(prefix.to_string());
        }
    }
    let mut layers = Vec::new();
    for prefix in prefixes {
        let (Some(r), Some(g), Some(b)) = (
            find(&channel_name(&prefix, "R")),
            find(&channel_name(&prefix, "G")),
            find(&channel_name(&prefix, "B")),
        ) else {
            if prefix.is_empty() {
                bail!("{}: the EXR file has no R, G, B channels", path.display());
            }
            continue;
        };
        let pixels: Vec<Rgb> = (0..w * h).map(|i| Rgb::new(r[i], g[i], b[i])).collect();
        layers.push((prefix, pixels));
    }
    Ok(Film {
        width: w as u32,
        height: h as u32,
        layers,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_every_layer_exactly() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.exr");
        let px: Vec<Rgb> = (0..6).map(|i| Rgb::new(i as f32, 0.5 * i as f32, 1e-3)).collect();
        let film = Film {
            width: 3,
            height: 2,
            layers: vec![
                (String::new(), px.clone()),
                ("single".into(), px.iter().map(|p| *p * 2.0).collect()),
            ],
        };
        write_exr(&path, &film).unwrap();
        let back = read_exr(&path).unwrap();
        assert_eq!(back, film);
    }

    /// Issue 12, item 5: a valid 1 x 1 EXR whose header is edited to claim 46341 x 46341
    /// pixels is refused from its length, before the crate allocates 25 GB for it.
    #[test]
    fn a_claimed_size_beyond_the_file_is_refused_before_allocating() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.exr");
        let film = Film {
            width: 1,
            height: 1,
            layers: vec![(String::new(), vec![Rgb::ONE])],
        };
        write_exr(&path, &film).unwrap();
        let mut bytes = std::fs::read(&path).unwrap();
        // dataWindow (box2i: xmin, ymin, xmax, ymax as i32) follows its name and type.
        let at = bytes.windows(10).position(|w| w == b"dataWindow").unwrap() + b"dataWindow\0box2i\0".len() + 4;
        bytes[at + 8..at + 12].copy_from_slice(&46340i32.to_le_bytes());
        bytes[at + 12..at + 16].copy_from_slice(&46340i32.to_le_bytes());
        std::fs::write(&path, &bytes).unwrap();
        let e = format!("{:#}", read_exr(&path).unwrap_err());
        assert!(e.contains("46341 x 46341"), "{e}");
    }
}
