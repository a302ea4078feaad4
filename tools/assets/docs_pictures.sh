#!/usr/bin/env bash
# Regenerates every picture in docs/ (and the README's) from the command its page documents,
# so pictures and commands cannot drift apart (issue 16):
#
#   tools/assets/docs_pictures.sh [BINARY]        (default: target/release/translucent)
#
# - docs/default.png (README.md): `translucent render` (the default scene; the README's
#   `cargo run --release -- render`), its render.png;
# - docs/dipole-NAME.png (docs/dipole.md): `translucent render volumes/NAME.toml --layers-png
#   docs/dipole-NAME.png --layers single,multiple,combined` for skin, marble, milk, ketchup;
# - docs/NAME_studio.png (README.md): `translucent render volumes/NAME_studio.toml -o
#   NAME_studio.png` for skin, marble, jade (the studio environment map and a rectangle key);
# - docs/NAME.png (README.md): `translucent render volumes/NAME.toml -o NAME.png` for
#   leaf_veins, marble_veins and marble_painted (issue 27's image textures).
#
# Renders run in a temporary folder with their caches baked there (TRANSLUCENT_CACHE_DIR), so
# the repository gets only the pictures; caches are deterministic, so the images are those the
# documented commands give with a fresh cache folder. Prints each picture with its time.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
bin=$(realpath "${1:-$root/target/release/translucent}")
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
echo -n "docs/default.png: "
timed "$bin" render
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
