#!/usr/bin/env bash
# bench_scale: builds and localises synthetic malls of growing size and prints
# one row per size: build time, file size, open time (cold, warm), the
# resident memory an open adds, peak resident memory while localising, median
# and p90 time per query (one thread), and recall at (0.25 m, 2 deg). Malls
# already rendered in WORK_DIR (mallN/) are reused.
#   [SIZE=640] tests/bench/bench_scale.sh BUILD_DIR WORK_DIR IMAGES [IMAGES ...]
# SIZE is the queries' working size (the README's table: 640; the library's
# default is 960).
set -euo pipefail
bin=$1/bin work=$2
shift 2
mkdir -p "$work"
rows=()
for n in "$@"; do
  d=$work/mall$n
  if [ ! -f "$d/query/sensors/records_camera.txt" ]; then
    "$bin/vloc-sim" --out "$d" --mapping-images "$n" --queries 24 --seed 7 --no-depth --quiet >/dev/null
  fi
  t0=$(date +%s.%N)
  "$bin/vloc-map" build --kapture "$d/mapping" --out "$d.vloc" --gravity 0,1,0 --quiet > "$d.build.txt"
  t1=$(date +%s.%N)
  build_s=$(echo "$t1 - $t0" | bc)
  mb=$(stat -c %s "$d.vloc" | awk '{printf "%.1f", $1/1e6}')
  read -r open open_rss < <("$bin/bench_map_open" "$d.vloc" --repeats 11 |
      awk 'NR==2 {printf "%s/%s %s\n", $3, $4, $7}')
  "$bin/bench_localize" --map "$d.vloc" --kapture "$d/query" --sizes "${SIZE:-640}" --repeats 1 --json > "$d.bench.json"
  read -r recall median p90 rss < <(jq -r '[(.["recall_0.25m_2deg"] * 100 | round | tostring) + "%",
      (.total_ms * 10 | round / 10), (.total_p90_ms * 10 | round / 10),
      (.peak_rss_kb / 1024 | round)] | @tsv' "$d.bench.json")
  rows+=("$(printf '%8s %10.1f %8s %16s %12s %9s %10s %10s %8s' "$n" "$build_s" "$mb" "$open" "$open_rss" "$rss" "$median" "$p90" "$recall")")
done
printf '%8s %10s %8s %16s %12s %9s %10s %10s %8s\n' images "build s" MB "open ms c/w" "open RSS KB" "RSS MB" "median ms" "p90 ms" recall
for r in "${rows[@]}"; do echo "$r"; done
