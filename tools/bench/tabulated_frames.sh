#!/usr/bin/env bash
# Whole-frame times of the dipole example scenes with `multiple_scattering = "dipole"` against
# `"tabulated"` (issue 29). For each scene two copies sit beside the original (so its relative
# paths hold) for the run and are removed after: the dipole variant, every "tabulated" line
# turned to "dipole" (the scene before issue 29's switch), and the tabulated variant, the scene
# as it is where it has a "tabulated" line (after the switch; a material whose eta the table
# lacks keeps "dipole"), else every "dipole" line turned to "tabulated". Caches go to a
# temporary folder, and a warm-up render of each variant bakes them first, so the timed frames
# read the same caches and dipole cloud. The variants alternate, ROUNDS rounds; prints each
# time and the per-scene medians. JOBS threads per render (default 2).
#
#   bash tools/bench/tabulated_frames.sh target/release/translucent 3 [scene ...]
set -euo pipefail
bin=${1:?binary}
rounds=${2:-3}
shift 2 || true
scenes=("$@")
[ ${#scenes[@]} -gt 0 ] || scenes=(skin marble milk ketchup bunny skin_studio marble_studio marble_painted two_objects)
cache=$(mktemp -d)
out=$(mktemp -d)
trap 'rm -rf "$cache" "$out"; rm -f volumes/.tabulated_*.toml' EXIT
median() { sort -n | awk '{a[NR]=$1} END {print (NR % 2) ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2}'; }
for s in "${scenes[@]}"; do
  src="volumes/$s.toml"
  dip="volumes/.tabulated_${s}_dipole.toml"
  tab="volumes/.tabulated_${s}_tabulated.toml"
  sed 's/multiple_scattering = "tabulated"/multiple_scattering = "dipole"/' "$src" > "$dip"
  if grep -q 'multiple_scattering = "tabulated"' "$src"; then
    cp "$src" "$tab"
  else
    sed 's/multiple_scattering = "dipole"/multiple_scattering = "tabulated"/' "$src" > "$tab"
  fi
  grep -q 'multiple_scattering = "dipole"' "$dip" || { echo "$s: no dipole line" >&2; exit 1; }
  declare -a td=() tt=()
  for v in "$dip" "$tab"; do
    TRANSLUCENT_CACHE_DIR=$cache "$bin" render "$v" -o "$out/warm.exr" -q -j "${JOBS:-2}" >/dev/null
  done
  for r in $(seq "$rounds"); do
    for v in "$dip" "$tab"; do
      t0=$(date +%s.%N)
      TRANSLUCENT_CACHE_DIR=$cache "$bin" render "$v" -o "$out/f.exr" -q -j "${JOBS:-2}" >/dev/null
      t=$(echo "$(date +%s.%N) - $t0" | bc)
      if [ "$v" = "$dip" ]; then td+=("$t"); else tt+=("$t"); fi
    done
  done
  md=$(printf '%s\n' "${td[@]}" | median)
  mt=$(printf '%s\n' "${tt[@]}" | median)
  echo "$s: dipole ${td[*]} s, tabulated ${tt[*]} s; medians $md / $mt s, ratio $(echo "scale=3; $mt / $md" | bc)"
  rm -f "$dip" "$tab"
  unset td tt
done
