#!/usr/bin/env bash
# Runs one coverage-guided fuzz target (libFuzzer, fuzz/fuzz_targets/TARGET.rs) for SECONDS
# seconds on the stable toolchain: see docs/fuzzing.md.
#
#   tools/checks/fuzz.sh TARGET SECONDS [libFuzzer flags...]
#   tools/checks/fuzz.sh list                 # the targets
#   tools/checks/fuzz.sh build TARGET         # build only
#
# Targets: scene_toml obj ply tcache vdb exr, and for issue 25's classes merge overrides
# lights cache_key. The corpus is fuzz/corpus/TARGET (seeds committed; new inputs libFuzzer
# finds are written to fuzz/corpus/TARGET/.work, not committed); crashes go to
# fuzz/artifacts/TARGET/. Every input is capped at 2 GiB of RSS and 1 GiB per allocation,
# and at 10 s; a panic, an abort, a timeout or a cap exceeded is a crash.
#
# The instrumentation is libFuzzer's SanitizerCoverage (inline 8-bit counters, PC table,
# compare tracing) passed to the stable rustc through -Cpasses/-Cllvm-args: no nightly
# toolchain and no cargo-fuzz needed. Rust's debug assertions and overflow checks are on.
# No AddressSanitizer: it needs the nightly -Zsanitizer flag (see docs/fuzzing.md).
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
targets="scene_toml obj ply tcache vdb exr merge overrides lights cache_key"
usage() { echo "usage: $0 TARGET SECONDS [libFuzzer flags...] | build TARGET | list (targets: $targets)" >&2; exit 2; }
[ $# -ge 1 ] || usage
if [ "$1" = list ]; then echo "$targets"; exit 0; fi
build_only=0
if [ "$1" = build ]; then build_only=1; shift; [ $# -ge 1 ] || usage; fi
target="$1"; shift
case " $targets " in *" $target "*) ;; *) echo "unknown target '$target' (targets: $targets)" >&2; exit 2;; esac
if [ $build_only = 0 ]; then
  [ $# -ge 1 ] || usage
  seconds="$1"; shift
  [[ "$seconds" =~ ^[0-9]+$ ]] || { echo "SECONDS must be a whole number, not '$seconds'" >&2; exit 2; }
fi

host="$(rustc -vV | sed -n 's/^host: //p')"
flags="-Cpasses=sancov-module -Cllvm-args=-sanitizer-coverage-level=4"
flags+=" -Cllvm-args=-sanitizer-coverage-inline-8bit-counters -Cllvm-args=-sanitizer-coverage-pc-table"
flags+=" -Cllvm-args=-sanitizer-coverage-trace-compares --cfg fuzzing -Cdebug-assertions -Coverflow-checks"
dir="$root/fuzz/target"
# --target keeps the flags off build scripts and proc macros (they run on the host).
RUSTFLAGS="$flags" CARGO_TARGET_DIR="$dir" nice -n 19 cargo build --release --quiet \
  --manifest-path "$root/fuzz/Cargo.toml" --target "$host" --bin "$target"
[ $build_only = 1 ] && exit 0

corpus="$root/fuzz/corpus/$target"
mkdir -p "$corpus/.work" "$root/fuzz/artifacts/$target"
cd "$root"   # scene seeds name volumes/... relative to the repository root
# New inputs go to .work (first folder); the committed seeds are read from the second.
exec nice -n 19 "$dir/$host/release/$target" "$corpus/.work" "$corpus" \
  -max_total_time="$seconds" -rss_limit_mb=2048 -malloc_limit_mb=1024 -timeout=10 \
  -max_len=65536 -print_final_stats=1 -artifact_prefix="$root/fuzz/artifacts/$target/" "$@"
