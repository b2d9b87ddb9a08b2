#!/usr/bin/env bash
# ctest fixture: builds the maps of the shared datasets that the data tests use,
# with vloc-map (so the CLI is exercised too). Skips (exit 77) when the datasets
# are absent. Usage: build_test_maps.sh BIN_DIR DATASETS_DIR OUT_DIR
set -euo pipefail
bin=$1 datasets=$2 out=$3
if [ ! -d "$datasets" ]; then
  echo "SKIP: $datasets is absent; the real-data tests skip"
  exit 77
fi
mkdir -p "$out"
# Gravity in each world frame, as the datasets' README gives it.
declare -A gravity=([virtual-gallery]=0,1,0 [strecha-entry-P10]=0,0,1 [strecha-castle-P19]=0,0,1)
for d in virtual-gallery strecha-entry-P10 strecha-castle-P19 fox; do
  [ -d "$datasets/$d/mapping" ] || { echo "SKIP: $d absent"; continue; }
  args=(build --kapture "$datasets/$d/mapping" --out "$out/$d.vloc" --quiet)
  [ -n "${gravity[$d]:-}" ] && args+=(--gravity "${gravity[$d]}")
  echo "== $d"
  "$bin/vloc-map" "${args[@]}"
done
