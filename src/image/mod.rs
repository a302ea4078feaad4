//! Images: the film, EXR and PNG files, and error metrics between images.

pub mod exr_io;
pub mod film;
pub mod metrics;
pub mod png_out;

pub use film::Film;
