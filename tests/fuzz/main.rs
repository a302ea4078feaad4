//! The fuzz harness of every loader (issue 12): mutated valid inputs of the scene TOML, the
//! `.tcache` cache (density and colour), `.vdb` import, OBJ, PLY, EXR, PNG textures (issue 27) and merged EXR tiles
//! (issue 25: their windows) must load or fail with
//! an error; never a panic, never an abort, and never more heap than a small multiple of the
//! input's size.
//!
//! Issue 25's classes are generated, not mutated, each with an oracle of its own computed
//! apart from the code it checks: `merge` (tile windows left of, above, into and past the
//! display window, huge displays), `lights` (radiance extremes), `cache_keys` (forged cache
//! headers with valid checksums) and `cli` (overrides, and the binary's frame patterns and
//! flags). docs/fuzzing.md lists them and their results.
//!
//! Mutations, from a fixed seed: bit flips, random bytes, truncations, inserted and deleted
//! runs, and huge integers (and float bit patterns: inf, NaN, f32::MAX) written at 4- and
//! 8-byte aligned offsets; in half the cases the offset falls in the first 512 bytes, where
//! the headers are. Scenes are mutated by key as well: every numeric value of the base scenes
//! is replaced, one at a time, by each of nan, inf, -inf, +-1e308, 1e-308, -0, i64 and u64
//! overflow, 1e999 and wrong types (strings, booleans, arrays, tables); further cases
//! combine several such edits with byte mutations.
//!
//! A counting global allocator tracks, per thread, the bytes live during each load, so the
//! bound holds for the load itself whatever other tests do in parallel (this binary holds only
//! these tests). Work a loader hands to other threads (rayon) is not counted.
//!
//! `cargo test --test fuzz` runs [`DEFAULT_CASES`] cases per loader (the suite's budget);
//! `TRANSLUCENT_FUZZ_CASES=100000 cargo test --release --test fuzz -- --nocapture` is the long
//! run (its result is in docs/fuzzing.md). Each test prints its tally. A failure names its case;
//! `TRANSLUCENT_FUZZ_CASE=I` replays case `I` of every test alone ([`only_case`]).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

use glam::Vec3;
use translucent::field::cache_file::{load_colour_grid, load_density_grid};
use translucent::field::grid::bake::bake;
use translucent::field::grid::file::write_grid;
use translucent::field::grid::CacheKey;
use translucent::field::vdb_export;
use translucent::geometry::mesh::Mesh;
use translucent::geometry::obj::load_obj;
use translucent::geometry::ply::load_ply;
use translucent::geometry::Aabb;
use translucent::image::exr_io::{read_exr, write_exr};
use translucent::image::film::Film;
use translucent::sampling::Pcg32;
use translucent::spectrum::Rgb;
use translucent::vdb::VdbFile;

mod cache_keys;
mod cli;
mod lights;
mod merge;
mod scenes;
mod vdb;

/// Cases per loader in the suite (issue 12: at least 2,000).
const DEFAULT_CASES: usize = 2000;
/// The fixed seed of every mutation.
const SEED: u64 = 12;

struct Counting;

thread_local! {
    static LIVE: Cell<usize> = const { Cell::new(0) };
    static PEAK: Cell<usize> = const { Cell::new(0) };
    /// Heap an accepted result may hold beyond its loader's bound, set by the load ([`allow`]).
    static ALLOWED: Cell<usize> = const { Cell::new(0) };
}

