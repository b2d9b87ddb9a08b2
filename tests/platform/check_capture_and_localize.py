#!/usr/bin/env python3
"""ctest driver for samples/capture_and_localize on the virtual-gallery query.

Runs the sample with --source kapture: over the query folder and --imu kapture:
over the same folder, then checks its output against the dataset's ground
truth: one JSON line per frame, every frame localised, each paired with the
accelerometer reading of its own timestamp, every pose within 0.25 m and
2 degrees of query/sensors/trajectories.txt.

--skip-busy runs the worker-thread mode at the recording's pace (timestamps
read as milliseconds) and checks the bookkeeping instead: every captured frame
is either localised or counted as dropped, and what is localised is right.

Exit 77 (ctest's skip) when the dataset is absent.
"""
import argparse
import json
import math
import os
import subprocess
import sys


def quat_to_rot(qw, qx, qy, qz):
    n = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    w, x, y, z = qw / n, qx / n, qy / n, qz / n
    return [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]


def centre(q, t):
    r = quat_to_rot(*q)
    return [-(r[0][i] * t[0] + r[1][i] * t[1] + r[2][i] * t[2]) for i in range(3)]


def rotation_error_deg(qa, qb):
    na = math.sqrt(sum(v * v for v in qa))
    nb = math.sqrt(sum(v * v for v in qb))
    dot = abs(sum(a * b for a, b in zip(qa, qb))) / (na * nb)
    return math.degrees(2 * math.acos(min(1.0, dot)))


def read_kapture(path):
    rows = []
    with open(path) as f:
        for line in f:
            line = line.strip()
            if line and not line.startswith("#"):
                rows.append([c.strip() for c in line.split(",")])
    return rows


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True)
    ap.add_argument("--map", required=True)
    ap.add_argument("--query", required=True)
    ap.add_argument("--skip-busy", action="store_true")
    a = ap.parse_args()

    if not os.path.isdir(a.query):
        print(f"SKIP: {a.query} is absent")
        return 77
    if not os.path.isfile(a.map):
        print(f"FAIL: the build_test_maps fixture did not build {a.map}")
        return 1

    sensors = os.path.join(a.query, "sensors")
    name_of = {int(r[0]): r[2] for r in read_kapture(os.path.join(sensors, "records_camera.txt"))}
    truth = {int(r[0]): ([float(v) for v in r[2:6]], [float(v) for v in r[6:9]])
             for r in read_kapture(os.path.join(sensors, "trajectories.txt"))}
    accel = {int(r[0]): [float(v) for v in r[2:5]]
             for r in read_kapture(os.path.join(sensors, "records_accelerometer.txt"))}

    cmd = [a.bin, "--map", a.map, "--source", "kapture:" + a.query, "--imu", "kapture:" + a.query]
    unit_ns = 1
    if a.skip_busy:
        unit_ns = 1000000  # the kapture timestamps as milliseconds: 0, 179, 214, 224 ms
        cmd += ["--skip-busy", "--realtime", "--time-unit-ns", str(unit_ns)]
    print("$", " ".join(cmd), flush=True)
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    sys.stdout.write(p.stdout)
    sys.stdout.write(p.stderr)
    if p.returncode != 0:
        print(f"FAIL: exit status {p.returncode}")
        return 1

    lines = [json.loads(l) for l in p.stdout.splitlines() if l.strip()]
    summary = json.loads(p.stderr.strip().splitlines()[-1])["summary"]
    failures = []
    if a.skip_busy:
        if summary["captured"] != 4:
            failures.append(f"captured {summary['captured']} frames, not 4")
        if summary["localised"] + summary["dropped_busy"] != summary["captured"]:
            failures.append("captured frames are neither localised nor counted as dropped")
        if len(lines) != summary["localised"] or not lines:
            failures.append(f"{len(lines)} JSON lines for {summary['localised']} localised frames")
        if lines and lines[0]["timestamp_ns"] != 267 * unit_ns:
            failures.append("the first frame was not the one localised first")
    else:
        if len(lines) != 4:
            failures.append(f"{len(lines)} JSON lines, not one per frame (4)")
        if summary["localised"] != 4 or summary["dropped_busy"] != 0:
            failures.append(f"summary {summary}")

    for j in lines:
        ts = j["timestamp_ns"] // unit_ns
        tag = j.get("name", str(ts))
        if j["status"] != "ok":
            failures.append(f"{tag}: status {j['status']}")
            continue
        if j.get("name") != name_of.get(ts):
            failures.append(f"{tag}: name does not match records_camera.txt ({name_of.get(ts)})")
        if j["gravity"] is None or j["gravity_dt_ms"] != 0:
            failures.append(f"{tag}: not paired with its accelerometer reading")
        elif max(abs(g - e) for g, e in zip(j["gravity"], accel[ts])) > 1e-5:
            failures.append(f"{tag}: gravity {j['gravity']} is not the recorded {accel[ts]}")
        q_gt, t_gt = truth[ts]
        q = [j["qw"], j["qx"], j["qy"], j["qz"]]
        c_gt = centre(q_gt, t_gt)
        dpos = math.dist(j["position"], c_gt)
        drot = rotation_error_deg(q, q_gt)
        print(f"{tag}: position error {dpos * 1000:.1f} mm, rotation error {drot:.3f} deg, "
              f"used_gravity {j['used_gravity']}")
        if dpos > 0.25 or drot > 2.0:
            failures.append(f"{tag}: {dpos:.3f} m, {drot:.2f} deg from the ground truth")
        if math.dist(centre(q, [j["tx"], j["ty"], j["tz"]]), j["position"]) > 1e-6:
            failures.append(f"{tag}: position is not -R^T t")

    for f in failures:
        print("FAIL:", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
