//! Images: the film, EXR and PNG files, pixel windows (crops, tiles), and error metrics
//! between images.

pub mod atomic_file;
pub mod cryptomatte;
pub mod exr_error;
pub mod exr_header;
pub mod exr_io;
pub mod film;
pub mod metrics;
pub mod png_out;
pub mod tile_merge;
pub mod window;

pub use film::Film;
