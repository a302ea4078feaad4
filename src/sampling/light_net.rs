//! The `N` stratified 2D values of one light-sampling use: `[render] light_samples` shadow
//! rays toward one area light from one scattering or shading point. Values in [0, 1)^2.
//!
//! **Sobol sampler.** The `N` values of pixel sample `s` are the points `s N .. s N + N - 1`
//! of the Owen-scrambled Sobol (0, 2)-sequence of the use's stream and pad (Burley 2020; the
//! pad seed is the stream's, [`Stream::get2d`]). A (0, 2)-sequence's aligned blocks of `2^m`
//! points are (0, m, 2)-nets, so for `N` a power of two the `N` values of one sample fill
//! every elementary interval of area `1 / N` once, and the values of all the pixel's samples
//! together are the first `spp N` points of one sequence: stratified within a sample and over
//! the pixel. For any other `N` the block is still a run of a low-discrepancy sequence.
//! `N = 1` gives exactly [`Stream::get2d`]'s value, so one sample per step draws what it drew
//! before `light_samples` existed. Past `sobol_burley`'s 2^16 points (`s N + j >= 2^16`) the
//! block restarts at index 0 under a seed that also hashes `s`: a net per sample, no longer
//! one sequence over the pixel.
//!
//! **Independent sampler.** Jittered strata: a grid of `nx x ny = N` cells (`nx` the largest
//! divisor of `N` up to `sqrt N`), one uniform jitter per cell from the pixel's generator in
//! cell order. `N = 1` draws the generator's next two values, as before.

use glam::Vec2;

use super::camera_sample::{Stream, SOBOL_MAX_SAMPLES};
use super::pcg::{mix64, Pcg32};

/// Value `j` of the `n` values of pad `pad` of `stream` (see the module docs).
#[inline]
pub fn net2d(stream: &Stream, pad: u64, j: u32, n: u32) -> Vec2 {
    let (index, seed) = net_index(stream, pad, j, n);
    Vec2::new(
        sobol_burley::sample(index, 0, seed),
        sobol_burley::sample(index, 1, seed),
    )
}

/// The 1D counterpart of [`net2d`]: value `j` of `n`, stratified as the first dimension of
/// the block (one value per interval of length `1 / n` for `n` a power of two).
#[inline]
pub fn net1d(stream: &Stream, pad: u64, j: u32, n: u32) -> f32 {
    let (index, seed) = net_index(stream, pad, j, n);
    sobol_burley::sample(index, 0, seed)
}

#[inline]
fn net_index(stream: &Stream, pad: u64, j: u32, n: u32) -> (u32, u32) {
    let seed = stream.pad_seed(pad);
    let first = stream.index() as u64 * n as u64;
    if first + n as u64 <= SOBOL_MAX_SAMPLES as u64 {
        ((first + j as u64) as u32, seed)
    } else {
        (j, (mix64(seed as u64 ^ (stream.index() as u64) << 32) >> 32) as u32)
    }
}

/// The grid of jittered strata for `n` values: `(nx, ny)` with `nx ny = n`, `nx <= ny` as
/// close to square as `n`'s divisors allow.
#[inline]
pub fn strata_grid(n: u32) -> (u32, u32) {
    let n = n.max(1);
    let mut nx = (n as f32).sqrt() as u32;
    while nx > 1 && n % nx != 0 {
        nx -= 1;
    }
    let nx = nx.max(1);
    (nx, n / nx)
}

/// Value `j` of `n` jittered strata, its jitter drawn from `rng` (the independent sampler).
#[inline]
pub fn jittered2d(rng: &mut Pcg32, j: u32, n: u32) -> Vec2 {
    let u = rng.next_vec2();
    if n <= 1 {
        return u;
    }
    let (nx, ny) = strata_grid(n);
    let (cx, cy) = (j % nx, j / nx);
    Vec2::new((cx as f32 + u.x) / nx as f32, (cy as f32 + u.y) / ny as f32)
}

/// Value `j` of `n` for one light-sampling use: [`net2d`] of `stream` and `pad` under the
/// Sobol sampler, else [`jittered2d`] from `rng`.
#[inline]
pub fn light_value(stream: Option<&Stream>, pad: u64, j: u32, n: u32, rng: &mut Pcg32) -> Vec2 {
    match stream {
        Some(s) => net2d(s, pad, j, n),
        None => jittered2d(rng, j, n),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::{CameraSample, Dim, SamplerKind};

    fn stream(index: u32) -> Stream {
        CameraSample::new(SamplerKind::Sobol, 7, 3, 4, index)
            .stream(Dim::LightPosition)
            .unwrap()
    }

    /// For N = 16 the values of one pixel sample fill a 4 x 4 grid once (and the 2 x 8 and
    /// 8 x 2 grids: every elementary interval of a (0, 4, 2)-net), for several samples and
    /// pads; N = 1 is the stream's own 2D value.
    #[test]
    fn the_values_of_one_sample_form_a_net() {
        for index in [0u32, 1, 5, 300] {
            for pad in [0u64, 9, (3 << 32) | 17] {
                let s = stream(index);
                for (bx, by) in [(4u32, 4u32), (2, 8), (8, 2), (1, 16), (16, 1)] {
                    let mut seen = [false; 16];
                    for j in 0..16 {
                        let v = net2d(&s, pad, j, 16);
                        assert!((0.0..1.0).contains(&v.x) && (0.0..1.0).contains(&v.y));
                        let cell = (v.x * bx as f32) as u32 + bx * (v.y * by as f32) as u32;
                        assert!(
                            !seen[cell as usize],
                            "index {index} pad {pad} {bx}x{by}: cell {cell} twice"
                        );
                        seen[cell as usize] = true;
                    }
                }
                assert_eq!(net2d(&s, pad, 0, 1), s.get2d(pad));
            }
        }
        // Blocks past the sequence's end stay nets.
        let s = stream(SOBOL_MAX_SAMPLES / 4);
        let mut seen = [false; 16];
        for j in 0..16 {
            let v = net2d(&s, 1, j, 16);
            let cell = (v.x * 4.0) as usize + 4 * (v.y * 4.0) as usize;
            assert!(!seen[cell]);
            seen[cell] = true;
        }
    }

    #[test]
    fn jittered_strata_cover_their_grid_once_and_one_value_is_the_generators() {
        assert_eq!(strata_grid(1), (1, 1));
        assert_eq!(strata_grid(4), (2, 2));
        assert_eq!(strata_grid(8), (2, 4));
        assert_eq!(strata_grid(7), (1, 7));
        let mut rng = Pcg32::new(1, 2);
        let (nx, ny) = strata_grid(12);
        let mut seen = [false; 12];
        for j in 0..12 {
            let v = jittered2d(&mut rng, j, 12);
            let cell = (v.x * nx as f32) as usize + nx as usize * (v.y * ny as f32) as usize;
            assert!(!seen[cell]);
            seen[cell] = true;
        }
        let (mut a, mut b) = (Pcg32::new(5, 5), Pcg32::new(5, 5));
        assert_eq!(jittered2d(&mut a, 0, 1), b.next_vec2());
    }
}
