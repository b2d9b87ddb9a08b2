#!/usr/bin/env bash
# A mall whose chain store repeats its whole front at 4 places (vloc-sim
# --look-alike 4; every other query faces one of them), end to end, scored by
# look_alike_report.py against the ground truth: wrong-place answers (more
# than 5 m off) with confidence >= 0.5, and the share within (0.25 m, 2 deg).
# The bars were set from measurement (seed 1, issue 13 part 3) and must not
# be loosened to pass: before the verification against look-alikes, 2
# confident wrong-place answers and 22/40 within; with it, 1 and 27/40. The
# issue's goal, no confident wrong place and 95% within, is not reached yet.
# Usage: sim_look_alike.sh BIN_DIR WORK_DIR
set -euo pipefail
bin=$1 work=$2
here=$(dirname "$0")
rm -rf "$work"
mkdir -p "$work"
"$bin/vloc-sim" --out "$work/mall" --mapping-images 300 --queries 40 --no-depth --look-alike 4 \
  --threads 0 --quiet > /dev/null
"$bin/vloc-map" build --kapture "$work/mall/mapping" --out "$work/mall.vloc" --gravity 0,1,0 \
  --quiet > /dev/null
"$bin/vloc-localize" --map "$work/mall.vloc" --kapture "$work/mall/query" --out "$work/poses.txt" \
  --jsonl "$work/details.jsonl" --quiet
python3 "$here/look_alike_report.py" "$work/mall/query" "$work/poses.txt" "$work/details.jsonl" \
  --max-wrong-confident 1 --min-recall 0.65
