#!/usr/bin/env bash
# Dipole (fast path) vs the Monte Carlo reference on the skin and marble examples: render time
# and error against a long reference render (a different seed), and the reference's time to
# reach the fast path's error. Errors: relative RMSE, plain and trimmed (the 1 % of pixels with
# the largest errors left out, so that fireflies of the reference do not decide the figure).
# Run from the repository root on a quiet machine:
#   bash tools/compare/dipole_vs_reference.sh 2>&1 | tee /tmp/dvr.txt
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release --quiet
bin=$PWD/target/release/translucent
work=$(mktemp -d)
size=${SIZE:-64x64}
long_spp=${LONG_SPP:-1024}
for scene in ${SCENES:-skin marble}; do
    sed -E 's/^seed = .*/seed = 9/' "volumes/$scene.toml" > "$work/$scene-long.toml"
    grep -q '^seed' "$work/$scene-long.toml" || sed -i 's/^\[render\]$/[render]\nseed = 9/' "$work/$scene-long.toml"
    cp "volumes/$scene.toml" "$work/$scene.toml"
    ( cd "$work"
      t0=$(date +%s%N); "$bin" render "$scene-long.toml" --size "$size" --integrator reference --spp "$long_spp" -q --no-png -o long.exr 2>/dev/null; t1=$(date +%s%N)
      echo "== $scene ($size): long reference, $long_spp spp, $(( (t1 - t0) / 1000000 )) ms"
      t0=$(date +%s%N); "$bin" render "$scene.toml" --size "$size" -q --no-png -o fast.exr 2>/dev/null; t1=$(date +%s%N)
      err() { "$bin" compare "$1" long.exr | awk '/^relative rmse/ {p=$3} /^trimmed/ {t=$3} END {printf "relative rmse %s %%, trimmed %s %%", p, t}'; }
      echo "fast path (single + dipole, scene spp): $(( (t1 - t0) / 1000000 )) ms, $(err fast.exr)"
      for spp in ${LADDER:-4 16 64 256}; do
          t0=$(date +%s%N); "$bin" render "$scene.toml" --size "$size" --integrator reference --spp "$spp" -q --no-png -o ref.exr 2>/dev/null; t1=$(date +%s%N)
          echo "reference $spp spp: $(( (t1 - t0) / 1000000 )) ms, $(err ref.exr)"
      done )
done
rm -rf "$work"
