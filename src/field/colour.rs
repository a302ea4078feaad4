//! The paper's colour function: an fbm-driven blend between two colours.
//!
//! `c(p) = lerp(a, b, t)`, `t = clamp(offset + scale * fbm(p), 0, 1)`. `c` multiplies the
//! scattering albedo per channel (see `field` module docs), so `a` and `b` are in [0, 1].

use glam::Vec3;

use super::fbm::{FbmNoise, FbmParams};
use super::grid::CacheKey;
use super::{EvalKind, VectorField};
use crate::spectrum::Rgb;

/// Two colours blended by noise.
#[derive(Clone, Debug)]
pub struct BlendColour {
    params: FbmParams,
    noise: FbmNoise,
    /// Colour where `t = 0`.
    pub a: Rgb,
    /// Colour where `t = 1`.
    pub b: Rgb,
    /// Added after scaling.
    pub offset: f32,
    /// Multiplies the raw fbm value.
    pub scale: f32,
}

impl BlendColour {
    /// The blend between `a` and `b` driven by fbm with `params`.
    pub fn new(params: &FbmParams, a: Rgb, b: Rgb, offset: f32, scale: f32) -> Self {
        BlendColour {
            params: *params,
            noise: FbmNoise::new(params),
            a,
            b,
            offset,
            scale,
        }
    }
}

impl BlendColour {
    /// Adds everything this field's values depend on to a cache key (`colour.*`; colours as
    /// `[r, g, b]` arrays, as the scene file writes them).
    pub fn add_to_key(&self, k: &mut CacheKey) {
        self.params.add_to_key(k, "colour", "fbm_blend");
        k.set("colour.a", self.a.to_array()).set("colour.b", self.b.to_array());
        k.set("colour.offset", self.offset).set("colour.scale", self.scale);
    }
}

impl VectorField for BlendColour {
    const KIND: EvalKind = EvalKind::Noise;
    #[inline]
    fn eval(&self, p: Vec3) -> Rgb {
        let t = (self.offset + self.scale * self.noise.get(p)).clamp(0.0, 1.0);
        self.a.lerp(self.b, t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stays_between_the_two_colours() {
        let a = Rgb::new(1.0, 0.2, 0.1);
        let b = Rgb::new(0.9, 0.8, 0.7);
        let f = BlendColour::new(&FbmParams::default(), a, b, 0.5, 1.0);
        for i in 0..500 {
            let c = f.eval(Vec3::new(i as f32 * 0.05, 0.3, -0.1));
            assert!(c.cmpge(a.min(b) - 1e-6).all() && c.cmple(a.max(b) + 1e-6).all());
        }
    }
}
