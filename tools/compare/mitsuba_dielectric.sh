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

variant=llvm_ad_rgb
# (Not `ldconfig -p | grep -q`: under pipefail, grep's early exit can fail the pipeline.)
has_llvm19() { ldconfig -p | grep -c 'libLLVM.so.19\|libLLVM-19' >/dev/null; }
if ! has_llvm19; then
    if [ "$(id -u)" = 0 ] && apt-cache policy libllvm19 2>/dev/null | grep -c 'Candidate: [0-9]' >/dev/null; then
        apt-get install -y -q libllvm19 >/dev/null
    fi
fi
if ! has_llvm19; then
    echo "libllvm19 is not installed and cannot be installed here: falling back to scalar_rgb" >&2
    variant=scalar_rgb
fi
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
    "$venv/bin/pip" install -q mitsuba==3.9.1 numpy
fi
if [ $variant = llvm_ad_rgb ]; then
    lib=$(ldconfig -p | grep -o '/[^ ]*libLLVM\(-19\|\.so\.19\)[^ ]*' | sed -n 1p)
    export DRJIT_LIBLLVM_PATH=$lib
fi
cd "$root"
cargo build --release --locked -q
"$venv/bin/python" tools/compare/mitsuba_dielectric.py "$variant" "$@"
