//! OpenEXR output and input through the `exr` crate.
//!
//! A render is written as one single-part scanline file (readable by every OpenEXR version,
//! Nuke, Houdini, Blender) with 32-bit float channels: `R`, `G`, `B` for the combined image
//! and `<layer>.R`, `<layer>.G`, `<layer>.B` for each component layer (the OpenEXR layer
//! naming convention), and single channels under their own names (`A`, `Z`, `P.X`, `N.X`,
//! `id`: see [`Film::channels`]), ZIP compressed (lossless). The file's `dataWindow` is the
//! film (a crop or tile in full-image coordinates) and its `displayWindow` the full image; the
//! attributes are [`super::exr_header`]'s. Files are written atomically ([`super::atomic_file`]).
//!
//! Reading checks the size the header claims before the `exr` crate allocates it (the crate
//! allocates a whole image before reading a byte of it, so a 297-byte file claiming
//! 46341 x 46341 pixels took 8.6 GB): each part's chunk offset table must fit in the file,
//! its decoded samples may be at most [`MAX_EXR_EXPANSION`] times the file's length, and
//! the decoded image must fit in the memory available ([`crate::memory`]).

use std::path::Path;

use exr::prelude::*;

use super::atomic_file::write_atomically;
pub use super::exr_error::ExrError;
use super::exr_header::{sort_header_attributes, ExrMeta};
use super::film::Film;
use crate::spectrum::Rgb;

/// A result with an [`ExrError`].
pub type ExrResult<T> = std::result::Result<T, ExrError>;

fn channel_name(layer: &str, c: &str) -> String {
    if layer.is_empty() {
        c.to_string()
    } else {
        format!("{layer}.{c}")
    }
}

/// One named channel of an EXR, as stored (any sample type): what [`read_channels`] returns
/// and [`write_channels`] takes, so a tool such as `translucent merge` carries every channel,
/// whatever the film's layers are, unchanged.
pub type Channel = (String, FlatSamples);

/// The channels of `film`: each layer's `R`, `G`, `B` as 32-bit floats.
pub fn film_channels(film: &Film) -> Vec<Channel> {
    let mut channels = Vec::new();
    for (name, pixels) in &film.layers {
        for (ci, c) in ["R", "G", "B"].iter().enumerate() {
            let samples: Vec<f32> = pixels.iter().map(|p| p[ci]).collect();
            channels.push((channel_name(name, c), FlatSamples::F32(samples)));
        }
    }
    for (name, values) in &film.channels {
        channels.push((name.clone(), FlatSamples::F32(values.clone())));
    }
    channels
}

/// Writes every layer of `film` as a full image without attributes.
pub fn write_exr(path: &Path, film: &Film) -> ExrResult<()> {
    write_exr_meta(path, film, &ExrMeta::full(film.width, film.height))
}

/// Writes every layer of `film` with the windows and attributes of `meta` (the film is the
/// size of `meta.window`).
pub fn write_exr_meta(path: &Path, film: &Film, meta: &ExrMeta) -> ExrResult<()> {
    write_channels(path, meta, film_channels(film))
}

/// Writes `channels` (each `meta.window`'s size, row-major) with the windows and attributes of
/// `meta`: the header in name order, the file written atomically
/// ([`super::atomic_file`]). The same channels and metadata give the same bytes.
pub fn write_channels(path: &Path, meta: &ExrMeta, channels: Vec<Channel>) -> ExrResult<()> {
    let (image_attributes, layer_attributes) = meta.to_exr();
    let size = (meta.window.width() as usize, meta.window.height() as usize);
    let channels: Vec<AnyChannel<FlatSamples>> = channels
        .into_iter()
        .map(|(name, samples)| AnyChannel::new(name.as_str(), samples))
        .collect();
    let layer = Layer::new(
        size,
        layer_attributes,
        Encoding::SMALL_LOSSLESS,
        AnyChannels::sort(SmallVec::from_vec(channels)),
    );
    let mut bytes = std::io::Cursor::new(Vec::new());
    Image::from_layers(image_attributes, vec![layer])
        .write()
        .to_buffered(&mut bytes)
        .map_err(|source| ExrError::Encode {
            path: path.to_path_buf(),
            source,
        })?;
    let mut bytes = bytes.into_inner();
    sort_header_attributes(&mut bytes).map_err(|why| ExrError::SortHeader {
        path: path.to_path_buf(),
        why,
    })?;
    write_atomically(path, &bytes).map_err(|source| ExrError::Write {
        path: path.to_path_buf(),
        source,
    })?;
    Ok(())
}

