#!/usr/bin/env bash
# Issue 28's turntable: 8 frames of the VDB cloud (volumes/cloud_sky.toml, albedo 0.99, sun
# and sky), the camera circling it every 45 degrees, rendered at the scene's settings with
# `multiple_scattering = "none"` (single scattering only) and with `"cache"` (full transport:
# the multiple-scattering cache baked by the first frame and read by the other seven, since
# its key holds no camera). Light caches on in both (the default), in one cache folder per run.
# Prints each frame's wall time and both totals, bakes included.
#
#   tools/bench/ms_turntable.sh [BINARY]        (default target/release/translucent)
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
bin=$(realpath "${1:-$root/target/release/translucent}")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
now() { date +%s.%N; }
for model in none cache; do
    for k in 0 1 2 3 4 5 6 7; do
        read -r x z < <(awk -v k="$k" 'BEGIN { a = k * 3.14159265358979 / 4; printf "%.6f %.6f\n", 6 * sin(a), 6 * cos(a) }')
        sed -e "s/^position = \[0.0, 0.4, 6.0\]/position = [$x, 0.4, $z]/" \
            -e "s/multiple_scattering = \"cache\"/multiple_scattering = \"$model\"/" \
            -e "s#path = \"cloud.vdb\"#path = \"$root/volumes/cloud.vdb\"#g" \
            "$root/volumes/cloud_sky.toml" >"$work/$model$k.toml"
    done
    export TRANSLUCENT_CACHE_DIR="$work/cache-$model"
    total=0
    for k in 0 1 2 3 4 5 6 7; do
        t0=$(now)
        "$bin" render "$work/$model$k.toml" -o "$work/f$k-$model.exr" --no-png -q 2>/dev/null
        t=$(echo "$(now) - $t0" | bc)
        total=$(echo "$total + $t" | bc)
        printf 'multiple_scattering %-5s frame %d  %6.2f s\n' "$model" "$k" "$t"
    done
    printf 'multiple_scattering %-5s total    %6.2f s\n' "$model" "$total"
done
