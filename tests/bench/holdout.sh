#!/usr/bin/env bash
# Accuracy of map-build settings on more queries than a dataset's query split
# holds: a K-fold hold-out of its mapping images. Fold j's map is built from
# the mapping images whose row is not j modulo K (tests/data/split_kapture.py
# --every K --offset j --invert) and localises those that are; the K folds'
# poses are pooled and scored by vloc-eval against the mapping ground truth, so
# every mapping image is a query once and every setting sees the same folds.
# Prints a markdown row per dataset and setting: queries, recall within
# (0.25 m, 2 deg), median position and rotation error, KB per image (mean of the
# folds' maps).
#   tests/bench/holdout.sh BUILD_DIR WORK_DIR [DATASETS_DIR]
# Environment: DATASETS (default: fox virtual-gallery strecha-castle-P19), K (5),
# CONFIGS ("name|flags;...", default "default|;borrowers|--borrowers").
set -euo pipefail
build=$1 work=$2
here=$(cd "$(dirname "$0")" && pwd)
datasets=${3:-$here/../../../shared/datasets}
bin=$build/bin
k=${K:-5}
py=/usr/bin/python3
[ -x "$py" ] || py=python3
read -r -a names <<< "${DATASETS:-fox virtual-gallery strecha-castle-P19}"
IFS=';' read -r -a configs <<< "${CONFIGS:-default|;borrowers|--borrowers}"
# shellcheck disable=SC2054  # the commas are inside the values
declare -A gravity=([virtual-gallery]=0,1,0 [strecha-entry-P10]=0,0,1 [strecha-castle-P19]=0,0,1)
mkdir -p "$work"
echo "| dataset | setting | queries | recall | median | KB/image |"
echo "|---|---|---|---|---|---|"
for d in "${names[@]}"; do
  src=$datasets/$d/mapping
  [ -d "$src" ] || { echo "skip $d: absent" >&2; continue; }
  g=()
  [ -n "${gravity[$d]:-}" ] && g=(--gravity "${gravity[$d]}")
  total=$(grep -cv -e '^#' -e '^[[:space:]]*$' "$src/sensors/records_camera.txt" || true)
  held=0
  for j in $(seq 0 $((k - 1))); do
    nm=$("$py" "$here/../data/split_kapture.py" "$src" "$work/$d-fold$j-map" --every "$k" --offset "$j" \
      --invert)
    nq=$("$py" "$here/../data/split_kapture.py" "$src" "$work/$d-fold$j-query" --every "$k" --offset "$j")
    [ $((nm + nq)) -eq "$total" ] || { echo "holdout: fold $j of $d splits $total images into $nm + $nq" >&2; exit 1; }
    held=$((held + nq))
  done
  [ "$held" -eq "$total" ] || { echo "holdout: the folds of $d hold out $held of $total images" >&2; exit 1; }
  for c in "${configs[@]}"; do
    name=${c%%|*} flags=${c#*|}
    pooled=$work/$d-$name.poses.txt
    : > "$pooled"
    kb=0
    for j in $(seq 0 $((k - 1))); do
      echo "== $d $name: fold $((j + 1)) of $k" >&2
      m=$work/$d-$name-fold$j.vloc
      # shellcheck disable=SC2086  # the flags are words
      "$bin/vloc-map" build --kapture "$work/$d-fold$j-map" --out "$m" "${g[@]}" $flags --quiet > /dev/null
      kb=$("$bin/vloc-map" inspect --json "$m" |
           "$py" -c "import json,sys; print($kb + json.load(sys.stdin)['bytes_per_image'] / 1024)")
      "$bin/vloc-localize" --map "$m" --kapture "$work/$d-fold$j-query" --out "$work/$d-$name-fold$j.txt" \
        --quiet
      cat "$work/$d-$name-fold$j.txt" >> "$pooled"
    done
    "$bin/vloc-eval" --gt "$src" --est "$pooled" --json > "$work/$d-$name.eval.json"
    "$py" - "$work/$d-$name.eval.json" "$d" "$name" "$kb" "$k" <<'PY'
import json, sys
e = json.load(open(sys.argv[1]))
print(f"| {sys.argv[2]} | {sys.argv[3]} | {e['n']} | {e['0.25m,2deg']:.3f} | "
      f"{1000 * e['median_m']:.2f} mm, {e['median_deg']:.3f} deg | {float(sys.argv[4]) / int(sys.argv[5]):.1f} |")
PY
  done
done
