#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (ASan + UBSan) in build-fuzz/ and runs
# each for SECONDS (default 30) from its corpus; prints executions per target
# and exits non-zero if any target finds a crash (the input is kept in
# build-fuzz/crashes/<target>/). Usage: scripts/fuzz.sh [SECONDS] [TARGET...]
# With no TARGET, every target named fuzz_* that the build defines is run, so
# a new target needs no change here.
# Corpus of target T: build-fuzz/corpus/T/, seeded from tests/fuzz/corpus/T/
# (committed seeds and every crash found so far) and from generated seeds:
# make_seed_map's maps for the map targets, the shared datasets' kapture
# files for fuzz_kapture and a COLMAP model made from them for fuzz_colmap_text.
# Environment: VLOC_FUZZ_BUILD_DIR, VLOC_JOBS, VLOC_CMAKE_ARGS,
# VLOC_FUZZ_ARGS (extra libFuzzer flags, e.g. -jobs=2 -workers=2).
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-30}
[ $# -gt 0 ] && shift
dir=${VLOC_FUZZ_BUILD_DIR:-build-fuzz}
datasets=${VLOC_DATASETS_DIR:-../shared/datasets}
CC=clang CXX=clang++ cmake -S . -B "$dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DVLOC_BUILD_FUZZERS=ON -DVLOC_BUILD_TESTS=OFF -DVLOC_BUILD_TOOLS=OFF \
  -DVLOC_BUILD_BENCHMARKS=OFF ${VLOC_CMAKE_ARGS:-} >/dev/null
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  mapfile -t targets < <(cmake --build "$dir" --target help | grep -oE '\bfuzz_[A-Za-z0-9_]+' | sort -u)
fi
[ ${#targets[@]} -gt 0 ] || { echo "fuzz: no fuzz_* targets defined" >&2; exit 1; }
cmake --build "$dir" --target "${targets[@]}" make_seed_map -j "${VLOC_JOBS:-$(nproc)}" >/dev/null

# Generated seeds, made once per build folder.
seeds=$dir/seeds
if [ ! -d "$seeds" ]; then
  mkdir -p "$seeds/maps" "$seeds/kapture" "$seeds/colmap"
  "$dir/bin/make_seed_map" "$seeds/maps"
  # kapture: sensors, rigs, trajectories, records, accelerometer, NUL between.
  for split in "$datasets"/*/mapping "$datasets"/*/query; do
    [ -d "$split/sensors" ] || continue
    name=$(basename "$(dirname "$split")")-$(basename "$split")
    first=1
    for f in sensors rigs trajectories records_camera records_accelerometer; do
      [ $first -eq 1 ] || printf '\0'
      first=0
      if [ -f "$split/sensors/$f.txt" ]; then head -c 16384 "$split/sensors/$f.txt"; fi
    done > "$seeds/kapture/$name"
    # COLMAP text: one PINHOLE camera and up to 8 posed images from the trajectories.
    if [ -f "$split/sensors/trajectories.txt" ]; then
      { echo "# Camera list"; echo "1 PINHOLE 640 480 500 500 320 240"; printf '\0'
        # One awk, no head: under pipefail a writer cut off by head exits 141.
        awk -F', *' '!/^#/ && NF >= 9 && n < 8 { n++; printf "%d %s %s %s %s %s %s %s 1 img%d.jpg\n\n", n, $3, $4, $5, $6, $7, $8, $9, n }' \
          "$split/sensors/trajectories.txt"
      } > "$seeds/colmap/$name"
    fi
  done
fi
# TUM and KITTI logs of the virtual gallery (tests/cli/kapture_to_trajectory.py):
# poses, image list, camera, NUL between. Made once, like the others.
if [ ! -d "$seeds/trajectory" ] && [ -d "$datasets/virtual-gallery/mapping" ]; then
  mkdir -p "$seeds/trajectory"
  log=$seeds/trajectory-log
  if python3 tests/cli/kapture_to_trajectory.py --kapture "$datasets/virtual-gallery/mapping" \
       --out "$log" --time-scale 1 > /dev/null; then
    { head -c 16384 "$log/trajectory.tum"; printf '\0'; cat "$log/rgb.txt"; printf '\0'; cat "$log/camera.txt"; } \
      > "$seeds/trajectory/vg-tum"
    { head -c 16384 "$log/poses.kitti"; printf '\0'; cat "$log/images.txt"; printf '\0'; cat "$log/camera.txt"; } \
      > "$seeds/trajectory/vg-kitti"
  fi
  rm -rf "$log"
fi
seed_dir() {  # TARGET: the generated seeds that suit it, if any
  case "$1" in
    fuzz_map_*) echo "$seeds/maps" ;;
    fuzz_kapture*) echo "$seeds/kapture" ;;
    fuzz_colmap_text*) echo "$seeds/colmap" ;;
    fuzz_trajectory*) echo "$seeds/trajectory" ;;
  esac
}

# UBSan's checks are recoverable in these builds (only printed): halting turns
# each report into a crash that libFuzzer keeps.
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:${UBSAN_OPTIONS:-}"
export ASAN_OPTIONS="detect_leaks=1:${ASAN_OPTIONS:-}"
status=0
for t in "${targets[@]}"; do
  corpus=$dir/corpus/$t crashes=$dir/crashes/$t
  mkdir -p "$corpus" "$crashes"
  [ -d "tests/fuzz/corpus/$t" ] && cp -n tests/fuzz/corpus/"$t"/* "$corpus"/ 2>/dev/null || true
  s=$(seed_dir "$t")
  [ -n "$s" ] && [ -d "$s" ] && cp -n "$s"/* "$corpus"/ 2>/dev/null || true
  log=$dir/$t.log
  start=$(date +%s)
  rc=0
  "$dir/bin/$t" "$corpus" -max_total_time="$seconds" -max_len=65536 -timeout=25 -rss_limit_mb=3072 \
    -print_final_stats=1 -artifact_prefix="$crashes/" ${VLOC_FUZZ_ARGS:-} >"$log" 2>&1 || rc=$?
  took=$(( $(date +%s) - start ))
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' | paste -sd+ | bc 2>/dev/null || echo "?")
  if [ $rc -ne 0 ]; then
    tail -60 "$log"
    echo "fuzz: $t FAILED after ${took}s (exit $rc); the input is in $crashes/"
    status=1
  else
    echo "fuzz: $t ok: $runs executions in ${took}s, corpus $(ls "$corpus" | wc -l) files"
  fi
done
[ $status -eq 0 ] && echo "fuzz: no crash"
exit $status
