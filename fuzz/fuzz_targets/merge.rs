//! Fuzz target: `merge` (issue 25, items 4 and 5): the input is two EXR tiles, a 4-byte
//! little-endian length of the first, then the first, then the second; each is read as
//! `merge` reads its inputs (`image::exr_io::read_channels`) and the two are merged
//! (`image::tile_merge::merge_tiles`: windows, overlaps, gaps, memory check). An accepted
//! merge is the display window: its channels hold exactly width x height samples, and each
//! tile's data window lay inside it.
#![no_main]

use exr::prelude::FlatSamples;
use libfuzzer_sys::fuzz_target;
use translucent::image::exr_io::read_channels;
use translucent::image::tile_merge::{merge_tiles, Tile};

fuzz_target!(|data: &[u8]| {
    let Some((len, rest)) = data.split_first_chunk::<4>() else {
        return;
    };
    let len = (u32::from_le_bytes(*len) as usize).min(rest.len());
    let (a, b) = rest.split_at(len);
    let read = |ext: &str, bytes: &[u8]| {
        let path = translucent_fuzz::scratch_file(ext, bytes);
        read_channels(&path).ok().map(|(meta, channels)| Tile {
            name: ext.to_string(),
            meta,
            channels,
        })
    };
    let (Some(a), Some(b)) = (read("a.exr", a), read("b.exr", b)) else {
        return;
    };
    let windows = [a.meta.window, b.meta.window];
    if let Ok((meta, channels)) = merge_tiles(&[a, b]) {
        let (w, h) = meta.display;
        let full = translucent::image::window::PixelWindow::full(w, h);
        assert!(windows.iter().all(|t| t.inside(&full)), "{windows:?} outside {w} x {h}");
        for (name, s) in &channels {
            let n = match s {
                FlatSamples::F16(v) => v.len(),
                FlatSamples::F32(v) => v.len(),
                FlatSamples::U32(v) => v.len(),
            };
            assert_eq!(n as u64, full.area(), "channel {name}");
        }
    }
});
