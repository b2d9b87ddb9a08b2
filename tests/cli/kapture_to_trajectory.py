#!/usr/bin/env python3
"""Writes a kapture split as a robot would log it: a TUM trajectory, a KITTI pose file, and images.

  kapture_to_trajectory.py --kapture SPLIT --out DIR [--time-scale 1e-6] [--name-by-time]
                           [--device ID] [--camera-to-body "tx ty tz qx qy qz qw"]

SPLIT is a kapture folder with sensors/ (one camera model for every image;
rigs are composed). DIR receives
  trajectory.tum  "timestamp tx ty tz qx qy qz qw" per image, seconds, the
                  body's pose in the world (x_world = R x_body + t): the camera's
                  own, or with --camera-to-body the body that carries it;
  poses.kitti     the same poses as 3x4 row-major [R | t], one per image, in
                  the order of images.txt;
  images/         symlinks to the images: named "<seconds>.<ext>" as TUM RGB-D
                  names its frames with --name-by-time, else by their kapture path;
  rgb.txt         "timestamp images-relative/path" per image (TUM RGB-D's list);
  images.txt      the same paths alone, in KITTI order;
  camera.txt      the camera as vloc-map build --camera takes it.
Timestamps are kapture's times --time-scale (kapture's integer timestamps in
microseconds by default). Two cameras of a rig share a timestamp; the second
and later are moved on by 1 microsecond each, so that every image has its own.
Plain Python, full double precision (repr).
"""
import argparse
import math
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "cross"))
from check_pose import quat_to_rot  # noqa: E402  (one copy of the quaternion formula)


def fields(line):
    return [x.strip() for x in line.split(",")]


def data_lines(path):
    with open(path, encoding="utf-8") as f:
        for line in f:
            s = line.strip()
            if s and not s.startswith("#"):
                yield s


def rot_to_quat(r):
    """(qw, qx, qy, qz) with qw >= 0 (Shepperd's method)."""
    tr = r[0][0] + r[1][1] + r[2][2]
    if tr > 0:
        s = 2 * math.sqrt(tr + 1)
        q = (s / 4, (r[2][1] - r[1][2]) / s, (r[0][2] - r[2][0]) / s, (r[1][0] - r[0][1]) / s)
    elif r[0][0] > r[1][1] and r[0][0] > r[2][2]:
        s = 2 * math.sqrt(1 + r[0][0] - r[1][1] - r[2][2])
        q = ((r[2][1] - r[1][2]) / s, s / 4, (r[0][1] + r[1][0]) / s, (r[0][2] + r[2][0]) / s)
    elif r[1][1] > r[2][2]:
        s = 2 * math.sqrt(1 + r[1][1] - r[0][0] - r[2][2])
        q = ((r[0][2] - r[2][0]) / s, (r[0][1] + r[1][0]) / s, s / 4, (r[1][2] + r[2][1]) / s)
    else:
        s = 2 * math.sqrt(1 + r[2][2] - r[0][0] - r[1][1])
        q = ((r[1][0] - r[0][1]) / s, (r[0][2] + r[2][0]) / s, (r[1][2] + r[2][1]) / s, s / 4)
    return q if q[0] >= 0 else tuple(-x for x in q)


