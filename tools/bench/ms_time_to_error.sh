#!/usr/bin/env bash
# Issue 28's benchmark: time to 5 % and to 2 % relative RMSE, full transport, for the Monte
# Carlo reference and for the fast path with its multiple-scattering cache, in one run, on
# the 64 x 64 unit sphere of tests/integration/ms_cache.rs (extinction 4, albedo 0.9, g 0.3,
# eta 1.3, smooth: no highlights, two point lights) or on the VDB cloud (volumes/cloud_sky.toml at albedo 0.99, 120 x 80).
#
#   tools/bench/ms_time_to_error.sh [sphere|cloud] [REFERENCE_SPP] [BINARY]
#   MS_RENDER='ms_cache_resolution = 24' tools/bench/ms_time_to_error.sh sphere 1024
#
# MS_RENDER adds `[render]` keys to the fast path's renders (the cache's settings); LAYER
# compares one layer (`single`, `multiple`) instead of the combined image.
# No ground truth is rendered: each estimator's noise comes from two seeds (the RMSE between
# them over sqrt 2), and the noise of a Monte Carlo estimate falls as 1 / sqrt(time), so the
# reference's time to E is `t (noise / E)^2`. The cache's error includes its bias: its squared
# RMSE against the reference, less the reference's and its own squared noise, is the bias;
# its time to E is the bake plus the render time at which noise^2 + bias^2 = E^2 (never, where
# the bias alone exceeds E). Relative RMSE is `sqrt(sum (a - b)^2 / sum b^2)` (translucent
# compare), on the combined image. Wall times on all cores; light caches on (the default).
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
which=${1:-sphere}
ref_spp=${2:-256}
bin=$(realpath "${3:-$root/target/release/translucent}")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export TRANSLUCENT_CACHE_DIR="$work/cache"
case "$which" in
sphere)
    cat >"$work/scene.toml" <<'EOF'
[camera]
position = [0.0, 0.0, 4.0]
look_at = [0.0, 0.0, 0.0]
fov = 35
resolution = [64, 64]

[render]
seed = SEED
spp = 4

[[lights]]
type = "point"
position = [3.0, 3.0, 3.0]
intensity = [10.0, 10.0, 10.0]

[[lights]]
type = "point"
position = [-3.0, 1.0, -2.0]
intensity = [6.0, 6.0, 6.0]

[materials.m]
type = "translucent"
sigma_s = [3.6, 3.6, 3.6]
sigma_a = [0.4, 0.4, 0.4]
g = 0.3
eta = 1.3
roughness = 0.0
multiple_scattering = "cache"

[[objects]]
type = "sphere"
centre = [0.0, 0.0, 0.0]
radius = 1.0
material = "m"
EOF
    ;;
cloud)
    sed -e 's/^seed = 1/seed = SEED/' -e 's/resolution = \[240, 160\]/resolution = [120, 80]/' \
        -e "s#path = \"cloud.vdb\"#path = \"$root/volumes/cloud.vdb\"#g" \
        "$root/volumes/cloud_sky.toml" >"$work/scene.toml"
    ;;
*)
    echo "usage: $0 [sphere|cloud] [REFERENCE_SPP] [BINARY]" >&2
    exit 2
    ;;
esac
for s in 1 2; do
    sed "s/SEED/$s/" "$work/scene.toml" >"$work/s$s.toml"
    # The fast path's scenes: the same, with MS_RENDER's keys.
    awk -v extra="${MS_RENDER:-}" '
        { key = $1 }
        /^[a-z_]+ = / && index("\n" extra, "\n" key " = ") { next }
        { print }
        /^\[render\]$/ && extra != "" { print extra }' "$work/s$s.toml" >"$work/c$s.toml"
done
now() { date +%s.%N; }
# A render's wall time (seconds) of scene $1 into $2 with extra flags.
timed() {
    local t0
    t0=$(now)
    "$bin" render "$1" -o "$2" --no-png -q "${@:3}" 2>/dev/null
    echo "$(now) - $t0" | bc -l
}
rel() { "$bin" compare "$1" "$2" --layer "${LAYER:-}" | awk '/^relative rmse/ { print $3 / 100 }'; }
# The reference, two seeds.
tr1=$(timed "$work/s1.toml" "$work/r1.exr" --integrator reference --spp "$ref_spp")
tr2=$(timed "$work/s2.toml" "$work/r2.exr" --integrator reference --spp "$ref_spp")
tr=$(echo "($tr1 + $tr2) / 2" | bc -l)
nr=$(echo "$(rel "$work/r1.exr" "$work/r2.exr") / sqrt(2)" | bc -l)
# The fast path: the first render bakes the caches (timed apart), then two seeds.
tb=$("$bin" bake "$work/c1.toml" -q >/dev/null 2>&1; t0=$(now); "$bin" bake "$work/c1.toml" -q >/dev/null; echo "$(now) - $t0" | bc -l)
tf1=$(timed "$work/c1.toml" "$work/f1.exr")
tf2=$(timed "$work/c2.toml" "$work/f2.exr")
tf=$(echo "($tf1 + $tf2) / 2" | bc -l)
nf=$(echo "$(rel "$work/f1.exr" "$work/f2.exr") / sqrt(2)" | bc -l)
e_fr=$(rel "$work/f1.exr" "$work/r1.exr")
bias2=$(echo "$e_fr^2 - $nr^2 - $nf^2" | bc -l)
if [ "$(echo "$bias2 < 0" | bc -l)" = 1 ]; then bias2=0; fi
bias=$(echo "sqrt($bias2)" | bc -l)
printf 'scene %s, reference %d spp: %.2f s, noise %.2f %%\n' "$which" "$ref_spp" "$tr" "$(echo "100 * $nr" | bc -l)"
printf 'fast + cache [%s]: bake %.2f s, render %.2f s, noise %.2f %%, bias %.2f %% (its RMSE vs the reference %.2f %%)\n' \
    "${MS_RENDER:-defaults}" "$tb" "$tf" "$(echo "100 * $nf" | bc -l)" "$(echo "100 * $bias" | bc -l)" "$(echo "100 * $e_fr" | bc -l)"
for e in 0.05 0.02; do
    t_ref=$(echo "$tr * ($nr / $e)^2" | bc -l)
    if [ "$(echo "$bias >= $e" | bc -l)" = 1 ]; then
        printf 'to %s %%: reference %.2f s, fast + cache never (bias %.2f %%)\n' "$(echo "100 * $e" | bc -l | sed 's/\.0*$//')" "$t_ref" "$(echo "100 * $bias" | bc -l)"
        continue
    fi
    # The render's noise at time t is nf sqrt(tf / t); its share of the budget is e^2 - bias^2.
    t_render=$(echo "$tf * $nf^2 / ($e^2 - $bias2)" | bc -l)
    t_fast=$(echo "$tb + $t_render" | bc -l)
    printf 'to %s %%: reference %.2f s, fast + cache %.2f s (bake %.2f + render %.3f; per frame after the first: %.3f s): %.1fx, %.0fx per frame; the bake pays for itself after %.2f frame(s)\n' \
        "$(echo "100 * $e" | bc -l | sed 's/\.0*$//')" "$t_ref" "$t_fast" "$tb" "$t_render" "$t_render" \
        "$(echo "$t_ref / $t_fast" | bc -l)" "$(echo "$t_ref / $t_render" | bc -l)" "$(echo "$tb / ($t_ref - $t_render)" | bc -l)"
done
