//! OpenEXR output and input through the `exr` crate.
//!
//! A render is written as one single-part scanline file (readable by every OpenEXR version,
//! Nuke, Houdini, Blender) with 32-bit float channels: `R`, `G`, `B` for the combined image
//! and `<layer>.R`, `<layer>.G`, `<layer>.B` for each component layer (the OpenEXR layer
//! naming convention), ZIP compressed (lossless).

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

/// Reads an EXR written by [`write_exr`] or any RGB EXR: the first part's `R`, `G`, `B` become
/// the combined layer and `<layer>.R/G/B` triples become named layers.
pub fn read_exr(path: &Path) -> anyhow::Result<Film> {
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
}