/// Lets the current load hold `bytes` beyond its bound: what an accepted result holds by
/// design whatever the input's length (a VDB grid's dense brick table spans the index box of
/// its nodes: a few leaves far apart need a large table, bounded by `MAX_TABLE_BRICKS`).
fn allow(bytes: usize) {
    ALLOWED.with(|a| a.set(a.get() + bytes));
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = LIVE.try_with(|l| {
            let now = l.get() + layout.size();
            l.set(now);
            let _ = PEAK.try_with(|p| p.set(p.get().max(now)));
        });
        unsafe { System.alloc(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = LIVE.try_with(|l| {
            let now = (l.get() + new_size).saturating_sub(layout.size());
            l.set(now);
            let _ = PEAK.try_with(|p| p.set(p.get().max(now)));
        });
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        let _ = LIVE.try_with(|l| l.set(l.get().saturating_sub(layout.size())));
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

fn cases() -> usize {
    std::env::var("TRANSLUCENT_FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(DEFAULT_CASES)
}

/// `TRANSLUCENT_FUZZ_CASE=I`: run only generated case `I` of each loader (the cases before it
/// are generated, not loaded, so case `I` is the same input as in a full run); a failure's
/// message names its case, so this replays it alone.
fn only_case() -> Option<usize> {
    std::env::var("TRANSLUCENT_FUZZ_CASE").ok().and_then(|s| s.parse().ok())
}

fn below(rng: &mut Pcg32, n: usize) -> usize {
    ((rng.next_u32() as u64 * n as u64) >> 32) as usize
}

/// Values written at aligned offsets: integer extremes and float bit patterns.
const HUGE: [u64; 10] = [
    u32::MAX as u64,
    0x7fff_ffff,
    0x8000_0000,
    u64::MAX,
    i64::MAX as u64,
    1 << 40,
    0x7f80_0000,           // f32 inf
    0x7fc0_0000,           // f32 NaN
    0x7f7f_ffff,           // f32::MAX
    0x7ff0_0000_0000_0000, // f64 inf
];

/// One to four byte-level mutations of `base`.
fn mutate(rng: &mut Pcg32, base: &[u8]) -> Vec<u8> {
    let mut b = base.to_vec();
    for _ in 0..1 + below(rng, 4) {
        if b.is_empty() {
            break;
        }
        let at = |rng: &mut Pcg32, len: usize| {
            if rng.next_u32() & 1 == 0 {
                below(rng, len.min(512))
            } else {
                below(rng, len)
            }
        };
        match below(rng, 6) {
            0 => {
                let i = at(rng, b.len());
                b[i] ^= 1 << below(rng, 8);
            }
            1 => {
                let i = at(rng, b.len());
                b[i] = rng.next_u32() as u8;
            }
            2 => {
                let n = below(rng, b.len());
                b.truncate(n);
            }
            3 => {
                let i = at(rng, b.len());
                let n = 1 + below(rng, 64);
                let fill = rng.next_u32() as u8;
                let run: Vec<u8> = (0..n)
                    .map(|_| if fill & 1 == 0 { fill } else { rng.next_u32() as u8 })
                    .collect();
                b.splice(i..i, run);
            }
            4 => {
                let i = at(rng, b.len());
                let n = (1 + below(rng, 64)).min(b.len() - i);
                b.drain(i..i + n);
            }
            _ => {
                let width = if rng.next_u32() & 1 == 0 { 4 } else { 8 };
                if b.len() >= width {
                    let i = at(rng, b.len() / width) * width;
                    let v = HUGE[below(rng, HUGE.len())];
                    b[i..i + width].copy_from_slice(&v.to_le_bytes()[..width]);
                }
            }
        }
    }
    b
}

#[derive(Debug, Default)]
struct Tally {
    cases: usize,
    accepted: usize,
    errors: usize,
    /// Largest heap use of one load, bytes, and the input length it came from.
    worst: (usize, usize),
}

/// Heap a load may use: `ratio` bytes per input byte plus `slack`.
struct Bound {
    ratio: usize,
    slack: usize,
}

/// Runs `load` on `data` (also written to `path` for loaders that read files) under
/// `catch_unwind`, checking the heap bound; `what` names the case in failures.
fn checked(
    data: &[u8],
    path: &Path,
    bound: &Bound,
    what: &str,
    tally: &mut Tally,
    load: &dyn Fn(&[u8], &Path) -> bool,
) {
    std::fs::write(path, data).unwrap();
    let base = LIVE.with(Cell::get);
    PEAK.with(|p| p.set(base));
    ALLOWED.with(|a| a.set(0));
    let result = catch_unwind(AssertUnwindSafe(|| load(data, path)));
    let used = PEAK.with(Cell::get) - base;
    let Ok(ok) = result else {
        // Kept outside the temporary folder, which the unwinding test removes.
        let name = path.file_name().unwrap().to_string_lossy();
        let kept = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("fuzz-panic-{name}"));
        std::fs::write(&kept, data).unwrap();
        panic!("{what}: the loader panicked (input kept in {})", kept.display())
    };
    let limit = bound.ratio * data.len() + bound.slack + ALLOWED.with(Cell::get);
    assert!(
        used <= limit,
        "{what}: {used} heap bytes for a {}-byte input (bound {limit})",
        data.len()
    );
    tally.cases += 1;
    if used > tally.worst.0 {
        tally.worst = (used, data.len());
    }
    if ok {
        tally.accepted += 1;
    } else {
        tally.errors += 1;
    }
}

/// Runs [`cases`] byte-mutation cases of `bases` through `load`.
fn fuzz_bytes(name: &str, ext: &str, bases: &[Vec<u8>], bound: Bound, load: &dyn Fn(&[u8], &Path) -> bool) -> Tally {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(format!("input.{ext}"));
    let mut rng = Pcg32::new(SEED, name.len() as u64);
    let mut tally = Tally::default();
    for (k, base) in bases.iter().enumerate() {
        checked(base, &path, &bound, &format!("{name} base {k}"), &mut tally, load);
        assert_eq!(tally.accepted, k + 1, "{name}: base input {k} does not load");
    }
    let only = only_case();
    let n = only.map_or_else(cases, |i| i + 1);
    for i in 0..n {
        let base = &bases[i % bases.len()];
        let data = mutate(&mut rng, base);
        if only.is_some_and(|o| o != i) {
            continue;
        }
        checked(
            &data,
            &path,
            &bound,
            &format!("{name} case {i} (seed {SEED})"),
            &mut tally,
            load,
        );
    }
    eprintln!("fuzz {name}: {tally:?}");
    tally
}

fn assert_mixed(name: &str, t: &Tally) {
    if only_case().is_some() {
        return;
    }
    assert!(t.errors > 0, "{name}: no mutation was refused: {t:?}");
}

// ---------------------------------------------------------------------------------------
// Inputs.

fn sphere_needed(b: &Aabb) -> bool {
    Vec3::ZERO.clamp(b.min, b.max).length() <= 1.0
}

fn tcache_bytes(colour: bool) -> Vec<u8> {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("g.tcache");
    let bounds = Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0));
    let mut key = CacheKey::default();
    key.set("fuzz", 1);
    if colour {
        let (g, _) = bake::<[f32; 3]>(
            &bounds,
            0.2,
            Vec3::ONE,
            |p| (p * 0.5 + 0.5).clamp(Vec3::ZERO, Vec3::ONE),
            sphere_needed,
            None,
        )
        .unwrap();
        write_grid(&path, &g, &key).unwrap();
    } else {
        let (g, _) = bake::<f32>(
            &bounds,
            0.2,
            0.0,
            |p| (p.x * 3.0).sin().max(0.0) + p.y.abs(),
            sphere_needed,
            None,
        )
        .unwrap();
        write_grid(&path, &g, &key).unwrap();
    }
    std::fs::read(&path).unwrap()
}

fn vdb_bytes() -> Vec<u8> {
    let bounds = Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0));
    let (g, _) = bake::<f32>(&bounds, 0.2, 0.0, |p| (1.0 - p.length()).max(0.0), sphere_needed, None).unwrap();
    VdbFile::new(vec![vdb_export::density_grid("density", &g)])
        .to_bytes()
        .unwrap()
}

