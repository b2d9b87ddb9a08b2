#!/usr/bin/env python3
"""Loopback load test of localize_server (issue 14, part 5).

Starts a real localize_server on the virtual-gallery test map, warms it up,
then runs 16 concurrent clients of 25 requests each, mixing: valid query
images (the pose checked against the ground truth, within 0.25 m and 2 deg),
noise images (must be "not localised"), bad parameters, malformed HTTP,
oversized bodies (declared and sent), slow senders and GET /health. Every
response is checked (status code and JSON body). Fails when any check fails,
when the server dies, when its resident memory after the run is more than 20%
above its resident memory after the warm-up, or when it does not stop on
SIGTERM. Prints p50/p99 latency per request class.

With --tls the same runs over HTTPS: the test makes a self-signed certificate
with the openssl command, starts the server with --cert and --key, and every
client (raw sockets included) speaks TLS and checks the certificate; two more
request classes then run: plain HTTP to the HTTPS port (must get a plain 400
that says so) and a client that never starts its handshake (must be dropped
within the header timeout). With --extra-map the server serves that map too
(after the gallery's): every valid answer must come from map 0.

Exit 77 (skipped) when the dataset is absent. Python standard library only.
"""
import argparse
import http.client
import json
import math
import os
import random
import signal
import shutil
import socket
import ssl
import struct
import subprocess
import sys
import tempfile
import threading
import time
import zlib

CLIENTS = 16
REQUESTS = 25
MAX_BODY_MB = 2
HEADER_TIMEOUT_S = 1.0
CONNECTIONS = 64
TLS = None  # the clients' ssl.SSLContext with --tls


def connect(port, timeout):
    """A client socket to the server, over TLS with --tls."""
    s = socket.create_connection(("127.0.0.1", port), timeout=timeout)
    return TLS.wrap_socket(s, server_hostname="127.0.0.1") if TLS else s


def quat_to_r(qw, qx, qy, qz):
    n = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    qw, qx, qy, qz = qw / n, qx / n, qy / n, qz / n
    return [[1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qz * qw), 2 * (qx * qz + qy * qw)],
            [2 * (qx * qy + qz * qw), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qx * qw)],
            [2 * (qx * qz - qy * qw), 2 * (qy * qz + qx * qw), 1 - 2 * (qx * qx + qy * qy)]]


def centre(r, t):
    return [-sum(r[k][i] * t[k] for k in range(3)) for i in range(3)]


def rotation_error_deg(ra, rb):
    # angle of ra * rb^T
    tr = sum(ra[i][k] * rb[i][k] for i in range(3) for k in range(3))
    return math.degrees(math.acos(max(-1.0, min(1.0, (tr - 1) / 2))))


def kapture_rows(path):
    rows = []
    with open(path) as f:
        for line in f:
            line = line.strip()
            if line and not line.startswith("#"):
                rows.append([c.strip() for c in line.split(",")])
    return rows


def load_queries(query_dir):
    s = os.path.join(query_dir, "sensors")
    cams = {r[0]: [float(v) for v in r[6:10]] for r in kapture_rows(os.path.join(s, "sensors.txt"))
            if len(r) >= 10 and r[2] == "camera"}
    poses = {(r[0], r[1]): [float(v) for v in r[2:9]]
             for r in kapture_rows(os.path.join(s, "trajectories.txt"))}
    accel = {r[0]: r[2:5] for r in kapture_rows(os.path.join(s, "records_accelerometer.txt"))}
    queries = []
    for ts, dev, rel in kapture_rows(os.path.join(s, "records_camera.txt")):
        qw, qx, qy, qz, tx, ty, tz = poses[(ts, dev)]
        r = quat_to_r(qw, qx, qy, qz)
        with open(os.path.join(s, "records_data", rel), "rb") as f:
            data = f.read()
        fx, fy, cx, cy = cams[dev]
        queries.append({"name": rel, "jpeg": data, "R": r, "C": centre(r, [tx, ty, tz]),
                        "url": "/localize?fx=%r&fy=%r&cx=%r&cy=%r&gravity=%s" % (
                            fx, fy, cx, cy, ",".join(accel[ts]))})
    return queries


def noise_png(w, h, seed):
    rnd = random.Random(seed)
    raw = b"".join(b"\x00" + bytes(rnd.getrandbits(8) for _ in range(3 * w)) for _ in range(h))

    def chunk(kind, data):
        return (struct.pack(">I", len(data)) + kind + data +
                struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF))
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)) +
            chunk(b"IDAT", zlib.compress(raw, 1)) + chunk(b"IEND", b""))


