#!/usr/bin/env bash
# Regenerates every picture in docs/ (and the README's) from the command its page documents,
# so pictures and commands cannot drift apart (issue 16):
#
#   tools/assets/docs_pictures.sh [BINARY]        (default: target/release/translucent)
#   tools/assets/docs_pictures.sh --examples-only [NAME...]
#
# - docs/default.png (README.md): `translucent render --size 512x512` (the default scene of
#   the README's `cargo run --release -- render`, at review size), its render.png;
# - docs/dipole-NAME.png (docs/dipole.md): `translucent render volumes/NAME.toml --layers-png
#   docs/dipole-NAME.png --layers single,multiple,combined` for skin, marble, milk, ketchup;
# - docs/NAME_studio.png (README.md): `translucent render volumes/NAME_studio.toml -o
#   NAME_studio.png` for skin, marble, jade (the studio environment map and a rectangle key);
# - docs/NAME.png (README.md): `translucent render volumes/NAME.toml -o NAME.png` for
#   leaf_veins, marble_veins and marble_painted (issue 27's image textures).
# - docs/cloud_sky.png (README.md): `translucent render volumes/cloud_sky.toml --layers-png
#   docs/cloud_sky.png --layers single,multiple,combined` (issue 28's full transport);
# - docs/examples/NAME.png and the contact sheet docs/examples.png (README.md, issue 31): every
#   example scene, `translucent render volumes/NAME.toml -o NAME.png` at its shipped size (512
#   pixels high or more; the built-in default scene, whose tests use its 256 x 256, with
#   `--size 512x512`), tiled by tools/assets/contact_sheet.py. `--examples-only` renders these
#   alone; `--examples-only NAME...` only those scenes (the sheet is rebuilt from every picture
#   in docs/examples/).
#
# Renders run in a temporary folder with their caches baked there (TRANSLUCENT_CACHE_DIR), so
# the repository gets only the pictures; caches are deterministic, so the images are those the
# documented commands give with a fresh cache folder. Prints each picture with its time.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
examples_only=0
if [ "${1:-}" = --examples-only ]; then
    examples_only=1
    shift
    bin=$(realpath "$root/target/release/translucent")
else
    bin=$(realpath "${1:-$root/target/release/translucent}")
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export TRANSLUCENT_CACHE_DIR="$work/cache"
cd "$work"
timed() {
    local start end
    start=$(date +%s.%N)
    "$@" -q 2>"$work/last.log" || { cat "$work/last.log"; exit 1; }
    end=$(date +%s.%N)
    printf '%.1f s\n' "$(echo "$end - $start" | bc)"
}
examples() {
    mkdir -p "$root/docs/examples"
    local names=("$@")
    if [ ${#names[@]} -eq 0 ]; then
        for f in "$root"/volumes/*.toml; do names+=("$(basename "$f" .toml)"); done
    fi
    for name in "${names[@]}"; do
        echo -n "docs/examples/$name.png: "
        if [ "$name" = default ]; then
            timed "$bin" render "$root/volumes/$name.toml" -o "$name.png" --size 512x512
        else
            timed "$bin" render "$root/volumes/$name.toml" -o "$name.png"
        fi
        cp "$name.png" "$root/docs/examples/$name.png"
    done
    python3 "$root/tools/assets/contact_sheet.py" "$root/docs/examples.png" "$root"/docs/examples/*.png
}
if [ $examples_only = 1 ]; then
    examples "$@"
    exit 0
fi
echo -n "docs/default.png: "
timed "$bin" render --size 512x512
cp render.png "$root/docs/default.png"
for name in skin marble milk ketchup; do
    echo -n "docs/dipole-$name.png: "
    timed "$bin" render "$root/volumes/$name.toml" -o "$name.exr" --no-png \
        --layers-png "$root/docs/dipole-$name.png" --layers single,multiple,combined
done
for name in skin marble jade; do
    echo -n "docs/${name}_studio.png: "
    timed "$bin" render "$root/volumes/${name}_studio.toml" -o "${name}_studio.png"
    cp "${name}_studio.png" "$root/docs/${name}_studio.png"
done
# Issue 27's painted looks (README.md): image textures baked into the density and colour caches.
for name in leaf_veins marble_veins marble_painted; do
    echo -n "docs/$name.png: "
    timed "$bin" render "$root/volumes/$name.toml" -o "$name.png"
    cp "$name.png" "$root/docs/$name.png"
done
# Issue 28's full transport (README.md): the cloud's single, multiple and combined layers.
echo -n "docs/cloud_sky.png: "
timed "$bin" render "$root/volumes/cloud_sky.toml" -o cloud_sky.exr --no-png \
    --layers-png "$root/docs/cloud_sky.png" --layers single,multiple,combined
examples
