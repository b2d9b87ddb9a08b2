#!/usr/bin/env bash
# Issue 10's quality comparison of vloc's SIFT with OpenCV's, at the same working
# size, against the ground truth of the shared datasets. Prints one markdown table:
#   - repeatability and matching score (bench_sift: ground-truth poses, depth
#     from a reference triangulation; see bench_sift.cc's header);
#   - inliers per query: a map built with each SIFT (vloc-map build --sift), its
#     queries localised with the same SIFT (bench_localize --sift), mean pose
#     inliers over the queries;
# and each vloc/opencv ratio, against the target "within 5% of OpenCV's or better".
#   tests/bench/quality.sh BUILD_DIR WORK_DIR [DATASETS_DIR]
# Environment: SIZE (640), FEATURES (1500), DATASETS (the four), MAX_IMAGES
# (bench_sift's image cap per dataset, 24), THREADS (map building, 2).
set -euo pipefail
build=$1 work=$2
datasets=${3:-$(cd "$(dirname "$0")/../.." && pwd)/../shared/datasets}
bin=$build/bin
here=$(cd "$(dirname "$0")" && pwd)
size=${SIZE:-640} features=${FEATURES:-1500}
names=(${DATASETS:-fox strecha-castle-P19 strecha-entry-P10 virtual-gallery})
mkdir -p "$work"
rows=()
for d in "${names[@]}"; do
  [ -d "$datasets/$d" ] || { echo "skip $d: $datasets/$d is absent" >&2; continue; }
  echo "== $d: bench_sift" >&2
  "$bin/bench_sift" --images "$datasets/$d" --sizes "$size" --features "$features" --repeats 1 \
      --max-images "${MAX_IMAGES:-24}" --reference-cache "$work/$d.reference.txt" --json > "$work/$d.sift.json"
  for s in opencv vloc; do
    echo "== $d: map and queries with $s SIFT" >&2
    map=$("$here/build_bench_maps.sh" "$build" "$work" "$datasets" "$s" "$d")
    "$bin/bench_localize" --map "$map" --kapture "$datasets/$d" --sizes "$size" --features "$features" \
        --sift "$s" --repeats 1 --json > "$work/$d.localize.$s.json"
  done
  rows+=("$(jq -rn --slurpfile q "$work/$d.sift.json" --slurpfile o "$work/$d.localize.opencv.json" \
      --slurpfile v "$work/$d.localize.vloc.json" --arg d "$d" '
    def fixed(n): (if n == 1 then 10 elif n == 2 then 100 else 1 end) as $m | (. * $m | round) as $x
      | if n == 0 then ($x | tostring)
        else "\($x / $m | floor).\(($x % $m) | tostring | if length < n then ("0" * (n - length)) + . else . end)" end;
    def pct: . * 100 | fixed(1) + "%";
    def r(a; b): if a > 0 then (b / a | fixed(2)) else "-" end;
    $q[0] as $s | $o[0] as $lo | $v[0] as $lv |
    "| \($d) | \($s.size) | \($s.opencv_keypoints | fixed(0)) / \($s.vloc_keypoints | fixed(0)) | \($s.pairs) | \($s.opencv_repeatability | pct) | \($s.vloc_repeatability | pct) | \(r($s.opencv_repeatability; $s.vloc_repeatability)) | \($s.opencv_matching_score | pct) | \($s.vloc_matching_score | pct) | \(r($s.opencv_matching_score; $s.vloc_matching_score)) | \($lo.mean_inliers | fixed(1)) | \($lv.mean_inliers | fixed(1)) | \(r($lo.mean_inliers; $lv.mean_inliers)) | \($lo["recall_0.25m_2deg"] | pct) / \($lv["recall_0.25m_2deg"] | pct) | \(if ($s.vloc_repeatability >= 0.95 * $s.opencv_repeatability and $s.vloc_matching_score >= 0.95 * $s.opencv_matching_score and $lv.mean_inliers >= 0.95 * $lo.mean_inliers) then "yes" else "**no**" end) |"')")
done
echo
echo "Quality at $size px, $features features: opencv = cv::SIFT, vloc = SiftImpl::kVloc; ratio = vloc / opencv"
echo
echo "| dataset | size | keypoints/image opencv / vloc | pairs | repeatability opencv | vloc | ratio | matching score opencv | vloc | ratio | inliers/query opencv | vloc | ratio | recall (0.25 m, 2 deg) opencv / vloc | all within 5% |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
for r in "${rows[@]}"; do echo "$r"; done