def rss_kb(pid):
    with open("/proc/%d/status" % pid) as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    return -1


class RssPeak:
    """The highest VmRSS of `pid` while sampled every 20 ms. Between requests the
    server's resident size swings by about 28 MB (a large request buffer held
    or trimmed), so a single reading after a round may land on either side of
    the swing; the peak over a round does not, and a leak raises it round by
    round."""

    def __init__(self, pid):
        self.pid, self.peak, self.stop = pid, rss_kb(pid), threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self):
        while not self.stop.wait(0.02):
            try:
                self.peak = max(self.peak, rss_kb(self.pid))
            except OSError:
                return

    def done(self):
        self.stop.set()
        self.thread.join()
        return max(self.peak, rss_kb(self.pid))


class Check(Exception):
    pass


def parse_json(body):
    try:
        return json.loads(body)
    except ValueError:
        raise Check("body is not JSON: %r" % body[:200])


def expect_error(code, body, want_code, text):
    if code != want_code:
        raise Check("expected %d, got %d: %r" % (want_code, code, body[:300]))
    j = parse_json(body)
    if not isinstance(j, dict) or j.get("code") != want_code or text not in j.get("error", ""):
        raise Check("expected an error body with %r, got %r" % (text, body[:300]))


def raw_exchange(port, chunks, timeout=20.0, pause=0.0):
    """Sends `chunks` (with `pause` seconds between them) on a fresh socket and
    reads until the server closes or a whole response is in. Returns
    (status, body, seconds from the first byte sent to the response)."""
    s = connect(port, timeout)
    t0 = time.monotonic()
    data = b""
    try:
        for i, c in enumerate(chunks):
            if i and pause:
                time.sleep(pause)
            try:
                s.sendall(c)
            except (BrokenPipeError, ConnectionResetError, ssl.SSLError):
                break  # the server answered and closed early: read what it sent
        while True:
            try:
                b = s.recv(65536)
            except (ConnectionResetError, ssl.SSLError):
                break
            if not b:
                break
            data += b
            head, sep, rest = data.partition(b"\r\n\r\n")
            if sep:
                length = None
                for line in head.split(b"\r\n")[1:]:
                    k, _, v = line.partition(b":")
                    if k.strip().lower() == b"content-length":
                        length = int(v.strip())
                if length is not None and len(rest) >= length:
                    break
    finally:
        s.close()
    elapsed = time.monotonic() - t0
    head, _, body = data.partition(b"\r\n\r\n")
    line = head.split(b"\r\n")[0].split(b" ")
    if len(line) < 2:
        raise Check("no HTTP response (got %r)" % data[:100])
    return int(line[1]), body.decode("utf-8", "replace"), elapsed


