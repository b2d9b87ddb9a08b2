#!/usr/bin/env bash
# Builds the libFuzzer target with clang (ASan + UBSan) in build-fuzz/ and runs it
# for SECONDS (default 30) on map opening, from a seed corpus of small valid
# maps. Exits non-zero if the fuzzer finds a crash. Usage: scripts/fuzz.sh [SECONDS]
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-30}
dir=${VLOC_FUZZ_BUILD_DIR:-build-fuzz}
CC=clang CXX=clang++ cmake -S . -B "$dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DVLOC_BUILD_FUZZERS=ON -DVLOC_BUILD_TESTS=OFF -DVLOC_BUILD_TOOLS=OFF \
  -DVLOC_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build "$dir" --target fuzz_map_open make_seed_map -j "${VLOC_JOBS:-$(nproc)}" >/dev/null
corpus=$dir/corpus
mkdir -p "$corpus"
"$dir/bin/make_seed_map" "$corpus"
echo "fuzz: fuzz_map_open for ${seconds}s"
"$dir/bin/fuzz_map_open" "$corpus" -max_total_time="$seconds" -max_len=65536 \
  -print_final_stats=1 -artifact_prefix="$dir/" 2>"$dir/fuzz.log" || {
  tail -40 "$dir/fuzz.log"
  echo "fuzz: fuzz_map_open FAILED; the crashing input is in $dir/"
  exit 1
}
grep -E "stat::number_of_executed_units|stat::peak_rss_mb" "$dir/fuzz.log" | sed 's/^/fuzz: /'
echo "fuzz: no crash"
