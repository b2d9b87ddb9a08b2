#!/usr/bin/env bash
# vloc-sim's 30 fps query sequence (issue 11, section 3) on a small mall:
# 90 frames at 640x360 (one kidnap, one dark and two blurred frames), checked
# against its own ground truth by sim_sequence_check.py (file lengths,
# timestamps, the kidnap's jump, continuity, VIO relative motion,
# accelerometer), and the mapping and query splits byte-identical to a run
# without the sequence options.
# Usage: sim_sequence.sh BIN_DIR WORK_DIR
set -euo pipefail
bin=$1 work=$2
here=$(cd "$(dirname "$0")" && pwd)
rm -rf "$work"
mkdir -p "$work"
common=(--seed 5 --mapping-images 60 --queries 2 --no-depth --quiet --threads 2)
"$bin/vloc-sim" --out "$work/seq" "${common[@]}" --sequence-frames 90 --sequence-size 640x360 \
  > "$work/summary.txt"
grep '^  sequence' "$work/summary.txt"
"$bin/vloc-sim" --out "$work/plain" "${common[@]}" > /dev/null
hashes() { (cd "$1" && find mapping query -type f -print0 | sort -z | xargs -0 sha256sum); }
if ! diff <(hashes "$work/seq") <(hashes "$work/plain") > "$work/split_diff.txt"; then
  echo "FAIL: mapping/ or query/ changed with --sequence-frames:"
  head "$work/split_diff.txt"
  exit 1
fi
test ! -e "$work/plain/query_seq" || { echo "FAIL: query_seq/ written without --sequence-frames"; exit 1; }
python3 "$here/sim_sequence_check.py" "$work/seq/query_seq" 90
