#!/usr/bin/env python3
"""Soak: 100 jobs submitted over time, with random cancels, random kill -9 of
the daemon and of jobs' simulation processes (issue 20). At the end every
job is terminal, every stream ends with one "done" and has no repeated event
number, and every successful job's history equals the CLI's for its scene.

usage: soak_test.py FDEMD FDEM [JOBS]"""
import csv
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from fdemd_harness import CONTRACT, Daemon, read_sse, scene  # noqa: E402

FDEMD, FDEM = sys.argv[1], sys.argv[2]
N = int(sys.argv[3]) if len(sys.argv) > 3 else 100
rng = random.Random(20261222)  # the same soak every time: a failure can be replayed
failures = 0


def check(cond, what, detail=""):
    global failures
    print(("ok   " if cond else "FAIL ") + what + ("" if cond else " %s" % (detail,)), flush=True)
    failures += not cond


def cli_history(s):
    d = tempfile.mkdtemp(prefix="fdem-soak-ref-")
    json.dump(s, open(os.path.join(d, "scene.json"), "w"))
    subprocess.run([FDEM, "run", os.path.join(d, "scene.json"), "--out", os.path.join(d, "out"), "--quiet", "--threads", "1"],
                   check=True, stdout=subprocess.DEVNULL)
    rows = [float(r["pressure"]) for r in csv.DictReader(open(os.path.join(d, "out", "history.csv")))]
    shutil.rmtree(d)
    return rows


variants = [scene(end_time=0.0006), scene(end_time=0.0012, output_interval=0.0002)]
reference = [cli_history(v) for v in variants]
d = Daemon(FDEMD, args=["--workers", "2", "--queue-max", "200", "--max-starts", "50"]).start()
jobs = {}  # id -> variant
kills = {"daemon": 0, "solver": 0, "cancel": 0}
for k in range(N):
    v = rng.randrange(len(variants))
    jobs[d.submit(variants[v])] = v
    r = rng.random()
    if r < 0.08:  # kill -9 the daemon, start it again
        d.stop(signal.SIGKILL)
        kills["daemon"] += 1
        d.start()
    elif r < 0.14:  # kill -9 one simulation process
        out = subprocess.run(["pgrep", "-f", "--", "--run-job .*%s/jobs/" % d.data_dir], capture_output=True, text=True).stdout.split()
        if out:
            os.kill(int(rng.choice(out)), signal.SIGKILL)
            kills["solver"] += 1
    elif r < 0.22:  # cancel a random job
        d.request("DELETE", "/api/v1/jobs/" + rng.choice(list(jobs)))
        kills["cancel"] += 1
    time.sleep(rng.random() * 0.3)
print("soak: %d jobs, %s" % (N, kills), flush=True)

deadline = time.time() + 900
states = {}
for jid in jobs:
    j = d.wait(jid, timeout=max(1, deadline - time.time()))
    states[jid] = j["status"]
check(all(s in ("successful", "failed", "dismissed") for s in states.values()), "every job is terminal",
      {s: list(states.values()).count(s) for s in set(states.values())})
bad_streams, bad_history, failed_why = [], [], set()
for jid, v in jobs.items():
    st, events = read_sse(d, jid, timeout=60)
    ids = [e[0] for e in events]
    dones = [e for e in events if e[1] == "done"]
    if st != 200 or len(dones) != 1 or events[-1][1] != "done" or len(ids) != len(set(ids)) or ids != sorted(ids):
        bad_streams.append((jid, st, len(dones)))
    if states[jid] == "successful":
        h = d.request("GET", "/api/v1/jobs/%s/history" % jid)[2]["data"]["pressure"]
        if len(h) != len(reference[v]) or any(abs(a - b) > 1e-8 * max(1.0, abs(b)) for a, b in zip(h, reference[v])):
            bad_history.append(jid)
    elif states[jid] == "failed":
        failed_why.add(d.job(jid)["message"])
check(not bad_streams, "every stream ends with one done, event numbers increasing, none repeated", bad_streams[:5])
n_ok = list(states.values()).count("successful")
check(n_ok > N / 2 and not bad_history, "every successful job's history equals the CLI's (%d jobs)" % n_ok, bad_history[:5])
check(all("crashed" in m or "simulation process" in m for m in failed_why), "jobs failed only where a solver was killed",
      failed_why)
d.stop()
shutil.rmtree(d.data_dir)
print("soak: %d failed; %d answers checked against api/openapi.yaml, %d disagreed" % (failures, CONTRACT.checked,
                                                                                    len(CONTRACT.violations)))
sys.exit(1 if failures or CONTRACT.violations else 0)
