#!/usr/bin/env bash
# The README's main command: on a fresh Debian machine, installs and builds
# (scripts/setup.sh), generates the default synthetic mall (vloc-sim), builds and
# calibrates its map from the mapping walk, localises the phone photos, and
# prints the accuracy table, the median time per query and the map's size.
# Pictures land in demo/: the top-down map with true and estimated query
# positions, and one match overlay.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
bin=${VLOC_BUILD_DIR:-build}/bin
out=${VLOC_DEMO_DIR:-demo}
seed=${VLOC_DEMO_SEED:-1}
mkdir -p "$out"
start=$(date +%s)

echo
echo "== 1/4 generating the synthetic mall (seed $seed)"
rm -rf "$out/mall"
"$bin/vloc-sim" --out "$out/mall" --seed "$seed" --quiet

echo
echo "== 2/4 building and calibrating the map from the mapping walk"
"$bin/vloc-map" build --kapture "$out/mall/mapping" --out "$out/mall.vloc" --gravity 0,1,0 \
  --calibrate --quiet | grep -vE "^  (retrieval|pose) weights"

echo
echo "== 3/4 localising the phone photos (one thread)"
"$bin/vloc-localize" --map "$out/mall.vloc" --kapture "$out/mall/query" --out "$out/poses.txt" \
  --jsonl "$out/details.jsonl" --overlay "$out/match_overlay.png" > "$out/localize.txt" 2>/dev/null
cat "$out/localize.txt"

echo
echo "== 4/4 accuracy against the generator's ground truth"
"$bin/vloc-eval" --gt "$out/mall/query" --est "$out/poses.txt" --details "$out/details.jsonl" \
  --plot "$out/map.png" --map "$out/mall.vloc"

size=$(stat -c %s "$out/mall.vloc")
images=$("$bin/vloc-map" inspect "$out/mall.vloc" --json | python3 -c 'import json,sys; print(json.load(sys.stdin)["images"])')
median=$(sed -n 's/.*median \([0-9.]*\) ms per query.*/\1/p' "$out/localize.txt")
echo
echo "map: $out/mall.vloc, $(awk -v s="$size" 'BEGIN{printf "%.1f MB", s/1e6}') for $images database images"
echo "median time per query: $median ms (one thread)"
echo "pictures: $out/map.png (true -> estimated positions), $out/match_overlay.png"
echo "done in $(( $(date +%s) - start )) s"
