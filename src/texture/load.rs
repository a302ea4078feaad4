//! Reading a texture file into linear RGB texels: PNG (8 or 16 bit; grey, grey and alpha,
//! RGB, RGBA or palette; alpha ignored) through the `png` crate, and EXR (the first part's
//! `R`, `G`, `B`, or a single `Y` channel) through [`crate::image::exr_io`], whose bounded
//! reader checks its header's claims before it decodes.
//!
//! Bounded memory: the header's width x height x channels is checked against
//! [`MAX_TEXELS`] and the memory available ([`crate::memory::ensure_fits`], counting the
//! decoded bytes, the f32 texels and the mip pyramid) before any pixel buffer is allocated, so
//! a 100000 x 100000 header in a file of a few bytes is refused, not attempted; so is a
//! header claiming more image data than deflate can pack into the file
//! ([`MAX_PNG_EXPANSION`]). Values are
//! decoded by the chosen [`Encoding`]; PNG samples are normalised (`/255`, `/65535`) first.
//! Rows are returned bottom row first (see [`super::mip`] for the UV convention).

use std::io::Cursor;
use std::path::Path;

use glam::Vec3;

use super::encoding::Encoding;
use super::mip::Level;
use super::TextureError;

/// Most texels accepted in a texture: 2^28 (16384 x 16384), 3 GiB of f32 RGB texels.
pub const MAX_TEXELS: u64 = 1 << 28;

/// Largest accepted ratio of a PNG's raw image bytes to its file bytes: above deflate's
/// maximum compression (about 1032:1), as `image::exr_io::MAX_EXR_EXPANSION` for EXR.
pub const MAX_PNG_EXPANSION: u64 = 2048;

/// The file formats read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// Portable Network Graphics.
    Png,
    /// OpenEXR.
    Exr,
}

impl Format {
    /// The format of `path` by its extension (`.exr`, else PNG).
    pub fn of(path: &Path) -> Format {
        let exr = path
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| e.eq_ignore_ascii_case("exr"));
        if exr {
            Format::Exr
        } else {
            Format::Png
        }
    }
}

/// Refuses a `w x h` image of `channels` stored bytes per texel, before allocation.
pub fn check_size(w: u64, h: u64, bytes_per_texel: u64) -> Result<(), TextureError> {
    let texels = w.saturating_mul(h);
    if w == 0 || h == 0 {
        return Err(TextureError::Corrupt("the image is empty (0 texels)".into()));
    }
    if texels > MAX_TEXELS {
        return Err(TextureError::TooLarge { w, h, max: MAX_TEXELS });
    }
    // Decoded bytes, the f32 texels, and the pyramid (a third more).
    let bytes = texels * bytes_per_texel + texels * 12 * 7 / 3;
    crate::memory::ensure_fits(&format!("a {w} x {h} texture"), bytes, |_| "use a smaller image".into())?;
    Ok(())
}

/// The PNG in `bytes` as a level of linear texels.
pub fn read_png(bytes: &[u8], encoding: Encoding) -> Result<Level, TextureError> {
    let corrupt = |e: png::DecodingError| TextureError::Corrupt(format!("not a valid PNG file: {e}"));
    let mut decoder = png::Decoder::new(Cursor::new(bytes));
    decoder.set_transformations(png::Transformations::EXPAND);
    let (w, h, raw) = {
        let info = decoder.read_header_info().map_err(corrupt)?;
        (info.width as u64, info.height as u64, info.raw_bytes() as u64)
    };
    // Up to 8 bytes a texel (16-bit RGBA) decoded.
    check_size(w, h, 8)?;
    // The image data is deflated: at most about 1032:1, so a header claiming more bytes than
    // that ratio of the file is corrupt, refused before its buffer is allocated.
    // Texels too: a 1-bit image packs 8 in a raw byte.
    if raw.max(w * h) > (bytes.len() as u64).saturating_mul(MAX_PNG_EXPANSION) {
        return Err(TextureError::Corrupt(format!(
            "corrupt PNG (it claims {w} x {h} texels, {raw} bytes of image data, more than {MAX_PNG_EXPANSION} times the file's {} bytes)",
            bytes.len()
        )));
    }
    let mut reader = decoder.read_info().map_err(corrupt)?;
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| TextureError::Corrupt("the PNG's size overflows".into()))?;
    let mut buf = vec![0u8; size];
    let frame = reader.next_frame(&mut buf).map_err(corrupt)?;
    let (colour, depth) = (frame.color_type, frame.bit_depth);
    let channels = colour.samples();
    let wide = depth == png::BitDepth::Sixteen;
    let sample = |k: usize| -> f32 {
        if wide {
            u16::from_be_bytes([buf[2 * k], buf[2 * k + 1]]) as f32 / 65535.0
        } else {
            buf[k] as f32 / 255.0
        }
    };
    if !wide && depth != png::BitDepth::Eight {
        return Err(TextureError::Corrupt(format!("unsupported PNG bit depth {depth:?}")));
    }
    let (w, h) = (w as usize, h as usize);
    let stride = frame.line_size / if wide { 2 } else { 1 };
    let mut texels = Vec::with_capacity(w * h);
    // File rows run top to bottom; levels bottom to top.
    for row in (0..h).rev() {
        for i in 0..w {
            let k = row * stride + i * channels;
            let t = match channels {
                1 | 2 => Vec3::splat(sample(k)),
                _ => Vec3::new(sample(k), sample(k + 1), sample(k + 2)),
            };
            texels.push(t.map(|c| encoding.decode(c)));
        }
    }
    Ok(Level { w, h, texels })
}