class Client:
    def __init__(self, port, queries, index, stats, failures, lock):
        self.port, self.queries, self.index = port, queries, index
        self.stats, self.failures, self.lock = stats, failures, lock
        self.conn = None

    def http(self, method, url, body=None, headers=None):
        for attempt in range(2):
            if self.conn is None:
                if TLS:
                    self.conn = http.client.HTTPSConnection("127.0.0.1", self.port, timeout=120,
                                                            context=TLS)
                else:
                    self.conn = http.client.HTTPConnection("127.0.0.1", self.port, timeout=120)
            try:
                self.conn.request(method, url, body=body, headers=headers or {})
                r = self.conn.getresponse()
                data = r.read().decode("utf-8", "replace")
                if r.getheader("Connection", "").lower() == "close":
                    self.conn.close()
                    self.conn = None
                return r.status, data, r
            except (http.client.RemoteDisconnected, ConnectionResetError, BrokenPipeError,
                    ssl.SSLEOFError, ssl.SSLZeroReturnError):
                # A keep-alive connection the server closed while idle: retry once, fresh.
                # (Over TLS, writing to it is an SSLEOFError, Python's broken pipe there.)
                self.conn.close()
                self.conn = None
                if attempt:
                    raise
        raise Check("unreachable")

    def valid(self, i):
        q = self.queries[(self.index + i) % len(self.queries)]
        code, body, _ = self.http("POST", q["url"], q["jpeg"], {"Content-Type": "image/jpeg"})
        if code != 200:
            raise Check("%s: %d %s" % (q["name"], code, body[:300]))
        j = parse_json(body)
        if j.get("status") != "ok":
            raise Check("%s: not localised: %s" % (q["name"], body[:300]))
        if not isinstance(j.get("confidence_calibrated"), bool):
            raise Check("no confidence_calibrated in %s" % body[:300])
        if not isinstance(j.get("map"), dict) or j["map"].get("index") != 0:
            raise Check("%s: answered by map %r, not the gallery's (0)" % (q["name"], j.get("map")))
        r = quat_to_r(j["qw"], j["qx"], j["qy"], j["qz"])
        c = centre(r, [j["tx"], j["ty"], j["tz"]])
        dp = math.dist(c, q["C"])
        dr = rotation_error_deg(r, q["R"])
        if dp > 0.25 or dr > 2.0:
            raise Check("%s: %.3f m, %.2f deg from the ground truth" % (q["name"], dp, dr))

    def noise(self, i):
        png = NOISE[(self.index + i) % len(NOISE)]
        code, body, _ = self.http("POST", "/localize?fx=300&fy=300&cx=159.5&cy=119.5", png,
                                  {"Content-Type": "image/png"})
        if code != 200 or parse_json(body).get("status") != "not localised":
            raise Check("noise: %d %s" % (code, body[:300]))

    def health(self, i):
        code, body, _ = self.http("GET", "/health")
        if code != 200 or parse_json(body).get("status") != "ok":
            raise Check("health: %d %s" % (code, body[:300]))

    def bad_params(self, i):
        code, body, _ = self.http("POST", "/localize?fy=300&cx=1&cy=1", NOISE[0], {"Content-Type": "image/png"})
        expect_error(code, body, 400, "missing fx")
        code, body, _ = self.http("POST", "/localize?fx=300&fy=300&cx=1&cy=1", b"GIF89a...",
                                  {"Content-Type": "image/gif"})
        expect_error(code, body, 400, "neither JPEG nor PNG")

    def malformed(self, i):
        variants = [b"GARBAGE\r\n\r\n",
                    b"POST /localize HTTP/1.1\r\nHost: x\r\nContent-Length: abc\r\n\r\n",
                    b"GET /health HTTP/1.1\r\nX-Long: " + b"a" * 9000 + b"\r\n\r\n",
                    b"\x00\xff\x10 / HTTP/9.9\r\n\r\n"]
        v = variants[(self.index + i) % len(variants)]
        code, body, _ = raw_exchange(self.port, [v])
        if code != 400:
            raise Check("malformed %r: %d %s" % (v[:40], code, body[:200]))
        parse_json(body)

    def oversized(self, i):
        length = (MAX_BODY_MB << 20) + 1
        head = ("POST /localize?fx=1&fy=1&cx=1&cy=1 HTTP/1.1\r\nHost: x\r\nContent-Type: image/jpeg\r\n"
                "Content-Length: %d\r\n\r\n" % length).encode()
        # Declared and never sent (must be answered at once), or sent whole.
        chunks = [head] if (self.index + i) % 2 else [head, b"\x55" * length]
        code, body, _ = raw_exchange(self.port, chunks)
        expect_error(code, body, 413, "larger than %d MB" % MAX_BODY_MB)

    def slow(self, i):
        # A header byte every 0.3 s: cut off after the header timeout with a 408.
        text = b"GET /health HTTP/1.1\r\nHost: x\r\nX-Slow: " + b"a" * 40 + b"\r\n\r\n"
        code, body, elapsed = raw_exchange(self.port, [bytes([b]) for b in text], pause=0.3)
        expect_error(code, body, 408, "did not arrive in time")
        if elapsed > HEADER_TIMEOUT_S + 5:
            raise Check("slow sender held %.1f s" % elapsed)

    def plain(self, i):
        # Plain HTTP to the HTTPS port: a plain-text 400 that says so.
        s = socket.create_connection(("127.0.0.1", self.port), timeout=20)
        try:
            s.sendall(b"GET /health HTTP/1.1\r\nHost: x\r\n\r\n")
            data = b""
            while True:
                b = s.recv(65536)
                if not b:
                    break
                data += b
        except ConnectionResetError:
            pass
        finally:
            s.close()
        head, _, body = data.partition(b"\r\n\r\n")
        if not head.startswith(b"HTTP/1.1 400"):
            raise Check("plain HTTP to the HTTPS port: %r" % data[:200])
        expect_error(400, body.decode("utf-8", "replace"), 400, "serves HTTPS")

    def silent(self, i):
        # A TCP connection that never starts its TLS handshake: dropped in time.
        s = socket.create_connection(("127.0.0.1", self.port), timeout=30)
        t0 = time.monotonic()
        try:
            while s.recv(4096):
                pass
        except ConnectionResetError:
            pass
        finally:
            s.close()
        elapsed = time.monotonic() - t0
        if elapsed > HEADER_TIMEOUT_S + 5:
            raise Check("a client without a handshake held its connection %.1f s" % elapsed)

    def run(self, plan):
        for i, kind in enumerate(plan):
            t0 = time.monotonic()
            try:
                getattr(self, kind)(i)
                ok = True
            except Check as e:
                ok = False
                with self.lock:
                    self.failures.append("client %d request %d (%s): %s" % (self.index, i, kind, e))
            except Exception as e:  # a connection error is a failure too
                ok = False
                with self.lock:
                    self.failures.append("client %d request %d (%s): %s: %s" % (
                        self.index, i, kind, type(e).__name__, e))
                if self.conn:
                    self.conn.close()
                    self.conn = None
            with self.lock:
                self.stats.setdefault(kind, []).append((time.monotonic() - t0, ok))
        if self.conn:
            self.conn.close()


