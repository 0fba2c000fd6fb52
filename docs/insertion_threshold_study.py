#!/usr/bin/env python3
"""Adaptive insertion's threshold against the answer, on a shipped scene (default the coarse seed case).

usage: docs/insertion_threshold_study.py FDEM_BINARY OUT_DIR [--scene SCENE] [--thresholds 0.3,0.5,0.7,0.9]
       [--threads N]

Runs the scene once with initial insertion and once per threshold with adaptive insertion
(breakable.insertion_threshold), and prints a Markdown table: breakdown pressure, the mean pressure
from 2 ms to the end (after breakdown the pressure goes in steps as cracks jump, so its value at one
time says little), broken count, crack elements inserted, late insertions, wall time.
docs/formulation.md quotes it.
"""
import argparse
import csv
import json
import os
import subprocess
import sys

ap = argparse.ArgumentParser()
ap.add_argument("fdem")
ap.add_argument("out")
ap.add_argument("--scene", default=os.path.join(os.path.dirname(__file__), "..", "api", "examples",
                                                "cavity_injection_coarse.json"))
ap.add_argument("--thresholds", default="0.3,0.5,0.7,0.9")
ap.add_argument("--threads", default="2")
a = ap.parse_args()
os.makedirs(a.out, exist_ok=True)
base = json.load(open(a.scene))
runs = [("initial", None)] + [("adaptive", float(t)) for t in a.thresholds.split(",")]
print("| insertion | threshold | P_b (MPa) | mean P, 2 ms to the end (MPa) | broken | crack elements | late | wall (s) |")
print("|---|---|---|---|---|---|---|---|")
for mode, thr in runs:
    scene = json.loads(json.dumps(base))
    scene["breakable"]["insertion"] = mode
    if thr is not None:
        scene["breakable"]["insertion_threshold"] = thr
    tag = mode if thr is None else "adaptive_%g" % thr
    path = os.path.join(a.out, tag + ".json")
    json.dump(scene, open(path, "w"))
    run_dir = os.path.join(a.out, tag)
    subprocess.run([a.fdem, "run", path, "--out", run_dir, "--threads", a.threads, "--quiet"], check=True,
                   stdout=subprocess.DEVNULL)
    s = json.load(open(os.path.join(run_dir, "summary.json")))
    ins = s["insertion"]
    late = [float(r["pressure"]) for r in csv.DictReader(open(os.path.join(run_dir, "history.csv")))
            if float(r["time"]) >= 2e-3]
    print("| %s | %s | %.3f | %.3f | %d | %d | %d | %.1f |" %
          (mode, "-" if thr is None else "%g" % thr, s["breakdown_pressure"] / 1e6, sum(late) / max(len(late), 1) / 1e6,
           sum(s["broken"].values()), ins["crack_elements_live"], ins["inserted_late"], s["wall_time"]))
    sys.stdout.flush()
