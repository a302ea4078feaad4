//! `merge`'s tile windows (issue 25, items 4 and 5): byte mutations of a tile's header, and
//! generated windows written as real EXR files. Windows are pixels; a tile's data window is
//! read relative to its display window's top-left corner, which files from elsewhere may place
//! away from the origin.
//!
//! The generated class draws, from the fixed seed, a display window (at the origin, shifted,
//! or near the i32 limits; 6 x 4, or huge) and two or three tiles: an exact split of the rows,
//! or one tile shifted left of, above, into or past the other or the display window, or
//! stretched to overlap it. The oracle is computed here, apart from `merge`: the tiles must be
//! accepted exactly when every data window lies inside the display window, no two overlap and
//! together they cover it; then every pixel must hold its own index. Otherwise the error must
//! name a tile (or the image, when it cannot be allocated). Never a panic, never more heap than the bound.

use std::path::Path;

use exr::prelude::*;
use translucent::image::exr_io::read_channels;
use translucent::image::tile_merge::{merge_tiles, Tile};
use translucent::sampling::Pcg32;

use super::{assert_mixed, below, cases, checked, fuzz_bytes, only_case, Bound, Tally, SEED};

/// Tile `index` of 2 of a 6 x 4 image (rows 0..2 or 2..4) whose channel `V` (f32) holds each
/// pixel's index in the full image, with a scene hash: what `merge` reads.
fn merge_tile(index: u32) -> Vec<u8> {
    use translucent::image::exr_header::{ExrMeta, MetaValue};
    use translucent::image::window::PixelWindow;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.exr");
    let mut meta = ExrMeta::full(6, 4);
    meta.window = PixelWindow::tile(index, 2, 6, 4).unwrap();
    meta.attributes.insert("sceneHash".into(), MetaValue::Text("h".into()));
    let w = meta.window;
    let v: Vec<f32> = (w.y0..w.y1)
        .flat_map(|y| (w.x0..w.x1).map(move |x| (y * 6 + x) as f32))
        .collect();
    translucent::image::exr_io::write_channels(&path, &meta, vec![("V".into(), exr::prelude::FlatSamples::F32(v))])
        .unwrap();
    std::fs::read(&path).unwrap()
}

/// Issue 25, item 4's class: mutated first tiles (windows, display window, attributes) merged
/// with an intact second one. Never a panic; and when the merge is accepted, every pixel holds
/// its own index (no tile misplaced: a window clamped to the corner would move its pixels).
#[test]
fn merge_windows() {
    use translucent::image::exr_io::read_channels;
    use translucent::image::tile_merge::{merge_tiles, Tile};
    let dir = tempfile::tempdir().unwrap();
    let second = dir.path().join("t1.exr");
    std::fs::write(&second, merge_tile(1)).unwrap();
    // The first four i32 after the attribute `name` of type box2i in `data` (xmin, ymin, ...).
    let box2i = |data: &[u8], name: &str| {
        let tag = [name.as_bytes(), b"\0box2i\0"].concat();
        let at = data.windows(tag.len()).position(|w| w == tag.as_slice())? + tag.len() + 4;
        let int = |k: usize| {
            Some(i32::from_le_bytes(
                data.get(at + 4 * k..at + 4 * k + 4)?.try_into().ok()?,
            ))
        };
        Some([int(0)?, int(1)?])
    };
    let load = |data: &[u8], p: &Path| {
        let read = |p: &Path| {
            read_channels(p).map(|(meta, channels)| Tile {
                name: p.display().to_string(),
                meta,
                channels,
            })
        };
        let (Ok(a), Ok(b)) = (read(p), read(&second)) else {
            return false;
        };
        let Ok((meta, channels)) = merge_tiles(&[a, b]) else {
            return false;
        };
        // Accepted: the first tile's data window starts inside its display window, as stored.
        if let (Some(d), Some(o)) = (box2i(data, "dataWindow"), box2i(data, "displayWindow")) {
            assert!(
                d[0] >= o[0] && d[1] >= o[1],
                "accepted a data window at {d:?} outside the display window at {o:?}"
            );
        }
        if let Some((_, exr::prelude::FlatSamples::F32(v))) = channels.iter().find(|(n, _)| n == "V") {
            if meta.display == (6, 4) {
                // Rows 2..4 come from the intact tile, so they must hold their indices.
                for (i, x) in v.iter().enumerate().skip(12) {
                    assert_eq!(*x, i as f32, "pixel {i} misplaced");
                }
            }
        }
        true
    };
    let t = fuzz_bytes(
        "merge",
        "exr",
        &[merge_tile(0)],
        Bound {
            ratio: 4 * 2048,
            slack: 1 << 20,
        },
        &load,
    );
    assert_mixed("merge", &t);
}

