//! A scene's fingerprint (issue 23) against its load: a VDB-backed volume whose grid is a fog
//! ball of 256^3 voxels, the largest the suite writes in a few seconds (issue 17's 1024^3 ball,
//! 1.15 GB, is too big for this machine's benches). Three numbers: `build` (the scene's
//! build: the VDB read and converted into a sparse grid, without the fingerprint),
//! `fingerprint` ([`Fingerprint::of`]: the description and the file's bytes hashed) and
//! `debug_hash` (what the scene hash was before: the built scene's `Debug` text hashed, every
//! voxel formatted). The ratio `fingerprint / build` goes in BENCHMARKS.md.
//!
//! Run: `cargo bench --bench fingerprint`. The VDB is written once, to
//! `target/fingerprint-ball256.vdb`.

use std::fmt::Write as _;
use std::hint::black_box;
use std::path::{Path, PathBuf};

use criterion::{criterion_group, criterion_main, Criterion};
use glam::{DVec3, IVec3};
use translucent::scene::desc::SceneDesc;
use translucent::scene::Fingerprint;
use translucent::vdb::{GridTree, Transform, Tree, VdbFile, VdbGrid};
use xxhash_rust::xxh3::Xxh3;

/// Voxels across the ball's box.
const N: i32 = 256;

/// Writes the fog ball (density `1 - r` with a ripple, active where positive) unless present.
fn ball(path: &Path) {
    if path.exists() {
        return;
    }
    let h = N / 2;
    let mut voxels = Vec::new();
    for z in -h..h {
        for y in -h..h {
            for x in -h..h {
                let p = (DVec3::new(x as f64, y as f64, z as f64) + 0.5) / h as f64;
                let d = 1.0 - p.length() + 0.1 * (9.0 * p.x).sin() * (7.0 * p.y).sin() * (5.0 * p.z).sin();
                if d > 0.0 {
                    voxels.push((IVec3::new(x, y, z), d as f32));
                }
            }
        }
    }
    eprintln!("fog ball: {} active voxels", voxels.len());
    let transform = Transform::ScaleTranslate {
        scale: DVec3::splat(2.0 / N as f64),
        translation: DVec3::ZERO,
    };
    let grid = VdbGrid::new(
        "density",
        transform,
        GridTree::Float(Tree::from_active_voxels(0.0f32, voxels).into()),
    );
    let tmp = path.with_extension("vdb.tmp");
    VdbFile::new(vec![grid]).write(&tmp).unwrap();
    std::fs::rename(&tmp, path).unwrap();
}

const SCENE: &str = r#"
[camera]
position = [0, 0, 6]
resolution = [64, 64]
[[lights]]
type = "point"
position = [2, 3, 4]
intensity = [10, 10, 10]
[materials.fog]
type = "translucent"
sigma_t = [4, 4, 4]
albedo = [0.9, 0.9, 0.9]
density = { type = "vdb", path = "fingerprint-ball256.vdb" }
[[objects]]
type = "volume"
material = "fog"
"#;

/// Streams formatted text into a hasher (the old scene hash's writer).
struct HashWriter(Xxh3);

impl std::fmt::Write for HashWriter {
    fn write_str(&mut self, s: &str) -> std::fmt::Result {
        self.0.update(s.as_bytes());
        Ok(())
    }
}

fn bench(c: &mut Criterion) {
    let target = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target");
    std::fs::create_dir_all(&target).unwrap();
    let vdb = target.join("fingerprint-ball256.vdb");
    ball(&vdb);
    eprintln!("{}: {} bytes", vdb.display(), std::fs::metadata(&vdb).unwrap().len());
    let desc: SceneDesc = toml::from_str(SCENE).unwrap();
    let scene = translucent::scene::build::build(&desc, &target).unwrap();

    let mut g = c.benchmark_group("fingerprint");
    g.sample_size(10);
    g.bench_function("build", |b| {
        b.iter(|| black_box(translucent::scene::build::build(&desc, &target).unwrap()))
    });
    g.bench_function("fingerprint", |b| {
        b.iter(|| black_box(Fingerprint::of(&desc, &target).unwrap().hash()))
    });
    g.bench_function("debug_hash", |b| {
        b.iter(|| {
            let mut h = HashWriter(Xxh3::new());
            let _ = write!(h, "{scene:?}");
            black_box(h.0.digest128())
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
