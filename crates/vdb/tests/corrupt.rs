//! Corrupt `.vdb` input: truncations at many offsets and random byte flips (fixed seed) of
//! valid files must give errors or, for flips inside payload bytes, a valid grid; never a
//! panic, never an abort, and never more heap than a small multiple of the file size.
//!
//! A counting global allocator tracks, per thread, the bytes live during each parse, so the
//! bound holds for the parse itself whatever other tests do in parallel. This binary holds
//! only these tests so the allocator does not slow the others.
//!
//! Every input also goes through the streaming reader ([`VdbTopology`], then each grid's
//! leaves walked and decoded one by one): under the same heap bound it must fail exactly when
//! [`VdbFile::parse`] fails and otherwise give the same trees bit for bit.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

use glam::{DVec3, IVec3, Vec3};
use translucent_vdb::{
    Compression, GridTree, Leaf, Tile, TopologyTree, Transform, Tree, VdbError, VdbFile, VdbGrid, VdbTopology, VdbValue,
};

/// PCG32 (O'Neill 2014), the renderer's generator, so the corrupted inputs stay the ones this
/// test has always used; written out here because this crate depends on nothing of the renderer.
struct Pcg32 {
    state: u64,
    inc: u64,
}

impl Pcg32 {
    fn new(seed: u64, stream: u64) -> Self {
        let mut rng = Pcg32 {
            state: 0,
            inc: (stream << 1) | 1,
        };
        rng.next_u32();
        rng.state = rng.state.wrapping_add(seed);
        rng.next_u32();
        rng
    }

    fn next_u32(&mut self) -> u32 {
        let old = self.state;
        self.state = old.wrapping_mul(0x5851_f42d_4c95_7f2d).wrapping_add(self.inc);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        xorshifted.rotate_right((old >> 59) as u32)
    }
}

struct Counting;

