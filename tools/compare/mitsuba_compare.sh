#!/usr/bin/env bash
# Peer comparison with Mitsuba 3 (issue 13): each renderer's time to 1 % relative RMSE against
# the exact image, in one run, and their ratio, on the index-matched single-scattering spheres
# of examples/sampling_convergence.rs: the constant-density one and the 64^3-grid-density one.
# Not part of CI.
#
#   tools/compare/mitsuba_compare.sh [SIZE] [constant|grid|both]     # defaults: 256, both
#   THREADS=1 tools/compare/mitsuba_compare.sh 64 both                # both renderers on one thread
#
# Installs Mitsuba 3 (PyPI mitsuba==3.9.1, pinned, with numpy) in a virtual environment of
# its own, $MITSUBA_VENV (default target/mitsuba-venv). Its llvm_ad_rgb variant needs Debian's
# libllvm19 (older LLVMs are refused or crash): installed with apt-get when missing and
# installable (needs root), else the script falls back to the scalar_rgb variant and says so.
# translucent's figure is its Sobol + MIS configuration: 8 view and 16 shadow steps on the
# constant sphere, 32 and 32 on the grid sphere (as in BENCHMARKS.md "Sampling"). The grid
# scene's baked density goes to Mitsuba as a `gridvolume` .vol file written by the example,
# its box chosen so Mitsuba's voxel centres ((i + 0.5) / n of the box) fall on translucent's
# index points; the Python side's calibration (mean of a 1024-spp render against the exact
# mean) checks that. THREADS=N (default: all cores) sets RAYON_NUM_THREADS and Dr.Jit's pool;
# MITSUBA_MAX_RENDER_S (default 30) is the render time past which Mitsuba's time to 1 % is
# extrapolated instead of rendered. BENCHMARKS.md "Sampling" has the figures, from
#
#   THREADS=1 nice -n 19 tools/compare/mitsuba_compare.sh 64 both
#   THREADS=1 MITSUBA_MAX_RENDER_S=120 nice -n 19 tools/compare/mitsuba_compare.sh 64 grid
set -euo pipefail
size=${1:-256}
which=${2:-both}
if [ -n "${THREADS:-}" ]; then
    export RAYON_NUM_THREADS=$THREADS MITSUBA_THREADS=$THREADS
fi
root=$(cd "$(dirname "$0")/../.." && pwd)
venv=${MITSUBA_VENV:-$root/target/mitsuba-venv}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# The pinned Mitsuba in its virtual environment, and its variant (sets $variant).
source "$root/tools/compare/mitsuba_setup.sh"

cd "$root"
cargo build --release --example sampling_convergence -q
for scene in constant grid; do
    if [ "$which" != both ] && [ "$which" != $scene ]; then
        continue
    fi
    if [ $scene = grid ]; then steps="32 32"; vol=$work/grid.vol; else steps="8 16"; vol=; fi
    # shellcheck disable=SC2086
    SAMPLING_REFERENCE_DIR=$work ./target/release/examples/sampling_convergence "$size" $scene $steps |
        tee "$work/translucent-$scene.txt"
    ours=$(sed -n 's/.*after \([0-9.]*\) s, ratio.*/\1/p' "$work/translucent-$scene.txt")
    # shellcheck disable=SC2086
    "$venv/bin/python" tools/compare/mitsuba_compare.py "$variant" "$size" "$work/exact-$scene.f32" $vol |
        tee "$work/mitsuba-$scene.txt"
    theirs=$(sed -n 's/^mitsuba time to 1 %: \([0-9.a-z]*\) s/\1/p' "$work/mitsuba-$scene.txt")
    python3 -c "print(f'$scene sphere, time to 1 % relative RMSE, {$size}x{$size}, threads ${THREADS:-all}: translucent (sobol + MIS) {$ours} s, mitsuba ($variant) {float(\"$theirs\")} s: translucent {float(\"$theirs\") / $ours:.1f}x sooner')"
done
