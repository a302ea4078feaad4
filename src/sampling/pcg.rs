//! The pixel's pseudo-random stream: a small PCG32 generator and per-pixel seeding.
//!
//! One [`Pcg32`] per pixel, seeded from (scene seed, pixel x, pixel y) only, so an image is
//! bit-identical for any thread count or tile split. It gives every value of the independent
//! sampler, and under the Sobol sampler every value outside the dimension table
//! ([`super::dimensions`]): the variable-length draws of delta and ratio tracking, the
//! visibility marches through other objects.
//!
//! Why hand-written: the image must not change when a dependency changes its stream (rand's
//! generators are explicitly allowed to change between versions); PCG32 is 20 lines, specified
//! by O'Neill (2014, pcg-random.org) and is what pbrt-v4 uses (`util/rng.h`).

use glam::Vec2;

/// PCG-XSH-RR 32-bit output, 64-bit state (O'Neill 2014).
#[derive(Clone, Debug)]
pub struct Pcg32 {
    state: u64,
    inc: u64,
}

const MULT: u64 = 0x5851_f42d_4c95_7f2d;

impl Pcg32 {
    /// A generator on stream `stream`, started from `seed`.
    pub fn new(seed: u64, stream: u64) -> Self {
        let mut rng = Pcg32 {
            state: 0,
            inc: (stream << 1) | 1,
        };
        rng.next_u32();
        rng.state = rng.state.wrapping_add(seed);
        rng.next_u32();
        rng
    }

    /// The generator for one pixel: depends only on the scene seed and the pixel.
    pub fn for_pixel(seed: u64, x: u32, y: u32) -> Self {
        let pixel = ((y as u64) << 32) | x as u64;
        Pcg32::new(mix64(seed ^ 0x9e37_79b9_7f4a_7c15), mix64(pixel))
    }

    /// A generator of its own for one part of a sample's work, seeded from the next 64 bits
    /// of this one: the shadow rays of a view march draw from it, so the view samples do not
    /// depend on how many numbers the shadow rays take (none when a light cache serves them),
    /// and a light-cached and a marched render place their view samples alike.
    pub fn split(&mut self) -> Pcg32 {
        let seed = (self.next_u32() as u64) << 32 | self.next_u32() as u64;
        Pcg32::new(seed, 0x5348_4144_4f57)
    }

    /// Next 32 uniformly distributed bits.
    #[inline]
    pub fn next_u32(&mut self) -> u32 {
        let old = self.state;
        self.state = old.wrapping_mul(MULT).wrapping_add(self.inc);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        let rot = (old >> 59) as u32;
        xorshifted.rotate_right(rot)
    }

    /// A uniform float in [0, 1).
    #[inline]
    pub fn next_f32(&mut self) -> f32 {
        // 24 random mantissa bits: exactly representable, strictly below 1.
        (self.next_u32() >> 8) as f32 * (1.0 / 16_777_216.0)
    }

    /// Two uniform floats in [0, 1).
    #[inline]
    pub fn next_vec2(&mut self) -> Vec2 {
        Vec2::new(self.next_f32(), self.next_f32())
    }
}

/// SplitMix64 finaliser: decorrelates nearby integers (pixel coordinates, seeds).
#[inline]
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_floats_are_in_unit_interval_with_mean_one_half() {
        let mut rng = Pcg32::new(42, 7);
        let n = 100_000;
        let mut sum = 0.0f64;
        for _ in 0..n {
            let u = rng.next_f32();
            assert!((0.0..1.0).contains(&u));
            sum += u as f64;
        }
        assert!((sum / n as f64 - 0.5).abs() < 0.005);
    }

    #[test]
    fn pixel_streams_are_reproducible_and_distinct() {
        let a: Vec<u32> = (0..4)
            .map(|_| 0)
            .scan(Pcg32::for_pixel(1, 3, 4), |r, _: u32| Some(r.next_u32()))
            .collect();
        let b: Vec<u32> = (0..4)
            .map(|_| 0)
            .scan(Pcg32::for_pixel(1, 3, 4), |r, _: u32| Some(r.next_u32()))
            .collect();
        let c: Vec<u32> = (0..4)
            .map(|_| 0)
            .scan(Pcg32::for_pixel(1, 4, 3), |r, _: u32| Some(r.next_u32()))
            .collect();
        assert_eq!(a, b);
        assert_ne!(a, c);
    }
}
