#!/usr/bin/env bash
# The VDB scaling table of issue 17 (BENCHMARKS.md, "VDB at production sizes"): fog balls of
# N^3 voxels (N = 128 .. 1024 by default) written by the OpenVDB reference library, each read
# by `translucent info`, by a render that loads the grid (f32, then `half = true`) and draws a
# 64^2 frame, and by the reference library's full read (pyopenvdb with delayed loading off;
# its time includes starting Python). Every run is timed with /usr/bin/time: wall seconds,
# CPU seconds (user + system, which other processes on a shared machine disturb less) and
# max RSS; each is the median of REPS runs (default 3), the runs of one N interleaved so that
# load from other processes hits both readers alike. "peak / grid" is the f32 render's max RSS
# over its grid's voxel bytes (leaves x 512 x 4).
#
#   tools/bench/vdb_scaling.sh [DIR] [N...]      (default DIR /tmp/vdb_scaling, N = 128 256 512 1024)
#
# The balls come from crates/vdb/tools/make_vdb_ball.py and are written to DIR when missing
# (the 1024^3 one is 1.2 GB: never commit it). Needs a release build (cargo build --release)
# and Debian's python3-openvdb. Prints one markdown table row per N.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
bin="$root/target/release/translucent"
dir=${1:-/tmp/vdb_scaling}
shift || true
sizes=${*:-128 256 512 1024}
reps=${REPS:-3}
mkdir -p "$dir"
[ -x "$bin" ] || { echo "build first: cargo build --release" >&2; exit 1; }

scene() { # N HALF -> a scene that renders the ball at 64^2
    cat <<EOF
[camera]
position = [0.0, 0.3, 5.0]
look_at = [0.0, 0.0, 0.0]
fov = 30.0
resolution = [64, 64]
[render]
view_steps = 32
shadow_steps = 16
spp = 1
seed = 1
[[lights]]
type = "directional"
direction = [-0.5, -0.7, -0.6]
irradiance = [10.0, 10.0, 10.0]
[materials.ball]
type = "translucent"
sigma_t = [4.0, 4.0, 4.0]
albedo = [0.9, 0.9, 0.9]
density = { type = "vdb", path = "ball$1.vdb", grid = "density", half = $2 }
[[objects]]
type = "volume"
material = "ball"
EOF
}

measure() { # OUTFILE CMD... : appends "wall_s maxrss_kb cpu_s"
    local out=$1
    shift
    /usr/bin/time -f "%e %M %U %S" -o "$dir/time.txt" "$@" > /dev/null 2> "$dir/stderr.txt" || {
        cat "$dir/stderr.txt" >&2
        exit 1
    }
    tail -1 "$dir/time.txt" | awk '{printf "%s %s %.2f\n", $1, $2, $3 + $4}' >> "$out"
}

median() { # FILE COLUMN
    awk -v c="$2" '{print $c}' "$1" | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'
}

echo "| N | active voxels | leaves | file | \`info\` | render f32 | peak / grid | render \`half = true\` | reference full read |"
echo "|---|---|---|---|---|---|---|---|---|"
for n in $sizes; do
    vdb="$dir/ball$n.vdb"
    [ -f "$vdb" ] || /usr/bin/python3 "$root/crates/vdb/tools/make_vdb_ball.py" "$n" "$vdb" >&2
    scene "$n" false > "$dir/ball$n.toml"
    scene "$n" true > "$dir/ball${n}_half.toml"
    info=$("$bin" info "$vdb")
    active=$(echo "$info" | sed -n 's/.*active *\([0-9,]*\) voxels (\([0-9]*\) leaves.*/\1/p')
    leaves=$(echo "$info" | sed -n 's/.*active *[0-9,]* voxels (\([0-9]*\) leaves.*/\1/p')
    rm -f "$dir"/t_*.txt
    for _ in $(seq "$reps"); do
        measure "$dir/t_info.txt" "$bin" info "$vdb"
        measure "$dir/t_f32.txt" "$bin" render "$dir/ball$n.toml" -o "$dir/ball$n.exr"
        measure "$dir/t_half.txt" "$bin" render "$dir/ball${n}_half.toml" -o "$dir/ball${n}_half.exr"
        measure "$dir/t_ref.txt" env OPENVDB_DISABLE_DELAYED_LOAD=1 /usr/bin/python3 -c \
            "import sys, pyopenvdb as v; g = v.read(sys.argv[1], 'density'); assert g.activeVoxelCount() > 0" "$vdb"
    done
    mb() { awk -v k="$1" 'BEGIN {printf "%.0f MB", k * 1024 / 1e6}'; }
    cell() { echo "$(median "$1" 1) s ($(median "$1" 3) s CPU), $(mb "$(median "$1" 2)")"; }
    grid=$((leaves * 512 * 4))
    ratio=$(awk -v k="$(median "$dir/t_f32.txt" 2)" -v g="$grid" 'BEGIN {printf "%.2f", k * 1024 / g}')
    size=$(stat -c %s "$vdb" | awk '{printf "%.0f MB", $1 / 1e6}')
    echo "| $n | $active | $leaves | $size | $(cell "$dir/t_info.txt") | $(cell "$dir/t_f32.txt") | $ratio | $(cell "$dir/t_half.txt") | $(cell "$dir/t_ref.txt") |"
done
