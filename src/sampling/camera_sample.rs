//! One camera sample's sample values: Owen-scrambled Sobol streams per table row, or the
//! pixel's PCG32 stream.
//!
//! The Sobol points are Burley's hash-based Owen scrambling ("Practical Hash-based Owen
//! Scrambling", JCGT 2020) as the `sobol_burley` crate implements it (MIT OR Apache-2.0, no
//! dependencies, integer hashing only: the same bits on every platform and with or without
//! its SIMD path, which the crate tests). Each stream uses the sequence's first two
//! dimensions (a (0, 2)-sequence: the best 2D stratification) under a seed of its own,
//! shuffled and scrambled by that seed: the padding of pbrt-v4's `PaddedSobolSampler`. The
//! seed is a hash of (scene seed, pixel, table row, use of the row, pad), so pixels are
//! decorrelated (their errors are noise, not structure) and values depend on nothing but the
//! pixel and the sample index: the image is identical for any thread count or tile split.
//!
//! Under the independent sampler a camera sample has no streams: callers draw from the
//! pixel's [`Pcg32`] in their own order ([`draw1d`], [`CameraSample::get1d`]).

use glam::Vec2;

use super::dimensions::Dim;
use super::pcg::{mix64, Pcg32};
use super::SamplerKind;

/// The largest sample count of one Sobol sequence (`sobol_burley`'s limit, 2^16).
pub const SOBOL_MAX_SAMPLES: u32 = 1 << 16;

/// The sampler state of one camera sample: which sample of its pixel it is and how many
/// streams of each table row it has used.
#[derive(Clone, Debug)]
pub struct CameraSample {
    /// `Some((pixel seed, sample index))` under the Sobol sampler.
    sobol: Option<(u64, u32)>,
    uses: [u32; Dim::COUNT],
}

/// One use of a table row under the Sobol sampler: values padded by an index.
#[derive(Clone, Copy, Debug)]
pub struct Stream {
    seed: u64,
    index: u32,
}

impl Stream {
    /// The value of pad `pad`, in [0, 1).
    #[inline]
    pub fn get1d(&self, pad: u64) -> f32 {
        sobol_burley::sample(self.index, 0, self.pad_seed(pad))
    }

    /// The 2D value of pad `pad`, in [0, 1)^2.
    #[inline]
    pub fn get2d(&self, pad: u64) -> Vec2 {
        let seed = self.pad_seed(pad);
        Vec2::new(
            sobol_burley::sample(self.index, 0, seed),
            sobol_burley::sample(self.index, 1, seed),
        )
    }

    /// The sample index of the stream's camera sample.
    #[inline]
    pub fn index(&self) -> u32 {
        self.index
    }

    /// The scramble seed of pad `pad`.
    #[inline]
    pub fn pad_seed(&self, pad: u64) -> u32 {
        (mix64(self.seed ^ pad.wrapping_mul(0x9e37_79b9_7f4a_7c15)) >> 32) as u32
    }
}

/// Value `pad` of `stream`, or the next value of `rng` where there is no stream (the
/// independent sampler).
#[inline]
pub fn draw1d(stream: Option<&Stream>, pad: u64, rng: &mut Pcg32) -> f32 {
    match stream {
        Some(s) => s.get1d(pad),
        None => rng.next_f32(),
    }
}

impl CameraSample {
    /// A camera sample without streams: every value from the PCG32 stream. Also what a trace
    /// outside a render uses (bakes, tests).
    pub fn independent() -> Self {
        CameraSample {
            sobol: None,
            uses: [0; Dim::COUNT],
        }
    }

    /// Sample `index` of pixel (`x`, `y`) of an image with seed `seed` under sampler `kind`.
    /// Sobol indices from [`SOBOL_MAX_SAMPLES`] on have no streams (see [`super::dimensions`]).
    pub fn new(kind: SamplerKind, seed: u64, x: u32, y: u32, index: u32) -> Self {
        let sobol = match kind {
            SamplerKind::Sobol if index < SOBOL_MAX_SAMPLES => {
                let pixel = ((y as u64) << 32) | x as u64;
                Some((mix64(mix64(seed ^ 0x50_4f42_4f53) ^ mix64(pixel)), index))
            }
            _ => None,
        };
        CameraSample {
            sobol,
            uses: [0; Dim::COUNT],
        }
    }

