#!/usr/bin/env python3
"""Compares a map built on the target (under qemu) with the host's map of the same data.

  compare_maps.py --host-json HOST.json --target-json TARGET.json
                  --host-app HOST_C_APP_STDOUT --target-app TARGET_C_APP_STDOUT
                  [--identical] [--same-mm 1] [--inliers-pct 2] [--depth-pct 1]
                  [--report-localisation]

The JSON files are what `vloc-map inspect --json` printed for each map; the
c_app outputs are the same query localised on each map by the same (host)
c_app. With --identical (the files are equal byte for byte) nothing else needs
to agree and the script only reports. Otherwise, where floating-point
differences between the machines are legitimate (fused multiply-add on ARM,
other vector paths), the maps must agree in
  * their 3D point count (equal),
  * keypoints with depth (within --depth-pct percent),
  * and the localisation of the query: inlier counts within --inliers-pct
    percent and camera centres within --same-mm millimetres.
With --report-localisation the last two are printed as notes, not checked:
for a target whose features differ from the host's (armhf: its SIFT finds a
few keypoints more or fewer), so that its localisation differs by more than
rounding; the caller checks that one against the ground truth instead.
Prints one line per check; exits 0 when all pass. Plain Python: no numpy.
"""
import argparse
import json
import os
import re
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from check_pose import camera_centre, quat_to_rot, read_pose  # noqa: E402


def read_app(path):
    with open(path, encoding="utf-8") as f:
        text = f.read()
    pose = read_pose(text)
    m = re.search(r"^inliers: (\d+) of (\d+) matches", text, re.M)
    if pose is None or m is None:
        raise SystemExit(f"compare_maps: no pose and inlier count in {path}")
    centre = camera_centre(quat_to_rot(*pose[:4]), pose[4:7])
    return centre, int(m.group(1))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--host-json", required=True)
    ap.add_argument("--target-json", required=True)
    ap.add_argument("--host-app", required=True)
    ap.add_argument("--target-app", required=True)
    ap.add_argument("--identical", action="store_true")
    ap.add_argument("--same-mm", type=float, default=1.0)
    ap.add_argument("--inliers-pct", type=float, default=2.0)
    ap.add_argument("--depth-pct", type=float, default=1.0)
    ap.add_argument("--report-localisation", action="store_true")
    a = ap.parse_args()
    with open(a.host_json, encoding="utf-8") as f:
        host = json.load(f)
    with open(a.target_json, encoding="utf-8") as f:
        target = json.load(f)
    c_host, in_host = read_app(a.host_app)
    c_target, in_target = read_app(a.target_app)

    failed = 0

    def check(ok, text, note=False):
        nonlocal failed
        if note and not ok:
            print(f"compare_maps: note: {text}")
            return
        print(f"compare_maps: {'ok' if ok or a.identical else 'FAIL'}: {text}")
        failed += 0 if ok or a.identical else 1

    check(host["points3d"] == target["points3d"],
          f"3D points {target['points3d']} (host {host['points3d']})")
    kd_h, kd_t = host["keypoints_with_depth"], target["keypoints_with_depth"]
    depth_pct = 100.0 * abs(kd_t - kd_h) / max(kd_h, 1)
    check(depth_pct <= a.depth_pct,
          f"keypoints with depth {kd_t} (host {kd_h}, {depth_pct:.2f}% apart, at most {a.depth_pct}%)")
    print(f"compare_maps: keypoints {target['keypoints']} (host {host['keypoints']}), "
          f"file {target['file_bytes']} B (host {host['file_bytes']})")
    in_pct = 100.0 * abs(in_target - in_host) / max(in_host, 1)
    check(in_pct <= a.inliers_pct,
          f"query inliers {in_target} (host map {in_host}, {in_pct:.2f}% apart, at most {a.inliers_pct}%)",
          a.report_localisation)
    d_mm = 1000.0 * sum((x - y) ** 2 for x, y in zip(c_host, c_target)) ** 0.5
    check(d_mm <= a.same_mm, f"query position {d_mm:.4f} mm from the host map's (at most {a.same_mm} mm)",
          a.report_localisation)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
