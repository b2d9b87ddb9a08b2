#!/usr/bin/env python3
"""Seeds for fuzz_colmap_binary: small valid COLMAP binary models, each as one
input (cameras.bin's length as 4 bytes little endian, cameras.bin, images.bin). Usage: colmap_binary_seeds.py DIR"""
import os
import struct
import sys

PARAMS = {0: 3, 1: 4, 2: 4, 3: 5, 4: 8}


def model(cams, images):
    c = struct.pack("<Q", len(cams))
    for cid, mid, w, h in cams:
        c += struct.pack("<iiQQ", cid, mid, w, h)
        c += struct.pack("<%dd" % PARAMS[mid], *([500.0, 500.0, w / 2, h / 2, 0.01, -0.02, 0.001, 0.002][: PARAMS[mid]]))
    i = struct.pack("<Q", len(images))
    for iid, cid, name, npts in images:
        i += struct.pack("<I7dI", iid, 1, 0, 0, 0, 0.5, -1, 2, cid) + name.encode() + b"\0"
        i += struct.pack("<Q", npts)
        for k in range(npts):
            i += struct.pack("<ddq", 10.0 * k, 20.0, k - 1)
    return struct.pack("<I", len(c)) + c + i


def main():
    out = sys.argv[1]
    os.makedirs(out, exist_ok=True)
    seeds = [
        model([(1, 1, 640, 480)], [(1, 1, "a.jpg", 0)]),
        model([(1, 0, 320, 240), (2, 4, 1920, 1080)], [(1, 1, "x/b.png", 2), (7, 2, "c d.jpg", 1)]),
        model([(3, 2, 100, 100), (4, 3, 50, 60)], [(2, 3, "e", 3), (3, 4, "f", 0), (4, 3, "g", 1)]),
    ]
    for k, s in enumerate(seeds):
        with open(os.path.join(out, "seed%d" % k), "wb") as f:
            f.write(s)


if __name__ == "__main__":
    main()
