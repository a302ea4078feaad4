//! 8-bit sRGB PNG output with exposure, via the `png` crate.
//!
//! Linear radiance is scaled by `2^exposure`, clamped to [0, 1] and encoded with the sRGB
//! transfer function (IEC 61966-2-1); the file carries an sRGB chunk. Files are written
//! atomically (a temporary name, then a rename).

use std::path::Path;

use thiserror::Error;

use super::atomic_file::write_atomically;
use crate::spectrum::Rgb;

/// A PNG that could not be written: the operation and path, and the cause.
#[derive(Debug, Error)]
pub enum PngError {
    /// The file could not be created.
    #[error("cannot create {path}")]
    Create {
        /// The PNG's path.
        path: std::path::PathBuf,
        /// The system's error.
        #[source]
        source: std::io::Error,
    },
    /// Encoding or writing failed.
    #[error("cannot write {path}")]
    Write {
        /// The PNG's path.
        path: std::path::PathBuf,
        /// The encoder's error.
        #[source]
        source: png::EncodingError,
    },
}

/// sRGB encoding of a linear value in [0, 1].
#[inline]
pub fn srgb_encode(v: f32) -> f32 {
    let v = v.clamp(0.0, 1.0);
    if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

/// The 8-bit sRGB bytes of linear pixels at `exposure` stops.
pub fn to_srgb8(pixels: &[Rgb], exposure: f32) -> Vec<u8> {
    let scale = exposure.exp2();
    pixels
        .iter()
        .flat_map(|p| p.to_array().map(|c| (srgb_encode(c * scale) * 255.0 + 0.5) as u8))
        .collect()
}

/// Writes `pixels` (row-major, top row first) as an sRGB PNG, atomically
/// ([`super::atomic_file`]).
pub fn write_png(path: &Path, width: u32, height: u32, pixels: &[Rgb], exposure: f32) -> Result<(), PngError> {
    let failed = |source| PngError::Write {
        path: path.to_path_buf(),
        source,
    };
    let mut bytes = Vec::new();
    let mut enc = png::Encoder::new(&mut bytes, width, height);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    enc.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
    let mut w = enc.write_header().map_err(failed)?;
    w.write_image_data(&to_srgb8(pixels, exposure)).map_err(failed)?;
    w.finish().map_err(failed)?;
    write_atomically(path, &bytes).map_err(|source| PngError::Create {
        path: path.to_path_buf(),
        source,
    })?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_curve_endpoints_and_midpoint() {
        assert_eq!(srgb_encode(0.0), 0.0);
        assert!((srgb_encode(1.0) - 1.0).abs() < 1e-6);
        assert!((srgb_encode(0.214) - 0.5).abs() < 2e-3);
        assert_eq!(to_srgb8(&[Rgb::new(2.0, -1.0, 0.5)], 0.0)[..2], [255, 0]);
        assert_eq!(to_srgb8(&[Rgb::splat(0.25)], 1.0), to_srgb8(&[Rgb::splat(0.5)], 0.0));
    }
}