/// The windows and attributes of the EXR at `path`, from its header alone.
pub fn read_exr_meta(path: &Path) -> ExrResult<ExrMeta> {
    let meta = exr::meta::MetaData::read_from_file(path, false).map_err(read_failed(path))?;
    let Some(h) = meta.headers.first() else {
        return Err(ExrError::NoImagePart { path: path.into() });
    };
    ExrMeta::from_exr(&h.shared_attributes, &h.own_attributes, h.layer_size).map_err(window_error(path))
}

/// The metadata and every channel of the first part of the EXR at `path`, as stored.
pub fn read_channels(path: &Path) -> ExrResult<(ExrMeta, Vec<Channel>)> {
    check_claimed_size(path)?;
    let image = read_all_flat_layers_from_file(path).map_err(read_failed(path))?;
    let Some(layer) = image.layer_data.into_iter().next() else {
        return Err(ExrError::NoImagePart { path: path.into() });
    };
    let meta = ExrMeta::from_exr(&image.attributes, &layer.attributes, layer.size).map_err(window_error(path))?;
    let channels = layer
        .channel_data
        .list
        .into_iter()
        .map(|c| (c.name.to_string(), c.sample_data))
        .collect();
    Ok((meta, channels))
}

/// The error of a data window that cannot be placed in the display window of `path`.
fn window_error(path: &Path) -> impl FnOnce(String) -> ExrError + '_ {
    move |what| ExrError::Window {
        path: path.to_path_buf(),
        what,
    }
}

/// The error of the `exr` crate failing to read `path`.
fn read_failed(path: &Path) -> impl FnOnce(exr::error::Error) -> ExrError + '_ {
    move |source| ExrError::Read {
        path: path.to_path_buf(),
        source,
    }
}

/// Largest accepted ratio of decoded sample bytes to file bytes: above deflate's maximum
/// compression (about 1032:1, the best any EXR compression achieves on a constant image:
/// ZIP and PXR24 are deflate, RLE is at most 64:1, PIZ's run codes at most about 450:1).
pub const MAX_EXR_EXPANSION: u64 = 2048;

