#!/usr/bin/env bash
# Runs every benchmark quoted in BENCHMARKS.md, in one session, and the bake used for the
# throughput, memory and break-even figures. Output goes to stdout; run on a quiet machine.
#   bash tools/bench/bench_all.sh 2>&1 | tee /tmp/bench.txt
set -euo pipefail
cd "$(dirname "$0")/../.."
echo "== machine"; nproc; uptime; date -u
cargo build --release --quiet
echo "== bake throughput and memory (default scene, both cores)"
rm -rf /tmp/translucent-bench-cache
./target/release/translucent bake -o /tmp/translucent-bench-cache -q
for b in field_lookup cache_render cache_io render; do
    echo "== cargo bench --bench $b"
    cargo bench --bench "$b" -- --warm-up-time 2 --measurement-time 6 2>&1 | grep -E "^[a-z_]+/|time:|thrpt:|shaded|cache file" | grep -v "change:" || true
done
uptime
