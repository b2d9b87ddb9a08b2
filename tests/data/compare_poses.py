#!/usr/bin/env python3
"""Compares two pose files in the benchmark format (image qw qx qy qz tx ty tz).

Exit 0 when both hold the same images and every pose agrees within TOL (each
translation component, and the quaternion up to sign); else 1, naming each
difference. Used by poses_unchanged.sh to pin localisation results across
refactorings.

Usage: compare_poses.py EXPECTED ACTUAL [TOL]
"""
import sys


def read(path):
    poses = {}
    with open(path) as f:
        for n, line in enumerate(f, 1):
            line = line.strip()
            if not line or line.startswith("#"):
                continue
            parts = line.split()
            if len(parts) != 8:
                sys.exit(f"{path}:{n}: expected 8 fields, got {len(parts)}")
            poses[parts[0]] = [float(v) for v in parts[1:]]
    return poses


def main():
    if len(sys.argv) not in (3, 4):
        sys.exit(__doc__)
    expected, actual = read(sys.argv[1]), read(sys.argv[2])
    tol = float(sys.argv[3]) if len(sys.argv) == 4 else 1e-6
    bad = 0
    for name in sorted(set(expected) | set(actual)):
        if name not in actual:
            print(f"  {name}: localised before, not now")
            bad += 1
            continue
        if name not in expected:
            print(f"  {name}: localised now, not before")
            bad += 1
            continue
        e, a = expected[name], actual[name]
        dq = min(max(abs(x - y) for x, y in zip(e[:4], a[:4])),
                 max(abs(x + y) for x, y in zip(e[:4], a[:4])))
        dt = max(abs(x - y) for x, y in zip(e[4:], a[4:]))
        if dq > tol or dt > tol:
            print(f"  {name}: quaternion differs by {dq:.3g}, translation by {dt:.3g}")
            bad += 1
    print(f"{len(expected)} expected poses, {len(actual)} now, {bad} differ (tolerance {tol:g})")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
