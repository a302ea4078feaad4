//! The preview window's pixels: linear radiance to 32-bit `0RGB` words (minifb's format: the
//! top byte unused, then red, green, blue), tone-mapped exactly as the PNG output is
//! ([`crate::image::png_out::to_srgb8`]: `2^exposure`, clamp, sRGB), so the window shows what
//! `render` would write.

use crate::image::png_out::to_srgb8;
use crate::spectrum::Rgb;

/// The `0RGB` words of `pixels` (row-major) at `exposure` stops.
pub fn to_0rgb(pixels: &[Rgb], exposure: f32) -> Vec<u32> {
    to_srgb8(pixels, exposure)
        .chunks_exact(3)
        .map(|c| (c[0] as u32) << 16 | (c[1] as u32) << 8 | c[2] as u32)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Black, white, a clamped value and a mid grey map to the PNG's bytes in minifb's order.
    #[test]
    fn words_hold_the_png_bytes_as_red_green_blue() {
        let pixels = [
            Rgb::splat(0.0),
            Rgb::splat(1.0),
            Rgb::new(4.0, 0.0, 0.0),
            Rgb::new(0.0, 0.0, 0.5),
        ];
        let words = to_0rgb(&pixels, 0.0);
        assert_eq!(words[..3], [0, 0x00ff_ffff, 0x00ff_0000]);
        let b = to_srgb8(&[Rgb::new(0.0, 0.0, 0.5)], 0.0)[2] as u32;
        assert_eq!(words[3], b);
        assert!(b > 128, "sRGB brightens a linear half");
        // One stop up doubles the radiance before the curve.
        assert_eq!(to_0rgb(&[Rgb::new(0.0, 0.0, 0.25)], 1.0)[0], b);
    }
}
