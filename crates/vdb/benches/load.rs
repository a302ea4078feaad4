//! Load time of a 256³ blosc fog volume written by the OpenVDB reference library.
//!
//! Make the file first (and get the reference library's own read time on it):
//! `/usr/bin/python3 crates/vdb/tools/make_vdb_bench.py` writes `target/fog256.vdb`; the reference's full
//! (not delayed) read time comes from `crates/vdb/tools/vdb_read_time.cpp`. Without the file this bench
//! prints a note and measures nothing. Each iteration reads the file from disk (page cache)
//! and parses it completely, as the reference's `File::open(false)` + `getGrids()` does.
//! Two more cases time the streaming reader on the same file: the topology alone (what
//! `translucent info` reads) and the topology plus every leaf decoded from its buffer offset
//! into one reused 512-value buffer (what a streamed load does before storing the values).

use std::path::PathBuf;

use criterion::{criterion_group, criterion_main, Criterion};
use translucent_vdb::{VdbFile, VdbTopology};

fn load(c: &mut Criterion) {
    let path = std::env::var_os("VDB_BENCH_FILE")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../target/fog256.vdb"));
    if !path.exists() {
        eprintln!(
            "{} not found: run /usr/bin/python3 crates/vdb/tools/make_vdb_bench.py first",
            path.display()
        );
        return;
    }
    let mut group = c.benchmark_group("vdb");
    group.sample_size(10);
    group.bench_function("load fog256 blosc", |b| {
        b.iter(|| {
            let f = VdbFile::read(&path).unwrap();
            assert_eq!(f.grids.len(), 1);
            f
        })
    });
    group.bench_function("topology fog256 blosc", |b| {
        b.iter(|| {
            let (_map, t) = VdbTopology::open(&path).unwrap();
            t.grids[0].active_voxel_count()
        })
    });
    group.bench_function("stream fog256 blosc, every leaf decoded", |b| {
        b.iter(|| {
            let (map, t) = VdbTopology::open(&path).unwrap();
            let tree = t.grids[0].float_tree().unwrap();
            let mut values = [0.0f32; 512];
            let mut sum = 0.0f32;
            for buf in tree.buffers(map.bytes()) {
                tree.decode_leaf(map.bytes(), &buf.unwrap(), &mut values).unwrap();
                sum += values[0];
            }
            sum
        })
    });
    group.finish();
}

criterion_group!(benches, load);
criterion_main!(benches);
