//! Fractional Brownian motion density, the paper's `fbm()` density function, on the `noise`
//! crate's `Fbm<Perlin>`.
//!
//! `d(p) = clamp(offset + scale * fbm(p), min, max)`, where `fbm` sums `octaves` Perlin
//! octaves at `frequency * lacunarity^k` with amplitude `persistence^k` (the noise crate
//! normalises the sum to about [-1, 1]). `p` is object space in scene units, so `frequency` is
//! in cycles per scene unit.

use glam::Vec3;
use noise::{Fbm, MultiFractal, NoiseFn, Perlin};
use serde::{Deserialize, Serialize};

use super::grid::CacheKey;
use super::{EvalKind, ScalarField};

/// The noise parameters shared by fbm densities and fbm colour blends.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FbmParams {
    /// Number of octaves (1 to 16).
    #[serde(default = "default_octaves")]
    pub octaves: u32,
    /// Base frequency, cycles per scene unit (> 0).
    #[serde(default = "default_frequency")]
    pub frequency: f32,
    /// Frequency multiplier between octaves (> 0).
    #[serde(default = "default_lacunarity")]
    pub lacunarity: f32,
    /// Amplitude multiplier between octaves (in (0, 1]).
    #[serde(default = "default_persistence")]
    pub persistence: f32,
    /// Noise seed.
    #[serde(default)]
    pub seed: u32,
}

/// Default number of octaves: the one definition, read by the scene format (`scene::desc`)
/// and checked against docs/scene-format.md by a test.
pub const DEFAULT_OCTAVES: u32 = 6;
/// Default base frequency, cycles per scene unit.
pub const DEFAULT_FREQUENCY: f32 = 2.0;
/// Default frequency multiplier between octaves.
pub const DEFAULT_LACUNARITY: f32 = 2.0;
/// Default amplitude multiplier between octaves.
pub const DEFAULT_PERSISTENCE: f32 = 0.5;

/// [`DEFAULT_OCTAVES`], for `#[serde(default)]`.
pub fn default_octaves() -> u32 {
    DEFAULT_OCTAVES
}
/// [`DEFAULT_FREQUENCY`], for `#[serde(default)]`.
pub fn default_frequency() -> f32 {
    DEFAULT_FREQUENCY
}
/// [`DEFAULT_LACUNARITY`], for `#[serde(default)]`.
pub fn default_lacunarity() -> f32 {
    DEFAULT_LACUNARITY
}
/// [`DEFAULT_PERSISTENCE`], for `#[serde(default)]`.
pub fn default_persistence() -> f32 {
    DEFAULT_PERSISTENCE
}

impl Default for FbmParams {
    fn default() -> Self {
        FbmParams {
            octaves: default_octaves(),
            frequency: default_frequency(),
            lacunarity: default_lacunarity(),
            persistence: default_persistence(),
            seed: 0,
        }
    }
}

/// A built fbm noise source (permutation tables allocated once).
#[derive(Clone, Debug)]
pub struct FbmNoise {
    fbm: Fbm<Perlin>,
}

impl FbmNoise {
    /// Builds the noise source for `params`.
    pub fn new(params: &FbmParams) -> Self {
        let fbm = Fbm::<Perlin>::new(params.seed)
            .set_octaves(params.octaves as usize)
            .set_frequency(params.frequency as f64)
            .set_lacunarity(params.lacunarity as f64)
            .set_persistence(params.persistence as f64);
        FbmNoise { fbm }
    }

    /// Raw fbm value at `p`, about [-1, 1]; NaN where `p` is not finite.
    #[inline]
    pub fn get(&self, p: Vec3) -> f32 {
        // The noise crate panics on non-finite coordinates (float-to-int unwrap). A NaN
        // instead makes the sample non-finite, which the renderer drops and counts.
        if !p.is_finite() {
            return f32::NAN;
        }
        self.fbm.get([p.x as f64, p.y as f64, p.z as f64]) as f32
    }
}

