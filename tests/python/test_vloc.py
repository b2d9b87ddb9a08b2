"""The Python module `vloc` against ground truth, bad input and threads.

Run by ctest (python_binding) with PYTHONPATH at build/python and
VLOC_TEST_MAP, VLOC_TEST_QUERY_PGM and VLOC_DATASETS_DIR set; the tests that
need the shared datasets skip where they are absent.
"""
import math
import os
import re
import threading
import time

import numpy as np
import pytest

import vloc

MAP = os.environ.get("VLOC_TEST_MAP", "")
QUERY_PGM = os.environ.get("VLOC_TEST_QUERY_PGM", "")
DATASETS = os.environ.get("VLOC_DATASETS_DIR", "")
QUERY_TS = "267"  # the C API tests' virtual-gallery query (its PGM is QUERY_PGM)

needs_data = pytest.mark.skipif(
    not (os.path.isfile(MAP) and os.path.isfile(QUERY_PGM)),
    reason="the virtual-gallery test map or query PGM is absent (../shared/datasets)")


def read_pgm(path):
    raw = open(path, "rb").read()
    m = re.match(rb"P5\s+(\d+)\s+(\d+)\s+(\d+)\s", raw)
    assert m, path + " is not a binary PGM"
    w, h = int(m.group(1)), int(m.group(2))
    return np.frombuffer(raw, np.uint8, w * h, m.end()).reshape(h, w)


def kapture_rows(path):
    rows = {}
    for line in open(path):
        if line.startswith("#") or not line.strip():
            continue
        f = [x.strip() for x in line.split(",")]
        rows.setdefault(f[0], f)
    return rows


def query_truth():
    """Intrinsics, accelerometer and world-to-camera pose of query 267 (kapture)."""
    s = os.path.join(DATASETS, "virtual-gallery", "query", "sensors")
    traj = kapture_rows(os.path.join(s, "trajectories.txt"))[QUERY_TS]
    cam = kapture_rows(os.path.join(s, "sensors.txt"))[traj[1]]
    acc = kapture_rows(os.path.join(s, "records_accelerometer.txt"))[QUERY_TS]
    qw, qx, qy, qz, tx, ty, tz = map(float, traj[2:9])
    assert cam[3] == "PINHOLE"
    K = np.array([[float(cam[6]), 0, float(cam[8])], [0, float(cam[7]), float(cam[9])], [0, 0, 1]])
    return K, np.array([float(x) for x in acc[2:5]]), quat_to_r(qw, qx, qy, qz), np.array([tx, ty, tz])


def quat_to_r(w, x, y, z):
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def pose_error(r, R_gt, t_gt):
    c, c_gt = -r.R.T @ r.t, -R_gt.T @ t_gt
    cos = (np.trace(r.R @ R_gt.T) - 1) / 2
    return np.linalg.norm(c - c_gt), math.degrees(math.acos(max(-1.0, min(1.0, cos))))


@pytest.fixture(scope="module")
def gallery():
    return vloc.Map(MAP)


