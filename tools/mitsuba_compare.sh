#!/usr/bin/env bash
# Peer comparison with Mitsuba 3 (issue 13): each renderer's time to 1 % relative RMSE on the
# constant-density, index-matched single-scattering sphere of examples/sampling_convergence.rs,
# against the exact image, in one run, and their ratio. Not part of CI.
#
#   tools/mitsuba_compare.sh [SIZE]        # SIZE: image side, default 256
#
# Installs Mitsuba 3 (PyPI mitsuba==3.9.1, pinned, with numpy) in a virtual environment of
# its own, $MITSUBA_VENV (default target/mitsuba-venv). Its llvm_ad_rgb variant needs Debian's
# libllvm19 (older LLVMs are refused or crash): installed with apt-get when missing and
# installable (needs root), else the script falls back to the scalar_rgb variant and says so.
# translucent's figure is its Sobol + MIS configuration at 8 view and 16 shadow steps.
set -euo pipefail
size=${1:-256}
root=$(cd "$(dirname "$0")/.." && pwd)
venv=${MITSUBA_VENV:-$root/target/mitsuba-venv}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

variant=llvm_ad_rgb
if ! ldconfig -p | grep -q 'libLLVM.so.19\|libLLVM-19'; then
    if [ "$(id -u)" = 0 ] && apt-cache policy libllvm19 2>/dev/null | grep -q 'Candidate: [0-9]'; then
        apt-get install -y -q libllvm19 >/dev/null
    fi
fi
if ! ldconfig -p | grep -q 'libLLVM.so.19\|libLLVM-19'; then
    echo "libllvm19 is not installed and cannot be installed here: falling back to scalar_rgb" >&2
    variant=scalar_rgb
fi
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
    "$venv/bin/pip" install -q mitsuba==3.9.1 numpy
fi
if [ $variant = llvm_ad_rgb ]; then
    lib=$(ldconfig -p | grep -o '/[^ ]*libLLVM\(-19\|\.so\.19\)[^ ]*' | head -1)
    export DRJIT_LIBLLVM_PATH=$lib
fi

cd "$root"
cargo build --release --example sampling_convergence -q
SAMPLING_REFERENCE_DIR=$work ./target/release/examples/sampling_convergence "$size" constant 8 16 | tee "$work/translucent.txt"
ours=$(sed -n 's/.*after \([0-9.]*\) s, ratio.*/\1/p' "$work/translucent.txt")
"$venv/bin/python" tools/mitsuba_compare.py "$variant" "$size" "$work/exact-constant.f32" | tee "$work/mitsuba.txt"
theirs=$(sed -n 's/^mitsuba time to 1 %: \([0-9.a-z]*\) s/\1/p' "$work/mitsuba.txt")
python3 -c "print(f'time to 1 % relative RMSE, {$size}x{$size}: translucent (sobol + MIS) {$ours} s, mitsuba ($variant) {$theirs} s: translucent {$theirs / $ours:.1f}x sooner')"
