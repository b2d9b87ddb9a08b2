#!/usr/bin/env bash
# Frames with little to hold on to (issue 10, section 3), end to end on the
# default mall of sim_end_to_end (seed 3): vloc-sim --hard-frames 40 (8 each
# of motion blur, dark and noisy, and 70-80% plain hoarding, floor covering or
# shutter) -> vloc-map build -> vloc-localize on query_hard/ with the default
# options -> hard_frames_report.py against the ground truth.
#
# Two bars, from measurement; they must not be loosened to pass:
#   - no localised pose more than 1 m off (issue 10). The code before adaptive
#     extraction and the vanishing-point check gave one (15/40 within
#     (0.25 m, 2 deg)).
#   - at least 70% within (0.25 m, 2 deg): the code of this test gave 23/40
#     (57.5%) when it was written (bar 55%), 27/40 with candidate groups, and
#     30/40 (75%) with the oblique retry of refused queries, which it checks:
#     without the retry it gives 27/40, under the bar. Two frames may be lost
#     to noise, no more.
# Issue 10's goal, 95% within (0.25 m, 2 deg), is printed, met or not; it is
# not met (see the report line "goal 95%"), on this map or on the one built at
# a lower contrast threshold below.
# Usage: sim_hard_frames.sh BIN_DIR WORK_DIR
set -euo pipefail
bin=$1 work=$2
here=$(cd "$(dirname "$0")" && pwd)
rm -rf "$work"
mkdir -p "$work"
"$bin/vloc-sim" --out "$work/mall" --seed 3 --hard-frames 40 --quiet > /dev/null
# --no-calibrate: the bars were measured on an uncalibrated map. vloc-map now
# calibrates by default; calibrated on the mall's clean mapping images, the
# confidence calls many right answers "not localised": 10/40 within, under the
# 55% bar, and still 0 more than 1 m off (measured when the default changed,
# issue 14).
# Until calibration sees hard frames, this test pins the uncalibrated decisions.
"$bin/vloc-map" build --kapture "$work/mall/mapping" --out "$work/mall.vloc" --gravity 0,1,0 \
  --no-calibrate --quiet > /dev/null
"$bin/vloc-localize" --map "$work/mall.vloc" --kapture "$work/mall/query_hard" \
  --out "$work/poses.txt" --jsonl "$work/details.jsonl" --quiet
"$bin/map_coverage" --map "$work/mall.vloc" --kapture "$work/mall/query_hard" --json \
  > "$work/coverage.jsonl"
python3 "$here/hard_frames_report.py" "$work/mall/query_hard" "$work/poses.txt" \
  --jsonl "$work/details.jsonl" --coverage "$work/coverage.jsonl" --min-recall 0.70 --goal 0.95

# map_coverage (tests/bench) at the ground truth: a frame answered with 60
# inliers or more must hold 20 or more features whose nearest map descriptor is
# a map point there (its geometry is right), and the refused frames are
# mostly thin: 10 of 10 when written.
python3 - "$work/details.jsonl" "$work/coverage.jsonl" <<'PY'
import json, sys
det = {j["image"]: j for j in map(json.loads, open(sys.argv[1]))}
cov = {j["image"]: j for j in map(json.loads, open(sys.argv[2]))}
assert set(det) == set(cov), "map_coverage did not cover every frame"
strong = [n for n, j in det.items() if j["status"] == "ok" and j["inliers"] >= 60]
bad = [n for n in strong if cov[n]["thin"]]
refused = [n for n, j in det.items() if j["status"] != "ok"]
thin = [n for n in refused if cov[n]["thin"]]
print("map_coverage: %d of %d refused frames thin; %d strong answers, %d of them thin"
      % (len(thin), len(refused), len(strong), len(bad)))
if bad or not strong or len(thin) * 10 < len(refused) * 8:
    print("FAIL: map_coverage disagrees with the localizer:", bad[:5])
    sys.exit(1)
PY

# The same frames on a map built at SIFT contrast threshold 0.005 (vloc-map
# build --contrast-threshold, README "Maps of plain surfaces"): more 3D points
# on the plain surfaces these frames mostly see. It gave 34/40 when written
# (30 on the default map), so the bar is 80%: two frames of noise, no more,
# and still none more than 1 m off.
"$bin/vloc-map" build --kapture "$work/mall/mapping" --out "$work/mall_faint.vloc" --gravity 0,1,0 \
  --no-calibrate --contrast-threshold 0.005 --quiet > "$work/build_faint.txt"
grep -q "contrast threshold 0.005" "$work/build_faint.txt" || {
  echo "FAIL: vloc-map build did not report its contrast threshold:"; cat "$work/build_faint.txt"; exit 1; }
"$bin/vloc-localize" --map "$work/mall_faint.vloc" --kapture "$work/mall/query_hard" \
  --out "$work/poses_faint.txt" --jsonl "$work/details_faint.jsonl" --quiet
"$bin/map_coverage" --map "$work/mall_faint.vloc" --kapture "$work/mall/query_hard" --json \
  > "$work/coverage_faint.jsonl"
python3 "$here/hard_frames_report.py" "$work/mall/query_hard" "$work/poses_faint.txt" \
  --jsonl "$work/details_faint.jsonl" --coverage "$work/coverage_faint.jsonl" \
  --min-recall 0.80 --goal 0.95

# The same frames through a localizer on two maps, another mall first: the set
# retries refused frames as one map's localizer does (extracting the oblique
# view once for both), so its poses are the mall's alone, byte for byte, every
# localised one from map 1, and the same frames are retried. Before the set
# retried, it gave 27/40 here.
"$bin/vloc-sim" --out "$work/other" --seed 5 --mapping-images 30 --queries 0 --quiet > /dev/null
"$bin/vloc-map" build --kapture "$work/other/mapping" --out "$work/other.vloc" --gravity 0,1,0 \
  --no-calibrate --quiet > /dev/null
"$bin/vloc-localize" --map "$work/other.vloc" --map "$work/mall.vloc" \
  --kapture "$work/mall/query_hard" --out "$work/poses_set.txt" \
  --jsonl "$work/details_set.jsonl" --quiet
if ! cmp -s "$work/poses.txt" "$work/poses_set.txt"; then
  echo "FAIL: the two-map set's poses differ from the mall's alone:"
  diff "$work/poses.txt" "$work/poses_set.txt" | head -20
  exit 1
fi
python3 - "$work/details.jsonl" "$work/details_set.jsonl" <<'PY'
import json, sys
alone = {j["image"]: j for j in map(json.loads, open(sys.argv[1]))}
in_set = {j["image"]: j for j in map(json.loads, open(sys.argv[2]))}
bad = [n for n in alone if alone[n]["retried"] != in_set[n]["retried"]]
bad += [n for n, j in in_set.items() if j["status"] == "ok" and j["map"]["index"] != 1]
retried = sum(j["retried"] for j in in_set.values())
if bad or retried == 0:
    print("FAIL: the two-map set retried or answered differently:", bad[:10], "retried", retried)
    sys.exit(1)
print("ok: the two-map set gives the mall's poses; %d frames retried in both" % retried)
PY