def mul(a, b):  # poses as (R, t): (a * b)(x) = a(b(x))
    ra, ta = a
    rb, tb = b
    r = [[sum(ra[i][k] * rb[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
    t = [sum(ra[i][k] * tb[k] for k in range(3)) + ta[i] for i in range(3)]
    return r, t


def inverse(p):
    r, t = p
    rt = [[r[j][i] for j in range(3)] for i in range(3)]
    return rt, [-sum(rt[i][k] * t[k] for k in range(3)) for i in range(3)]


def pose(v):  # kapture qw qx qy qz tx ty tz, world to device
    return quat_to_rot(*v[:4]), list(v[4:7])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--kapture", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--time-scale", type=float, default=1e-6)
    ap.add_argument("--name-by-time", action="store_true")
    ap.add_argument("--device", help="only this camera's images")
    ap.add_argument("--camera-to-body", help="'tx ty tz qx qy qz qw': log the body, not the camera")
    a = ap.parse_args()
    sensors_dir = os.path.join(a.kapture, "sensors")
    cams = {}
    for line in data_lines(os.path.join(sensors_dir, "sensors.txt")):
        f = fields(line)
        if len(f) > 3 and f[2].lower() == "camera":
            cams[f[0]] = ", ".join(f[3:])
    rigs = {}
    rigs_path = os.path.join(sensors_dir, "rigs.txt")
    if os.path.exists(rigs_path):
        for line in data_lines(rigs_path):
            f = fields(line)
            rigs.setdefault(f[0], {})[f[1]] = pose([float(x) for x in f[2:9]])
    traj = {}
    for line in data_lines(os.path.join(sensors_dir, "trajectories.txt")):
        f = fields(line)
        traj[(int(f[0]), f[1])] = pose([float(x) for x in f[2:9]])
    body_from_cam = None
    if a.camera_to_body:
        v = [float(x) for x in a.camera_to_body.replace(",", " ").split()]
        body_from_cam = (quat_to_rot(v[6], v[3], v[4], v[5]), v[0:3])
    rows = []  # (seconds, kapture path, world-to-camera)
    per_ts = {}
    for line in data_lines(os.path.join(sensors_dir, "records_camera.txt")):
        ts, dev, path = fields(line)[:3]
        if dev not in cams or (a.device and dev != a.device):
            continue
        key = (int(ts), dev)
        w2c = traj.get(key)
        if w2c is None:
            for rig, members in rigs.items():
                if dev in members and (int(ts), rig) in traj:
                    w2c = mul(members[dev], traj[(int(ts), rig)])
        if w2c is None:
            continue
        k = per_ts.get(int(ts), 0)
        per_ts[int(ts)] = k + 1
        rows.append((int(ts) * a.time_scale + k * 1e-6, path, w2c, dev))
    specs = {cams[r[3]] for r in rows}
    if len(specs) != 1:
        sys.exit(f"kapture_to_trajectory: {len(specs)} camera models; a robot log has one camera")
    rows.sort(key=lambda r: r[0])
    os.makedirs(os.path.join(a.out, "images"), exist_ok=True)
    with open(os.path.join(a.out, "trajectory.tum"), "w", encoding="utf-8") as tum, \
         open(os.path.join(a.out, "poses.kitti"), "w", encoding="utf-8") as kitti, \
         open(os.path.join(a.out, "rgb.txt"), "w", encoding="utf-8") as rgb, \
         open(os.path.join(a.out, "images.txt"), "w", encoding="utf-8") as lst:
        tum.write("# timestamp tx ty tz qx qy qz qw (camera or body to world)\n")
        rgb.write("# timestamp filename\n")
        for t, path, w2c, _ in rows:
            c2w = inverse(w2c)
            if body_from_cam:
                c2w = mul(c2w, inverse(body_from_cam))  # world <- body
            r, tr = c2w
            qw, qx, qy, qz = rot_to_quat(r)
            stamp = repr(t)
            tum.write(" ".join([stamp] + [repr(x) for x in tr] + [repr(qx), repr(qy), repr(qz), repr(qw)]) + "\n")
            kitti.write(" ".join(repr(x) for i in range(3) for x in (r[i] + [tr[i]])) + "\n")
            name = (stamp + os.path.splitext(path)[1]) if a.name_by_time else path
            link = os.path.join(a.out, "images", name)
            os.makedirs(os.path.dirname(link), exist_ok=True)
            if os.path.lexists(link):
                os.remove(link)
            os.symlink(os.path.abspath(os.path.join(sensors_dir, "records_data", path)), link)
            rgb.write(f"{stamp} {name}\n")
            lst.write(f"{name}\n")
    with open(os.path.join(a.out, "camera.txt"), "w", encoding="utf-8") as f:
        f.write(specs.pop() + "\n")
    print(f"kapture_to_trajectory: {len(rows)} images to {a.out}")


if __name__ == "__main__":
    main()
