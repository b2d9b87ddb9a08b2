#!/usr/bin/env bash
# SIGKILL at random moments: `vloc-map build`, `calibrate` and `update` are each
# killed at 20 moments drawn uniformly over (0, 1.1 x) their measured run time,
# on a small generated mall. After every kill the previous map at the output
# path must still verify; after the next complete run no NAME.tmp.* file may be
# left beside it (a killed writer's temporary file is removed by the next
# writer, util/atomic_file.h). The update replaces every image of the map by
# name with the same images, in place.
# Usage: kill_test.sh BIN_DIR [KILLS_PER_COMMAND]
set -u
bin=$1
kills=${2:-20}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fails=0
fail() { echo "FAIL $*"; fails=$((fails + 1)); }
RANDOM=14  # fixed seed: the same moments every run

"$bin/vloc-sim" --out "$tmp/mall" --mapping-images 8 --queries 0 --image-size 320x240 \
  --no-depth --seed 3 --quiet > /dev/null || { echo "FAIL vloc-sim"; exit 1; }
mkdir -p "$tmp/out"
map=$tmp/out/mall.vloc
build=("$bin/vloc-map" build --kapture "$tmp/mall/mapping" --out "$map" --gravity 0,1,0
       --threads 1 --quiet)
calibrate=("$bin/vloc-map" calibrate "$map" --kapture "$tmp/mall/mapping" --threads 1 --quiet)
update=("$bin/vloc-map" update "$map" --kapture "$tmp/mall/mapping" --threads 1 --quiet)

now_ms() { date +%s%3N; }
leftovers() { find "$tmp/out" -name 'mall.vloc.tmp.*' | wc -l; }

# run_kills NAME COMMAND...: the first, complete run gives the time to draw from.
run_kills() {
  local name=$1
  shift
  local t0 t1 dur_ms killed=0 finished=0 left_seen=0
  t0=$(now_ms)
  "$@" > /dev/null || { fail "$name: the first run failed"; return; }
  t1=$(now_ms)
  dur_ms=$((t1 - t0))
  "$bin/vloc-map" verify "$map" > /dev/null || { fail "$name: the first map does not verify"; return; }
  for ((i = 0; i < kills; ++i)); do
    local at_ms=$(((RANDOM * 32768 + RANDOM) % (dur_ms * 11 / 10 + 1)))
    "$@" > /dev/null 2>&1 &
    local pid=$!
    sleep "$(printf '%d.%03d' $((at_ms / 1000)) $((at_ms % 1000)))"
    kill -KILL "$pid" 2> /dev/null
    { wait "$pid"; } 2> /dev/null  # no "Killed" line from the shell
    local rc=$?
    if [ $rc -eq 137 ]; then killed=$((killed + 1)); else finished=$((finished + 1)); fi
    [ $rc -ne 137 ] && [ $rc -ne 0 ] && fail "$name: a run that was not killed exited $rc"
    if ! "$bin/vloc-map" verify "$map" > /dev/null 2>&1; then
      fail "$name: after a kill at ${at_ms} ms (exit $rc) the map does not verify"
    fi
    local l
    l=$(leftovers)
    [ "$l" -gt 0 ] && left_seen=$((left_seen + 1))
    [ "$l" -gt 1 ] && fail "$name: $l temporary files pile up (the next writer should remove them)"
  done
  "$@" > /dev/null || fail "$name: the run after the kills failed"
  "$bin/vloc-map" verify "$map" > /dev/null || fail "$name: the map after the kills does not verify"
  local left
  left=$(leftovers)
  [ "$left" -eq 0 ] || fail "$name: $left temporary files left after a complete run: $(ls "$tmp/out")"
  echo "$name: run ${dur_ms} ms; $kills kills: $killed killed mid-run, $finished had finished;" \
       "$left_seen kills left a temporary file (removed by the next run), $left left after the last run"
}

run_kills build "${build[@]}"
run_kills calibrate "${calibrate[@]}"
run_kills update "${update[@]}"
[ $fails -eq 0 ] && echo "kill test passed" || echo "kill test: $fails failures"
[ $fails -eq 0 ]
