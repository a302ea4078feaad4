//! Cache key versus header (issue 25, item 11): a cache whose checksums are valid but whose
//! header fields are not the ones its key determines must never be used. From the fixed seed,
//! each case forges the density cache or the light cache of a small lit sphere (read, edited,
//! written back with its own key and fresh checksums): a voxel size scaled on one axis (the
//! resolution), the origin moved by a fraction of a voxel, the first index moved, the brick
//! table's dimensions permuted (the brick layout), the background changed, or the values
//! pushed out of their role's bounds (density below 0, a transmission factor below 0 or above
//! 1). One case in eight leaves the file as it is.
//!
//! The oracle: `prepare` never panics; a forged cache is re-baked with a reason (its key or
//! contents) and the re-bake restores the file's bytes; an untouched cache is used as it is.
//! The heap of `prepare` on the calling thread stays within 8 bytes per cache byte plus
//! 16 MiB (the bakes' rayon workers are not counted).

use std::path::Path;

use glam::{IVec3, UVec3};
use translucent::field::grid::file::{read_grid, write_grid};
use translucent::field::grid::{GridTransform, SparseGrid, Voxel};
use translucent::prepare::{prepare, CacheMode, PrepareOptions, Prepared};
use translucent::sampling::Pcg32;
use translucent::scene::parse_scene;

use super::{below, cases, checked, only_case, Bound, Tally, SEED};

/// A sphere of procedural density under a point light, light-cached: one density cache and
/// one light cache to forge.
const SCENE: &str = r#"
[camera]
position = [0.0, 0.0, 5.0]
fov = 30.0
[render]
view_steps = 16
shadow_steps = 16
light_path = "refracted"
cache_voxel_size = 0.25
light_cache_resolution = 8
[[lights]]
type = "point"
position = [0.3, 4.0, 0.5]
intensity = [40.0, 40.0, 40.0]
[materials.wax]
type = "translucent"
sigma_s = [2.0, 2.2, 2.4]
sigma_a = [0.05, 0.1, 0.2]
eta = 1.3
density = { type = "fbm", octaves = 2, frequency = 1.0, seed = 2, offset = 0.7, scale = 0.6, min = 0.1, max = 1.4 }
[[objects]]
type = "sphere"
radius = 1.0
material = "wax"
"#;

fn prepared(dir: &Path) -> Prepared {
    let scene = parse_scene("keys.toml", SCENE).unwrap().scene;
    let opts = PrepareOptions {
        cache: CacheMode::Dir(dir.to_path_buf()),
        light_cache: CacheMode::Dir(dir.to_path_buf()),
        ..Default::default()
    };
    prepare(scene, &opts).unwrap_or_else(|e| panic!("{e:#}"))
}

/// One header or value edit of a cache (see the module doc); `None` leaves it as it is.
#[derive(Clone, Copy, Debug)]
enum Forgery {
    VoxelSize(usize, f32),
    Origin(usize, f32),
    IndexMin(usize, i32),
    SwapBricks(usize, usize),
    Background(f32),
    Values(usize, f32),
    None,
}

fn draw(rng: &mut Pcg32) -> Forgery {
    let axis = below(rng, 3);
    match below(rng, 8) {
        0 => Forgery::VoxelSize(axis, [0.5, 2.0, 1.001, 0.999][below(rng, 4)]),
        1 => Forgery::Origin(axis, [0.5, -0.25, 1e-3][below(rng, 3)]),
        2 => Forgery::IndexMin(axis, [1, -1, 8, -8, 1 << 20][below(rng, 5)]),
        3 => Forgery::SwapBricks(axis, (axis + 1 + below(rng, 2)) % 3),
        4 => Forgery::Background([0.5, 2.0, -1.0][below(rng, 3)]),
        // Out of the role's bounds: a density below 0, a light cache's transmission factor
        // (channels 1 to 3) below 0 or above 1. (A density scaled by a positive factor is a
        // valid cache of another density: no header can tell, and the key's checksum of the
        // procedural field's parameters is what guards it.)
        5 | 6 => Forgery::Values(1 + below(rng, 3), [-1.0, 9.5][below(rng, 2)]),
        _ => Forgery::None,
    }
}

