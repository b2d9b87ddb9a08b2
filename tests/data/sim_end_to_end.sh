#!/usr/bin/env bash
# End to end on a generated mall: vloc-sim -> vloc-map build -> vloc-localize
# -> vloc-eval. The bar was set from measurement and must not be loosened to
# pass: seeds 1 and 2 of the default mall localised 12/12 and 24/24 queries
# within (0.25 m, 2 deg); the bar, 90% within (0.25 m, 2 deg) and a median
# position error under 5 cm, allows one miss in twelve.
# With GOLDEN, the poses must also equal that file's (see poses_unchanged.sh).
# Usage: sim_end_to_end.sh BIN_DIR WORK_DIR [GOLDEN_POSES]
set -euo pipefail
bin=$1 work=$2 golden=${3:-}
rm -rf "$work"
mkdir -p "$work"
"$bin/vloc-sim" --out "$work/mall" --seed 3 --quiet > /dev/null
# --no-calibrate: the golden poses pin the pose pipeline, and which queries an
# uncalibrated map calls localised. vloc-map calibrates by default; on this
# mall the calibrated confidence turns one right answer (phone/000007.jpg)
# into "not localised" (11 of 12 within the bar), which would hide a change in
# the poses behind a change in the decisions. cli_errors.sh and
# poses_unchanged.sh (the shared datasets' maps are calibrated) cover that path.
"$bin/vloc-map" build --kapture "$work/mall/mapping" --out "$work/mall.vloc" --gravity 0,1,0 \
  --no-calibrate --quiet > /dev/null
"$bin/vloc-localize" --map "$work/mall.vloc" --kapture "$work/mall/query" --out "$work/poses.txt" --quiet
json=$("$bin/vloc-eval" --gt "$work/mall/query" --est "$work/poses.txt" --json)
echo "$json"
recall=$(echo "$json" | python3 -c 'import json,sys; print(json.load(sys.stdin)["0.25m,2deg"])')
median=$(echo "$json" | python3 -c 'import json,sys; m=json.load(sys.stdin)["median_m"]; print("" if m is None else m)')
awk -v r="$recall" -v m="$median" 'BEGIN { exit !(r >= 0.9 && m != "" && m < 0.05) }' || {
  echo "FAIL: recall $recall at (0.25 m, 2 deg) or median $median m misses the bar (0.9, 0.05 m)"
  exit 1
}
echo "ok: recall $recall, median $median m"
if [ -n "$golden" ]; then
  python3 "$(dirname "$0")/compare_poses.py" "$golden" "$work/poses.txt" 1e-6
fi