NOISE = []


def plan_for(index, n):
    # At least one valid image per client; the rest a fixed mix, shuffled per client.
    kinds = (["valid"] * 2 + ["noise"] * 4 + ["health"] * 6 + ["bad_params"] * 3 +
             ["malformed"] * 4 + ["oversized"] * 3 + ["slow"] * 3)
    if TLS:  # two of the health requests become the HTTPS-only classes
        kinds = kinds[:2 + 4 + 4] + ["plain", "silent"] + kinds[2 + 4 + 6:]
    kinds = (kinds * (n // len(kinds) + 1))[:n]
    rnd = random.Random(1000 + index)
    rnd.shuffle(kinds)
    return kinds


def run_clients(port, queries, plans):
    stats, failures, lock = {}, [], threading.Lock()
    threads = [threading.Thread(target=Client(port, queries, i, stats, failures, lock).run, args=(p,))
               for i, p in enumerate(plans)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    return stats, failures


def percentile(values, p):
    v = sorted(values)
    return v[min(len(v) - 1, max(0, int(math.ceil(p / 100.0 * len(v))) - 1))]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--server", required=True)
    ap.add_argument("--map", required=True)
    ap.add_argument("--query", required=True)
    ap.add_argument("--max-image-size", default="960")
    ap.add_argument("--tls", action="store_true", help="over HTTPS, with a certificate made here")
    ap.add_argument("--extra-map", help="a second map for the server, after the gallery's")
    a = ap.parse_args()
    if not os.path.isdir(a.query):
        print("server_load_test: %s is absent; skipped" % a.query)
        return 77
    if not os.path.isfile(a.map):
        print("server_load_test: the build_test_maps fixture did not build %s" % a.map)
        return 1
    queries = load_queries(a.query)
    NOISE.extend(noise_png(320, 240, s) for s in range(4))

    tmp = tempfile.mkdtemp(prefix="vloc_load_")
    port_file = os.path.join(tmp, "port")
    extra = []
    if a.extra_map:
        if not os.path.isfile(a.extra_map):
            print("server_load_test: the build_test_maps fixture did not build %s" % a.extra_map)
            return 1
        extra += ["--map", a.extra_map]
    if a.tls:
        global TLS
        if not shutil.which("openssl"):
            print("server_load_test: --tls needs the openssl command (apt-get install openssl)")
            return 1
        cert, key = os.path.join(tmp, "cert.pem"), os.path.join(tmp, "key.pem")
        subprocess.run(["openssl", "req", "-x509", "-newkey", "ec", "-pkeyopt",
                        "ec_paramgen_curve:prime256v1", "-nodes", "-subj", "/CN=localhost",
                        "-addext", "subjectAltName=IP:127.0.0.1,DNS:localhost", "-days", "2",
                        "-keyout", key, "-out", cert], check=True, capture_output=True)
        TLS = ssl.SSLContext(ssl.PROTOCOL_TLS_CLIENT)
        TLS.load_verify_locations(cert)
        extra += ["--cert", cert, "--key", key]
        print("server_load_test: over HTTPS, certificate %s" % cert)
    proc = subprocess.Popen([a.server, "--map", a.map] + extra + ["--port", "0", "--port-file", port_file,
                             "--threads", "2", "--connections", str(CONNECTIONS), "--quiet",
                             "--max-body-mb", str(MAX_BODY_MB), "--max-image-size", a.max_image_size,
                             "--header-timeout", str(HEADER_TIMEOUT_S), "--read-timeout", "1",
                             "--body-timeout", "5", "--busy-timeout", "120", "--max-seconds", "600"])
    try:
        deadline = time.monotonic() + 60
        while not os.path.exists(port_file):
            if proc.poll() is not None or time.monotonic() > deadline:
                print("server_load_test: the server did not start")
                return 1
            time.sleep(0.05)
        port = int(open(port_file).read())

        # Warm-up: one round of the same mix (shuffled otherwise), checked like
        # the run. A shorter one (each class once per client) leaves the
        # resident size about 28 MB short of where it then stays, round after
        # round: the 64 connection threads' stacks and buffers are first
        # touched over a full round.
        t0 = time.monotonic()
        warm_peak = RssPeak(proc.pid)
        _, warm_failures = run_clients(port, queries, [plan_for(100 + i, REQUESTS) for i in range(CLIENTS)])
        # Then a request on every connection thread at once (each holds its
        # thread while its headers are incomplete), so that each thread's
        # stack and malloc arena exist before the measurement.
        held = []
        for _ in range(CONNECTIONS):
            s = connect(port, 20)
            s.sendall(b"GET /health HTTP/1.1\r\nHost: x\r\n")
            held.append(s)
        time.sleep(0.3)
        for s in held:
            s.sendall(b"\r\n")
        for s in held:
            if not s.recv(16).startswith(b"HTTP/1.1 200"):
                warm_failures.append("warm-up: a held /health request failed")
            s.close()
        rss_warm = warm_peak.done()
        print("warm-up: %d clients x %d requests in %.1f s, peak VmRSS %d kB" % (
            CLIENTS, REQUESTS, time.monotonic() - t0, rss_warm))

        t0 = time.monotonic()
        run_peak = RssPeak(proc.pid)
        stats, failures = run_clients(port, queries, [plan_for(i, REQUESTS) for i in range(CLIENTS)])
        wall = time.monotonic() - t0
        alive = proc.poll() is None
        rss_after = run_peak.done() if alive else -1
        failures = warm_failures + failures

        print("load: %d clients x %d requests in %.1f s" % (CLIENTS, REQUESTS, wall))
        print("%-11s %6s %6s %10s %10s %10s" % ("class", "count", "fail", "p50 ms", "p99 ms", "max ms"))
        for kind in sorted(stats):
            t = [s[0] * 1000 for s in stats[kind]]
            bad = sum(1 for s in stats[kind] if not s[1])
            print("%-11s %6d %6d %10.1f %10.1f %10.1f" % (kind, len(t), bad, percentile(t, 50),
                                                          percentile(t, 99), max(t)))
        print("peak VmRSS during warm-up %d kB, during the run %d kB (%+.1f%%)" % (
            rss_warm, rss_after, 100.0 * (rss_after - rss_warm) / max(1, rss_warm)))
        if not alive:
            failures.append("the server died during the run (exit %s)" % proc.returncode)
        elif rss_after > 1.2 * rss_warm:
            failures.append("resident memory grew more than 20%% (%d -> %d kB)" % (rss_warm, rss_after))
        if alive:
            t0 = time.monotonic()
            proc.send_signal(signal.SIGTERM)
            try:
                rc = proc.wait(15)
                print("SIGTERM: exit %d after %.2f s" % (rc, time.monotonic() - t0))
                if rc != 0:
                    failures.append("exit status %d on SIGTERM" % rc)
            except subprocess.TimeoutExpired:
                failures.append("the server did not stop within 15 s of SIGTERM")
        for f in failures[:40]:
            print("FAIL: " + f)
        if failures:
            print("server_load_test: %d failures" % len(failures))
            return 1
        print("server_load_test: every response as expected")
        return 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        for n in os.listdir(tmp):
            os.remove(os.path.join(tmp, n))
        os.rmdir(tmp)


if __name__ == "__main__":
    sys.exit(main())