fn ply_cube(binary: bool) -> Vec<u8> {
    let corner = |i: u32| [(i & 1) as f32, ((i >> 1) & 1) as f32, ((i >> 2) & 1) as f32];
    let quads = [
        [0u32, 4, 6, 2],
        [1, 3, 7, 5],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 2, 3, 1],
        [4, 5, 7, 6],
    ];
    let format = if binary { "binary_little_endian" } else { "ascii" };
    let mut out = format!(
        "ply\nformat {format} 1.0\nelement vertex 8\nproperty float x\nproperty float y\nproperty float z\n\
         element face 6\nproperty list uchar int vertex_indices\nend_header\n"
    )
    .into_bytes();
    for i in 0..8 {
        let c = corner(i);
        if binary {
            c.iter().for_each(|v| out.extend_from_slice(&v.to_le_bytes()));
        } else {
            out.extend_from_slice(format!("{} {} {}\n", c[0], c[1], c[2]).as_bytes());
        }
    }
    for q in quads {
        if binary {
            out.push(4);
            q.iter().for_each(|v| out.extend_from_slice(&(*v as i32).to_le_bytes()));
        } else {
            out.extend_from_slice(format!("4 {} {} {} {}\n", q[0], q[1], q[2], q[3]).as_bytes());
        }
    }
    out
}

fn exr_bytes() -> Vec<u8> {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.exr");
    let px: Vec<Rgb> = (0..12).map(|i| Rgb::new(i as f32, 0.5, 1e-3 * i as f32)).collect();
    let film = Film {
        width: 4,
        height: 3,
        layers: vec![(String::new(), px.clone()), ("single".into(), px)],
        channels: Vec::new(),
    };
    write_exr(&path, &film).unwrap();
    std::fs::read(&path).unwrap()
}

// ---------------------------------------------------------------------------------------
// Loaders.

