//! The rendered image: named RGB layers of linear radiance, row-major, top row first.

use crate::integrator::Layers;
use crate::spectrum::Rgb;

/// An image with a combined layer and the per-component layers.
#[derive(Clone, Debug, PartialEq)]
pub struct Film {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `(name, pixels)`; the first is the combined image, named `""`.
    pub layers: Vec<(String, Vec<Rgb>)>,
}

impl Film {
    /// A film from per-pixel layer values.
    pub fn from_layers(width: u32, height: u32, pixels: &[Layers]) -> Film {
        let mut layers = vec![(String::new(), pixels.iter().map(|l| l.combined()).collect())];
        for (i, name) in Layers::NAMES.iter().enumerate() {
            layers.push((name.to_string(), pixels.iter().map(|l| l.to_array()[i]).collect()));
        }
        Film { width, height, layers }
    }

    /// The combined image.
    pub fn combined(&self) -> &[Rgb] {
        &self.layers[0].1
    }

    /// A layer by name (`""` for the combined image).
    pub fn layer(&self, name: &str) -> Option<&[Rgb]> {
        self.layers.iter().find(|(n, _)| n == name).map(|(_, p)| p.as_slice())
    }
}