thread_local! {
    static LIVE: Cell<usize> = const { Cell::new(0) };
    static PEAK: Cell<usize> = const { Cell::new(0) };
    static LARGEST: Cell<usize> = const { Cell::new(0) };
    static TOTAL: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = LIVE.try_with(|l| {
            let now = l.get() + layout.size();
            l.set(now);
            let _ = PEAK.try_with(|p| p.set(p.get().max(now)));
            let _ = LARGEST.try_with(|m| m.set(m.get().max(layout.size())));
            let _ = TOTAL.try_with(|t| t.set(t.get() + layout.size()));
        });
        unsafe { System.alloc(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // Counted as the system does it (glibc grows large blocks in place or by remapping).
        let _ = LIVE.try_with(|l| {
            let now = (l.get() + new_size).saturating_sub(layout.size());
            l.set(now);
            let _ = PEAK.try_with(|p| p.set(p.get().max(now)));
            let _ = LARGEST.try_with(|m| m.set(m.get().max(new_size)));
            let _ = TOTAL.try_with(|t| t.set(t.get() + new_size.saturating_sub(layout.size())));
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

/// Heap beyond the input that one parse may use: 64 bytes per input byte plus 1 MiB.
/// The dense worst cases are a leaf (vec3: 6 KiB in memory from >= 129 file bytes, 48x)
/// and an upper node with 32768 constant tiles (~1.3 MiB from >= 8 KiB, 160x) which the
/// 1 MiB slack covers for files of one such node; random corruption stays far below.
const BYTES_PER_INPUT_BYTE: usize = 192;
const SLACK: usize = 1 << 20;

#[derive(Default)]
struct Tally {
    cases: usize,
    errors: usize,
    accepted: usize,
    worst_ratio: f64,
}

/// Bitwise equality of two trees (NaNs from corrupt bytes equal themselves).
fn same_tree<T: VdbValue>(a: &Tree<T>, b: &Tree<T>) -> bool {
    let bits = |v: &T| v.components().map(f32::to_bits);
    let leaf = |x: &Leaf<T>, y: &Leaf<T>| {
        x.origin == y.origin && x.value_mask == y.value_mask && x.values.iter().map(bits).eq(y.values.iter().map(bits))
    };
    let tile = |x: &Tile<T>, y: &Tile<T>| {
        (x.origin, x.level, x.active) == (y.origin, y.level, y.active) && bits(&x.value) == bits(&y.value)
    };
    bits(&a.background) == bits(&b.background)
        && a.leaves.len() == b.leaves.len()
        && a.leaves.iter().zip(&b.leaves).all(|(x, y)| leaf(x, y))
        && a.tiles.len() == b.tiles.len()
        && a.tiles.iter().zip(&b.tiles).all(|(x, y)| tile(x, y))
}

/// The streaming reader over `data`: topology, then every grid's leaves decoded from their
/// buffer offsets, then the counts and bounds `info` shows.
fn stream(data: &[u8]) -> Result<Vec<GridTree>, VdbError> {
    let topo = VdbTopology::parse(data)?;
    let mut trees = Vec::new();
    for g in &topo.grids {
        let _ = (
            g.active_voxel_count(),
            g.index_bounds(),
            g.world_bounds(),
            g.node_counts(),
        );
        trees.push(match &g.tree {
            TopologyTree::Float(t) => GridTree::Float(t.read_tree(data)?.into()),
            TopologyTree::Vec3(t) => GridTree::Vec3(t.read_tree(data)?.into()),
        });
    }
    Ok(trees)
}

/// Runs `f` under `catch_unwind`, checking the heap bound against `len` input bytes.
fn bounded<R>(len: usize, what: &str, tally: &mut Tally, f: impl FnOnce() -> R) -> R {
    let base = LIVE.with(Cell::get);
    PEAK.with(|p| p.set(base));
    LARGEST.with(|m| m.set(0));
    let result = catch_unwind(AssertUnwindSafe(f));
    let used = PEAK.with(Cell::get) - base;
    let largest = LARGEST.with(Cell::get);
    let Ok(result) = result else {
        panic!("{what}: the reader panicked")
    };
    assert!(
        used <= BYTES_PER_INPUT_BYTE * len + SLACK,
        "{what}: {used} heap bytes for a {len}-byte file (largest allocation {largest})"
    );
    if len >= 8192 {
        tally.worst_ratio = tally.worst_ratio.max(used as f64 / len as f64);
    }
    result
}

/// Parses `data` with both readers under `catch_unwind`, checking the heap bound, and that the
/// streaming reader agrees with the full one; returns whether it parsed.
fn parse_checked(data: &[u8], what: &str, tally: &mut Tally) -> bool {
    let streamed = bounded(data.len(), &format!("{what} (streaming)"), tally, || stream(data));
    let full = bounded(data.len(), what, tally, || VdbFile::parse(data));
    match (&full, &streamed) {
        (Ok(f), Ok(s)) => {
            assert_eq!(f.grids.len(), s.len(), "{what}");
            for (g, t) in f.grids.iter().zip(s) {
                let same = match (&g.tree, t) {
                    (GridTree::Float(a), GridTree::Float(b)) => same_tree(a, b),
                    (GridTree::Vec3(a), GridTree::Vec3(b)) => same_tree(a, b),
                    _ => false,
                };
                assert!(same, "{what}: grid {:?} streams other values", g.name);
            }
        }
        (Err(_), Err(_)) => {}
        (f, s) => panic!(
            "{what}: the full reader says {:?}, the streaming reader {:?}",
            f.as_ref().err(),
            s.as_ref().err()
        ),
    }
    parse_checked_full(data, what, tally)
}

/// Parses `data` with the full reader under `catch_unwind`, checking the heap bound and that
/// whatever it accepts is safe to use; returns whether it parsed.
fn parse_checked_full(data: &[u8], what: &str, tally: &mut Tally) -> bool {
    let base = LIVE.with(Cell::get);
    PEAK.with(|p| p.set(base));
    LARGEST.with(|m| m.set(0));
    let result = catch_unwind(AssertUnwindSafe(|| {
        VdbFile::parse(data).map(|f| {
            // Whatever is accepted must also be safe to use.
            for g in &f.grids {
                let _ = (
                    g.active_voxel_count(),
                    g.index_bounds(),
                    g.world_bounds(),
                    g.transform.voxel_size(),
                );
                for p in [IVec3::ZERO, IVec3::new(-1, 7, 4096), IVec3::MAX, IVec3::MIN] {
                    let _ = (g.value_at(p), g.is_active(p));
                }
            }
            f.grids.len()
        })
    }));
    let used = PEAK.with(Cell::get) - base;
    let largest = LARGEST.with(Cell::get);
    let Ok(result) = result else {
        panic!("{what}: the reader panicked")
    };
    assert!(
        used <= BYTES_PER_INPUT_BYTE * data.len() + SLACK,
        "{what}: {used} heap bytes for a {}-byte file (largest allocation {largest})",
        data.len()
    );
    tally.cases += 1;
    if data.len() >= 8192 {
        // Below that the fixed slack dominates and the ratio says little.
        tally.worst_ratio = tally.worst_ratio.max(used as f64 / data.len() as f64);
    }
    match result {
        Ok(_) => tally.accepted += 1,
        Err(_) => tally.errors += 1,
    }
    result.is_ok()
}

fn inputs() -> Vec<(String, Vec<u8>)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/vdb");
    let mut names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "vdb"))
        .collect();
    names.sort();
    assert!(names.len() >= 10, "fixtures missing: run tools/make_vdb_fixtures.py");
    let mut out: Vec<(String, Vec<u8>)> = names
        .iter()
        .map(|p| {
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(p).unwrap(),
            )
        })
        .collect();
    // Files from translucent's own writer (other metadata choices, one-stream blosc frames).
    for (k, comp) in [Compression::DEFAULT, Compression::ZIP, Compression::NONE]
        .into_iter()
        .enumerate()
    {
        let voxels = (0..300).map(|i| (IVec3::new(i % 37 - 18, i % 11, -(i % 13)), Vec3::splat(i as f32 * 0.5)));
        let mut tree = Tree::from_active_voxels(Vec3::new(1.0, 0.0, -1.0), voxels);
        tree.tiles.push(Tile {
            origin: IVec3::new(4096, 0, 0),
            level: 3,
            value: Vec3::ONE,
            active: true,
        });
        let tree = Tree::new(tree.background, tree.leaves, tree.tiles).unwrap();
        let t = Transform::ScaleTranslate {
            scale: DVec3::new(0.5, 1.0, 2.0),
            translation: DVec3::ONE,
        };
        let mut g = VdbGrid::new("color", t, GridTree::Vec3(tree.into()));
        (g.compression, g.half) = (comp, k == 1);
        out.push((format!("written_{k}"), VdbFile::new(vec![g]).to_bytes().unwrap()));
    }
    out
}

#[test]
fn truncated_files_are_errors() {
    let mut tally = Tally::default();
    let mut rng = Pcg32::new(6, 1);
    for (name, data) in inputs() {
        assert!(parse_checked(&data, &name, &mut tally), "{name} itself must parse");
        let mut cuts: Vec<usize> = (0..200.min(data.len())).collect();
        cuts.extend((0..150).map(|_| rng.next_u32() as usize % data.len()));
        cuts.extend((1..40).map(|k| data.len() - k));
        for cut in cuts {
            let ok = parse_checked(&data[..cut], &format!("{name} cut at {cut}"), &mut tally);
            assert!(!ok, "{name} truncated to {cut} bytes was accepted");
        }
    }
    println!(
        "truncations: {} cases, all errors, no panics; worst heap {:.1} bytes per input byte (inputs >= 8 KiB)",
        tally.cases, tally.worst_ratio
    );
}

#[test]
fn flipped_bytes_never_panic_or_over_allocate() {
    let mut tally = Tally::default();
    let mut rng = Pcg32::new(6, 2);
    let files = inputs();
    for (name, data) in &files {
        let mut buf = data.clone();
        // Half the flips land in the first 4 KiB (header, descriptors, metadata, transform and
        // root), where sizes and structure live; the rest anywhere.
        for k in 0..300 {
            let span = if k % 2 == 0 { data.len().min(4096) } else { data.len() };
            let at = rng.next_u32() as usize % span;
            let flip = (rng.next_u32() % 255 + 1) as u8;
            buf[at] ^= flip;
            parse_checked(&buf, &format!("{name} byte {at} ^ {flip:#x}"), &mut tally);
            buf[at] = data[at];
        }
        // A few multi-byte corruptions: 8 random bytes overwritten at once.
        for _ in 0..30 {
            let at = rng.next_u32() as usize % (data.len() - 8);
            for b in &mut buf[at..at + 8] {
                *b = rng.next_u32() as u8;
            }
            parse_checked(&buf, &format!("{name} 8 bytes at {at}"), &mut tally);
            buf[at..at + 8].copy_from_slice(&data[at..at + 8]);
        }
    }
    println!(
        "byte flips: {} cases, {} errors, {} accepted (payload bytes), no panics; worst heap {:.1} bytes per input byte (inputs >= 8 KiB)",
        tally.cases, tally.errors, tally.accepted, tally.worst_ratio
    );
    assert!(tally.cases >= 4000);
}

#[test]
fn garbage_and_huge_sizes_are_errors() {
    let mut tally = Tally::default();
    let mut rng = Pcg32::new(6, 3);
    for len in [0usize, 1, 7, 8, 64, 1000] {
        let data: Vec<u8> = (0..len).map(|_| rng.next_u32() as u8).collect();
        assert!(!parse_checked(&data, "random bytes", &mut tally));
    }
    // A valid header whose metadata count and grid count claim billions of entries.
    let files = inputs();
    let (_, data) = &files[0];
    let mut evil = data[..57].to_vec();
    evil.extend_from_slice(&u32::MAX.to_le_bytes());
    assert!(!parse_checked(&evil, "huge metadata count", &mut tally));
}

#[test]
fn topology_reads_allocate_no_leaf_values() {
    // A grid of 4096 full leaves (128^3 voxels, values varying) written by our writer, blosc
    // and zip. Decoding a leaf allocates its values' bytes (the decoded chunk), so the full
    // read allocates at least all of them; the topology read allocates, in all, less than
    // half of that (its internal nodes' slot values and 80 bytes per leaf): it decodes none.
    for comp in [Compression::DEFAULT, Compression::ZIP] {
        let voxels = (0..1 << 21).map(|i| (IVec3::new(i & 127, i >> 7 & 127, i >> 14), (i % 977) as f32 * 0.25));
        let tree = Tree::from_active_voxels(0.0f32, voxels);
        let leaves = tree.leaves.len();
        assert_eq!(leaves, 4096);
        let mut g = VdbGrid::new(
            "density",
            Transform::uniform(0.1, DVec3::ZERO),
            GridTree::Float(tree.into()),
        );
        g.compression = comp;
        let data = VdbFile::new(vec![g]).to_bytes().unwrap();
        let total = |f: &dyn Fn()| {
            let before = TOTAL.with(Cell::get);
            f();
            TOTAL.with(Cell::get) - before
        };
        let topo_bytes = total(&|| {
            let t = VdbTopology::parse(&data).unwrap();
            assert_eq!(t.grids[0].active_voxel_count(), 1 << 21);
            assert_eq!(t.grids[0].node_counts(), (leaves, 0));
        });
        let full_bytes = total(&|| {
            VdbFile::parse(&data).unwrap();
        });
        let values = leaves * 512 * 4;
        println!("{comp:?}: topology read allocated {topo_bytes} bytes, full read {full_bytes} ({values} of values)");
        assert!(
            topo_bytes < values / 2,
            "{topo_bytes} bytes allocated for {leaves} leaves' topology"
        );
        assert!(full_bytes >= values, "the full read decodes every value");
    }
}
