#!/usr/bin/env bash
# Issue 10's sweep of the query's working size and feature count on the shared
# datasets, as a markdown table for the README: recall, median error (and its
# ratio to COLMAP's), median pose inliers, the median time of each stage, and the
# median end-to-end time over OpenCV's SIFT alone at 640 px measured in the same
# run (the criterion is at most 0.6). Builds the maps it needs first.
#   tests/bench/sweep.sh BUILD_DIR WORK_DIR [DATASETS_DIR]
# Environment: SIZES (512,640,800,1024), FEATURES (1000,1500,2000), REPEATS (3),
# SIFT (vloc; opencv for the before table), FINE (1: queries with the fine
# octave, --fine-octave), DATASETS (the four), THREADS (2).
set -euo pipefail
build=$1 work=$2
datasets=${3:-$(cd "$(dirname "$0")/../.." && pwd)/../shared/datasets}
bin=$build/bin
here=$(cd "$(dirname "$0")" && pwd)
sift=${SIFT:-vloc}
fine=() tag=$sift
if [ "${FINE:-0}" = 1 ]; then fine=(--fine-octave); tag=$sift.fine; fi
names=(${DATASETS:-fox strecha-castle-P19 strecha-entry-P10 virtual-gallery})
mkdir -p "$work"
out=()
for d in "${names[@]}"; do
  [ -d "$datasets/$d" ] || { echo "skip $d: $datasets/$d is absent" >&2; continue; }
  echo "== $d: map ($sift SIFT)" >&2
  map=$("$here/build_bench_maps.sh" "$build" "$work" "$datasets" "$sift" "$d")
  echo "== $d: sweep" >&2
  "$bin/bench_localize" --map "$map" --kapture "$datasets/$d" --sift "$sift" \
      --sizes "${SIZES:-512,640,800,1024}" --features "${FEATURES:-1000,1500,2000}" \
      --repeats "${REPEATS:-3}" "${fine[@]}" --json > "$work/$d.sweep.$tag.json"
  out+=("$work/$d.sweep.$tag.json")
done
echo
echo "Sweep, $sift SIFT${fine:+ with the fine octave}, one thread, median over queries x ${REPEATS:-3} repeats; OCV640 = OpenCV SIFT alone at 640 px on the same queries, same run"
echo
echo "| dataset | size | features | recall (0.25 m, 2 deg) | (0.5 m, 5 deg) | median error | vs COLMAP | inliers | extract ms | search ms | vote ms | verify ms | pose ms | total ms | OCV640 ms | total / OCV640 | total / OCV640, CPU time | page faults / query |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
jq -r '
  def fixed(n): (if n == 1 then 10 elif n == 2 then 100 else 1 end) as $m | (. * $m | round) as $x
    | if n == 0 then ($x | tostring)
      else "\($x / $m | floor).\(($x % $m) | tostring | if length < n then ("0" * (n - length)) + . else . end)" end;
  def pct: . * 100 | fixed(0) + "%";
  def err: if . >= 1e8 then "n/a" elif . < 1 then (. * 1000 | fixed(1)) + " mm" else (. | fixed(2)) + " m" end;
  "| \(.dataset) | \(.size) | \(.features) | \(.["recall_0.25m_2deg"] | pct) | \(.["recall_0.5m_5deg"] | pct) | \(.median_m | err) | \(if .colmap_median_m then (.median_m / .colmap_median_m | fixed(2)) + "x" else "-" end) | \(.median_inliers | fixed(0)) | \(.extract_ms | fixed(1)) | \(.search_ms | fixed(1)) | \(.vote_ms | fixed(1)) | \(.verify_ms | fixed(1)) | \(.pose_ms | fixed(1)) | \(.total_ms | fixed(1)) | \(.opencv_sift_640_ms | fixed(1)) | \(.total_over_opencv_sift_640 | fixed(2)) | \(.total_over_opencv_sift_640_cpu | fixed(2)) | \(.minor_faults | fixed(0)) |"' "${out[@]}"
echo
echo "fox has no metric scale (COLMAP units), and no COLMAP figure. Wall times on a shared machine are inflated by other load; the CPU-time ratio is the check. Page faults: glibc handing the SIFT pyramid back between queries (bench_localize.cc)."
