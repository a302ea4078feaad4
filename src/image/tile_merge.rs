//! Joining the EXR tiles of one image (farm tiles, `render --tile I/N` or `--crop`) into the
//! full image, channel by channel, whatever the channels are (any names, any sample type).
//!
//! Tiles are joined only when they are of one image: each carries the scene hash
//! (`translucent/sceneHash`, see `crate::render_header`) and all agree on it, on the display
//! window, on the channel list and on every other header attribute but `renderTime`; they may
//! not overlap, and together they must cover the display window. Each refusal names the tile
//! at fault. The result's header is the tiles' with the data window made the display window
//! and `renderTime` the sum of the tiles' (left out when any tile has none), so merging the
//! tiles of a `--reproducible` render gives the bytes of the one-process render. The full
//! image is allocated only after a memory check ([`crate::memory`]), as the loaders do.

use exr::prelude::FlatSamples;
use thiserror::Error;

use super::exr_header::{ExrMeta, MetaValue};
use super::exr_io::Channel;
use super::window::PixelWindow;

/// A tile: its name (for errors), header and channels.
pub struct Tile {
    /// The file, as the user named it.
    pub name: String,
    /// Its windows and attributes.
    pub meta: ExrMeta,
    /// Its channels, each the size of `meta.window`.
    pub channels: Vec<Channel>,
}

/// Why tiles cannot be merged.
#[derive(Debug, Error, PartialEq)]
pub enum MergeError {
    /// No tiles were given.
    #[error("no tiles to merge")]
    NoTiles,
    /// A tile lacks the scene hash.
    #[error("{tile}: not a tile of a translucent render (it has no translucent/sceneHash attribute)")]
    NoHash {
        /// The tile.
        tile: String,
    },
    /// A tile is of another scene or settings.
    #[error("{tile}: a tile of another scene or other settings (scene hash {hash}; {first} has {first_hash})")]
    ForeignScene {
        /// The tile.
        tile: String,
        /// Its hash.
        hash: String,
        /// The first tile.
        first: String,
        /// Its hash.
        first_hash: String,
    },
    /// A tile's header differs from the first tile's.
    #[error("{tile}: its {what} differs from {first}'s ({value} against {first_value})")]
    Mismatch {
        /// The tile.
        tile: String,
        /// What differs.
        what: String,
        /// Its value.
        value: String,
        /// The first tile.
        first: String,
        /// The first tile's value.
        first_value: String,
    },
    /// Two tiles share pixels.
    #[error("{a} and {b} overlap in the pixels {window} (X0 Y0 X1 Y1); each pixel must come from one tile")]
    Overlap {
        /// One tile.
        a: String,
        /// The other.
        b: String,
        /// The shared pixels.
        window: PixelWindow,
    },
    /// The tiles leave pixels uncovered.
    #[error("the tiles leave {missing} of the {width} x {height} pixels uncovered, the first at x = {x}, y = {y} (rows {y}..{y_end} lack it); a tile is missing")]
    Gap {
        /// Uncovered pixels in all.
        missing: u64,
        /// Image width.
        width: u32,
        /// Image height.
        height: u32,
        /// First uncovered column.
        x: u32,
        /// First uncovered row.
        y: u32,
        /// One past the last row, from `y` on, that lacks column `x`.
        y_end: u32,
    },
    /// The merged image would not fit in memory (its estimate, the memory available).
    #[error("{0}")]
    NotEnoughMemory(String),
    /// A channel's samples do not fill its tile's window (a corrupt file).
    #[error("{tile}: channel {channel} holds {len} samples, not the {want} of its window")]
    BadChannel {
        /// The tile.
        tile: String,
        /// The channel.
        channel: String,
        /// Samples found.
        len: usize,
        /// Samples expected.
        want: u64,
    },
}

fn kind(s: &FlatSamples) -> &'static str {
    match s {
        FlatSamples::F16(_) => "half",
        FlatSamples::F32(_) => "float",
        FlatSamples::U32(_) => "uint",
    }
}