/// Writes `f` of the cache at `path` back with the file's key and fresh checksums; `false`
/// when the edit makes no valid grid (then the case is not counted) or changes nothing.
fn forge<S: Voxel>(path: &Path, f: Forgery) -> bool {
    let (g, key) = read_grid::<S>(path).unwrap();
    let mut t: GridTransform = g.transform();
    let (mut lo, mut bricks): (IVec3, UVec3) = (g.index_min(), g.bricks());
    let (mut tiles, mut data, mut ranges) = (g.tiles().to_vec(), g.data().to_vec(), g.ranges().to_vec());
    // Both caches store plain f32 lanes (density: 1, light: 4 per voxel).
    let channels = std::mem::size_of::<S>() / 4;
    match f {
        Forgery::VoxelSize(a, k) => t.voxel_size[a] *= k,
        Forgery::Origin(a, k) => t.origin[a] += k * t.voxel_size[a],
        Forgery::IndexMin(a, d) => lo[a] += d,
        Forgery::SwapBricks(a, b) => {
            if bricks[a] == bricks[b] {
                return false;
            }
            bricks = UVec3::from_array({
                let mut v = bricks.to_array();
                v.swap(a, b);
                v
            });
        }
        Forgery::Background(v) => bytemuck::cast_slice_mut::<S, f32>(&mut tiles[..1]).fill(v),
        Forgery::Values(c, k) => {
            let (c, k) = if channels == 1 { (0, -1.0) } else { (c, k) };
            for v in bytemuck::cast_slice_mut::<S, f32>(&mut data).chunks_exact_mut(channels) {
                v[c] *= k;
            }
            for r in ranges.chunks_exact_mut(2 * channels) {
                let (lo, hi) = (r[c] * k, r[channels + c] * k);
                (r[c], r[channels + c]) = (lo.min(hi), lo.max(hi));
            }
        }
        Forgery::None => return true,
    }
    let table = g.table().to_vec();
    let Ok(forged) = SparseGrid::new(t, lo, bricks, table, tiles, data, ranges) else {
        return false;
    };
    write_grid(path, &forged, &key).unwrap();
    true
}

/// The generated key-versus-header class of issue 25, item 11 (see the module doc).
#[test]
fn forged_cache_headers_are_never_used() {
    type Rgba = [f32; 4];
    let dir = tempfile::tempdir().unwrap();
    let first = prepared(dir.path());
    let density = first.field_reports()[0].path.clone();
    let light = first.light_reports()[0].path.clone();
    let originals = [std::fs::read(&density).unwrap(), std::fs::read(&light).unwrap()];
    let bound = Bound {
        ratio: 8,
        slack: 16 << 20,
    };
    let mut rng = Pcg32::new(SEED, 11);
    let mut tally = Tally::default();
    let mut skipped = 0;
    let only = only_case();
    // A prepare with a re-bake costs about 15 ms: one case per 20 of the loaders'.
    for i in 0..only.map_or_else(|| (cases() / 20).max(24), |i| i + 1) {
        let f = draw(&mut rng);
        let which = below(&mut rng, 2);
        if only.is_some_and(|o| o != i) {
            continue;
        }
        let path = if which == 0 { &density } else { &light };
        std::fs::write(path, &originals[which]).unwrap();
        let made = if which == 0 {
            forge::<f32>(path, f)
        } else {
            forge::<Rgba>(path, f)
        };
        if !made {
            skipped += 1;
            continue;
        }
        let bytes = std::fs::read(path).unwrap();
        // An edit of nothing (a background of the same value) is no forgery.
        let f = if bytes == originals[which] { Forgery::None } else { f };
        let what = format!(
            "cache key case {i} (seed {SEED}): {} {f:?}",
            ["density", "light"][which]
        );
        let load = |_: &[u8], _: &Path| {
            let p = prepared(dir.path());
            let (baked, why) = if which == 0 {
                let r = &p.field_reports()[0];
                (r.baked.is_some(), r.rebake_reason.clone())
            } else {
                let r = &p.light_reports()[0];
                (r.baked.is_some(), r.rebake_reason.clone())
            };
            if matches!(f, Forgery::None) {
                assert!(!baked, "{what}: an untouched cache was re-baked: {why:?}");
                return true;
            }
            assert!(baked && why.is_some(), "{what}: a forged cache was used");
            assert_eq!(
                std::fs::read(path).unwrap(),
                originals[which],
                "{what}: the re-bake differs"
            );
            false
        };
        checked(&bytes, &dir.path().join("forged"), &bound, &what, &mut tally, &load);
    }
    eprintln!("fuzz cache keys: {skipped} edits made no grid, {tally:?}");
    if only.is_none() {
        assert!(tally.accepted > 0 && tally.errors > 0, "{tally:?}");
    }
}