#[test]
fn tcache_density_and_colour() {
    for (name, colour) in [("tcache density", false), ("tcache colour", true)] {
        let bases = vec![tcache_bytes(colour)];
        let load = move |_: &[u8], p: &Path| {
            if colour {
                load_colour_grid(p).is_ok()
            } else {
                load_density_grid(p).is_ok()
            }
        };
        // A grid in memory is its file's arrays, read once.
        let t = fuzz_bytes(
            name,
            "tcache",
            &bases,
            Bound {
                ratio: 3,
                slack: 1 << 20,
            },
            &load,
        );
        assert_mixed(name, &t);
    }
}

#[test]
fn obj_meshes() {
    let block = std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/volumes/block.obj")).unwrap();
    let load = |_: &[u8], p: &Path| match load_obj(p) {
        Ok(d) => Mesh::new(d, Vec3::ZERO).is_ok(),
        Err(_) => false,
    };
    let t = fuzz_bytes(
        "obj",
        "obj",
        &[block],
        Bound {
            ratio: 64,
            slack: 1 << 20,
        },
        &load,
    );
    assert_mixed("obj", &t);
}

#[test]
fn ply_meshes() {
    let load = |_: &[u8], p: &Path| match load_ply(p) {
        Ok(d) => Mesh::new(d, Vec3::ZERO).is_ok(),
        Err(_) => false,
    };
    let bases = [ply_cube(false), ply_cube(true)];
    let t = fuzz_bytes(
        "ply",
        "ply",
        &bases,
        Bound {
            ratio: 64,
            slack: 1 << 20,
        },
        &load,
    );
    assert_mixed("ply", &t);
}

#[test]
fn exr_images() {
    let load = |_: &[u8], p: &Path| read_exr(p).is_ok();
    // Decoded samples may be up to 2048 times the file (exr_io::MAX_EXR_EXPANSION).
    let t = fuzz_bytes(
        "exr",
        "exr",
        &[exr_bytes()],
        Bound {
            ratio: 4 * 2048,
            slack: 1 << 20,
        },
        &load,
    );
    assert_mixed("exr", &t);
}

/// A small PNG: 8-bit RGB or 16-bit grey, `w x h`.
fn png_bytes(w: u32, h: u32, wide: bool) -> Vec<u8> {
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, w, h);
    let data: Vec<u8> = if wide {
        enc.set_color(png::ColorType::Grayscale);
        enc.set_depth(png::BitDepth::Sixteen);
        (0..w * h).flat_map(|i| ((i * 4099) as u16).to_be_bytes()).collect()
    } else {
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        (0..w * h * 3).map(|i| (i * 37) as u8).collect()
    };
    enc.write_header().unwrap().write_image_data(&data).unwrap();
    out
}

/// Issue 27: image textures (PNG 8 and 16 bit). A PNG may claim at most 2048 texels and raw
/// bytes per file byte (`MAX_PNG_EXPANSION`); each texel costs up to 8 decoded bytes, 12 as
/// f32 and 16 in the pyramid (a third more, and its Vec3 alignment): the bound.
#[test]
fn png_textures() {
    use translucent::texture::{Encoding, Texture};
    let load = |_: &[u8], p: &Path| Texture::load(p, Encoding::Srgb).is_ok();
    let bases = [png_bytes(8, 4, false), png_bytes(5, 3, true)];
    let t = fuzz_bytes(
        "png",
        "png",
        &bases,
        Bound {
            ratio: 2048 * 40,
            slack: 1 << 20,
        },
        &load,
    );
    assert_mixed("png", &t);
    // A header claiming 100000 x 100000 texels in 33 bytes: refused before allocating.
    let mut huge = png_bytes(1, 1, false);
    huge[16..20].copy_from_slice(&100_000u32.to_be_bytes());
    huge[20..24].copy_from_slice(&100_000u32.to_be_bytes());
    let crc = crc32(&huge[12..29]);
    huge[29..33].copy_from_slice(&crc.to_be_bytes());
    let dir = tempfile::tempdir().unwrap();
    let mut tally = Tally::default();
    let refused = |_: &[u8], p: &Path| {
        let e = Texture::load(p, Encoding::Srgb).unwrap_err().to_string();
        assert!(e.contains("100000 x 100000"), "{e}");
        false
    };
    let bound = Bound {
        ratio: 4,
        slack: 1 << 20,
    };
    checked(
        &huge,
        &dir.path().join("huge.png"),
        &bound,
        "png 100000 x 100000 header",
        &mut tally,
        &refused,
    );
}

/// The CRC-32 of PNG chunks (ISO 3309).
fn crc32(data: &[u8]) -> u32 {
    let mut c = 0xffff_ffffu32;
    for &b in data {
        c ^= b as u32;
        for _ in 0..8 {
            c = if c & 1 != 0 { 0xedb8_8320 ^ (c >> 1) } else { c >> 1 };
        }
    }
    !c
}
