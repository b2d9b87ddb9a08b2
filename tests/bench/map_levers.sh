#!/usr/bin/env bash
# Issue 12's map-size levers that exist as vloc-map build flags (kd-trees,
# descriptor dimension, feature count), as a markdown table: KB per database
# image and its main sections (vloc-map inspect --json), recall within
# (0.25 m, 2 deg) and the median position error (vloc-eval), and vloc-localize's
# median time per query. One map per dataset and setting, built into WORK_DIR.
#   tests/bench/map_levers.sh BUILD_DIR WORK_DIR [DATASETS_DIR]
# Environment: DATASETS (the four shared ones), EXTRA (more kapture folders with
# mapping/ and query/, e.g. a vloc-sim mall; built with --gravity 0,1,0),
# CONFIGS ("name|flags;..." to replace the default settings).
set -euo pipefail
build=$1 work=$2
datasets=${3:-$(cd "$(dirname "$0")/../.." && pwd)/../shared/datasets}
bin=$build/bin
py=/usr/bin/python3
[ -x "$py" ] || py=python3
read -r -a names <<< "${DATASETS:-virtual-gallery strecha-entry-P10 strecha-castle-P19 fox}"
IFS=';' read -r -a configs <<< "${CONFIGS:-default|;trees2|--trees 2;trees1|--trees 1;dim16|--descriptor-dim 16;dim16trees2|--descriptor-dim 16 --trees 2;feat1000|--max-features 1000}"
# The datasets' down directions, as tests/data/build_test_maps.sh builds them
# (fox has none); EXTRA folders are vloc-sim malls, y down.
# shellcheck disable=SC2054  # the commas are inside the values
declare -A gravity=([virtual-gallery]=0,1,0 [strecha-entry-P10]=0,0,1 [strecha-castle-P19]=0,0,1)
dirs=() downs=()  # each folder and its --gravity ("" for none)
for d in "${names[@]}"; do
  if [ -d "$datasets/$d/mapping" ]; then dirs+=("$datasets/$d"); downs+=("${gravity[$d]:-}");
  else echo "skip $d: absent" >&2; fi
done
for e in ${EXTRA:-}; do dirs+=("$e"); downs+=("0,1,0"); done
mkdir -p "$work"
echo "| dataset | setting | KB/image | descriptors | index | keypoint blocks | recall | median | ms/query |"
echo "|---|---|---|---|---|---|---|---|---|"
for i in "${!dirs[@]}"; do
  dir=${dirs[$i]}
  d=$(basename "$dir")
  g=()
  [ -n "${downs[$i]}" ] && g=(--gravity "${downs[$i]}")
  for c in "${configs[@]}"; do
    name=${c%%|*} flags=${c#*|}
    m=$work/$d-$name.vloc
    echo "== $d $name: build" >&2
    # shellcheck disable=SC2086  # the flags are words
    "$bin/vloc-map" build --kapture "$dir/mapping" --out "$m" "${g[@]}" $flags --quiet \
      > "$work/$d-$name.build.txt"
    "$bin/vloc-map" inspect --json "$m" > "$work/$d-$name.json"
    ms=$("$bin/vloc-localize" --map "$m" --kapture "$dir/query" --out "$work/$d-$name.poses.txt" 2>&1 |
         sed -n 's/.*median \([0-9.]*\) ms per query.*/\1/p')
    "$bin/vloc-eval" --gt "$dir/query" --est "$work/$d-$name.poses.txt" --json > "$work/$d-$name.eval.json"
    "$py" - "$work/$d-$name.json" "$work/$d-$name.eval.json" "$d" "$name" "$ms" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
e = json.load(open(sys.argv[2]))
n, s = j["images"], j["sections"]
kb = lambda *keys: sum(s.get(k, 0) for k in keys) / 1024 / n
print(f"| {sys.argv[3]} ({e['n']}) | {sys.argv[4]} | {j['bytes_per_image'] / 1024:.1f} | "
      f"{kb('descriptors'):.1f} | {kb('index_nodes', 'index_permutation'):.1f} | "
      f"{kb('keypoint_blocks'):.1f} | {e['0.25m,2deg']:.3f} | {1000 * e['median_m']:.1f} mm | {sys.argv[5]} |")
PY
  done
done