/// One tile of a generated case: its data window, in absolute EXR coordinates.
#[derive(Clone, Copy, Debug)]
struct Window {
    x0: i32,
    y0: i32,
    w: usize,
    h: usize,
}

/// A generated case: the display window (corner, size) and the tiles' data windows.
#[derive(Debug)]
struct Case {
    corner: (i32, i32),
    display: (usize, usize),
    tiles: Vec<Window>,
}

/// Writes a tile of `case` as an EXR (channel `V`: each pixel's index in the full image,
/// relative to the display window's corner); `None` when the exr crate cannot write it.
fn write_tile(case: &Case, t: &Window) -> Option<Vec<u8>> {
    let (cx, cy) = case.corner;
    let (dw, dh) = case.display;
    let image = ImageAttributes::new(IntegerBounds::new(Vec2(cx, cy), Vec2(dw, dh)));
    let mut layer = LayerAttributes {
        layer_position: Vec2(t.x0, t.y0),
        ..LayerAttributes::default()
    };
    layer.other.insert(
        Text::from("translucent/sceneHash"),
        AttributeValue::Text(Text::from("h")),
    );
    let v: Vec<f32> = (0..t.h as i64)
        .flat_map(|r| (0..t.w as i64).map(move |c| (r, c)))
        .map(|(r, c)| ((t.y0 as i64 + r - cy as i64) * dw as i64 + (t.x0 as i64 + c - cx as i64)) as f32)
        .collect();
    let channels = AnyChannels::sort(SmallVec::from_vec(vec![AnyChannel::new("V", FlatSamples::F32(v))]));
    let layer = Layer::new(Vec2(t.w, t.h), layer, Encoding::UNCOMPRESSED, channels);
    let mut out = std::io::Cursor::new(Vec::new());
    // The crate refuses some windows itself (beyond its coordinate range); not a case then.
    let written = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        Image::from_layers(image, vec![layer]).write().to_buffered(&mut out)
    }));
    matches!(written, Ok(Ok(()))).then(|| out.into_inner())
}

/// Whether `merge` must accept `case`: every data window inside the display window, no two
/// overlapping, and together covering it (the full image small enough to allocate here).
fn must_accept(case: &Case) -> bool {
    let (cx, cy) = (case.corner.0 as i64, case.corner.1 as i64);
    let (dw, dh) = (case.display.0 as i64, case.display.1 as i64);
    let rel = |t: &Window| {
        let (x0, y0) = (t.x0 as i64 - cx, t.y0 as i64 - cy);
        (x0, y0, x0 + t.w as i64, y0 + t.h as i64)
    };
    let inside = case
        .tiles
        .iter()
        .map(rel)
        .all(|(x0, y0, x1, y1)| x0 >= 0 && y0 >= 0 && x1 <= dw && y1 <= dh);
    let disjoint = case.tiles.iter().enumerate().all(|(i, a)| {
        case.tiles[..i].iter().all(|b| {
            let (a, b) = (rel(a), rel(b));
            a.2 <= b.0 || b.2 <= a.0 || a.3 <= b.1 || b.3 <= a.1
        })
    });
    let area: i64 = case.tiles.iter().map(|t| (t.w * t.h) as i64).sum();
    inside && disjoint && area == dw * dh && dw * dh <= 1 << 20
}

