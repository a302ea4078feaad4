#!/usr/bin/env bash
# An 8-position turntable of the default scene: the camera circles the static sphere and
# lights (radius 5, height 0.4, every 45 degrees), each frame rendered at the scene's own
# settings, once with shadow rays marched through the density cache (--light-cache off) and
# once with light caches (--light-cache auto, the default: baked by the first frame, read by
# the other seven). Prints each frame's wall time and both totals, bakes included.
#
#   tools/bench/turntable.sh [BINARY]        (default target/release/translucent)
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
bin=$(realpath "${1:-$root/target/release/translucent}")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export TRANSLUCENT_CACHE_DIR="$work/cache"
# The density caches both runs share, baked before either is timed.
"$bin" bake "$root/volumes/default.toml" --no-light-cache -q >/dev/null
for k in 0 1 2 3 4 5 6 7; do
    read -r x z < <(awk -v k="$k" 'BEGIN { a = k * 3.14159265358979 / 4; printf "%.6f %.6f\n", 5 * sin(a), 5 * cos(a) }')
    sed "s/^position = \[0.0, 0.4, 5.0\]/position = [$x, 0.4, $z]/" "$root/volumes/default.toml" >"$work/frame$k.toml"
done
now() { date +%s.%N; }
for mode in off auto; do
    total=0
    for k in 0 1 2 3 4 5 6 7; do
        t0=$(now)
        "$bin" render "$work/frame$k.toml" --light-cache "$mode" -o "$work/f$k-$mode.exr" --no-png -q 2>/dev/null
        t=$(echo "$(now) - $t0" | bc)
        total=$(echo "$total + $t" | bc)
        printf 'light-cache %-4s frame %d  %6.2f s\n' "$mode" "$k" "$t"
    done
    printf 'light-cache %-4s total    %6.2f s\n' "$mode" "$total"
done
