#!/usr/bin/env bash
# Full transport against Mitsuba 3 (issue 28): image means with their noise and the time to 5 %
# and 2 % relative RMSE of Mitsuba's volpath, translucent's reference and its fast path with
# the multiple-scattering cache, in one run, on the 64^3-grid sphere (index-matched, three
# point lights), on the constant sphere behind a smooth eta 1.3 dielectric (two sphere
# lights) and on volumes/cloud_sky.toml's VDB cloud (albedo 0.99, sun and sky; its density
# exported by examples/export_mitsuba_vol.rs): tools/compare/mitsuba_full_transport.py's
# docstring says what is measured. Not part of CI.
#
#   tools/compare/mitsuba_full_transport.sh [SIZE] [grid|dielectric|cloud|both|all]  # 64, both
#   THREADS=1 nice -n 19 tools/compare/mitsuba_full_transport.sh 64 all              # one thread each
#
# `both` is the two spheres, `all` adds the cloud (rendered at 1.5 SIZE x SIZE).
#
# Sets up the pinned Mitsuba as tools/compare/mitsuba_compare.sh does (PyPI mitsuba==3.9.1 with
# numpy in $MITSUBA_VENV, default target/mitsuba-venv; llvm_ad_rgb with Debian's libllvm19,
# installed with apt-get when missing and possible, else scalar_rgb). THREADS=N runs every
# renderer on N threads (translucent's -j, RAYON_NUM_THREADS, Dr.Jit's pool); REF_SPP (default
# 64) and FAST_SPP (default 4) are translucent's spp per render on the spheres, CLOUD_REF_SPP
# (16) and CLOUD_FAST_SPP (4) on the cloud, MITSUBA_TARGET_S (default 45)
# the seconds one Mitsuba render aims at. BENCHMARKS.md "Full transport against Mitsuba 3
# (issue 28)" has the figures.
set -euo pipefail
size=${1:-64}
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
cargo build --release --locked -q --bin translucent --example sampling_convergence --example export_mitsuba_vol
echo "$(date -u '+%Y-%m-%d %H:%M:%S UTC'), $(uptime | sed 's/.*load/load/')"
for scene in grid dielectric cloud; do
    case "$which" in
    all) ;;
    both) if [ $scene = cloud ]; then continue; fi ;;
    *) if [ "$which" != $scene ]; then continue; fi ;;
    esac
    vol=
    if [ $scene = grid ]; then
        SAMPLING_REFERENCE_DIR=$work SAMPLING_EXPORT_ONLY=1 ./target/release/examples/sampling_convergence "$size" grid 32 32 >/dev/null
        vol=$work/grid.vol
    elif [ $scene = cloud ]; then
        ./target/release/examples/export_mitsuba_vol volumes/cloud_sky.toml "$work/cloud.vol"
        vol=$work/cloud.vol
    fi
    # shellcheck disable=SC2086
    "$venv/bin/python" tools/compare/mitsuba_full_transport.py "$variant" $scene "$size" "$work" $vol
    echo "$(date -u '+%Y-%m-%d %H:%M:%S UTC'), $(uptime | sed 's/.*load/load/')"
done
