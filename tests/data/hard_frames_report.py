#!/usr/bin/env python3
"""Scores vloc-localize's poses on vloc-sim's hard frames, per kind, against
the ground truth.

Reads QUERY_HARD/sensors/{trajectories,records_camera}.txt (world-to-camera
truth), QUERY_HARD/query_details.txt (each frame's hard_kind) and POSES
(vloc-localize --out: image qw qx qy qz tx ty tz; absent = not localised).
Prints one line per kind and a total: frames, localised, within
(0.25 m, 2 deg), and localised more than 1 m off (wrong answers given as
right). With --jsonl (vloc-localize --jsonl) it adds the contrast threshold
and solver columns.

With --coverage (map_coverage --json on the same map and frames) it also
prints the share within among the frames the map can support (not "thin":
20 or more features whose nearest map descriptor is a map point there), and
marks each unanswered thin frame.

Exit 0 when at least MIN_RECALL of all frames are within (0.25 m, 2 deg) and
no localised pose is more than 1 m off; else 1. --goal G only reports whether
the share reaches G (issue 10 asks for 0.95); it does not change the exit.

Usage: hard_frames_report.py QUERY_HARD POSES [--min-recall R] [--goal G] [--jsonl FILE]
                             [--coverage FILE]
"""
import argparse
import json
import math
import sys


def kapture_rows(path):
    with open(path) as f:
        for line in f:
            line = line.strip()
            if line and not line.startswith("#"):
                yield [v.strip() for v in line.split(",")]


def quat_to_r(w, x, y, z):
    n = math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    return [[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]]


def centre(pose):
    r = quat_to_r(*pose[:4])
    t = pose[4:]
    return [-sum(r[k][i] * t[k] for k in range(3)) for i in range(3)]


def errors(est, gt):
    ce, cg = centre(est), centre(gt)
    dm = math.sqrt(sum((a - b) ** 2 for a, b in zip(ce, cg)))
    re, rg = quat_to_r(*est[:4]), quat_to_r(*gt[:4])
    # trace(Re Rg^T)
    tr = sum(re[i][k] * rg[i][k] for i in range(3) for k in range(3))
    deg = math.degrees(math.acos(max(-1.0, min(1.0, (tr - 1) / 2))))
    return dm, deg


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("query_hard")
    ap.add_argument("poses")
    ap.add_argument("--min-recall", type=float, default=0.95)
    ap.add_argument("--goal", type=float)
    ap.add_argument("--jsonl")
    ap.add_argument("--coverage")
    a = ap.parse_args()
    d = a.query_hard
    name_of = {r[0]: r[2] for r in kapture_rows(d + "/sensors/records_camera.txt")}
    truth = {name_of[r[0]]: [float(v) for v in r[2:9]]
             for r in kapture_rows(d + "/sensors/trajectories.txt")}
    kind = {r[1]: r[2] for r in kapture_rows(d + "/query_details.txt")}
    est = {}
    with open(a.poses) as f:
        for line in f:
            p = line.split()
            if len(p) == 8:
                est[p[0]] = [float(v) for v in p[1:]]
    extra = {}
    if a.jsonl:
        with open(a.jsonl) as f:
            for line in f:
                j = json.loads(line)
                extra[j["image"]] = j
    thin = {}
    if a.coverage:
        with open(a.coverage) as f:
            for line in f:
                j = json.loads(line)
                thin[j["image"]] = bool(j["thin"])
    kinds = []
    for k in kind.values():
        if k not in kinds:
            kinds.append(k)
    print(f"{'kind':8} {'frames':>6} {'localised':>9} {'<=0.25m,2deg':>12} {'>1m off':>7}"
          f" {'median m':>9} {'features':>9} {'threshold<0.04':>14} {'vp solver':>9}")
    total = {"n": 0, "loc": 0, "good": 0, "wrong": 0}
    failures = []
    for k in kinds + ["all"]:
        names = sorted(n for n in truth if k == "all" or kind.get(n) == k)
        n = len(names)
        loc = good = wrong = lowered = vp = 0
        errs, feats = [], []
        for name in names:
            if name in extra:
                feats.append(extra[name].get("features", 0))
                lowered += extra[name].get("contrast_threshold", 0.04) < 0.04 - 1e-9
                vp += str(extra[name].get("solver", "")).startswith("vp")
            if name not in est:
                if k != "all":
                    failures.append(f"{name} ({k}): not localised" + (" (thin)" if thin.get(name) else ""))
                continue
            loc += 1
            dm, deg = errors(est[name], truth[name])
            errs.append(dm)
            good += dm <= 0.25 and deg <= 2.0
            if dm > 1.0:
                wrong += 1
            if k != "all" and not (dm <= 0.25 and deg <= 2.0):
                failures.append(f"{name} ({k}): {dm:.3f} m, {deg:.2f} deg off")
        errs.sort()
        med = f"{errs[len(errs) // 2]:.4f}" if errs else "-"
        feats.sort()
        fm = str(feats[len(feats) // 2]) if feats else "-"
        print(f"{k:8} {n:6d} {loc:9d} {good:12d} {wrong:7d} {med:>9} {fm:>9}"
              f" {lowered if extra else '-':>14} {vp if extra else '-':>9}")
        if k == "all":
            total = {"n": n, "loc": loc, "good": good, "wrong": wrong}
    for line in failures:
        print("  " + line)
    if total["n"] == 0:
        sys.exit("no hard frames found in " + d)
    recall = total["good"] / total["n"]
    ok = recall >= a.min_recall and total["wrong"] == 0
    if thin:
        supported = [n for n in truth if not thin.get(n, False)]
        good_s = sum(1 for n in supported if n in est and
                     (lambda e: e[0] <= 0.25 and e[1] <= 2.0)(errors(est[n], truth[n])))
        print(f"of the {len(supported)} frames the map can support (map_coverage: not thin), "
              f"{good_s} within (0.25 m, 2 deg); {len(truth) - len(supported)} thin")
    if a.goal is not None:
        print(f"goal {100 * a.goal:.0f}% within (0.25 m, 2 deg): "
              f"{'met' if recall >= a.goal else 'not met'} ({total['good']}/{total['n']})")
    print(f"{'ok' if ok else 'FAIL'}: {total['good']}/{total['n']} ({100 * recall:.1f}%) within "
          f"(0.25 m, 2 deg), bar {100 * a.min_recall:.0f}%; {total['wrong']} localised more "
          f"than 1 m off, bar 0")
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
