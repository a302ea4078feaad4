#!/usr/bin/env bash
# Issue 13's benchmark: time to 1 % relative RMSE against the exact single-scattering image,
# before (independent sampler + view-transmittance strata) and after (Sobol + equiangular
# MIS), on the constant-density and the 64^3-grid sphere, in one run. The figures in
# BENCHMARKS.md ("Sampling") came from
#
#   tools/bench/sampling_convergence.sh 256 constant 8 16
#   tools/bench/sampling_convergence.sh 128 grid 32 32
#
# Arguments: SIZE [constant|grid|both] [VIEW_STEPS] [SHADOW_STEPS] (see
# examples/sampling_convergence.rs). Set SAMPLING_REFERENCE_DIR to keep the exact images.
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release --example sampling_convergence -q
exec ./target/release/examples/sampling_convergence "$@"
