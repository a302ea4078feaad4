#!/usr/bin/env bash
# Whole-frame times of the dipole example scenes with `multiple_scattering = "dipole"` against
# `"tabulated"` (issue 29). For each scene a copy with every "dipole" line replaced sits beside
# the original (so its relative paths hold) for the run and is removed after; caches go to a
# temporary folder, and a warm-up render of each variant bakes them first, so the timed frames
# read the same caches and dipole cloud. The variants alternate, ROUNDS rounds; prints each
# time and the per-scene medians.
#
#   bash tools/bench/tabulated_frames.sh target/release/translucent 3 [scene ...]
set -euo pipefail
bin=${1:?binary}
rounds=${2:-3}
shift 2 || true
scenes=("$@")
[ ${#scenes[@]} -gt 0 ] || scenes=(skin marble milk ketchup bunny skin_studio marble_studio marble_painted)
cache=$(mktemp -d)
out=$(mktemp -d)
trap 'rm -rf "$cache" "$out"; rm -f volumes/.tabulated_*.toml' EXIT
median() { sort -n | awk '{a[NR]=$1} END {print (NR % 2) ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2}'; }
for s in "${scenes[@]}"; do
  src="volumes/$s.toml"
  tab="volumes/.tabulated_$s.toml"
  n=$(grep -c 'multiple_scattering = "dipole"' "$src")
  [ "$n" -gt 0 ] || { echo "$s: no dipole line" >&2; exit 1; }
  sed 's/multiple_scattering = "dipole"/multiple_scattering = "tabulated"/' "$src" > "$tab"
  declare -a td=() tt=()
  for v in "$src" "$tab"; do
    TRANSLUCENT_CACHE_DIR=$cache "$bin" render "$v" -o "$out/warm.exr" -q -j 2 >/dev/null
  done
  for r in $(seq "$rounds"); do
    for v in "$src" "$tab"; do
      t0=$(date +%s.%N)
      TRANSLUCENT_CACHE_DIR=$cache "$bin" render "$v" -o "$out/f.exr" -q -j 2 >/dev/null
      t=$(echo "$(date +%s.%N) - $t0" | bc)
      if [ "$v" = "$src" ]; then td+=("$t"); else tt+=("$t"); fi
    done
  done
  md=$(printf '%s\n' "${td[@]}" | median)
  mt=$(printf '%s\n' "${tt[@]}" | median)
  echo "$s: dipole ${td[*]} s, tabulated ${tt[*]} s; medians $md / $mt s, ratio $(echo "scale=3; $mt / $md" | bc)"
  rm -f "$tab"
  unset td tt
done