@needs_data
def test_localises_a_shared_query_within_025m_2deg(gallery):
    K, acc, R_gt, t_gt = query_truth()
    grey = read_pgm(QUERY_PGM)
    loc = vloc.Localizer(gallery)
    for image, kw in [(grey, {}), (np.dstack([grey] * 3), {"format": "rgb"}),
                      (np.dstack([grey] * 3 + [np.full_like(grey, 255)]), {})]:
        r = loc.localize(image, K, gravity=acc, gravity_kind="accelerometer", **kw)
        assert r.ok and r.status == vloc.Status.OK
        dist, ang = pose_error(r, R_gt, t_gt)
        print(f"query {QUERY_TS} {image.shape}: {dist * 100:.1f} cm, {ang:.2f} deg, "
              f"{r.inliers} inliers, confidence {r.confidence:.2f}, {r.times['total_ms']:.1f} ms")
        assert dist < 0.25 and ang < 2.0
        # The pose's parts agree with each other.
        assert np.allclose(r.R @ r.R.T, np.eye(3), atol=1e-9)
        assert np.allclose(r.position, -r.R.T @ r.t, atol=1e-9)
        assert np.allclose(quat_to_r(*r.q), r.R, atol=1e-9)
        assert r.inliers >= 12 and 0 < r.confidence <= 1 and r.features > r.matches > 0
        assert r.db_image_name and r.db_image_name == gallery.image_name(r.db_image)
        assert r.times["total_ms"] > 0 and r.path == "global"
    # The second look's threshold passes through. This query has more than
    # the default's 100 inliers, so only "every pose" gives it the second
    # look, which adds the map's matches around the pose; off, it is the
    # default's answer. The pose stays right either way.
    base = loc.localize(grey, K, gravity=acc, gravity_kind="accelerometer")
    assert base.inliers >= 100
    for rb in (0, 4294967295):
        r2 = vloc.Localizer(gallery, rematch_below_inliers=rb).localize(
            grey, K, gravity=acc, gravity_kind="accelerometer")
        assert r2.ok and pose_error(r2, R_gt, t_gt)[0] < 0.25
        assert r2.inliers > base.inliers if rb else r2.inliers == base.inliers
    # The fine octave passes through: at 640 px it finds more features than
    # the same size without it, and the pose stays right.
    at640 = [vloc.Localizer(gallery, max_image_size=640, fine_octave=f).localize(
        grey, K, gravity=acc, gravity_kind="accelerometer") for f in (False, True)]
    assert all(a.ok and pose_error(a, R_gt, t_gt)[0] < 0.25 for a in at640)
    assert at640[1].features > at640[0].features
    # K as (fx, fy, cx, cy), no gravity, and a prior at the truth.
    r = loc.localize(grey, (K[0, 0], K[1, 1], K[0, 2], K[1, 2]))
    assert r.ok and pose_error(r, R_gt, t_gt)[0] < 0.25
    r = loc.localize(grey, K, prior={"R": R_gt, "t": t_gt, "position_sigma": 0.3,
                                     "rotation_sigma_deg": 5})
    assert r.ok and r.path in ("prior", "prior_then_global")
    assert pose_error(r, R_gt, t_gt)[0] < 0.25
    # The same prior as a quaternion gives the same answer as from R.
    w = math.sqrt(max(0.0, 1 + np.trace(R_gt))) / 2
    q = (w, (R_gt[2, 1] - R_gt[1, 2]) / (4 * w), (R_gt[0, 2] - R_gt[2, 0]) / (4 * w),
         (R_gt[1, 0] - R_gt[0, 1]) / (4 * w))
    rq = loc.localize(grey, K, prior={"q": q, "t": t_gt, "position_sigma": 0.3,
                                      "rotation_sigma_deg": 5})
    assert rq.ok and np.allclose(rq.t, r.t, atol=1e-6)


@needs_data
def test_a_strided_crop_is_read_through_its_stride(gallery):
    # A view into a wider array: rows are strided, pixels packed; the answer
    # equals that of a packed copy of the same pixels.
    K, acc, _, _ = query_truth()
    grey = read_pgm(QUERY_PGM)
    wide = np.zeros((grey.shape[0], grey.shape[1] + 64), np.uint8)
    wide[:, 32:32 + grey.shape[1]] = grey
    view = wide[:, 32:32 + grey.shape[1]]
    assert not view.flags["C_CONTIGUOUS"]
    loc = vloc.Localizer(gallery)
    a = loc.localize(view, K, gravity=acc, gravity_kind="accelerometer")
    b = loc.localize(np.ascontiguousarray(view), K, gravity=acc, gravity_kind="accelerometer")
    assert a.ok and b.ok and np.array_equal(a.t, b.t) and a.inliers == b.inliers


@needs_data
def test_a_localizer_keeps_its_map_alive():
    K, acc, R_gt, t_gt = query_truth()
    loc = vloc.Localizer(vloc.Map(MAP))  # the Map object is dropped at once
    import gc
    gc.collect()
    r = loc.localize(read_pgm(QUERY_PGM), K, gravity=acc, gravity_kind="accelerometer")
    assert r.ok and pose_error(r, R_gt, t_gt)[0] < 0.25


@needs_data
def test_bad_input_raises_with_the_message(gallery):
    K, _, _, _ = query_truth()
    grey = read_pgm(QUERY_PGM)
    loc = vloc.Localizer(gallery)
    with pytest.raises(TypeError, match="uint8"):
        loc.localize(grey.astype(np.float32), K)
    with pytest.raises(ValueError, match="HxW"):
        loc.localize(np.zeros((64, 64, 2), np.uint8), K)
    with pytest.raises(ValueError, match="3x3 matrix or"):
        loc.localize(grey, (1.0, 2.0))
    with pytest.raises(ValueError, match="rgb"):
        loc.localize(np.dstack([grey] * 3), K, format="yuv")
    with pytest.raises(vloc.Error, match="finite") as e:
        loc.localize(grey, K, gravity=(float("nan"), 1.0, 0.0))
    assert e.value.status == vloc.Status.INVALID_ARGUMENT
    with pytest.raises(vloc.Error, match="intrinsics") as e:
        loc.localize(grey, (float("nan"), 1000.0, 959.5, 539.5))
    assert e.value.status == vloc.Status.INVALID_ARGUMENT
    with pytest.raises(vloc.Error, match="16") as e:
        loc.localize(np.zeros((8, 8), np.uint8), (8.0, 8.0, 4.0, 4.0))
    assert e.value.status == vloc.Status.INVALID_ARGUMENT
    with pytest.raises(ValueError, match="rematch_below_inliers is out of range"):
        vloc.Localizer(gallery, rematch_below_inliers=-1)
    with pytest.raises(TypeError, match="unknown option 'max_featurez'"):
        vloc.Localizer(gallery, max_featurez=10)
    with pytest.raises(vloc.Error) as e:
        vloc.Localizer(gallery, max_features=0)
    assert e.value.status == vloc.Status.INVALID_ARGUMENT and "max_features" in str(e.value)
    # The localizer is still usable after each refusal.
    r = loc.localize(grey, K)
    assert r.ok and r.refusal is None and not r.retried
    # A blank frame has no pose, and says so. It was refused at the first
    # try, so the oblique retry ran (one more extraction), unless turned off.
    blank = loc.localize(np.full_like(grey, 128), K)
    assert not blank.ok and blank.status == vloc.Status.NOT_LOCALISED
    assert blank.refusal == "no pose" and "no pose" in repr(blank)
    assert blank.retried and blank.extractions >= 2
    once = vloc.Localizer(gallery, oblique_retry=False).localize(np.full_like(grey, 128), K)
    assert not once.ok and not once.retried and once.extractions == blank.extractions - 1


