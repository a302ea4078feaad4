//! Image textures: a file read once into a mip pyramid of linear RGB texels, and its filtered
//! lookup by UV. One concept per file: [`load`] (PNG and EXR, bounded before allocation),
//! [`encoding`] (the colour-space choice, sRGB decoding), [`mip`] (bilinear filtering and the
//! pyramid by footprint), [`wrap`] (repeat, clamp, mirror), [`mapping`] (where a surface point
//! reads the image: its UVs, a triplanar projection, or lat-long).
//!
//! A texture's identity is its file's content (an xxh3 hash of the bytes) and the encoding it
//! was decoded with: cache keys of fields made from it hold both, so an edited image re-bakes
//! every cache that read it.

pub mod encoding;
pub mod load;
pub mod mapping;
pub mod mip;
pub mod wrap;

use std::path::{Path, PathBuf};

use glam::{Vec2, Vec3};

pub use encoding::{srgb_to_linear, Encoding};
pub use load::{Format, MAX_TEXELS};
pub use mapping::Mapping;
pub use mip::{Level, Pyramid};
pub use wrap::Wrap;

/// Why a texture file cannot be used. The message names the problem; the scene builder adds
/// the key and the file.
#[derive(Debug, thiserror::Error)]
pub enum TextureError {
    /// The file cannot be read.
    #[error("cannot read {path}: {source}")]
    Access {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file is not a valid image of its format.
    #[error("{0}")]
    Corrupt(String),
    /// The header claims more texels than accepted, refused before allocating.
    #[error("the image claims {w} x {h} texels, more than the {max} a texture may have")]
    TooLarge {
        /// Claimed width.
        w: u64,
        /// Claimed height.
        h: u64,
        /// [`MAX_TEXELS`].
        max: u64,
    },
    /// The decoded image would not fit in memory.
    #[error(transparent)]
    Memory(#[from] crate::memory::NotEnoughMemory),
}

/// A loaded texture: its pyramid and identity.
#[derive(Clone, Debug)]
pub struct Texture {
    pyramid: Pyramid,
    content_hash: u64,
    encoding: Encoding,
}

impl Texture {
    /// Reads the image at `path` (EXR by a `.exr` extension, else PNG), decoding its values by
    /// `encoding`.
    pub fn load(path: &Path, encoding: Encoding) -> Result<Texture, TextureError> {
        let bytes = std::fs::read(path).map_err(|source| TextureError::Access {
            path: path.to_path_buf(),
            source,
        })?;
        let content_hash = xxhash_rust::xxh3::xxh3_64(&bytes);
        let level = match Format::of(path) {
            Format::Png => load::read_png(&bytes, encoding)?,
            Format::Exr => {
                drop(bytes);
                load::read_exr(path, encoding)?
            }
        };
        Ok(Texture::from_level(level, content_hash, encoding))
    }

    /// A texture of texels already in memory (tests, generated images), identified by
    /// `content_hash`.
    pub fn from_level(level: Level, content_hash: u64, encoding: Encoding) -> Texture {
        Texture {
            pyramid: Pyramid::new(level),
            content_hash,
            encoding,
        }
    }

    /// The hash of the file's bytes.
    pub fn content_hash(&self) -> u64 {
        self.content_hash
    }

    /// The encoding its values were decoded with.
    pub fn encoding(&self) -> Encoding {
        self.encoding
    }

    /// The full-resolution level.
    pub fn base(&self) -> &Level {
        &self.pyramid.levels()[0]
    }

    /// The largest channel value of any texel (an upper bound of every lookup: filtering
    /// only averages).
    pub fn max_value(&self) -> f32 {
        self.base().texels.iter().fold(0.0f32, |m, t| m.max(t.max_element()))
    }

    /// The first texel whose value is outside `[lo, hi]` or not finite: `(column, row from the
    /// top, value)`.
    pub fn first_outside(&self, lo: f32, hi: f32) -> Option<(usize, usize, Vec3)> {
        let b = self.base();
        b.texels
            .iter()
            .position(|t| !t.is_finite() || t.min_element() < lo || t.max_element() > hi)
            .map(|k| (k % b.w, b.h - 1 - k / b.w, b.texels[k]))
    }

    /// The filtered value at `uv` for a lookup of footprint `footprint` (UV units), wrapped
    /// by `wrap` across u and across v.
    #[inline]
    pub fn lookup(&self, uv: Vec2, footprint: f32, wrap: [Wrap; 2]) -> Vec3 {
        self.pyramid.lookup(uv, footprint, wrap)
    }

    /// Bytes of texels held.
    pub fn memory_bytes(&self) -> usize {
        self.pyramid.memory_bytes()
    }
}