/// Checks the sizes the header of the EXR at `path` claims against the file's length and
/// the memory available, before anything is allocated for the pixels.
fn check_claimed_size(path: &Path) -> ExrResult<()> {
    let p = path.display();
    let file_len = std::fs::metadata(path)
        .map_err(|source| ExrError::Access {
            path: path.into(),
            source,
        })?
        .len();
    let meta = exr::meta::MetaData::read_from_file(path, false).map_err(read_failed(path))?;
    let corrupt = |what: String| {
        Err(ExrError::Corrupt {
            path: path.into(),
            what,
        })
    };
    let mut total: u64 = 0;
    for (i, h) in meta.headers.iter().enumerate() {
        let (w, ht) = (h.layer_size.width() as u64, h.layer_size.height() as u64);
        let claimed = w
            .checked_mul(ht)
            .and_then(|n| n.checked_mul(h.channels.bytes_per_pixel as u64));
        let Some(claimed) = claimed else {
            return corrupt(format!(
                "corrupt EXR (part {i} claims {w} x {ht} pixels, more than any file can hold)"
            ));
        };
        if (h.chunk_count as u64).saturating_mul(8) > file_len {
            return corrupt(format!(
                "corrupt or truncated EXR (part {i} claims {w} x {ht} pixels in {} chunks; the file's {file_len} bytes cannot hold even their offset table)",
                h.chunk_count
            ));
        }
        if claimed > file_len.saturating_mul(MAX_EXR_EXPANSION) {
            return corrupt(format!(
                "corrupt EXR (part {i} claims {w} x {ht} pixels, {claimed} bytes of samples, more than {MAX_EXR_EXPANSION} times the file's {file_len} bytes)"
            ));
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
/// the combined layer, `<layer>.R/G/B` triples become named layers, and every other channel
/// a single channel. The film is the data window (see [`read_exr_meta`] for where it lies in
/// the image).
pub fn read_exr(path: &Path) -> ExrResult<Film> {
    check_claimed_size(path)?;
    let image = read_all_flat_layers_from_file(path).map_err(read_failed(path))?;
    let Some(layer) = image.layer_data.first() else {
        return Err(ExrError::NoImagePart { path: path.into() });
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
                return Err(ExrError::NoRgb { path: path.into() });
            }
            continue;
        };
        let pixels: Vec<Rgb> = (0..w * h).map(|i| Rgb::new(r[i], g[i], b[i])).collect();
        layers.push((prefix, pixels));
    }
    let in_layer = |n: &str| {
        ["R", "G", "B"]
            .iter()
            .any(|c| layers.iter().any(|(prefix, _)| channel_name(prefix, c) == n))
    };
    let channels = layer
        .channel_data
        .list
        .iter()
        .filter(|c| !in_layer(&c.name.to_string()))
        .map(|c| (c.name.to_string(), c.sample_data.values_as_f32().collect()))
        .collect();
    Ok(Film {
        width: w as u32,
        height: h as u32,
        layers,
        channels,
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
            channels: vec![
                ("A".into(), vec![0.0, 0.25, 0.5, 0.75, 1.0, 1.0]),
                ("P.X".into(), vec![-1.0, 2.0, 3.5, f32::INFINITY, 0.0, 1e-7]),
            ],
        };
        write_exr(&path, &film).unwrap();
        let back = read_exr(&path).unwrap();
        assert_eq!(back, film);
    }

    /// The `exr` crate keeps custom attributes in a `HashMap` (a new order for every map):
    /// the header is sorted, so equal films and metadata give equal bytes, and the window and
    /// attributes read back.
    #[test]
    fn equal_films_and_metadata_give_equal_bytes_and_read_back() {
        use super::super::exr_header::MetaValue;
        use super::super::window::PixelWindow;
        let dir = tempfile::tempdir().unwrap();
        let film = Film {
            width: 3,
            height: 2,
            layers: vec![(String::new(), vec![Rgb::splat(0.25); 6])],
            channels: vec![("A".into(), vec![1.0; 6])],
        };
        let mut meta = ExrMeta::full(5, 4);
        meta.window = PixelWindow::crop(1, 2, 4, 4, 5, 4).unwrap();
        for i in 0..12 {
            meta.attributes.insert(format!("attr{i}"), MetaValue::Int(i));
        }
        let bytes: Vec<Vec<u8>> = (0..4)
            .map(|i| {
                let p = dir.path().join(format!("{i}.exr"));
                write_exr_meta(&p, &film, &meta).unwrap();
                std::fs::read(&p).unwrap()
            })
            .collect();
        assert!(bytes.iter().all(|b| *b == bytes[0]));
        let p = dir.path().join("0.exr");
        assert_eq!(read_exr_meta(&p).unwrap(), meta);
        assert_eq!(read_exr(&p).unwrap(), film);
        // The header's attribute names are in byte order.
        let names: Vec<&[u8]> = {
            let b = &bytes[0];
            let mut at = 8;
            let mut names = Vec::new();
            while b[at] != 0 {
                let n = b[at..].iter().position(|&c| c == 0).unwrap();
                let t = b[at + n + 1..].iter().position(|&c| c == 0).unwrap();
                let size_at = at + n + 1 + t + 1;
                let size = i32::from_le_bytes(b[size_at..size_at + 4].try_into().unwrap()) as usize;
                names.push(&b[at..at + n]);
                at = size_at + 4 + size;
            }
            names
        };
        assert!(names.len() > 12 && names.windows(2).all(|w| w[0] < w[1]), "{names:?}");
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
            channels: Vec::new(),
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
