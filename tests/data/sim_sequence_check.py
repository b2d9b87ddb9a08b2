#!/usr/bin/env python3
"""Checks vloc-sim's 30 fps sequence (query_seq/) against its own ground truth.

Reads SEQ/sensors/{trajectories,records_camera,records_accelerometer,odometry}.txt
and SEQ/sequence_details.txt and checks: one line per frame in each file and
one image per frame; timestamps strictly increasing by 33333 us, the same in
every file; exactly one kidnap (with 60 frames or more) whose ground-truth jump
is more than 5 m; every other pair of consecutive ground-truth poses within
0.1 m and 10 deg; the VIO's relative motions T_k T_{k-1}^-1 within 5% (+1 mm,
+0.05 deg) of the ground truth's, except at the kidnap, where the VIO moves as
little as on a normal frame; the accelerometer within 2 deg of gravity in the
camera frame; dark and blur frames about 1% and 2%, none in the first 10.
Prints the figures; exit 0 when every check passes, else 1.

With --poses POSES (vloc-localize --out: image qw qx qy qz tx ty tz) it also
prints, per frame kind, the share of frames within (0.25 m, 2 deg) of the
ground truth (a report only: it does not change the exit).

Usage: sim_sequence_check.py SEQ FRAMES [--poses POSES]
"""
import math
import os
import sys


# The kapture reader and quaternion conversion hard_frames_report.py already has.
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from hard_frames_report import kapture_rows as rows, quat_to_r  # noqa: E402


def mat_mul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def mat_vec(a, v):
    return [sum(a[i][k] * v[k] for k in range(3)) for i in range(3)]


def transpose(a):
    return [[a[j][i] for j in range(3)] for i in range(3)]


def angle_deg(r):
    return math.degrees(math.acos(max(-1.0, min(1.0, (r[0][0] + r[1][1] + r[2][2] - 1) / 2))))


def pose(vals):
    v = [float(x) for x in vals]
    return quat_to_r(*v[:4]), v[4:7]


def relative(a, b):
    """b * a^-1: the motion from camera a to camera b, (R, t)."""
    ra, ta = a
    rb, tb = b
    r = mat_mul(rb, transpose(ra))
    rt = mat_vec(r, ta)
    return r, [tb[i] - rt[i] for i in range(3)]


def centre(p):
    r, t = p
    return [-sum(r[k][i] * t[k] for k in range(3)) for i in range(3)]


def norm(v):
    return math.sqrt(sum(x * x for x in v))


