#!/usr/bin/env bash
# Robot trajectories in (issue 16, part 3), end to end through the command line:
#  1. the shared virtual-gallery mapping split, written as a robot would log
#     it (kapture_to_trajectory.py: a TUM file with frames named by their time,
#     as TUM RGB-D names them, and a KITTI file with an image list), builds with
#     vloc-map build --tum / --kitti the map that --kapture builds: the same
#     keypoints, 3D points and keypoints with depth, and the same poses for the
#     four queries (camera centres within 1 mm);
#  2. a generated mall's mapping route (vloc-sim), written as a TUM log the same
#     way, builds a map that localises the mall's phone queries as well as the
#     kapture route's map does: as many within (0.25 m, 2 deg), and a median
#     position error within 10% of it.
# Usage: trajectory_input.sh BIN_DIR DATASETS_DIR WORK_DIR
set -euo pipefail
bin=$1 datasets=$2 work=$3
here=$(cd "$(dirname "$0")" && pwd)
vg=$datasets/virtual-gallery
rm -rf "$work"
mkdir -p "$work"
py=python3
[ -x /usr/bin/python3 ] && py=/usr/bin/python3
fail=0

build() {  # build NAME ARGS...: vloc-map build into $work/NAME.vloc
  local name=$1
  shift
  "$bin/vloc-map" build "$@" --gravity 0,1,0 --threads 2 --quiet --out "$work/$name.vloc" \
    > "$work/$name.log" 2>&1 || { cat "$work/$name.log"; echo "FAIL: vloc-map build $name"; exit 1; }
  "$bin/vloc-map" inspect --json "$work/$name.vloc" > "$work/$name.json"
}

localise() {  # localise NAME QUERY: poses of the query split on $work/NAME.vloc
  "$bin/vloc-localize" --map "$work/$1.vloc" --kapture "$2" --out "$work/$1.poses.txt" \
    > "$work/$1.localize.log" 2>&1 || true
}

# --- 1. The virtual gallery as TUM and KITTI logs.
if [ -d "$vg/mapping" ]; then
  "$py" "$here/kapture_to_trajectory.py" --kapture "$vg/mapping" --out "$work/vg-tum" \
    --time-scale 1 --name-by-time
  "$py" "$here/kapture_to_trajectory.py" --kapture "$vg/mapping" --out "$work/vg-kitti" --time-scale 1
  build vg-kapture --kapture "$vg/mapping"
  build vg-tum --tum "$work/vg-tum/trajectory.tum" --images "$work/vg-tum/images" \
    --camera "$(cat "$work/vg-tum/camera.txt")"
  build vg-kitti --kitti "$work/vg-kitti/poses.kitti" --images "$work/vg-kitti/images" \
    --image-list "$work/vg-kitti/images.txt" --camera "$(cat "$work/vg-kitti/camera.txt")"
  for m in vg-kapture vg-tum vg-kitti; do localise "$m" "$vg/query"; done
  "$py" - "$work" <<'PY' || fail=1
import json, math, sys
work = sys.argv[1]

def centres(path):
    out = []
    for line in open(path):
        f = line.split()
        qw, qx, qy, qz, tx, ty, tz = map(float, f[1:8])
        n = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
        qw, qx, qy, qz = qw / n, qx / n, qy / n, qz / n
        R = [[1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qz * qw), 2 * (qx * qz + qy * qw)],
             [2 * (qx * qy + qz * qw), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qx * qw)],
             [2 * (qx * qz - qy * qw), 2 * (qy * qz + qx * qw), 1 - 2 * (qx * qx + qy * qy)]]
        out.append((f[0], [-sum(R[k][i] * (tx, ty, tz)[k] for k in range(3)) for i in range(3)]))
    return dict(out)

ref = json.load(open(f"{work}/vg-kapture.json"))
ref_c = centres(f"{work}/vg-kapture.poses.txt")
bad = 0
for m in ("vg-tum", "vg-kitti"):
    j = json.load(open(f"{work}/{m}.json"))
    same = all(j[k] == ref[k] for k in ("images", "keypoints", "keypoints_with_depth", "points3d"))
    c = centres(f"{work}/{m}.poses.txt")
    d = [1000 * math.dist(c[q], ref_c[q]) for q in ref_c if q in c]
    ok = same and len(ref_c) == 4 and len(d) == len(ref_c) and max(d) <= 1.0
    print(f"{m}: {j['images']} images, {j['keypoints']} keypoints, {j['points3d']} points, "
          f"{j['keypoints_with_depth']} with depth (kapture map: {ref['images']}, {ref['keypoints']}, "
          f"{ref['points3d']}, {ref['keypoints_with_depth']}); {len(d)} of {len(ref_c)} queries, "
          f"largest centre difference {max(d) if d else float('nan'):.4f} mm: {'ok' if ok else 'FAIL'}")
    bad += not ok
sys.exit(1 if bad else 0)
PY
else
  echo "trajectory_input: no $vg: part 1 skipped"
fi

# --- 2. A generated mall's route as a TUM log.
"$bin/vloc-sim" --out "$work/mall" --mapping-images 60 --queries 12 --threads 2 --quiet
# vloc-sim numbers the route's rig frames 0, 1, 2 ...: one second apart in the log.
"$py" "$here/kapture_to_trajectory.py" --kapture "$work/mall/mapping" --out "$work/mall-tum" \
  --time-scale 1 --name-by-time
build mall-kapture --kapture "$work/mall/mapping"
build mall-tum --tum "$work/mall-tum/trajectory.tum" --images "$work/mall-tum/images" \
  --camera "$(cat "$work/mall-tum/camera.txt")"
for m in mall-kapture mall-tum; do
  localise "$m" "$work/mall/query"
  "$bin/vloc-eval" --gt "$work/mall/query" --est "$work/$m.poses.txt" --json > "$work/$m.eval.json"
done
"$py" - "$work" <<'PY' || fail=1
import json, sys
work = sys.argv[1]
k = json.load(open(f"{work}/mall-kapture.eval.json"))
t = json.load(open(f"{work}/mall-tum.eval.json"))
ok = t["0.25m,2deg"] >= k["0.25m,2deg"] and t["median_m"] <= 1.1 * k["median_m"]
print(f"mall: TUM-built map {t['0.25m,2deg']:.4f} within (0.25 m, 2 deg), median {1000 * t['median_m']:.2f} mm; "
      f"kapture route {k['0.25m,2deg']:.4f}, median {1000 * k['median_m']:.2f} mm "
      f"({t['n']} queries): {'ok' if ok else 'FAIL'}")
sys.exit(0 if ok else 1)
PY
[ $fail -eq 0 ] && echo "trajectory_input: ok" || echo "trajectory_input: FAIL"
exit $fail
