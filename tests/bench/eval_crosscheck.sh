#!/usr/bin/env bash
# Three scorers on the same poses: bench_localize's own figures, vloc-eval and
# the independent ../shared/tools/eval_poses.py. Localises DATASET's queries once
# (SIZE, FEATURES), writes the poses, scores them with each and prints the figures
# side by side; exits 1 if they disagree by more than 1e-4 (m, deg, share).
#   tests/bench/eval_crosscheck.sh BUILD_DIR WORK_DIR DATASET [DATASETS_DIR]
set -euo pipefail
build=$1 work=$2 d=$3
datasets=${4:-$(cd "$(dirname "$0")/../.." && pwd)/../shared/datasets}
bin=$build/bin
here=$(cd "$(dirname "$0")" && pwd)
sift=${SIFT:-vloc} size=${SIZE:-640} features=${FEATURES:-1500}
tools=${SHARED_TOOLS:-$datasets/../tools}
mkdir -p "$work/eval-$d"
map=$("$here/build_bench_maps.sh" "$build" "$work" "$datasets" "$sift" "$d")
"$bin/bench_localize" --map "$map" --kapture "$datasets/$d" --sift "$sift" --sizes "$size" \
    --features "$features" --repeats 1 --poses-dir "$work/eval-$d" --json > "$work/eval-$d/bench.json"
poses=$work/eval-$d/poses_${size}_${features}.txt
"$bin/vloc-eval" --gt "$datasets/$d/query" --est "$poses" --json > "$work/eval-$d/vloc-eval.json"
/usr/bin/python3 "$tools/eval_poses.py" "$datasets/$d/query" "$datasets/$d/query" "$poses" --json \
    > "$work/eval-$d/eval_poses.json"
jq -rn --slurpfile b "$work/eval-$d/bench.json" --slurpfile v "$work/eval-$d/vloc-eval.json" \
    --slurpfile p "$work/eval-$d/eval_poses.json" --arg d "$d" '
  $b[0] as $b | $v[0] as $v | $p[0] as $p |
  [["(0.25m, 2deg)", $b["recall_0.25m_2deg"], $v["0.25m,2deg"], $p["0.25m,2deg"]],
   ["(0.5m, 5deg)", $b["recall_0.5m_5deg"], $v["0.5m,5deg"], $p["0.5m,5deg"]],
   ["(5m, 10deg)", $b["recall_5m_10deg"], $v["5m,10deg"], $p["5m,10deg"]],
   ["median m", $b.median_m, $v.median_m, $p.median_m],
   ["median deg", $b.median_deg, $v.median_deg, $p.median_deg]] as $rows |
  "\($d): \($b.queries) queries, \($b.sift) SIFT, \($b.size) px, \($b.features) features",
  "| figure | bench_localize | vloc-eval | eval_poses.py |", "|---|---|---|---|",
  ($rows[] | "| \(.[0]) | \(.[1]) | \(.[2]) | \(.[3]) |"),
  (if all($rows[]; (.[1] - .[2] | fabs) <= 1e-4 and (.[1] - .[3] | fabs) <= 1e-4)
   then "agree (to 1e-4)" else "DISAGREE\n" | halt_error(1) end)'
