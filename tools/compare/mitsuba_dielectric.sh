#!/usr/bin/env bash
# Single scattering behind a dielectric boundary, translucent against Mitsuba 3 (issue 22):
# sets up the pinned Mitsuba as tools/compare/mitsuba_compare.sh does (PyPI mitsuba==3.9.1 with numpy
# in $MITSUBA_VENV, default target/mitsuba-venv; llvm_ad_rgb with Debian's libllvm19, installed
# with apt-get when missing and possible, else scalar_rgb), builds the release binary and runs
# tools/compare/mitsuba_dielectric.py with the arguments given (its docstring says what it measures).
# Not part of CI. The figures of docs/exact-light-connection.md come from, for example,
#
#   nice -n 10 tools/compare/mitsuba_dielectric.sh --shape sphere --eta 1.3 --light spheres
#   MITSUBA_THREADS=1 nice -n 10 tools/compare/mitsuba_dielectric.sh --eta 1.0 --spp 2048
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
venv=${MITSUBA_VENV:-$root/target/mitsuba-venv}

# The pinned Mitsuba in its virtual environment, and its variant (sets $variant).
source "$root/tools/compare/mitsuba_setup.sh"
cd "$root"
cargo build --release --locked -q
"$venv/bin/python" tools/compare/mitsuba_dielectric.py "$variant" "$@"
