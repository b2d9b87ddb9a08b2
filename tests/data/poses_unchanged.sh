#!/usr/bin/env bash
# Pins localisation results: each shared dataset's queries, localised with the
# default options against the map the build_test_maps fixture made, must give
# the poses in tests/data/golden/ (last written by vloc-localize when
# calibration gained the distant view and a lighter penalty,
# mapping/calibrate.h: the recalibrated maps accept strecha-entry's
# images/0009.jpg and the castle's images/0015.jpg, right poses that the
# models before refused, and no pose moved; before that when each
# candidate's pose came to be found on its group's correspondences, the
# candidates at its place (localize/correspondences.h), and place verification
# matched each place's map twice: one virtual-gallery query, three of
# strecha-entry and three of fox moved, and the recalibrated strecha-entry map
# stopped accepting images/0009.jpg, a right pose whose confidence is 0.484;
# before that when a pose
# with fewer than 100 inliers got the second look, localize/rematch.h, and the
# confidence feature set 3: the castle's three weakest queries and one each of
# strecha-entry and fox moved, and the recalibrated castle map stopped
# accepting images/0015.jpg again, a right pose; before that when the
# build stopped keeping the borrowers by default, issue 12: a map keeps only the
# keypoints with a 3D point, and the castle answers its 9 queries again; before
# that when the
# confidence's reprojection feature became an angle, feature set 2, and the
# recalibrated castle map stopped accepting images/0015.jpg, a right pose whose
# confidence had been 0.567; before that when the
# build's defaults became smaller maps, issue 12: of the keypoints without a 3D
# point only those that can borrow depth, and two kd-trees; before that when
# the fractional resize to the working size became the fixed-point
# ResizeAreaExact, issue 16, and when vloc's own SIFT and the 960 px default
# came in, issue 10) to 1e-6 in every quaternion and translation component, with the
# same queries localised. A change that is meant to move
# poses (a new extractor, new defaults) regenerates the golden files in the
# same commit and says why; a refactoring never does.
# Skips (exit 77) when the datasets are absent.
# Usage: poses_unchanged.sh BIN_DIR DATASETS_DIR MAPS_DIR GOLDEN_DIR WORK_DIR
set -euo pipefail
bin=$1 datasets=$2 maps=$3 golden=$4 work=$5
here=$(cd "$(dirname "$0")" && pwd)
if [ ! -d "$datasets" ]; then
  echo "SKIP: $datasets is absent"
  exit 77
fi
mkdir -p "$work"
status=0 compared=0
for d in virtual-gallery strecha-entry-P10 strecha-castle-P19 fox; do
  [ -d "$datasets/$d/query" ] && [ -f "$maps/$d.vloc" ] || { echo "SKIP: $d absent"; continue; }
  "$bin/vloc-localize" --map "$maps/$d.vloc" --kapture "$datasets/$d/query" \
    --out "$work/$d.txt" --quiet
  echo "== $d"
  python3 "$here/compare_poses.py" "$golden/$d.txt" "$work/$d.txt" 1e-6 || status=1
  compared=$((compared + 1))
done
[ "$compared" -gt 0 ] || { echo "SKIP: no dataset found"; exit 77; }
exit $status