fn len(s: &FlatSamples) -> usize {
    match s {
        FlatSamples::F16(v) => v.len(),
        FlatSamples::F32(v) => v.len(),
        FlatSamples::U32(v) => v.len(),
    }
}

fn layout(t: &Tile) -> String {
    t.channels
        .iter()
        .map(|(n, s)| format!("{n}:{}", kind(s)))
        .collect::<Vec<_>>()
        .join(",")
}

/// The attributes that must agree, as text: all but `renderTime` (Cryptomatte's included).
fn fixed_attributes(m: &ExrMeta) -> String {
    let mut a = m.attributes.clone();
    a.remove("renderTime");
    format!("{a:?} {:?} {:?} {:?}", m.cryptomatte, m.world_to_camera, m.world_to_ndc)
}

/// Copies the rows of `src` (a `w`-wide window at `(x0, y0)`) into `dst` (`full_w` wide).
fn blit<T: Copy>(dst: &mut [T], full_w: usize, src: &[T], win: &PixelWindow) {
    let w = win.width() as usize;
    for (r, row) in src.chunks_exact(w).enumerate() {
        let at = (win.y0 as usize + r) * full_w + win.x0 as usize;
        dst[at..at + w].copy_from_slice(row);
    }
}

/// Bytes per pixel of the merge beyond the tiles already read: the merged channels twice
/// (the image, then its encoded copy), plus the PNG's RGB and its three f32 copies of R, G, B.
fn merged_bytes_per_pixel(first: &Tile) -> u64 {
    let samples: u64 = first
        .channels
        .iter()
        .map(|(_, s)| match s {
            FlatSamples::F16(_) => 2,
            FlatSamples::F32(_) | FlatSamples::U32(_) => 4,
        })
        .sum();
    2 * samples + 24
}

/// Refuses a merge whose full image (the display window of `first`, with its channels) does
/// not fit in `available` bytes (`None`: no bound), before it is allocated, as the other
/// loaders do ([`crate::memory`]).
fn check_memory(first: &Tile, available: Option<u64>) -> Result<(), MergeError> {
    let (w, h) = first.meta.display;
    let bytes = (w as u64 * h as u64).saturating_mul(merged_bytes_per_pixel(first));
    crate::memory::check_against(&format!("merging a {w} x {h} image"), bytes, available, |_| {
        "merge on a machine with more memory, or fewer channels".into()
    })
    .map_err(|e| MergeError::NotEnoughMemory(e.to_string()))
}

