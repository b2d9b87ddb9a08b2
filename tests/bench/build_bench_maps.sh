#!/usr/bin/env bash
# Builds (or reuses) the maps the benchmark scripts localise against: one per
# shared dataset and SIFT implementation, as WORK/maps/DATASET.SIFT.vloc, with
# vloc-map's defaults and each dataset's gravity (as tests/data/build_test_maps.sh).
# A map newer than the vloc-map binary is reused, so a rebuilt extractor (a new
# vloc-map) rebuilds the maps. Prints each map's path on stdout.
#   tests/bench/build_bench_maps.sh BUILD_DIR WORK_DIR DATASETS_DIR SIFT DATASET [DATASET ...]
set -euo pipefail
bin=$1/bin work=$2 datasets=$3 sift=$4
shift 4
declare -A gravity=([virtual-gallery]=0,1,0 [strecha-entry-P10]=0,0,1 [strecha-castle-P19]=0,0,1)
mkdir -p "$work/maps"
for d in "$@"; do
  out=$work/maps/$d.$sift.vloc
  if [ ! -f "$out" ] || [ "$bin/vloc-map" -nt "$out" ]; then
    args=(build --kapture "$datasets/$d/mapping" --out "$out" --sift "$sift" --threads "${THREADS:-2}" --quiet)
    [ -n "${gravity[$d]:-}" ] && args+=(--gravity "${gravity[$d]}")
    "$bin/vloc-map" "${args[@]}" > "$work/maps/$d.$sift.build.txt"
  fi
  echo "$out"
done
