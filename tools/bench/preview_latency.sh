#!/usr/bin/env bash
# Issue 26's preview benchmark: the time from saving an edit that moves a light to the first
# updated preview image, reload and re-bake included. For each scene (copied with the assets
# of volumes/ into a temporary folder, with its own cold cache folder), it starts
# `translucent preview` under Xvfb, waits for the first image (the first load baked every
# cache), then moves one light in the scene file EDITS times, back and forth, and prints the
# preview's own line `updated image N s after the save` (from the file's modification time to
# the frame handed to the window) with the load's line (what it re-baked, how long).
#
# Usage: [SCENES="a.toml b.toml"] tools/bench/preview_latency.sh [BIN [EDITS]]
# (BIN: target/release/translucent, EDITS: 3, SCENES: the four below). Needs Xvfb (Debian's xvfb).
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
bin=$(realpath "${1:-$root/target/release/translucent}")
edits=${2:-3}
work=$(mktemp -d)
pids=()
cleanup() {
    for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
    rm -rf "$work"
}
trap cleanup EXIT

Xvfb -displayfd 3 -screen 0 1024x768x24 -nolisten tcp 3>"$work/display" 2>/dev/null &
pids+=($!)
for _ in $(seq 100); do [ -s "$work/display" ] && break; sleep 0.1; done
export DISPLAY=":$(cat "$work/display")"

# Waits until FILE holds PATTERN at least N times (at most 900 s).
wait_for() {
    local file=$1 pattern=$2 n=$3
    for _ in $(seq 9000); do
        [ "$(grep -c -- "$pattern" "$file" || true)" -ge "$n" ] && return 0
        sleep 0.1
    done
    echo "timed out waiting for '$pattern' in $file" >&2
    cat "$file" >&2
    return 1
}

# scene, the light's line, the line it is moved to.
while IFS='|' read -r scene from to; do
    case " ${SCENES:-$scene} " in *" $scene "*) ;; *) continue ;; esac
    dir="$work/${scene%.toml}"
    mkdir -p "$dir"
    cp -r "$root/volumes/." "$dir/"
    grep -qF -- "$from" "$dir/$scene" || { echo "$scene: no line '$from'" >&2; exit 1; }
    log="$dir/preview.log"
    (cd "$dir" && exec "$bin" preview "$scene") 2>"$log" &
    pids+=($!)
    wait_for "$log" "first image after" 1
    sleep 1
    for k in $(seq "$edits"); do
        if [ $((k % 2)) -eq 1 ]; then a=$from b=$to; else a=$to b=$from; fi
        sed -i "s/$(printf '%s' "$a" | sed 's/[][\.*^$/]/\\&/g')/$b/" "$dir/$scene"
        wait_for "$log" "updated image" "$k"
        sleep 1
    done
    kill "${pids[-1]}"
    echo "== $scene ($(grep -m1 'first image after' "$log" | sed 's/^preview: //'))"
    grep -E "loaded in|updated image" "$log" | sed 's/^preview: /  /'
done <<'EOF'
default.toml|position = [4.0, 0.5, 2.0]|position = [4.0, 1.5, 2.0]
jade_studio.toml|position = [2.5, 3.5, 3.0]|position = [2.0, 3.5, 3.0]
skin_studio.toml|position = [-3.5, 3.0, 3.5]|position = [-3.0, 3.0, 3.5]
marble_studio.toml|position = [-5.0, 4.0, 5.0]|position = [-4.5, 4.0, 5.0]
EOF