def test_bad_map_files_raise_with_the_status(tmp_path):
    with pytest.raises(vloc.Error, match="cannot open") as e:
        vloc.Map(str(tmp_path / "absent.vloc"))
    assert e.value.status == vloc.Status.IO
    junk = tmp_path / "junk.vloc"
    junk.write_bytes(b"not a map at all, " * 100)
    with pytest.raises(vloc.Error) as e:
        vloc.Map(str(junk))
    assert e.value.status == vloc.Status.MAP_BAD_IDENTIFIER
    if os.path.isfile(MAP):
        data = open(MAP, "rb").read()
        half = tmp_path / "half.vloc"
        half.write_bytes(data[: len(data) // 2])
        with pytest.raises(vloc.Error) as e:
            vloc.Map(str(half))
        assert e.value.status == vloc.Status.MAP_TRUNCATED
        flipped = bytearray(data)
        flipped[len(data) // 2] ^= 0x10
        bad = tmp_path / "flipped.vloc"
        bad.write_bytes(bytes(flipped))
        # Open checks the tables and small sections; a flip in a large one is
        # caught when its block is first read, or by verify().
        with pytest.raises(vloc.Error) as e:
            vloc.Map(str(bad)).verify()
        assert e.value.status in (vloc.Status.MAP_CHECKSUM, vloc.Status.MAP_CORRUPT)
        assert "block" in str(e.value) or "section" in str(e.value)


@needs_data
def test_localize_releases_the_gil(gallery):
    # Two threads, a localizer each. Each call's total_ms is the wall time vloc
    # measured inside the call. With the GIL held for the whole call, the calls
    # could not overlap, so their times would sum to at most the run's wall
    # time; released, they overlap and sum to nearly twice it, whether the two
    # threads get two cores or share one.
    K, acc, R_gt, t_gt = query_truth()
    grey = read_pgm(QUERY_PGM)
    locs = [vloc.Localizer(gallery), vloc.Localizer(gallery)]
    results = [[], []]

    def work(i):
        for _ in range(4):
            results[i].append(locs[i].localize(grey, K, gravity=acc, gravity_kind="accelerometer"))

    threads = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    start = time.perf_counter()
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    wall_ms = (time.perf_counter() - start) * 1000
    inside_ms = sum(r.times["total_ms"] for rs in results for r in rs)
    print(f"8 calls on 2 threads: {inside_ms:.0f} ms inside vloc in {wall_ms:.0f} ms of wall time "
          f"({inside_ms / wall_ms:.2f}x)")
    assert inside_ms > 1.3 * wall_ms, "the calls did not overlap: the GIL is held during localize"
    # Threads do not change answers: every result is the same pose.
    ts = [r.t for rs in results for r in rs]
    assert all(r.ok for rs in results for r in rs)
    assert all(np.array_equal(t, ts[0]) for t in ts)
    assert pose_error(results[0][0], R_gt, t_gt)[0] < 0.25


@needs_data
def test_tracker_gives_a_pose_per_frame(gallery):
    K, acc, R_gt, t_gt = query_truth()
    grey = read_pgm(QUERY_PGM)
    tr = vloc.Tracker(gallery)
    states = []
    for i in range(3):
        r = tr.push(i / 30.0, grey, K, gravity=acc, gravity_kind="accelerometer")
        states.append(r.state)
        assert r.has_pose and np.linalg.norm(r.position - (-R_gt.T @ t_gt)) < 0.25
        assert r.fix.ok and r.fix.db_image_name == gallery.image_name(r.fix.db_image)
    assert states[0] == "relocalised" and "tracking" in states[1:]
    with pytest.raises(vloc.Error, match="increase"):
        tr.push(0.0, grey, K)
