#!/usr/bin/env bash
# Photos as phones write them (issue 14, part 1), end to end through
# vloc-localize against ground truth: EXIF-rotated, mirrored, grey, 16-bit PNG,
# CMYK JPEG, truncated JPEG, 1x1 and 1920x1 images, a half-size copy, EXIF
# intrinsics. Each is localised within (0.25 m, 2 deg) of its ground truth or
# refused with the expected message; none is a wrong "ok".
# Usage: odd_photos.sh BIN_DIR DATASETS_DIR MAPS_DIR WORK_DIR
set -euo pipefail
bin=$1 datasets=$2 maps=$3 work=$4
query=$datasets/virtual-gallery/query
map=$maps/virtual-gallery.vloc
if [ ! -d "$query" ] || [ ! -f "$map" ]; then
  echo "SKIP: $query or $map is absent"
  exit 77
fi
rm -rf "$work"
mkdir -p "$work"
# Query 0 (frame 267): the dataset's longest focal length, well inside the map.
"$bin/make_odd_photos" "$query" 0 "$work/set"
run() {  # run FOLDER [OPTIONS...]: vloc-localize exits 1 when a query is refused
  local folder=$1
  shift
  "$bin/vloc-localize" --map "$map" --kapture "$work/set/$folder" --out "$work/$folder.txt" \
    --jsonl "$work/$folder.jsonl" --quiet "$@" 2>"$work/$folder.stderr" || true
}
run plain
run turn --exif-orientation
run exif --intrinsics exif
python3 - "$work" <<'PY'
import json, math, sys

work = sys.argv[1]

def quat_to_r(w, x, y, z):
    n = math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    return [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]

def centre(R, t):  # -R^T t
    return [-sum(R[k][i] * t[k] for k in range(3)) for i in range(3)]

def angle_deg(Ra, Rb):  # angle of Ra Rb^T
    tr = sum(Ra[i][k] * Rb[i][k] for i in range(3) for k in range(3))
    return math.degrees(math.acos(max(-1.0, min(1.0, (tr - 1) / 2))))

def poses(path, name_col, skip_comments):
    out = {}
    for line in open(path):
        if line.startswith("#") or not line.strip():
            continue
        f = [s.strip() for s in (line.split(",") if skip_comments else line.split())]
        out[f[name_col]] = [float(v) for v in f[-7:]]
    return out

failures = 0
rows = []
for line in open(f"{work}/set/expected.txt"):
    folder, name, expect = line.split(" ", 2)
    expect = expect.strip()
    sensors = f"{work}/set/{folder}/sensors"
    ids = {}
    for r in open(f"{sensors}/records_camera.txt"):
        if not r.startswith("#"):
            ts, dev, path = [s.strip() for s in r.split(",")]
            ids[path] = ts
    gt = poses(f"{sensors}/trajectories.txt", 0, True)[ids[name]]
    res = {j["image"]: j for j in map(json.loads, open(f"{work}/{folder}.jsonl"))}[name]
    est = poses(f"{work}/{folder}.txt", 0, False).get(name)
    status, message = res["status"], res.get("error", "")
    err = ""
    ok = False
    if status == "ok":
        Rg, Re = quat_to_r(*gt[:4]), quat_to_r(*est[:4])
        dp = math.dist(centre(Re, est[4:]), centre(Rg, gt[4:]))
        da = angle_deg(Re, Rg)
        err = f"{dp * 100:.1f} cm {da:.2f} deg"
        ok = expect == "ok" and dp <= 0.25 and da <= 2
        if expect != "ok" or not ok:
            err += "  WRONG OK" if expect != "ok" or dp > 0.25 or da > 2 else ""
    elif expect.startswith("refused"):
        ok = status != "not localised" and expect[len("refused "):] in message
    extra = f" intrinsics={res.get('intrinsics')} orientation={res.get('exif_orientation')} turned={res.get('turned')}"
    rows.append(f"{'PASS' if ok else 'FAIL'} {folder:5s} {name:22s} {status:16s} {err or message[:110]}{extra if status == 'ok' else ''}")
    failures += not ok
print("\n".join(rows))
print(f"odd_photos: {len(rows) - failures} of {len(rows)} as expected")
sys.exit(1 if failures else 0)
PY
