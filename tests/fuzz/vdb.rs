//! VDB import (`field::vdb_import`, the streamed reader a scene's `vdb` field uses): byte
//! mutations of an exported grid, and the regression tests of the 100,000-case run's one
//! failure (issue 25's run, case 59,665: a dense brick table allocated before the leaf buffers
//! were checked). An accepted grid's dense table is allowed beyond the loader's bound.

use std::path::Path;

use glam::Vec3;
use translucent::field::grid::SparseGrid;
use translucent::field::vdb_import;
use translucent::vdb::VdbFile;

use super::{allow, assert_mixed, checked, fuzz_bytes, vdb_bytes, Bound, Tally};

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