/// Checks `tiles` (see the module doc) and joins them into the full image's header and
/// channels; the full image is allocated only when it fits in memory.
pub fn merge_tiles(tiles: &[Tile]) -> Result<(ExrMeta, Vec<Channel>), MergeError> {
    let first = tiles.first().ok_or(MergeError::NoTiles)?;
    let hash_of = |t: &Tile| {
        t.meta
            .text("sceneHash")
            .map(str::to_string)
            .ok_or_else(|| MergeError::NoHash { tile: t.name.clone() })
    };
    let first_hash = hash_of(first)?;
    let mismatch = |t: &Tile, what: &str, value: String, first_value: String| MergeError::Mismatch {
        tile: t.name.clone(),
        what: what.into(),
        value,
        first: first.name.clone(),
        first_value,
    };
    for t in tiles {
        let hash = hash_of(t)?;
        if hash != first_hash {
            return Err(MergeError::ForeignScene {
                tile: t.name.clone(),
                hash,
                first: first.name.clone(),
                first_hash,
            });
        }
        if t.meta.display != first.meta.display {
            let d = |m: &ExrMeta| format!("{} x {}", m.display.0, m.display.1);
            return Err(mismatch(t, "display window", d(&t.meta), d(&first.meta)));
        }
        if layout(t) != layout(first) {
            return Err(mismatch(t, "channel list", layout(t), layout(first)));
        }
        if fixed_attributes(&t.meta) != fixed_attributes(&first.meta) {
            return Err(mismatch(
                t,
                "header",
                fixed_attributes(&t.meta),
                fixed_attributes(&first.meta),
            ));
        }
        for (name, s) in &t.channels {
            if len(s) as u64 != t.meta.window.area() {
                return Err(MergeError::BadChannel {
                    tile: t.name.clone(),
                    channel: name.clone(),
                    len: len(s),
                    want: t.meta.window.area(),
                });
            }
        }
    }
    // Before the windows' checks too: the search for a gap walks the display window.
    check_memory(first, crate::memory::available_bytes())?;
    let (w, h) = first.meta.display;
    let full = PixelWindow::full(w, h);
    for (i, a) in tiles.iter().enumerate() {
        if !a.meta.window.inside(&full) {
            return Err(mismatch(
                a,
                "data window",
                format!("{} (outside the image)", a.meta.window),
                full.to_string(),
            ));
        }
        for b in &tiles[..i] {
            if let Some(window) = a.meta.window.intersection(&b.meta.window) {
                return Err(MergeError::Overlap {
                    a: b.name.clone(),
                    b: a.name.clone(),
                    window,
                });
            }
        }
    }
    let covered: u64 = tiles.iter().map(|t| t.meta.window.area()).sum();
    if covered != full.area() {
        let covers = |x: u32, y: u32| {
            tiles.iter().any(|t| {
                let win = &t.meta.window;
                (win.x0..win.x1).contains(&x) && (win.y0..win.y1).contains(&y)
            })
        };
        let (x, y) = (0..h)
            .flat_map(|y| (0..w).map(move |x| (x, y)))
            .find(|&(x, y)| !covers(x, y))
            .unwrap_or((0, 0));
        let y_end = (y..h).find(|&yy| covers(x, yy)).unwrap_or(h);
        return Err(MergeError::Gap {
            missing: full.area() - covered,
            width: w,
            height: h,
            x,
            y,
            y_end,
        });
    }
    let n = full.area() as usize;
    let mut channels: Vec<Channel> = first
        .channels
        .iter()
        .map(|(name, s)| {
            let samples = match s {
                FlatSamples::F16(_) => FlatSamples::F16(vec![half::f16::ZERO; n]),
                FlatSamples::F32(_) => FlatSamples::F32(vec![0.0; n]),
                FlatSamples::U32(_) => FlatSamples::U32(vec![0; n]),
            };
            (name.clone(), samples)
        })
        .collect();
    for t in tiles {
        for ((_, dst), (_, src)) in channels.iter_mut().zip(&t.channels) {
            let win = &t.meta.window;
            match (dst, src) {
                (FlatSamples::F16(d), FlatSamples::F16(s)) => blit(d, w as usize, s, win),
                (FlatSamples::F32(d), FlatSamples::F32(s)) => blit(d, w as usize, s, win),
                (FlatSamples::U32(d), FlatSamples::U32(s)) => blit(d, w as usize, s, win),
                _ => unreachable!("channel types were checked equal"),
            }
        }
    }
    let mut meta = first.meta.clone();
    meta.window = full;
    let times: Option<Vec<f64>> = tiles
        .iter()
        .map(|t| match t.meta.get("renderTime") {
            Some(MetaValue::Double(s)) => Some(*s),
            _ => None,
        })
        .collect();
    match times {
        Some(t) => meta
            .attributes
            .insert("renderTime".into(), MetaValue::Double(t.iter().sum())),
        None => meta.attributes.remove("renderTime"),
    };
    Ok((meta, channels))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Tiles of a 4 x 6 image whose channel `V` holds each pixel's index, and a `half` channel.
    fn tiles(windows: &[PixelWindow], hash: &str) -> Vec<Tile> {
        windows
            .iter()
            .enumerate()
            .map(|(i, win)| {
                let mut meta = ExrMeta::full(4, 6);
                meta.window = *win;
                meta.attributes.insert("sceneHash".into(), MetaValue::Text(hash.into()));
                meta.attributes.insert("renderTime".into(), MetaValue::Double(1.0));
                let idx: Vec<u32> = (win.y0..win.y1)
                    .flat_map(|y| (win.x0..win.x1).map(move |x| y * 4 + x))
                    .collect();
                let h: Vec<half::f16> = idx.iter().map(|&v| half::f16::from_f32(v as f32)).collect();
                Tile {
                    name: format!("t{i}.exr"),
                    meta,
                    channels: vec![("V".into(), FlatSamples::U32(idx)), ("Z".into(), FlatSamples::F16(h))],
                }
            })
            .collect()
    }

    fn bands(n: u32) -> Vec<PixelWindow> {
        (0..n).map(|i| PixelWindow::tile(i, n, 4, 6).unwrap()).collect()
    }

    #[test]
    fn tiles_join_into_every_channel_in_place() {
        let mut wins = bands(3);
        wins.reverse();
        let (meta, ch) = merge_tiles(&tiles(&wins, "h")).unwrap();
        assert_eq!(meta.window, PixelWindow::full(4, 6));
        assert_eq!(meta.get("renderTime"), Some(&MetaValue::Double(3.0)));
        assert_eq!(ch[0].1, FlatSamples::U32((0..24).collect()));
        let FlatSamples::F16(z) = &ch[1].1 else { panic!() };
        assert_eq!(z[23].to_f32(), 23.0);
    }

    /// Issue 25, item 5: the full image was allocated without a memory check; a merge whose
    /// image cannot fit is refused with the estimate, before allocating.
    #[test]
    fn a_merge_that_cannot_fit_is_refused_before_it_is_allocated() {
        let t = tiles(&bands(2), "h");
        // 4 x 6 pixels of a u32 and a half channel: (2 * 6 + 24) bytes each.
        let need = 24 * merged_bytes_per_pixel(&t[0]);
        assert_eq!(need, 24 * 36);
        assert!(check_memory(&t[0], Some(need)).is_ok() && check_memory(&t[0], None).is_ok());
        let e = check_memory(&t[0], Some(need - 1)).unwrap_err().to_string();
        assert!(
            e.contains("merging a 4 x 6 image needs about") && e.contains("available"),
            "{e}"
        );
        // A display window of 2^31 x 2^31 pixels from a forged tile: refused, not attempted.
        let mut big = tiles(&bands(1), "h");
        big[0].meta.display = (1 << 31, 1 << 31);
        assert!(check_memory(&big[0], Some(1 << 40)).is_err());
    }

    #[test]
    fn foreign_overlapping_and_missing_tiles_are_refused_by_name() {
        let mut t = tiles(&bands(3), "h");
        t[2].meta
            .attributes
            .insert("sceneHash".into(), MetaValue::Text("other".into()));
        let e = merge_tiles(&t).unwrap_err().to_string();
        assert!(
            e.starts_with("t2.exr: a tile of another scene") && e.contains("t0.exr has h"),
            "{e}"
        );

        let mut wins = bands(3);
        wins[1].y1 += 1;
        let e = merge_tiles(&tiles(&wins, "h")).unwrap_err().to_string();
        assert!(e.contains("t1.exr and t2.exr overlap in the pixels 0 4 4 5"), "{e}");

        let wins = bands(3);
        let e = merge_tiles(&tiles(&[wins[0], wins[2]], "h")).unwrap_err().to_string();
        assert!(
            e.contains("8 of the 4 x 6 pixels uncovered, the first at x = 0, y = 2 (rows 2..4"),
            "{e}"
        );

        let mut t = tiles(&bands(2), "h");
        t[1].channels.pop();
        let e = merge_tiles(&t).unwrap_err().to_string();
        assert!(e.starts_with("t1.exr: its channel list differs"), "{e}");

        let mut t = tiles(&bands(2), "h");
        t[0].meta.attributes.remove("sceneHash");
        assert_eq!(
            merge_tiles(&t).unwrap_err(),
            MergeError::NoHash { tile: "t0.exr".into() }
        );
    }
}
