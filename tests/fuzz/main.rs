//! The fuzz harness of every loader (issue 12): mutated valid inputs of the scene TOML, the
//! `.tcache` cache (density and colour), `.vdb` import, OBJ, PLY, EXR and merged EXR tiles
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
use translucent::field::grid::{CacheKey, SparseGrid};
use translucent::field::{vdb_export, vdb_import};
use translucent::geometry::mesh::Mesh;
use translucent::geometry::obj::load_obj;
use translucent::geometry::ply::load_ply;
use translucent::geometry::Aabb;
use translucent::image::exr_io::{read_exr, write_exr};
use translucent::image::film::Film;
use translucent::sampling::Pcg32;
use translucent::scene::{parse_scene, DEFAULT_SCENE};
use translucent::spectrum::Rgb;
use translucent::vdb::VdbFile;

mod cache_keys;
mod cli;
mod lights;
mod merge;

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
fn vdb_import() {
    let load = |_: &[u8], p: &Path| match load_vdb_density(p) {
        Some(g) => {
            // Whatever is accepted must be safe to sample.
            for q in [Vec3::ZERO, Vec3::splat(0.3), Vec3::splat(1e6)] {
                let _ = g.sample(q);
            }
            true
        }
        None => false,
    };
    // The crate's own bound is 192 bytes per byte plus 1 MiB (crates/vdb/tests/corrupt.rs); the
    // brick table of an accepted grid is allowed on top (above).
    let t = fuzz_bytes(
        "vdb",
        "vdb",
        &[vdb_bytes()],
        Bound {
            ratio: 256,
            slack: 4 << 20,
        },
        &load,
    );
    assert_mixed("vdb", &t);
}

/// A VDB density grid as a scene loads it, `None` when refused. The dense brick table of an
/// accepted grid is sized by the index box of its nodes, not by the file, and bounded by
/// `MAX_TABLE_BRICKS`: it is allowed beyond the loader's bound ([`allow`]). A refused file
/// never holds it (the table is built after the leaf buffers decode).
fn load_vdb_density(p: &Path) -> Option<SparseGrid<f32>> {
    let g = vdb_import::load_density::<f32>(p, "density", &vdb_import::Placement::default()).ok()?;
    assert!(g.table().len() as u64 <= vdb_import::MAX_TABLE_BRICKS);
    allow(std::mem::size_of_val(g.table()));
    Some(g)
}

/// The 100,000-case run's one failure (issue 25; seed 12, VDB case 59,665), replayed as the
/// two edits the mutation made to the base file: a byte of the header, and the first root
/// child's origin x moved from -4096 to 2^24 (a multiple of 4096, so accepted), which also
/// breaks the order of the leaf buffers. The import held a 33.6 MB dense brick table (the
/// index box of nodes 16.7 million voxels apart) before it found the first buffer wrong;
/// now the table is built only after the buffers decode, and the refusal stays in the bound.
#[test]
fn vdb_case_59665_is_refused_within_the_bound() {
    let mut data = vdb_bytes();
    // Offsets of the base file as the exporter writes it today; if it changes, find the first
    // root entry origin again (the first (-4096, -4096, -4096) triple after the header).
    let at = 19330;
    assert_eq!(data[19], 0, "the exporter's header changed: update this case");
    assert_eq!(
        data[at..at + 4],
        (-4096i32).to_le_bytes(),
        "the exporter changed: update this case"
    );
    data[19] = 0x28;
    data[at..at + 4].copy_from_slice(&(1i32 << 24).to_le_bytes());
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("case-59665.vdb");
    let mut tally = Tally::default();
    let bound = Bound {
        ratio: 256,
        slack: 4 << 20,
    };
    checked(&data, &path, &bound, "vdb case 59665", &mut tally, &|_, p| {
        load_vdb_density(p).is_some()
    });
    assert_eq!(tally.errors, 1, "{tally:?}");
}

