#!/usr/bin/env bash
# A mall mapped from panoramas (issue 13, part 1), end to end: vloc-sim
# --panoramas -> vloc-map build (each EQUIRECTANGULAR panorama cut into 36
# views) -> vloc-localize of the same phone queries as the perspective-mapped
# mall -> vloc-eval. The bar is the issue's: at least 95% of the queries within
# (0.25 m, 2 deg). Measured when it was set (seed 1, 200 mapping images' walk,
# 15 panoramas, 40 queries): 40/40, median 4.5 mm; the perspective-mapped mall
# of the same walk gave 37/40, median 10.8 mm.
# Usage: sim_panoramas.sh BIN_DIR WORK_DIR
set -euo pipefail
bin=$1 work=$2
rm -rf "$work"
mkdir -p "$work"
"$bin/vloc-sim" --out "$work/mall" --mapping-images 200 --queries 40 --no-depth --panoramas \
  --threads 0 --quiet
panoramas=$(grep -c ', tripod, ' "$work/mall/mapping/sensors/records_camera.txt")
"$bin/vloc-map" build --kapture "$work/mall/mapping" --out "$work/mall.vloc" --gravity 0,1,0 \
  --quiet > /dev/null
images=$("$bin/vloc-map" inspect "$work/mall.vloc" --json |
         python3 -c 'import json,sys; print(json.load(sys.stdin)["images"])')
if [ "$images" != $((36 * panoramas)) ]; then
  echo "FAIL: $panoramas panoramas gave $images database images, not 36 each"
  exit 1
fi
"$bin/vloc-localize" --map "$work/mall.vloc" --kapture "$work/mall/query" --out "$work/poses.txt" \
  --quiet
json=$("$bin/vloc-eval" --gt "$work/mall/query" --est "$work/poses.txt" --json)
echo "$json"
recall=$(echo "$json" | python3 -c 'import json,sys; print(json.load(sys.stdin)["0.25m,2deg"])')
awk -v r="$recall" 'BEGIN { exit !(r >= 0.95) }' || {
  echo "FAIL: $recall of the queries within (0.25 m, 2 deg) on the panorama map (the bar: 0.95)"
  exit 1
}
echo "ok: $panoramas panoramas, $images cutouts, recall $recall at (0.25 m, 2 deg)"
