#!/usr/bin/env python3
"""fdemd under load: the figures of docs/service.md ("Load"). A benchmark,
not a test: it prints what it measured.

usage: load_bench.py FDEMD [STREAMS]     (STREAMS: concurrent stream clients, default 1000)

  1. /health: requests per second, 8 clients on kept-alive connections;
  2. /jobs with 10,000 jobs in the store: p50 and p99 latency of a page of 100;
  3. STREAMS event-stream clients on one running job: all admitted and fed,
     the daemon's resident memory per client, /health latency meanwhile."""
import http.client
import json
import os
import shutil
import socket
import sqlite3
import sys
import threading
import time
import uuid

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from fdemd_harness import Daemon, scene  # noqa: E402

FDEMD = sys.argv[1]
STREAMS = int(sys.argv[2]) if len(sys.argv) > 2 else 1000


def rss_kb(pid):
    for line in open("/proc/%d/status" % pid):
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    return 0


def health_rps(d, clients=8, seconds=5.0):
    counts = [0] * clients

    def run(k):
        c = http.client.HTTPConnection(d.host, d.port, timeout=10)
        t_end = time.time() + seconds
        while time.time() < t_end:
            c.request("GET", "/api/v1/health")
            c.getresponse().read()
            counts[k] += 1
        c.close()
    ts = [threading.Thread(target=run, args=(k,)) for k in range(clients)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    return sum(counts) / seconds


def latency(d, path, n=200):
    c = http.client.HTTPConnection(d.host, d.port, timeout=30)
    out = []
    for _ in range(n):
        t0 = time.perf_counter()
        c.request("GET", path)
        c.getresponse().read()
        out.append(time.perf_counter() - t0)
    c.close()
    out.sort()
    return out[len(out) // 2], out[int(0.99 * len(out)) - 1]


d = Daemon(FDEMD, args=["--workers", "1", "--max-connections", str(2 * STREAMS + 64), "--max-streams", str(STREAMS)]).start()
try:
    print("health: %.0f requests/s (8 clients, kept-alive)" % health_rps(d), flush=True)

    # 10,000 finished jobs, written straight into the store while the daemon is down.
    d.stop()
    db = sqlite3.connect(os.path.join(d.data_dir, "fdemd.sqlite3"))
    text = json.dumps(scene())
    now = "2026-12-22T00:00:00.000Z"
    db.executemany("INSERT INTO jobs(id, name, scene, state, message, created, updated, finished, progress)"
                   " VALUES (?, 'tiny_injection', ?, 'successful', 'finished', ?, ?, ?, 100)",
                   [(str(uuid.uuid4()), text, now, now, now) for _ in range(10000)])
    db.commit()
    db.close()
    d.start()
    p50, p99 = latency(d, "/api/v1/jobs?limit=100")
    print("jobs (10,000 in the store, pages of 100): p50 %.1f ms, p99 %.1f ms" % (1e3 * p50, 1e3 * p99), flush=True)

    jid = d.submit(scene(end_time=0.2))
    d.wait(jid, states=("running",))
    time.sleep(1)
    base_rss = rss_kb(d.proc.pid)
    socks, admitted = [], 0
    for _ in range(STREAMS):
        sk = socket.create_connection((d.host, d.port), timeout=30)
        sk.sendall(("GET /api/v1/jobs/%s/stream HTTP/1.1\r\nHost: 127.0.0.1:%d\r\n\r\n" % (jid, d.port)).encode())
        socks.append(sk)
    for sk in socks:
        try:
            admitted += b" 200 " in sk.recv(4096).split(b"\r\n")[0]
        except OSError:
            pass
    time.sleep(3)
    fed = 0
    for sk in socks:
        sk.settimeout(5)
        try:
            fed += len(sk.recv(1 << 16)) > 0
        except OSError:
            pass
    rss = rss_kb(d.proc.pid)
    p50, p99 = latency(d, "/api/v1/health", n=100)
    print("streams: %d of %d admitted, %d received events within 3 s; daemon RSS %.0f -> %.0f MB, %.0f kB per client; "
          "/health meanwhile p50 %.1f ms, p99 %.1f ms" % (admitted, STREAMS, fed, base_rss / 1024, rss / 1024,
                                                          (rss - base_rss) / max(1, admitted), 1e3 * p50, 1e3 * p99))
    if admitted < STREAMS:
        print("the daemon's log about refused clients:\n" + "\n".join(
            l for l in d.log().splitlines() if "warn" in l or "error" in l)[-1500:])
    for sk in socks:
        sk.close()
    d.request("DELETE", "/api/v1/jobs/" + jid)
finally:
    d.stop()
    shutil.rmtree(d.data_dir, ignore_errors=True)
