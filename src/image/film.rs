//! The rendered image: named RGB layers of linear radiance and named single channels (alpha,
//! depth, positions, normals, ids), row-major, top row first.

use crate::spectrum::Rgb;

/// Peak bytes per pixel of a render's film without optional AOVs, from the code path:
/// per-pixel layers (48 B) and AOV values (at most 112 B, checked by a test in
/// `crate::render`) while the film's five RGB f32 layers and alpha (64 B) are built, then the
/// EXR writer's copy of every channel (64 B); rounded up.
pub const PEAK_BYTES_PER_PIXEL: u64 = 288;

/// Peak bytes per pixel of each optional f32 channel (an AOV channel, a light group's R, G
/// or B): its per-pixel value, its film copy and the EXR writer's copy.
pub const PEAK_BYTES_PER_AOV_CHANNEL: u64 = 12;

/// The peak memory of rendering a `width` x `height` film with `aov_channels` optional f32
/// channels (see [`PEAK_BYTES_PER_PIXEL`]).
pub fn estimated_peak_bytes(width: u32, height: u32, aov_channels: u32) -> u64 {
    width as u64 * height as u64 * (PEAK_BYTES_PER_PIXEL + aov_channels as u64 * PEAK_BYTES_PER_AOV_CHANNEL)
}

/// A layer asked for by name that the film does not have.
#[derive(Debug, thiserror::Error)]
#[error("no layer {name:?}; the image has {known}")]
pub struct NoSuchLayer {
    /// The name asked for.
    pub name: String,
    /// The film's layers, comma separated (`combined` for the combined image).
    pub known: String,
}

/// An image with a combined layer and the per-component layers.
#[derive(Clone, Debug, PartialEq)]
pub struct Film {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `(name, pixels)`; the first is the combined image, named `""`.
    pub layers: Vec<(String, Vec<Rgb>)>,
    /// `(channel name, values)` of single channels: `A`, `Z`, `P.X`, ... (full EXR names).
    pub channels: Vec<(String, Vec<f32>)>,
}

impl Film {
    /// The combined image.
    pub fn combined(&self) -> &[Rgb] {
        &self.layers[0].1
    }

    /// A layer by name (`""` for the combined image).
    pub fn layer(&self, name: &str) -> Option<&[Rgb]> {
        self.layers.iter().find(|(n, _)| n == name).map(|(_, p)| p.as_slice())
    }

    /// A single channel by its EXR name (`A`, `Z`, `P.X`, ...).
    pub fn channel(&self, name: &str) -> Option<&[f32]> {
        self.channels.iter().find(|(n, _)| n == name).map(|(_, p)| p.as_slice())
    }

    /// The named layers (`""` for the combined image) side by side, left to right, with a
    /// 2-pixel black gap: `(width, height, pixels)`.
    pub fn side_by_side(&self, names: &[&str]) -> Result<(u32, u32, Vec<Rgb>), NoSuchLayer> {
        const GAP: u32 = 2;
        let layers = names
            .iter()
            .map(|n| {
                self.layer(n).ok_or_else(|| {
                    let known: Vec<_> = self
                        .layers
                        .iter()
                        .map(|(n, _)| if n.is_empty() { "combined" } else { n })
                        .collect();
                    NoSuchLayer {
                        name: n.to_string(),
                        known: known.join(", "),
                    }
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let k = layers.len() as u32;
        let width = k * self.width + k.saturating_sub(1) * GAP;
        let mut out = vec![Rgb::ZERO; (width * self.height) as usize];
        for (i, layer) in layers.iter().enumerate() {
            let x0 = i as u32 * (self.width + GAP);
            for y in 0..self.height {
                for x in 0..self.width {
                    out[(y * width + x0 + x) as usize] = layer[(y * self.width + x) as usize];
                }
            }
        }
        Ok((width, self.height, out))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn side_by_side_places_layers_left_to_right_and_names_missing_ones() {
        let f = Film {
            width: 2,
            height: 1,
            layers: vec![
                (String::new(), vec![Rgb::ONE; 2]),
                ("single".into(), vec![Rgb::splat(0.5); 2]),
            ],
            channels: Vec::new(),
        };
        let (w, h, px) = f.side_by_side(&["single", ""]).unwrap();
        assert_eq!((w, h), (6, 1));
        assert_eq!(
            px,
            vec![
                Rgb::splat(0.5),
                Rgb::splat(0.5),
                Rgb::ZERO,
                Rgb::ZERO,
                Rgb::ONE,
                Rgb::ONE
            ]
        );
        assert!(f
            .side_by_side(&["multiple"])
            .unwrap_err()
            .to_string()
            .contains("combined, single"));
    }
}
