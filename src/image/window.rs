//! Pixel windows: the rectangle of an image that a crop or a farm tile renders.
//!
//! Coordinates are raster pixels of the full image ([`crate::camera`]: (0, 0) is the top-left
//! pixel), half-open: a window holds the pixels x0 <= x < x1, y0 <= y < y1. In an EXR the
//! window is the `dataWindow` (inclusive corners (x0, y0), (x1 - 1, y1 - 1)) and the full image
//! the `displayWindow`, as OpenEXR intends ("TechnicalIntroduction", Data and Display Windows).
//!
//! Tiles are row bands: tile `I` of `N` (0-based, `0 <= I < N`) holds the full width and the
//! rows `floor(I * H / N) <= y < floor((I + 1) * H / N)`, so `N` tiles cover an image of height
//! `H` exactly once and differ in height by at most one row. Bands keep an EXR's scanline
//! blocks whole and give every tile a similar mix of the scene.

use thiserror::Error;

/// A window that cannot be rendered.
#[derive(Debug, Error, PartialEq)]
pub enum WindowError {
    /// The crop is empty or leaves the image.
    #[error("crop {x0} {y0} {x1} {y1}: expected 0 <= X0 < X1 <= {width} and 0 <= Y0 < Y1 <= {height} (the image is {width} x {height}; X1 and Y1 are exclusive)")]
    BadCrop {
        /// Requested left column.
        x0: u32,
        /// Requested top row.
        y0: u32,
        /// Requested right column (exclusive).
        x1: u32,
        /// Requested bottom row (exclusive).
        y1: u32,
        /// Image width.
        width: u32,
        /// Image height.
        height: u32,
    },
    /// The tile index or count is out of range.
    #[error("tile {index}/{count}: expected 0 <= I < N <= {height} (tiles are 0-based row bands of the image's {height} rows)")]
    BadTile {
        /// Requested index.
        index: u32,
        /// Requested count.
        count: u32,
        /// Image height.
        height: u32,
    },
}

/// A rectangle of pixels in full-image raster coordinates, half-open, never empty.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct PixelWindow {
    /// Left column.
    pub x0: u32,
    /// Top row.
    pub y0: u32,
    /// One past the right column.
    pub x1: u32,
    /// One past the bottom row.
    pub y1: u32,
}

impl PixelWindow {
    /// The whole `width` x `height` image.
    pub fn full(width: u32, height: u32) -> Self {
        PixelWindow {
            x0: 0,
            y0: 0,
            x1: width,
            y1: height,
        }
    }

    /// The crop `[x0, x1) x [y0, y1)` of a `width` x `height` image.
    pub fn crop(x0: u32, y0: u32, x1: u32, y1: u32, width: u32, height: u32) -> Result<Self, WindowError> {
        if x0 >= x1 || y0 >= y1 || x1 > width || y1 > height {
            return Err(WindowError::BadCrop {
                x0,
                y0,
                x1,
                y1,
                width,
                height,
            });
        }
        Ok(PixelWindow { x0, y0, x1, y1 })
    }

    /// Tile `index` of `count` (0-based row bands, see the module doc) of a `width` x `height`
    /// image.
    pub fn tile(index: u32, count: u32, width: u32, height: u32) -> Result<Self, WindowError> {
        if count == 0 || index >= count || count > height {
            return Err(WindowError::BadTile { index, count, height });
        }
        let row = |i: u32| (i as u64 * height as u64 / count as u64) as u32;
        Ok(PixelWindow {
            x0: 0,
            y0: row(index),
            x1: width,
            y1: row(index + 1),
        })
    }

    /// Columns.
    pub fn width(&self) -> u32 {
        self.x1 - self.x0
    }

    /// Rows.
    pub fn height(&self) -> u32 {
        self.y1 - self.y0
    }

    /// Pixels.
    pub fn area(&self) -> u64 {
        self.width() as u64 * self.height() as u64
    }

    /// True when `self` is the whole `width` x `height` image.
    pub fn is_full(&self, width: u32, height: u32) -> bool {
        *self == PixelWindow::full(width, height)
    }

    /// True when `self` lies inside `other`.
    pub fn inside(&self, other: &PixelWindow) -> bool {
        self.x0 >= other.x0 && self.y0 >= other.y0 && self.x1 <= other.x1 && self.y1 <= other.y1
    }

    /// The pixels `self` and `other` share, if any.
    pub fn intersection(&self, other: &PixelWindow) -> Option<PixelWindow> {
        let w = PixelWindow {
            x0: self.x0.max(other.x0),
            y0: self.y0.max(other.y0),
            x1: self.x1.min(other.x1),
            y1: self.y1.min(other.y1),
        };
        (w.x0 < w.x1 && w.y0 < w.y1).then_some(w)
    }
}

impl std::fmt::Display for PixelWindow {
    /// `x0 y0 x1 y1`, as `render --crop` takes it.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} {} {} {}", self.x0, self.y0, self.x1, self.y1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tiles_cover_every_row_exactly_once() {
        for (w, h) in [(5u32, 1u32), (7, 13), (64, 64), (3, 100)] {
            for n in 1..=h.min(17) {
                let mut hits = vec![0u32; (w * h) as usize];
                for i in 0..n {
                    let t = PixelWindow::tile(i, n, w, h).unwrap();
                    assert!(t.height() >= h / n && t.height() <= h / n + 1, "{t:?}");
                    for y in t.y0..t.y1 {
                        for x in t.x0..t.x1 {
                            hits[(y * w + x) as usize] += 1;
                        }
                    }
                }
                assert!(hits.iter().all(|&c| c == 1), "{w}x{h} in {n} tiles");
            }
        }
    }

    #[test]
    fn bad_crops_and_tiles_are_refused() {
        assert!(PixelWindow::crop(0, 0, 4, 4, 4, 4).unwrap().is_full(4, 4));
        for (x0, y0, x1, y1) in [(2, 0, 2, 4), (0, 0, 5, 4), (0, 3, 4, 1), (0, 0, 4, 5)] {
            assert!(PixelWindow::crop(x0, y0, x1, y1, 4, 4).is_err(), "{x0} {y0} {x1} {y1}");
        }
        assert!(PixelWindow::tile(4, 4, 8, 8).is_err());
        assert!(PixelWindow::tile(0, 0, 8, 8).is_err());
        assert!(PixelWindow::tile(0, 9, 8, 8).is_err());
        let e = PixelWindow::tile(4, 4, 8, 8).unwrap_err().to_string();
        assert!(e.contains("0-based"), "{e}");
    }

    #[test]
    fn intersection_and_inside() {
        let a = PixelWindow::crop(0, 0, 4, 4, 8, 8).unwrap();
        let b = PixelWindow::crop(3, 3, 8, 8, 8, 8).unwrap();
        assert_eq!(a.intersection(&b), Some(PixelWindow::crop(3, 3, 4, 4, 8, 8).unwrap()));
        assert_eq!(a.intersection(&PixelWindow::crop(4, 0, 8, 4, 8, 8).unwrap()), None);
        assert!(a.inside(&PixelWindow::full(8, 8)));
        assert!(!PixelWindow::full(8, 8).inside(&a));
    }
}
