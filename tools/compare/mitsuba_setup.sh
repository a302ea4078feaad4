# Sourced by the Mitsuba comparison scripts (mitsuba_compare.sh, mitsuba_dielectric.sh,
# mitsuba_full_transport.sh), with $venv set: installs the pinned Mitsuba 3 (PyPI
# mitsuba==3.9.1 with numpy) in the virtual environment $venv when it is missing, and picks
# its variant into $variant: llvm_ad_rgb where Debian's libllvm19 is installed (installed with
# apt-get when missing and possible; older LLVMs are refused or crash), else scalar_rgb, which
# it says. Not part of CI.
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