/// The EXR at `path` as a level: `R`, `G`, `B`, or `Y` as grey, decoded by `encoding`.
pub fn read_exr(path: &Path, encoding: Encoding) -> Result<Level, TextureError> {
    let meta = crate::image::exr_io::read_exr_meta(path).map_err(|e| TextureError::Corrupt(format!("{e:#}")))?;
    let (w, h) = (meta.window.width() as u64, meta.window.height() as u64);
    check_size(w, h, 16)?;
    let (_, channels) =
        crate::image::exr_io::read_channels(path).map_err(|e| TextureError::Corrupt(format!("{e:#}")))?;
    let find = |name: &str| {
        channels
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, s)| s.values_as_f32().collect::<Vec<f32>>())
    };
    let rgb = match (find("R"), find("G"), find("B"), find("Y")) {
        (Some(r), Some(g), Some(b), _) => [r, g, b],
        (_, _, _, Some(y)) => [y.clone(), y.clone(), y],
        _ => {
            return Err(TextureError::Corrupt(
                "the EXR has neither R, G, B nor Y channels".into(),
            ))
        }
    };
    let (w, h) = (w as usize, h as usize);
    if rgb.iter().any(|c| c.len() != w * h) {
        return Err(TextureError::Corrupt("the EXR's channels do not match its size".into()));
    }
    let mut texels = Vec::with_capacity(w * h);
    for row in (0..h).rev() {
        for i in 0..w {
            let k = row * w + i;
            texels.push(Vec3::new(rgb[0][k], rgb[1][k], rgb[2][k]).map(|c| encoding.decode(c)));
        }
    }
    Ok(Level { w, h, texels })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::texture::{srgb_to_linear, Texture};

    /// A 16-bit RGB PNG's samples are read as `v / 65535`, bottom row first, and decoded by
    /// the chosen encoding.
    #[test]
    fn sixteen_bit_png_reads_every_sample() {
        let (w, h) = (3u32, 2u32);
        let value = |i: u32, j: u32, c: u32| (i * 20_000 + j * 7_000 + c * 1_000) as u16;
        let mut data = Vec::new();
        for j in 0..h {
            for i in 0..w {
                for c in 0..3 {
                    data.extend(value(i, j, c).to_be_bytes());
                }
            }
        }
        let mut bytes = Vec::new();
        let mut enc = png::Encoder::new(&mut bytes, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Sixteen);
        enc.write_header().unwrap().write_image_data(&data).unwrap();
        let linear = read_png(&bytes, Encoding::Linear).unwrap();
        let srgb = read_png(&bytes, Encoding::Srgb).unwrap();
        assert_eq!((linear.w, linear.h), (3, 2));
        for j in 0..h {
            for i in 0..w {
                // File row j is level row h - 1 - j.
                let k = ((h - 1 - j) * w + i) as usize;
                for c in 0..3 {
                    let v = value(i, j, c as u32) as f32 / 65535.0;
                    assert_eq!(linear.texels[k][c], v);
                    assert!((srgb.texels[k][c] - srgb_to_linear(v)).abs() < 1e-7);
                }
            }
        }
    }

    /// An EXR's linear values are read as stored (rows flipped to bottom first); a file that
    /// is not an EXR is an error, not a panic.
    #[test]
    fn exr_textures_read_their_rgb() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.exr");
        let px: Vec<Vec3> = (0..6).map(|k| Vec3::new(k as f32 * 0.1, 0.5, 2.0)).collect();
        let film = crate::image::film::Film {
            width: 3,
            height: 2,
            layers: vec![(String::new(), px.clone())],
            channels: Vec::new(),
        };
        crate::image::exr_io::write_exr(&path, &film).unwrap();
        let t = Texture::load(&path, Encoding::Linear).unwrap();
        assert_eq!(t.base().texels[0], px[3]);
        assert_eq!(t.base().texels[5], px[2]);
        assert_eq!(t.max_value(), 2.0);
        std::fs::write(&path, b"not an exr").unwrap();
        assert!(matches!(
            Texture::load(&path, Encoding::Linear),
            Err(TextureError::Corrupt(_))
        ));
    }

    #[test]
    fn sizes_are_checked_before_allocation() {
        assert!(matches!(
            check_size(100_000, 100_000, 3),
            Err(TextureError::TooLarge { .. })
        ));
        assert!(matches!(check_size(0, 5, 3), Err(TextureError::Corrupt(_))));
        assert!(check_size(64, 64, 3).is_ok());
    }
}
