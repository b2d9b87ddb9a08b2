#!/usr/bin/env python3
"""Writes a kapture folder holding part of another's images, for map updates.

Usage: split_kapture.py SRC DST [--time-from T] [--time-to T]
                                [--box x0,y0,z0,x1,y1,z1] [--every K [--offset J]]
                                [--invert] [--prefix P]

SRC and DST are kapture folders (with sensors/). An image is selected when its
timestamp lies in [--time-from, --time-to] and its camera centre in --box
(world frame; rig poses composed with rigs.txt, which kapture stores as
rig-to-camera) and, with --every K, its row of records_camera.txt is J modulo K
(a fold of a K-fold hold-out); --invert takes the others. DST gets sensors.txt and rigs.txt as
they are, the selected records and their trajectory rows, and records_data as a
link to SRC's; with --prefix, every image is named P + its name instead (a link
to the same file), as new photos of the same places would be. Prints the number
of images written.
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'cli'))
from kapture_to_trajectory import mul, pose as kapture_pose  # noqa: E402  (one copy of the pose maths)


def rows(path):
    if not os.path.exists(path):
        return [], []
    header, body = [], []
    with open(path) as f:
        for line in f:
            (header if line.startswith('#') else body).append(line)
    return header, [l for l in body if l.strip()]


def fields(line):
    return [x.strip() for x in line.split(',')]


def pose(values):  # text fields qw qx qy qz tx ty tz -> (R, t)
    return kapture_pose([float(x) for x in values])


def centre(p):
    r, t = p
    return [-sum(r[k][i] * t[k] for k in range(3)) for i in range(3)]


def trajectory_centres(kapture):
    """{(timestamp, device): camera or rig centre} of a kapture's trajectories."""
    _, body = rows(os.path.join(kapture, 'sensors', 'trajectories.txt'))
    out = {}
    for r in body:
        f = fields(r)
        out[(int(f[0]), f[1])] = centre(pose(f[2:9]))
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('src')
    ap.add_argument('dst')
    ap.add_argument('--time-from', type=int)
    ap.add_argument('--time-to', type=int)
    ap.add_argument('--box')
    ap.add_argument('--every', type=int)
    ap.add_argument('--offset', type=int, default=0)
    ap.add_argument('--invert', action='store_true')
    ap.add_argument('--prefix', default='')
    a = ap.parse_args()
    box = [float(x) for x in a.box.split(',')] if a.box else None
    s = os.path.join(a.src, 'sensors')
    d = os.path.join(a.dst, 'sensors')
    os.makedirs(d, exist_ok=True)
    rig_h, rig_rows = rows(os.path.join(s, 'rigs.txt'))
    rig = {}
    for r in rig_rows:
        f = fields(r)
        rig[(f[0], f[1])] = pose(f[2:9])
    traj_h, traj_rows = rows(os.path.join(s, 'trajectories.txt'))
    traj = {}
    for r in traj_rows:
        f = fields(r)
        traj[(int(f[0]), f[1])] = pose(f[2:9])
    rec_h, rec_rows = rows(os.path.join(s, 'records_camera.txt'))
    kept, kept_times = [], set()
    if a.every is not None and not 0 <= a.offset < a.every:
        sys.exit('split_kapture: --offset must be in [0, --every)')
    for row, r in enumerate(rec_rows):
        f = fields(r)
        ts, dev = int(f[0]), f[1]
        sel = (a.time_from is None or ts >= a.time_from) and (a.time_to is None or ts <= a.time_to)
        sel = sel and (a.every is None or row % a.every == a.offset)
        if sel and box:
            p = traj.get((ts, dev))
            if p is None:
                for (rig_id, sensor), t in rig.items():
                    if sensor == dev and (ts, rig_id) in traj:
                        p = mul(t, traj[(ts, rig_id)])
                        break
            if p is None:
                sys.exit('split_kapture: no pose for %s at %d' % (dev, ts))
            c = centre(p)
            sel = all(box[i] <= c[i] <= box[i + 3] for i in range(3))
        if sel != a.invert:
            if a.prefix:
                f[2] = a.prefix + f[2]
                r = ', '.join(f) + '\n'
            kept.append(r)
            kept_times.add(ts)
    with open(os.path.join(d, 'records_camera.txt'), 'w') as f:
        f.writelines(rec_h + kept)
    with open(os.path.join(d, 'trajectories.txt'), 'w') as f:
        f.writelines(traj_h + [r for r in traj_rows if int(fields(r)[0]) in kept_times])
    for name in ('sensors.txt', 'rigs.txt'):
        src = os.path.join(s, name)
        if os.path.exists(src):
            with open(src) as i, open(os.path.join(d, name), 'w') as o:
                o.write(i.read())
    data = os.path.abspath(os.path.join(s, 'records_data'))
    link = os.path.join(d, 'records_data')
    if not a.prefix:
        if not os.path.lexists(link):
            os.symlink(data, link)
    else:
        for r in kept:
            name = fields(r)[2]
            path = os.path.join(link, name)
            os.makedirs(os.path.dirname(path), exist_ok=True)
            if not os.path.lexists(path):
                os.symlink(os.path.join(data, name[len(a.prefix):]), path)
    print(len(kept))


if __name__ == '__main__':
    main()