    /// The next stream of row `dim`; `None` under the independent sampler.
    #[inline]
    pub fn stream(&mut self, dim: Dim) -> Option<Stream> {
        let (pixel_seed, index) = self.sobol?;
        let uses = &mut self.uses[dim.index()];
        let seed = mix64(pixel_seed ^ ((dim.index() as u64) << 32 | *uses as u64));
        *uses += 1;
        Some(Stream { seed, index })
    }

    /// One value of row `dim` (its next stream, pad 0), or the next value of `rng`.
    #[inline]
    pub fn get1d(&mut self, rng: &mut Pcg32, dim: Dim) -> f32 {
        match self.stream(dim) {
            Some(s) => s.get1d(0),
            None => rng.next_f32(),
        }
    }

    /// One 2D value of row `dim`, or the next two values of `rng`.
    #[inline]
    pub fn get2d(&mut self, rng: &mut Pcg32, dim: Dim) -> Vec2 {
        match self.stream(dim) {
            Some(s) => s.get2d(0),
            None => rng.next_vec2(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Sobol values of one pixel over 2^k samples are stratified: each of 2^k equal
    /// intervals holds exactly one (a (0, 1)-sequence, kept by Owen scrambling), in every pad.
    #[test]
    fn sobol_streams_are_stratified_per_pad_and_decorrelated_between_pixels() {
        let n = 64u32;
        for pad in [0u64, 1, 77] {
            let mut seen = vec![false; n as usize];
            for i in 0..n {
                let mut cs = CameraSample::new(SamplerKind::Sobol, 3, 5, 9, i);
                let _ = cs.stream(Dim::Pixel);
                let u = cs.stream(Dim::ViewJitter).unwrap().get1d(pad);
                let cell = (u * n as f32) as usize;
                assert!(!seen[cell], "pad {pad}: two samples in cell {cell}");
                seen[cell] = true;
            }
        }
        let a = CameraSample::new(SamplerKind::Sobol, 3, 5, 9, 0)
            .stream(Dim::Pixel)
            .unwrap()
            .get2d(0);
        let b = CameraSample::new(SamplerKind::Sobol, 3, 6, 9, 0)
            .stream(Dim::Pixel)
            .unwrap()
            .get2d(0);
        assert_ne!(a, b);
    }

    /// 2D pixel positions over 16 samples: one per cell of a 4 x 4 grid.
    #[test]
    fn pixel_positions_are_stratified_in_2d() {
        let mut seen = [false; 16];
        for i in 0..16 {
            let mut cs = CameraSample::new(SamplerKind::Sobol, 1, 0, 0, i);
            let v = cs.get2d(&mut Pcg32::new(0, 0), Dim::Pixel);
            let cell = (v.x * 4.0) as usize + 4 * (v.y * 4.0) as usize;
            assert!(!seen[cell]);
            seen[cell] = true;
        }
    }

    /// A row's second use is a different stream; the independent sampler has none and its
    /// values are the generator's, in order.
    #[test]
    fn uses_get_their_own_streams_and_independent_draws_from_the_generator() {
        let mut cs = CameraSample::new(SamplerKind::Sobol, 1, 2, 3, 5);
        let first = cs.stream(Dim::ViewJitter).unwrap().get1d(0);
        let second = cs.stream(Dim::ViewJitter).unwrap().get1d(0);
        assert_ne!(first, second);
        let mut ind = CameraSample::new(SamplerKind::Independent, 1, 2, 3, 5);
        assert!(ind.stream(Dim::Pixel).is_none());
        let (mut a, mut b) = (Pcg32::new(9, 9), Pcg32::new(9, 9));
        assert_eq!(ind.get2d(&mut a, Dim::Pixel), b.next_vec2());
        assert_eq!(draw1d(None, 4, &mut a), b.next_f32());
        // Past the Sobol sequence's end: no streams.
        assert!(CameraSample::new(SamplerKind::Sobol, 1, 2, 3, SOBOL_MAX_SAMPLES)
            .stream(Dim::Pixel)
            .is_none());
    }
}
