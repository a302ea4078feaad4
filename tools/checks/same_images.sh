#!/usr/bin/env bash
# Renders every scene in volumes/ with two translucent binaries and compares the EXR files
# byte for byte: the check that a refactoring changed no image.
#
#   tools/checks/same_images.sh OLD_BINARY NEW_BINARY [SIZE]
#
# SIZE (default 64x64) overrides each scene's resolution so the run takes about a minute on
# two cores; SIZE=full renders at the scenes' own settings. Both binaries bake their density
# caches into folders of their own (so a cache-format change cannot leak between them) and
# render with --cache auto, the default. Prints one line per scene and exits 1 when any
# image differs, naming the differing layers and the number of differing pixels. Binaries that
# know `render --reproducible` get it (no wall time in the header), so equal renders are equal
# bytes; when the bytes differ but every layer's pixels are equal (max abs error 0: a header
# change, such as a binary without the header attributes against one with them), the scene
# is reported as "same pixels, header differs" and does not fail the check.
# NEW_ARGS (environment) adds render flags to the new binary's renders only, e.g.
#   NEW_ARGS="--sampler independent --view-sampling transmittance" tools/checks/same_images.sh OLD NEW
# checks that a binary with the Sobol sampler and MIS still renders its predecessor's images
# when both are switched off.
set -euo pipefail
old=$(realpath "$1")
new=$(realpath "$2")
size=${3:-64x64}
root=$(cd "$(dirname "$0")/../.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
status=0
size_args=()
read -r -a new_args <<<"${NEW_ARGS:-}"
[ "$size" != full ] && size_args=(--size "$size")
for scene in "$root"/volumes/*.toml; do
    name=$(basename "$scene" .toml)
    for side in old new; do
        bin=$old
        extra=()
        [ $side = new ] && bin=$new && extra=("${new_args[@]}")
        repro=()
        "$bin" render --help | grep -- --reproducible >/dev/null && repro=(--reproducible)
        TRANSLUCENT_CACHE_DIR="$work/cache-$side" "$bin" render "$scene" "${size_args[@]}" "${repro[@]}" "${extra[@]}" \
            -o "$work/$name-$side.exr" --no-png -q >"$work/$name-$side.log" 2>&1 ||
            { echo "$name: $side binary failed:"; cat "$work/$name-$side.log"; status=1; continue 2; }
    done
    if cmp -s "$work/$name-old.exr" "$work/$name-new.exr"; then
        echo "$name: identical"
    elif same=1 && for layer in "" surface single multiple unscattered; do
        "$new" compare "$work/$name-old.exr" "$work/$name-new.exr" --layer "$layer" | grep '^max abs error  0\.000000e0$' >/dev/null || same=0
    done && [ $same = 1 ]; then
        echo "$name: same pixels, header differs"
    else
        echo "$name: DIFFERS"
        "$new" compare "$work/$name-old.exr" "$work/$name-new.exr" || true
        status=1
    fi
done
exit $status