/// Identifies the procedural noise implementation in cache keys (a different noise crate
/// version could change values).
pub const NOISE_IMPL: &str = "noise-0.9 Fbm<Perlin>";

impl FbmParams {
    /// Sets the noise parameters of an fbm-driven field of type `kind` under `prefix`
    /// (`density` or `colour`) in a cache key.
    pub fn add_to_key(&self, k: &mut CacheKey, prefix: &str, kind: &str) {
        k.set(&format!("{prefix}.type"), kind)
            .set(&format!("{prefix}.noise"), NOISE_IMPL);
        k.set(&format!("{prefix}.octaves"), self.octaves)
            .set(&format!("{prefix}.frequency"), self.frequency)
            .set(&format!("{prefix}.lacunarity"), self.lacunarity);
        k.set(&format!("{prefix}.persistence"), self.persistence)
            .set(&format!("{prefix}.seed"), self.seed);
    }
}

/// Remapped fbm density.
#[derive(Clone, Debug)]
pub struct FbmDensity {
    params: FbmParams,
    noise: FbmNoise,
    /// Added after scaling.
    pub offset: f32,
    /// Multiplies the raw fbm value.
    pub scale: f32,
    /// Lower clamp (>= 0).
    pub min: f32,
    /// Upper clamp.
    pub max: f32,
}

impl FbmDensity {
    /// The density `clamp(offset + scale * fbm(p), min, max)`.
    pub fn new(params: &FbmParams, offset: f32, scale: f32, min: f32, max: f32) -> Self {
        FbmDensity {
            params: *params,
            noise: FbmNoise::new(params),
            offset,
            scale,
            min,
            max,
        }
    }

    /// Adds everything this field's values depend on to a cache key (`density.*`).
    pub fn add_to_key(&self, k: &mut CacheKey) {
        self.params.add_to_key(k, "density", "fbm");
        k.set("density.offset", self.offset).set("density.scale", self.scale);
        k.set("density.min", self.min).set("density.max", self.max);
    }

    /// Upper bound of the density: the clamp, or the remapped bound of fbm's [-1, 1] range.
    pub fn max_value(&self) -> f32 {
        (self.offset + self.scale.abs()).min(self.max).max(self.min)
    }
}

impl ScalarField for FbmDensity {
    const KIND: EvalKind = EvalKind::Noise;
    #[inline]
    fn eval(&self, p: Vec3) -> f32 {
        (self.offset + self.scale * self.noise.get(p)).clamp(self.min, self.max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn remap_and_clamp_hold_everywhere() {
        let f = FbmDensity::new(&FbmParams::default(), 0.5, 1.5, 0.0, 1.0);
        let mut seen_low = false;
        let mut seen_high = false;
        for i in 0..2000 {
            let p = Vec3::new(i as f32 * 0.137, (i as f32 * 0.71).sin(), (i as f32 * 0.37).cos());
            let d = f.eval(p);
            assert!((0.0..=1.0).contains(&d));
            seen_low |= d == 0.0;
            seen_high |= d == 1.0;
        }
        assert!(seen_low && seen_high, "clamps should be reached with scale 1.5");
        assert!(f.max_value() <= 1.0);
    }

    #[test]
    fn same_seed_same_field_other_seed_other_field() {
        let a = FbmNoise::new(&FbmParams::default());
        let b = FbmNoise::new(&FbmParams::default());
        let c = FbmNoise::new(&FbmParams {
            seed: 9,
            ..Default::default()
        });
        let p = Vec3::new(0.3, 0.7, -0.2);
        assert_eq!(a.get(p), b.get(p));
        assert_ne!(a.get(p), c.get(p));
    }

    #[test]
    fn non_finite_positions_give_nan_not_a_panic() {
        let f = FbmNoise::new(&FbmParams::default());
        assert!(f.get(Vec3::new(f32::INFINITY, 0.0, 0.0)).is_nan());
        assert!(f.get(Vec3::new(0.0, f32::NAN, 0.0)).is_nan());
    }
}
