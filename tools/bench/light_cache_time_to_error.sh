#!/usr/bin/env bash
# Issue 24's benchmark: time to 1 % relative RMSE against the exact single-scattering image
# with light caches off (every shadow ray marched) and on (the default, with the cells above
# the interpolation error bound computed), on the sampling benchmark's two canonical spheres
# (constant density; the 64^3 grid), in one run each, Sobol + equiangular MIS both. Render
# wall times on all cores; the light caches' bake is printed apart.
#
#   tools/bench/light_cache_time_to_error.sh [SIZE] [constant|grid|both] [VIEW_STEPS] [SHADOW_STEPS]
#   tools/bench/light_cache_time_to_error.sh 256 constant 8 16
#   tools/bench/light_cache_time_to_error.sh 128 grid 32 32
#
# (examples/sampling_convergence.rs with its `light-cache` mode; the exact image is computed
# first, as there.)
set -euo pipefail
cd "$(dirname "$0")/../.."
size=${1:-256}
which=${2:-both}
view=${3:-8}
shadow=${4:-16}
cargo build --release --locked --example sampling_convergence -q
exec ./target/release/examples/sampling_convergence "$size" "$which" "$view" "$shadow" light-cache
