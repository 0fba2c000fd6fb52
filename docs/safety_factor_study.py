#!/usr/bin/env python3
"""The stable step's safety factor against the answer: speed against error on a shipped scene.

usage: docs/safety_factor_study.py FDEM_BINARY OUT_DIR [--scene SCENE] [--factors 0.5,0.7,0.9]
       [--modes initial,adaptive] [--threads N]
       docs/safety_factor_study.py --summarize RUN_DIR [RUN_DIR ...]

Runs the scene (default the coarse seed case) once per insertion mode and safety factor
(run.safety_factor) and prints a Markdown table: steps, breakdown pressure, the mean pressure from
2 ms to the end (after breakdown the pressure goes in steps as cracks jump, so its value at one
time says little), the pressure at the end, broken count, the largest energy balance error, wall
time. --summarize prints the same row for runs already made (the full seed case).
docs/seed-case.md quotes it.
"""
import argparse
import csv
import json
import os
import subprocess
import sys

HEADER = ("| insertion | safety | steps | P_b (MPa) | mean P, 2 ms to the end (MPa) | P at the end (MPa) | broken "
          "| energy balance error | wall (s) |\n|---|---|---|---|---|---|---|---|---|")


def row(run_dir):
    s = json.load(open(os.path.join(run_dir, "summary.json")))
    scene = json.load(open(os.path.join(run_dir, "scene.json")))
    rows = list(csv.DictReader(open(os.path.join(run_dir, "history.csv"))))
    late = [float(r["pressure"]) for r in rows if float(r["time"]) >= 2e-3]
    return "| %s | %g | %d | %.4f | %.4f | %.4f | %d | %.1e | %.0f |" % (
        scene["breakable"].get("insertion", "initial"), scene["run"].get("safety_factor", 0.5), s["steps"],
        s["breakdown_pressure"] / 1e6, sum(late) / max(len(late), 1) / 1e6, float(rows[-1]["pressure"]) / 1e6,
        sum(s["broken"].values()), s["energy_balance_error_max"], s["wall_time"])


if len(sys.argv) > 1 and sys.argv[1] == "--summarize":
    print(HEADER)
    for d in sys.argv[2:]:
        print(row(d))
    sys.exit(0)

ap = argparse.ArgumentParser()
ap.add_argument("fdem")
ap.add_argument("out")
ap.add_argument("--scene", default=os.path.join(os.path.dirname(__file__), "..", "api", "examples",
                                                "cavity_injection_coarse.json"))
ap.add_argument("--factors", default="0.5,0.7,0.9")
ap.add_argument("--modes", default="initial,adaptive")
ap.add_argument("--threads", default="2")
a = ap.parse_args()
os.makedirs(a.out, exist_ok=True)
base = json.load(open(a.scene))
print(HEADER)
for mode in a.modes.split(","):
    for factor in a.factors.split(","):
        scene = json.loads(json.dumps(base))
        scene["breakable"]["insertion"] = mode
        scene["run"]["safety_factor"] = float(factor)
        tag = "%s_%s" % (mode, factor)
        path = os.path.join(a.out, tag + ".json")
        json.dump(scene, open(path, "w"))
        run_dir = os.path.join(a.out, tag)
        subprocess.run([a.fdem, "run", path, "--out", run_dir, "--threads", a.threads, "--quiet"], check=True,
                       stdout=subprocess.DEVNULL)
        print(row(run_dir))
        sys.stdout.flush()
