//! How a texture's stored numbers become linear values: the colour-space choice.
//!
//! `srgb`: the stored value `c` in [0, 1] is sRGB-encoded and decoded with the standard
//! piecewise function (IEC 61966-2-1): `c / 12.92` for `c <= 0.04045`, else
//! `((c + 0.055) / 1.055)^2.4`. `linear`: the value is used as stored (data maps such as a
//! density scale, and EXR files, which hold linear values). The default, when the scene does
//! not choose, is per use: a colour from a PNG is `srgb` (what painting tools write), a colour
//! from an EXR and every density map are `linear`.

use serde::{Deserialize, Serialize};

/// The encoding of a texture's stored values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Encoding {
    /// sRGB-encoded, decoded to linear by [`srgb_to_linear`].
    Srgb,
    /// Linear, used as stored.
    Linear,
}

impl Encoding {
    /// The name the scene file uses.
    pub fn name(self) -> &'static str {
        match self {
            Encoding::Srgb => "srgb",
            Encoding::Linear => "linear",
        }
    }

    /// The linear value of stored value `c`.
    #[inline]
    pub fn decode(self, c: f32) -> f32 {
        match self {
            Encoding::Srgb => srgb_to_linear(c),
            Encoding::Linear => c,
        }
    }
}

/// The standard sRGB decoding of `c` in [0, 1] (IEC 61966-2-1).
#[inline]
pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The piecewise function's known points: its ends, the break (both pieces agree there
    /// within f32 rounding) and middle grey (sRGB 0.5 is about 21.4 % linear).
    #[test]
    fn srgb_decoding_is_the_standard_piecewise_function() {
        assert_eq!(srgb_to_linear(0.0), 0.0);
        assert!((srgb_to_linear(1.0) - 1.0).abs() < 1e-6);
        let below = 0.04045 / 12.92;
        let above = ((0.04045f64 + 0.055) / 1.055).powf(2.4) as f32;
        assert!((below - above).abs() < 1e-6 && (srgb_to_linear(0.04045) - below).abs() < 1e-9);
        assert!((srgb_to_linear(0.5) - 0.214_041_1).abs() < 1e-6);
        assert_eq!(Encoding::Linear.decode(0.5), 0.5);
        let mut last = -1.0;
        for i in 0..=255 {
            let v = srgb_to_linear(i as f32 / 255.0);
            assert!(v > last);
            last = v;
        }
    }
}
