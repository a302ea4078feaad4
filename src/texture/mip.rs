//! The filtered lookup of a texture: bilinear on one level, and a mip pyramid (box-filtered
//! halvings) blended by footprint where the lookup's footprint is larger than a texel.
//!
//! UV space: `u` across the image left to right, `v` up it bottom to top (the OBJ and OpenGL
//! convention: `(0, 0)` is the bottom-left corner, row 0 of the file the top), texel `(i, j)`
//! of a `w x h` level centred at `((i + 0.5) / w, (j + 0.5) / h)` in its own column and
//! bottom-up row. A footprint is a width in UV units (the side of the region a lookup stands
//! for); level `l` has texels `2^l` times wider than level 0, and a lookup reads level
//! `log2(footprint * max(w, h))`, interpolated between the two nearest levels (trilinear), or
//! level 0 bilinear when that is below 0. A value so filtered differs from the bilinear value
//! of level 0 by at most the texels' spread over about one footprint, the filter's bound.

use glam::{Vec2, Vec3};

use super::wrap::Wrap;

/// One level: `w x h` linear RGB texels, rows bottom to top (row 0 at `v = 0`).
#[derive(Clone, Debug)]
pub struct Level {
    /// Width, texels.
    pub w: usize,
    /// Height, texels.
    pub h: usize,
    /// Row-major texels, bottom row first.
    pub texels: Vec<Vec3>,
}

impl Level {
    /// The texel at column `i`, row `j` (from the bottom), wrapped by `wrap` (across u, then
    /// across v).
    #[inline]
    pub fn texel(&self, i: i64, j: i64, wrap: [Wrap; 2]) -> Vec3 {
        self.texels[wrap[1].index(j, self.h) * self.w + wrap[0].index(i, self.w)]
    }

    /// The bilinear value at `uv`, wrapped by `wrap` across u and across v.
    #[inline]
    pub fn bilinear(&self, uv: Vec2, wrap: [Wrap; 2]) -> Vec3 {
        let x = uv.x as f64 * self.w as f64 - 0.5;
        let y = uv.y as f64 * self.h as f64 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = ((x - x0) as f32, (y - y0) as f32);
        let (i, j) = (x0 as i64, y0 as i64);
        let a = self.texel(i, j, wrap).lerp(self.texel(i + 1, j, wrap), fx);
        let b = self.texel(i, j + 1, wrap).lerp(self.texel(i + 1, j + 1, wrap), fx);
        a.lerp(b, fy)
    }

    /// The level of half the size (rounded up), each texel the mean of the up-to-four texels
    /// it covers (a box filter; an odd edge's last texel is counted once).
    fn halved(&self) -> Level {
        let (w, h) = (self.w.div_ceil(2), self.h.div_ceil(2));
        let mut texels = Vec::with_capacity(w * h);
        for j in 0..h {
            for i in 0..w {
                let (mut sum, mut n) = (Vec3::ZERO, 0.0);
                for (di, dj) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                    let (x, y) = (2 * i + di, 2 * j + dj);
                    if x < self.w && y < self.h {
                        sum += self.texels[y * self.w + x];
                        n += 1.0;
                    }
                }
                texels.push(sum / n);
            }
        }
        Level { w, h, texels }
    }
}

/// A mip pyramid: level 0 the image, each next level half the size, down to 1 x 1.
#[derive(Clone, Debug)]
pub struct Pyramid {
    levels: Vec<Level>,
}

impl Pyramid {
    /// The pyramid over `base` (non-empty).
    pub fn new(base: Level) -> Pyramid {
        let mut levels = vec![base];
        while let Some(last) = levels.last().filter(|l| l.w > 1 || l.h > 1) {
            let next = last.halved();
            levels.push(next);
        }
        Pyramid { levels }
    }

    /// The levels, finest first.
    pub fn levels(&self) -> &[Level] {
        &self.levels
    }

    /// The filtered value at `uv` for a lookup of footprint `footprint` (UV units, >= 0),
    /// wrapped by `wrap` across u and across v.
    #[inline]
    pub fn lookup(&self, uv: Vec2, footprint: f32, wrap: [Wrap; 2]) -> Vec3 {
        let base = &self.levels[0];
        let texels = footprint * base.w.max(base.h) as f32;
        // NaN footprints (never built: footprints are checked lengths) read level 0 too.
        if texels.is_nan() || texels <= 1.0 {
            return base.bilinear(uv, wrap);
        }
        let top = (self.levels.len() - 1) as f32;
        let l = texels.log2().min(top);
        let l0 = l.floor();
        let lo = self.levels[l0 as usize].bilinear(uv, wrap);
        if l0 >= top {
            return lo;
        }
        let hi = self.levels[l0 as usize + 1].bilinear(uv, wrap);
        lo.lerp(hi, l - l0)
    }

    /// The bytes of the pyramid's texels.
    pub fn memory_bytes(&self) -> usize {
        self.levels
            .iter()
            .map(|l| l.texels.len() * std::mem::size_of::<Vec3>())
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn checker(n: usize) -> Level {
        let texels = (0..n * n).map(|k| Vec3::splat(((k % n + k / n) % 2) as f32)).collect();
        Level { w: n, h: n, texels }
    }

    /// At texel centres the bilinear lookup returns the texel; between two it is their mean;
    /// and a linear ramp is reproduced exactly (bilinear is exact on linear data).
    #[test]
    fn bilinear_hits_texel_centres_and_reproduces_a_ramp() {
        let l = checker(4);
        for j in 0..4 {
            for i in 0..4 {
                let uv = Vec2::new((i as f32 + 0.5) / 4.0, (j as f32 + 0.5) / 4.0);
                assert_eq!(l.bilinear(uv, [Wrap::Clamp; 2]), l.texels[j * 4 + i]);
            }
        }
        assert_eq!(l.bilinear(Vec2::new(0.25, 0.125), [Wrap::Clamp; 2]), Vec3::splat(0.5));
        let ramp = Level {
            w: 8,
            h: 1,
            texels: (0..8).map(|i| Vec3::splat(i as f32)).collect(),
        };
        for k in 0..50 {
            let x = 0.5 + k as f32 * 0.14;
            assert!((ramp.bilinear(Vec2::new(x / 8.0, 0.5), [Wrap::Clamp; 2]).x - x + 0.5).abs() < 1e-5);
        }
    }

    /// The pyramid halves to 1 x 1, keeps the mean, and a footprint of many texels reads the
    /// mean of a checkerboard instead of its aliased texels; a footprint below a texel reads
    /// level 0.
    #[test]
    fn pyramid_filters_by_footprint() {
        let p = Pyramid::new(checker(16));
        assert_eq!(p.levels().len(), 5);
        assert_eq!(p.levels()[4].texels, [Vec3::splat(0.5)]);
        let uv = Vec2::new(0.5 / 16.0, 0.5 / 16.0);
        assert_eq!(p.lookup(uv, 0.01, [Wrap::Repeat; 2]), Vec3::ZERO);
        assert!((p.lookup(uv, 4.0 / 16.0, [Wrap::Repeat; 2]) - Vec3::splat(0.5)).length() < 1e-6);
        let odd = Pyramid::new(Level {
            w: 3,
            h: 1,
            texels: vec![Vec3::ONE, Vec3::ZERO, Vec3::ONE],
        });
        assert_eq!(odd.levels().len(), 3);
        assert_eq!(odd.levels()[1].texels, [Vec3::splat(0.5), Vec3::ONE]);
    }
}
