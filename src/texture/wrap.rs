//! Wrap modes: where a texel index outside the image reads (`repeat`, `clamp`, `mirror`).
//! Indices are texel columns or rows, `0..n` inside the image.

use serde::{Deserialize, Serialize};

/// What a lookup outside [0, 1) of UV space reads.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Wrap {
    /// The image tiles the plane (a UV seam at 0 = 1 reads continuously).
    #[default]
    Repeat,
    /// The edge texels extend outward.
    Clamp,
    /// The image tiles the plane with every other copy flipped, so edges meet themselves.
    Mirror,
}

impl Wrap {
    /// The name the scene file uses.
    pub fn name(self) -> &'static str {
        match self {
            Wrap::Repeat => "repeat",
            Wrap::Clamp => "clamp",
            Wrap::Mirror => "mirror",
        }
    }

    /// The index inside `0..n` (n >= 1) that index `i` reads.
    #[inline]
    pub fn index(self, i: i64, n: usize) -> usize {
        let n = n as i64;
        (match self {
            Wrap::Repeat => i.rem_euclid(n),
            Wrap::Clamp => i.clamp(0, n - 1),
            Wrap::Mirror => {
                let k = i.rem_euclid(2 * n);
                if k < n {
                    k
                } else {
                    2 * n - 1 - k
                }
            }
        }) as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_mode_maps_outside_indices_inside() {
        let n = 4;
        let got = |w: Wrap| (-5..9).map(|i| w.index(i, n)).collect::<Vec<_>>();
        assert_eq!(got(Wrap::Repeat), [3, 0, 1, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3, 0]);
        assert_eq!(got(Wrap::Clamp), [0, 0, 0, 0, 0, 0, 1, 2, 3, 3, 3, 3, 3, 3]);
        assert_eq!(got(Wrap::Mirror), [3, 3, 2, 1, 0, 0, 1, 2, 3, 3, 2, 1, 0, 0]);
        assert_eq!(Wrap::Repeat.index(i64::MIN / 4, 1), 0);
    }
}