def main():
    seq, n = sys.argv[1], int(sys.argv[2])
    poses = sys.argv[4] if len(sys.argv) > 4 and sys.argv[3] == "--poses" else None
    s = seq + "/sensors/"
    failures = []

    def check(ok, what):
        if not ok:
            failures.append(what)

    traj = list(rows(s + "trajectories.txt"))
    recs = list(rows(s + "records_camera.txt"))
    acc = list(rows(s + "records_accelerometer.txt"))
    odo = list(rows(s + "odometry.txt"))
    with open(seq + "/sequence_details.txt") as f:
        lines = f.read().splitlines()
    check(lines[0] == "index timestamp kind people mapped_fraction", "details header")
    details = [l.split() for l in lines[1:]]
    for name, r in (("trajectories", traj), ("records_camera", recs), ("accelerometer", acc),
                    ("odometry", odo), ("sequence_details", details)):
        check(len(r) == n, "%s has %d lines, not %d" % (name, len(r), n))
    images = os.listdir(s + "records_data/phone")
    check(len(images) == n, "%d images, not %d" % (len(images), n))
    for k, r in enumerate(recs):
        check(r[1] == "phone" and r[2] == "phone/%06d.jpg" % k and
              os.path.exists(s + "records_data/" + r[2]), "record %d: %s" % (k, r))
    ts = [int(r[0]) for r in traj]
    for name, r in (("records_camera", recs), ("accelerometer", acc), ("odometry", odo)):
        check([int(x[0]) for x in r] == ts, name + " timestamps differ from trajectories'")
    check([int(d[1]) for d in details] == ts, "sequence_details timestamps differ")
    check([int(d[0]) for d in details] == list(range(n)), "sequence_details indices")
    steps = set(b - a for a, b in zip(ts, ts[1:]))
    check(steps == {33333}, "timestamp steps %s, not 33333" % sorted(steps))

    kinds = [d[2] for d in details]
    kidnaps = [k for k, x in enumerate(kinds) if x == "kidnap"]
    dark = [k for k, x in enumerate(kinds) if x == "dark"]
    blur = [k for k, x in enumerate(kinds) if x == "blur"]
    check(set(kinds) <= {"normal", "dark", "blur", "kidnap"}, "unknown kinds")
    check(len(kidnaps) == (1 if n >= 60 else 0), "%d kidnap lines" % len(kidnaps))
    check(len(dark) == int(0.01 * n + 0.5) and len(blur) == int(0.02 * n + 0.5),
          "%d dark, %d blur frames" % (len(dark), len(blur)))
    check(all(k >= 10 for k in dark + blur), "a hard frame among the first 10")

    gt = [pose(r[2:9]) for r in traj]
    vio = [pose(r[2:9]) for r in odo]
    kid = kidnaps[0] if kidnaps else -1
    jump = norm([a - b for a, b in zip(centre(gt[kid]), centre(gt[kid - 1]))]) if kid > 0 else 0
    if kid > 0:
        check(0.55 * n <= kid <= 0.70 * n, "kidnap at frame %d" % kid)
        check(jump > 5.0, "kidnap jump %.2f m" % jump)
    max_move = max_turn = 0.0
    max_t_err = max_r_err = 0.0
    for k in range(1, n):
        rel_gt = relative(gt[k - 1], gt[k])
        rel_vio = relative(vio[k - 1], vio[k])
        move, turn = norm(rel_gt[1]), angle_deg(rel_gt[0])
        vmove, vturn = norm(rel_vio[1]), angle_deg(rel_vio[0])
        if k == kid:
            check(vmove < 0.1 and vturn < 10, "VIO at the kidnap: %.3f m, %.2f deg" % (vmove, vturn))
            continue
        max_move, max_turn = max(max_move, move), max(max_turn, turn)
        check(move <= 0.1 and turn <= 10, "frames %d-%d: %.3f m, %.2f deg" % (k - 1, k, move, turn))
        t_err = norm([a - b for a, b in zip(rel_vio[1], rel_gt[1])])
        r_err = angle_deg(mat_mul(rel_vio[0], transpose(rel_gt[0])))
        max_t_err = max(max_t_err, t_err / max(move, 1e-9))
        max_r_err = max(max_r_err, r_err)
        check(t_err <= 0.05 * move + 0.001 and r_err <= 0.05 * turn + 0.05,
              "VIO frame %d: %.4f m (of %.4f), %.3f deg (of %.3f)" % (k, t_err, move, r_err, turn))
    max_acc = 0.0
    for k, r in enumerate(acc):
        a = [float(x) for x in r[2:5]]
        g = [-9.81 * gt[k][0][i][1] for i in range(3)]  # -9.81 * R * (0, 1, 0)
        c = sum(x * y for x, y in zip(a, g)) / (norm(a) * norm(g))
        max_acc = max(max_acc, math.degrees(math.acos(max(-1.0, min(1.0, c)))))
    check(max_acc <= 2.0, "accelerometer %.2f deg off gravity" % max_acc)
    mapped = sorted(float(d[4]) for d in details)
    print("sequence: %d frames, %d dark, %d blur, kidnap at %d (%.2f m); consecutive poses at most "
          "%.3f m, %.2f deg; VIO relative error at most %.1f%% of the step, %.3f deg; "
          "accelerometer at most %.2f deg off; mapped fraction min %.2f, median %.2f"
          % (n, len(dark), len(blur), kid, jump, max_move, max_turn, 100 * max_t_err, max_r_err,
             max_acc, mapped[0], mapped[len(mapped) // 2]))
    if poses:
        est = {}
        with open(poses) as f:
            for line in f:
                p = line.split()
                if len(p) == 8:
                    est[p[0]] = pose(p[1:])
        per = {}
        for k, r in enumerate(recs):
            good = False
            if r[2] in est:
                e = est[r[2]]
                dm = norm([a - b for a, b in zip(centre(e), centre(gt[k]))])
                good = dm <= 0.25 and angle_deg(mat_mul(e[0], transpose(gt[k][0]))) <= 2.0
            for key in (kinds[k], "all"):
                tot, ok = per.get(key, (0, 0))
                per[key] = (tot + 1, ok + good)
        for key in ("normal", "dark", "blur", "kidnap", "all"):
            if key in per:
                tot, ok = per[key]
                print("  (0.25m, 2deg) %-7s %5.1f%%  (%d/%d)" % (key, 100.0 * ok / tot, ok, tot))
    for f in failures[:20]:
        print("FAIL:", f)
    if len(failures) > 20:
        print("... and %d more failures" % (len(failures) - 20))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
