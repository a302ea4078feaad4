#!/usr/bin/env bash
# The cost of alpha and the AOVs: interleaved renders of SCENE by an OLD binary, a NEW one
# (default output: beauty, layers, alpha) and NEW with --aov all, RUNS times each, after one
# warm-up render of each binary (caches baked). Prints each variant's render times (the
# "rendered ... in X s" of the summary, without loading and preparing), sorted.
#
#   tools/bench/aov_timing.sh OLD_BINARY NEW_BINARY SCENE SIZE RUNS
set -u
old=$1; new=$2; scene=$3; size=$4; runs=$5
w=$(mktemp -d)
for bin in $old $new; do TRANSLUCENT_CACHE_DIR=$w/c "$bin" render "$scene" --size $size -j 2 -o $w/warm.exr --no-png -q >/dev/null 2>&1; done
for i in $(seq $runs); do
  for v in old new new-aov; do
    case $v in old) b=$old; a=();; new) b=$new; a=();; new-aov) b=$new; a=(--aov all);; esac
    t=$(TRANSLUCENT_CACHE_DIR=$w/c "$b" render "$scene" --size $size -j 2 -o $w/$v.exr --no-png -q "${a[@]}" 2>&1 | sed -n 's/.* in \([0-9.]*\) s.*/\1/p')
    echo "$v $t"
  done
done | sort | awk '{a[$1]=a[$1]" "$2} END {for (k in a) print k":"a[k]}'
rm -rf $w