/// The class of case 59,665, built: two leaves 4096 x 4096 x 512 voxels apart (a dense table
/// of 17 million bricks, 68 MB, under `MAX_TABLE_BRICKS`) in a file of a few KB. Intact, it is
/// accepted and holds its table; with its last leaf buffer's copy of the leaf mask changed (the
/// case's error) it is refused holding no table (the bound of a small file, 256 bytes per
/// byte + 4 MiB).
#[test]
fn vdb_far_apart_leaves_hold_their_table_only_when_accepted() {
    use translucent::vdb::{GridTree, Transform, Tree, VdbGrid};
    let far = glam::IVec3::new(4096, 4096, 512);
    let tree = Tree::from_active_voxels(0.0f32, [(glam::IVec3::ZERO, 1.0), (far, 0.5)]);
    let transform = Transform::Scale {
        scale: glam::DVec3::splat(0.01),
    };
    let grid = VdbGrid::new("density", transform, GridTree::Float(tree.into()));
    let intact = VdbFile::new(vec![grid]).to_bytes().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("far.vdb");
    let bound = Bound {
        ratio: 256,
        slack: 4 << 20,
    };
    let mut tally = Tally::default();
    let entries = std::cell::Cell::new(0);
    let load = |_: &[u8], p: &Path| {
        let g = load_vdb_density(p);
        entries.set(g.as_ref().map_or(0, |g| g.table().len()));
        g.is_some()
    };
    checked(&intact, &path, &bound, "far leaves, intact", &mut tally, &load);
    assert_eq!(tally.accepted, 1, "the intact file is refused: {tally:?}");
    assert_eq!(entries.get(), 513 * 513 * 65);
    // The table alone is above the bound of a small file: only the allowance let it pass.
    assert!(tally.worst.0 > 256 * intact.len() + (4 << 20), "{tally:?}");
    // Both leaves have voxel 0 alone active: mask words (1, 0, ..., 0). Its last copy is the
    // last leaf buffer's.
    let mask: Vec<u8> = (0..8u64).flat_map(|w| u64::from(w == 0).to_le_bytes()).collect();
    let at = intact.windows(64).rposition(|w| w == mask.as_slice()).unwrap();
    let mut bad = intact.clone();
    bad[at] = 3;
    let mut refused = Tally::default();
    checked(&bad, &path, &bound, "far leaves, last buffer mask", &mut refused, &load);
    assert_eq!(refused.errors, 1, "{refused:?}");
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

// ---------------------------------------------------------------------------------------
// Scenes: every numeric value replaced by each hostile value, then combinations.

/// Replacements of a numeric value: non-finite, extreme, overflowing and wrongly typed.
const HOSTILE: [&str; 22] = [
    "nan",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "1e-308",
    "-0.0",
    "-0",
    "9223372036854775808",
    "-9223372036854775809",
    "18446744073709551616",
    "4294967296",
    "-1",
    "1e999",
    "3.4e38",
    "1e30",
    "\"x\"",
    "true",
    "[1, 2]",
    "[]",
    "{}",
    "0x7fffffff",
];

/// Byte spans of the numeric values in a TOML text (after `=`, `[` or `,`).
fn numeric_spans(src: &str) -> Vec<(usize, usize)> {
    let b = src.as_bytes();
    let mut spans = Vec::new();
    let mut prev = b'\n';
    let mut i = 0;
    let mut comment = false;
    while i < b.len() {
        let c = b[i];
        if c == b'\n' {
            comment = false;
        } else if c == b'#' {
            comment = true;
        }
        let starts = c.is_ascii_digit() || ((c == b'-' || c == b'+') && b.get(i + 1).is_some_and(u8::is_ascii_digit));
        if !comment && starts && matches!(prev, b'=' | b'[' | b',') {
            let s = i;
            while i < b.len() && (b[i].is_ascii_alphanumeric() || matches!(b[i], b'.' | b'+' | b'-' | b'_')) {
                i += 1;
            }
            spans.push((s, i));
            prev = b[i - 1];
            continue;
        }
        if !c.is_ascii_whitespace() {
            prev = c;
        }
        i += 1;
    }
    spans
}

fn replace_span(src: &str, (s, e): (usize, usize), with: &str) -> String {
    format!("{}{with}{}", &src[..s], &src[e..])
}

#[test]
fn scenes() {
    let docs = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/scene-format.md")).unwrap();
    let body = &docs[docs.find("## Example").unwrap()..];
    let start = body.find("```toml\n").unwrap() + "```toml\n".len();
    let example = body[start..start + body[start..].find("```").unwrap()].to_string();
    // A third base with area lights whose radiance comes from a power over a small size, so
    // hostile values reach `power`, `radius` and the edges (issue 25, item 10).
    let lit = format!(
        "{DEFAULT_SCENE}\n[[lights]]\ntype = \"sphere\"\nposition = [0.0, 8.0, 0.0]\nradius = 0.01\npower = [50.0, 50.0, 50.0]\n\
         [[lights]]\ntype = \"rect\"\nposition = [0.0, -8.0, 0.0]\nedge_u = [0.001, 0.0, 0.0]\nedge_v = [0.0, 0.0, 0.001]\npower = [10.0, 10.0, 10.0]\n"
    );
    if let Err(e) = parse_scene("lit.toml", &lit) {
        panic!("the lit base does not load: {e}");
    }
    let bases = [DEFAULT_SCENE.to_string(), example, lit];
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.toml");
    // A scene is small; building it makes noise tables, lights and a BVH.
    let bound = Bound {
        ratio: 64,
        slack: 2 << 20,
    };
    let load = |data: &[u8], _: &Path| {
        let Ok(src) = std::str::from_utf8(data) else {
            return false;
        };
        let Ok(loaded) = parse_scene("fuzz.toml", src) else {
            return false;
        };
        // Issue 25, item 10: an accepted area light's radiance is finite and within the bound
        // (a power over a tiny radius, or a huge radiance, was accepted and rendered black).
        for l in &loaded.scene.lights {
            use translucent::light::Light;
            if let Light::Sphere { radiance, .. } | Light::Rect { radiance, .. } = l {
                let max = translucent::scene::build::MAX_RADIANCE;
                assert!(
                    radiance.is_finite() && radiance.max_element() <= max,
                    "accepted radiance {radiance:?}"
                );
            }
        }
        true
    };
    let mut tally = Tally::default();
    let mut rng = Pcg32::new(SEED, 99);
    let only = only_case();
    let n = only.map_or_else(cases, |i| i + 1);
    let mut i = 0;
    // Every numeric value of every base, by each hostile value (always all of them).
    for base in &bases {
        let spans = numeric_spans(base);
        assert!(spans.len() > 20, "too few numeric values found: {spans:?}");
        for &span in &spans {
            for h in HOSTILE {
                let src = replace_span(base, span, h);
                if only.is_none_or(|o| o == i) {
                    checked(
                        src.as_bytes(),
                        &path,
                        &bound,
                        &format!("scene case {i}: {span:?} = {h}"),
                        &mut tally,
                        &load,
                    );
                }
                i += 1;
            }
        }
    }
    let systematic = i;
    // Then combinations: a few hostile values at once, sometimes with byte mutations.
    while i < n {
        let base = &bases[below(&mut rng, bases.len())];
        let mut src = base.clone();
        for _ in 0..1 + below(&mut rng, 3) {
            let spans = numeric_spans(&src);
            if spans.is_empty() {
                break;
            }
            let span = spans[below(&mut rng, spans.len())];
            src = replace_span(&src, span, HOSTILE[below(&mut rng, HOSTILE.len())]);
        }
        let data = if rng.next_u32() % 3 == 0 {
            mutate(&mut rng, src.as_bytes())
        } else {
            src.into_bytes()
        };
        if only.is_none_or(|o| o == i) {
            checked(
                &data,
                &path,
                &bound,
                &format!("scene case {i} (seed {SEED})"),
                &mut tally,
                &load,
            );
        }
        i += 1;
    }
    eprintln!("fuzz scenes: {systematic} systematic, {tally:?}");
    assert!(only.is_some() || tally.cases >= 2000.min(n), "{tally:?}");
    assert_mixed("scenes", &tally);
}