/// Draws a case: an exact row split of the display window, then perhaps one edit.
fn draw(rng: &mut Pcg32) -> Case {
    let corners = [
        (0, 0),
        (0, 0),
        (3, 7),
        (-5, -2),
        (-1_000_000, 0),
        (i32::MAX - 10, 0),
        (0, i32::MIN),
    ];
    let corner = corners[below(rng, corners.len())];
    let huge = [(1 << 20, 4), (6, 1 << 24), (65_536, 65_536), (1 << 30, 1 << 30)];
    let display = if below(rng, 8) == 0 {
        huge[below(rng, huge.len())]
    } else {
        (6, 4)
    };
    // Rows split among 2 or 3 tiles (a huge display keeps tiles of at most 8 rows of 6).
    let (w, h) = (display.0.min(6), display.1.min(8));
    let n = 2 + below(rng, 2);
    let mut cuts: Vec<usize> = (0..n - 1).map(|_| 1 + below(rng, h - 1)).collect();
    cuts.extend([0, h]);
    cuts.sort_unstable();
    cuts.dedup();
    let mut tiles: Vec<Window> = cuts
        .windows(2)
        .map(|c| Window {
            x0: corner.0,
            y0: corner.1.saturating_add(c[0] as i32),
            w,
            h: c[1] - c[0],
        })
        .collect();
    let k = below(rng, tiles.len());
    let shifts = [-1, -8, 1, 2, 6, -6, i32::MIN, i32::MAX, 1 << 30];
    let t = &mut tiles[k];
    match below(rng, 6) {
        // Left of, above, into or past the display window or another tile.
        0 => t.x0 = t.x0.saturating_add(shifts[below(rng, shifts.len())]),
        1 => t.y0 = t.y0.saturating_add(shifts[below(rng, shifts.len())]),
        // Stretched: overlapping a neighbour, or past the edge.
        2 => t.h += 1 + below(rng, 2),
        3 => t.w += 1 + below(rng, 2),
        // The display window alone moved: every tile now starts elsewhere in it.
        4 if below(rng, 2) == 0 => {
            return Case {
                corner: (corner.0.saturating_sub(1 + below(rng, 3) as i32), corner.1),
                display,
                tiles,
            }
        }
        _ => {}
    }
    Case { corner, display, tiles }
}

/// The generated window class of issue 25, item 4 (see the module doc).
#[test]
fn merge_window_classes() {
    let dir = tempfile::tempdir().unwrap();
    let mut rng = Pcg32::new(SEED, 4);
    let bound = Bound {
        ratio: 4 * 2048,
        slack: 1 << 20,
    };
    let mut tally = Tally::default();
    let (mut must, mut unwritable) = (0, 0);
    let only = only_case();
    for i in 0..only.map_or_else(cases, |i| i + 1) {
        let case = draw(&mut rng);
        if only.is_some_and(|o| o != i) {
            continue;
        }
        let Some(files) = case
            .tiles
            .iter()
            .map(|t| write_tile(&case, t))
            .collect::<Option<Vec<_>>>()
        else {
            unwritable += 1;
            continue;
        };
        let paths: Vec<_> = (0..files.len()).map(|k| dir.path().join(format!("t{k}.exr"))).collect();
        for (p, f) in paths.iter().zip(&files) {
            std::fs::write(p, f).unwrap();
        }
        let accept = must_accept(&case);
        must += accept as usize;
        let what = format!("merge windows case {i} (seed {SEED}): {case:?}");
        let load = |_: &[u8], _: &Path| {
            let tiles: std::result::Result<Vec<Tile>, String> = paths
                .iter()
                .map(|p| {
                    read_channels(p)
                        .map(|(meta, channels)| Tile {
                            name: p.display().to_string(),
                            meta,
                            channels,
                        })
                        .map_err(|e| e.to_string())
                })
                .collect();
            let result = tiles.and_then(|t| merge_tiles(&t).map_err(|e| e.to_string()));
            match result {
                Ok((meta, channels)) => {
                    assert!(accept, "{what}: accepted");
                    assert_eq!(meta.display, (case.display.0 as u32, case.display.1 as u32), "{what}");
                    let Some((_, FlatSamples::F32(v))) = channels.iter().find(|(n, _)| n == "V") else {
                        panic!("{what}: no channel V");
                    };
                    for (p, x) in v.iter().enumerate() {
                        assert_eq!(*x, p as f32, "{what}: pixel {p} misplaced");
                    }
                    true
                }
                Err(e) => {
                    assert!(!accept, "{what}: refused: {e}");
                    // Each refusal names the tile at fault, or the image (too large to allocate,
                    // or not covered).
                    let named = paths.iter().any(|p| e.contains(&*p.display().to_string()));
                    let image = format!("{} x {}", case.display.0, case.display.1);
                    assert!(named || e.contains(&image), "{what}: {e}");
                    false
                }
            }
        };
        checked(
            &files.concat(),
            &dir.path().join("all"),
            &bound,
            &what,
            &mut tally,
            &load,
        );
    }
    eprintln!("fuzz merge windows: {must} must merge, {unwritable} unwritable, {tally:?}");
    if only.is_none() {
        assert!(tally.accepted > 0 && tally.errors > 0, "{tally:?}");
    }
}
