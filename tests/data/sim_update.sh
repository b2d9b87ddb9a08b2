#!/usr/bin/env bash
# vloc-map update against a fresh build of the union, on a generated mall.
# The mapping walk is cut in two by time: map A is built from its first part,
# then updated with the rest (a new wing); a fresh build of every image is the
# reference. The phone queries are localised in A alone, in the updated map
# and in the fresh one, and scored with vloc-eval. Then the updated map's
# images of one area are replaced (--replace-area, and the area's images again
# under new names), as after a shop is re-fitted.
# Bars, set from measurement (see the README's "Updating a map"):
#  * the updated map, and the replaced one, localise within one query of the
#    fresh map at (0.25 m, 2 deg), and their median position error is within
#    10% of the fresh map's plus 5 mm;
#  * A alone localises fewer queries than the fresh map (the update's images
#    are needed), so the test can fail;
#  * the replaced map holds as many images as the updated one.
# Usage: sim_update.sh BIN_DIR WORK_DIR [MALL_DIR]
# MALL_DIR: an existing vloc-sim output to use instead of the default mall
# (seed 3), e.g. one with hundreds of queries for the README's figures.
set -euo pipefail
bin=$1 work=$2
here=$(cd "$(dirname "$0")" && pwd)
rm -rf "$work"
mkdir -p "$work"
mall=${3:-$work/mall}
[ -n "${3:-}" ] || "$bin/vloc-sim" --out "$mall" --seed 3 --quiet > /dev/null
map=$mall/mapping
times=$(grep -v '^#' "$map/sensors/trajectories.txt" | cut -d, -f1 | sort -n | uniq)
count=$(echo "$times" | wc -l)
cut=$(echo "$times" | sed -n "$(( count * 6 / 10 ))p")
na=$(python3 "$here/split_kapture.py" "$map" "$work/a" --time-to "$cut")
nb=$(python3 "$here/split_kapture.py" "$map" "$work/b" --time-from "$(( cut + 1 ))")
echo "mapping walk: $na images up to time $cut in A, $nb after it added"
build() { "$bin/vloc-map" build --kapture "$1" --out "$2" --gravity 0,1,0 --no-calibrate --quiet > "$2.txt"; }
build "$map" "$work/fresh.vloc"
build "$work/a" "$work/a.vloc"
"$bin/vloc-map" update "$work/a.vloc" --kapture "$work/b" --out "$work/updated.vloc" --quiet |
  tee "$work/updated.txt"
# The area: the walk's middle fifth, across the corridor (2 m either side of
# the rig centres, which the cameras sit a few cm off).
read -r x0 z0 x1 z1 < <(python3 - "$here" "$map" <<'EOF'
import sys
sys.path.insert(0, sys.argv[1])
from split_kapture import trajectory_centres
centres = trajectory_centres(sys.argv[2])
times = sorted({t for t, _ in centres})
n = len(times)
mid = set(times[2 * n // 5: 3 * n // 5])
xs = [c[0] for (t, _), c in centres.items() if t in mid]
zs = [c[2] for (t, _), c in centres.items() if t in mid]
print(min(xs), min(zs) - 2, max(xs), max(zs) + 2)
EOF
)
box="$x0,-10,$z0,$x1,10,$z1"
nr=$(python3 "$here/split_kapture.py" "$map" "$work/area" --box "$box" --prefix new/)
echo "area $box: $nr images"
"$bin/vloc-map" update "$work/updated.vloc" --kapture "$work/area" --replace-area "$box" \
  --out "$work/replaced.vloc" --quiet | tee "$work/replaced.txt"
grep -q "$nr removed in --replace-area, $nr added" "$work/replaced.txt" || {
  echo "FAIL: --replace-area did not remove the area's $nr images"
  exit 1
}
images() { "$bin/vloc-map" inspect "$1" --json | python3 -c 'import json,sys; print(json.load(sys.stdin)["images"])'; }
[ "$(images "$work/updated.vloc")" = "$(images "$work/replaced.vloc")" ] || {
  echo "FAIL: the replaced map holds $(images "$work/replaced.vloc") images, the updated one $(images "$work/updated.vloc")"
  exit 1
}
score() {  # MAP -> "recall median_m"
  "$bin/vloc-localize" --map "$1" --kapture "$mall/query" --out "$1.poses.txt" --quiet
  "$bin/vloc-eval" --gt "$mall/query" --est "$1.poses.txt" --json |
    python3 -c 'import json,sys; j=json.load(sys.stdin); m=j["median_m"]; print(j["0.25m,2deg"], 1e9 if m is None else m)'
}
read -r r_fresh m_fresh < <(score "$work/fresh.vloc")
read -r r_a m_a < <(score "$work/a.vloc")
read -r r_up m_up < <(score "$work/updated.vloc")
read -r r_rep m_rep < <(score "$work/replaced.vloc")
queries=$(grep -vc '^#' "$mall/query/sensors/records_camera.txt")
printf '%-10s %8s %12s\n' map recall median_m
printf '%-10s %8s %12s\n' fresh "$r_fresh" "$m_fresh" A "$r_a" "$m_a" updated "$r_up" "$m_up" \
  replaced "$r_rep" "$m_rep"
for m in fresh a; do echo "build $m: $(grep '^  time' "$work/$m.vloc.txt")"; done
ok=1
for row in "updated $r_up $m_up" "replaced $r_rep $m_rep"; do
  read -r name r m <<< "$row"
  awk -v r="$r" -v m="$m" -v rf="$r_fresh" -v mf="$m_fresh" -v q="$queries" \
    'BEGIN { exit !(r >= rf - 1.0 / q - 1e-9 && m <= 1.1 * mf + 0.005) }' || {
    echo "FAIL: the $name map ($r, $m m) falls short of the fresh build ($r_fresh, $m_fresh m)"
    ok=0
  }
done
awk -v a="$r_a" -v f="$r_fresh" 'BEGIN { exit !(a < f) }' || {
  echo "FAIL: map A alone localises as many queries ($r_a) as the union ($r_fresh): the split tests nothing"
  ok=0
}
[ $ok = 1 ] && echo "ok: the updated and replaced maps localise as the fresh build does"
[ $ok = 1 ]
