#!/usr/bin/env python3
"""Checks one pose printed by samples/c_app against a kapture ground truth.

  check_pose.py --query QUERY_DIR --timestamp TS --output C_APP_STDOUT [--max-m 0.25]
                [--same-as OTHER_C_APP_STDOUT [--same-m 1e-6]]

QUERY_DIR is a kapture folder (sensors/trajectories.txt holds world-to-camera
poses, qw qx qy qz tx ty tz, so the camera centre is -R^T t). C_APP_STDOUT is
what c_app printed: its "pose (world to camera) ..." and "position: x y z"
lines. Prints the position and rotation errors; exits 0 when the position is
within --max-m metres (and, with --max-deg, the rotation within that angle),
1 otherwise or when c_app printed no pose. With --same-as (another build's
c_app output for the same query, e.g. the host's) the two camera centres must
also agree within --same-m metres, from the poses as printed (9 decimals).
Plain Python: no numpy.
"""
import argparse
import math
import re
import sys


def quat_to_rot(qw, qx, qy, qz):
    n = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    qw, qx, qy, qz = qw / n, qx / n, qy / n, qz / n
    return [
        [1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qz * qw), 2 * (qx * qz + qy * qw)],
        [2 * (qx * qy + qz * qw), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qx * qw)],
        [2 * (qx * qz - qy * qw), 2 * (qy * qz + qx * qw), 1 - 2 * (qx * qx + qy * qy)],
    ]


def camera_centre(r, t):
    # x_cam = R x_world + t  =>  centre = -R^T t
    return [-(r[0][i] * t[0] + r[1][i] * t[1] + r[2][i] * t[2]) for i in range(3)]


def rotation_angle_deg(r1, r2):
    # angle of R1 R2^T: trace = 1 + 2 cos(theta)
    tr = sum(r1[i][k] * r2[i][k] for i in range(3) for k in range(3))
    return math.degrees(math.acos(max(-1.0, min(1.0, (tr - 1.0) / 2.0))))


def read_ground_truth(query_dir, timestamp):
    path = f"{query_dir}/sensors/trajectories.txt"
    with open(path, encoding="utf-8") as f:
        for line in f:
            line = line.strip()
            if not line or line.startswith("#"):
                continue
            fields = [x.strip() for x in line.split(",")]
            if fields[0] == str(timestamp):
                return [float(x) for x in fields[2:9]]
    raise SystemExit(f"check_pose: timestamp {timestamp} not in {path}")


def read_pose(text):
    """The 7 numbers of c_app's pose line, or None."""
    m = re.search(r"^pose \(world to camera\) qw qx qy qz tx ty tz:((?:\s+\S+){7})", text, re.M)
    return [float(x) for x in m.group(1).split()] if m else None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--query", required=True)
    ap.add_argument("--timestamp", required=True)
    ap.add_argument("--output", required=True)
    ap.add_argument("--max-m", type=float, default=0.25)
    ap.add_argument("--max-deg", type=float, default=None)
    ap.add_argument("--same-as", default=None)
    ap.add_argument("--same-m", type=float, default=1e-6)
    a = ap.parse_args()

    gt = read_ground_truth(a.query, a.timestamp)
    r_gt = quat_to_rot(*gt[:4])
    c_gt = camera_centre(r_gt, gt[4:7])

    with open(a.output, encoding="utf-8", errors="replace") as f:
        text = f.read()
    est = read_pose(text)
    if est is None:
        print("check_pose: FAIL: c_app printed no pose")
        return 1
    r_est = quat_to_rot(*est[:4])
    c_est = camera_centre(r_est, est[4:7])
    p = re.search(r"^position:\s+(\S+)\s+(\S+)\s+(\S+)", text, re.M)
    if p:  # the library's own camera centre must agree with -R^T t
        c_lib = [float(x) for x in p.groups()]
        if max(abs(c_lib[i] - c_est[i]) for i in range(3)) > 1e-3:
            print(f"check_pose: FAIL: position {c_lib} disagrees with -R^T t = {c_est}")
            return 1

    err_m = math.dist(c_est, c_gt)
    err_deg = rotation_angle_deg(r_est, r_gt)
    ok = err_m <= a.max_m and (a.max_deg is None or err_deg <= a.max_deg)
    same = ""
    if a.same_as is not None:
        with open(a.same_as, encoding="utf-8", errors="replace") as f:
            other = read_pose(f.read())
        if other is None:
            print(f"check_pose: FAIL: {a.same_as} holds no pose to compare with")
            return 1
        d_m = math.dist(c_est, camera_centre(quat_to_rot(*other[:4]), other[4:7]))
        d_max = max(abs(x - y) for x, y in zip(est, other))
        ok = ok and d_m <= a.same_m
        same = "; {} the other build's pose: centres {:.1e} m apart (limit {:.0e}), largest " \
               "component difference {:.1e}".format("as" if d_m <= a.same_m else "NOT as", d_m,
                                                    a.same_m, d_max)
    print(
        "check_pose: {}: position ({:.3f} {:.3f} {:.3f}), truth ({:.3f} {:.3f} {:.3f}), "
        "error {:.3f} m (limit {:.2f}), {:.2f} deg{}".format(
            "ok" if ok else "FAIL", *c_est, *c_gt, err_m, a.max_m, err_deg, same))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
