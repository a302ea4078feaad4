//! Load time of a 256³ blosc fog volume written by the OpenVDB reference library.
//!
//! Make the file first (and get the reference library's own read time on it):
//! `/usr/bin/python3 crates/vdb/tools/make_vdb_bench.py` writes `target/fog256.vdb`; the reference's full
//! (not delayed) read time comes from `crates/vdb/tools/vdb_read_time.cpp`. Without the file this bench
//! prints a note and measures nothing. Each iteration reads the file from disk (page cache)
//! and parses it completely, as the reference's `File::open(false)` + `getGrids()` does.

use std::path::PathBuf;

use criterion::{criterion_group, criterion_main, Criterion};
use translucent_vdb::VdbFile;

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
    group.finish();
}

criterion_group!(benches, load);
criterion_main!(benches);
