#!/usr/bin/env python3
"""The seed case under refinement and under three breakable extents: what each answer converges
to, and what modelling only the breakable region near the cavity buys.

usage: docs/seed_convergence.py FDEM_BINARY OUT_DIR [--sizes 0.008,0.005] [--extents 0.06,0.1,all]
                                [--threads N] [--reuse 1]

Mesh family (the shipped full seed scene, api/examples/cavity_injection.json, with size_near = h,
size_far = 4 h, grading from 20 mm to 120 mm off the cavity wall): h = 8, 5 and 3 mm (3 mm is the
shipped full scene itself, 27 min on this machine; pass it in --sizes to include it). Breakable
extents (at the coarsest h): tets within 60 mm, 100 mm of the cavity wall, and the whole block.
Every run to 5 ms with the examples' damping (damping_ratio 1). Prints a markdown table per study:
breakdown pressure (the curve's maximum once a crack broke), first-crack pressure, pressure at 2, 3
and 5 ms, broken count, crack extent (the farthest broken element's distance from the cavity wall),
steps, wall time, step time and peak memory; then where each run's step time goes (the phases:
tets, crack elements, contact, node update, loads with the fluid); and for the mesh family the
observed order and Richardson's extrapolation of P_b where three sizes are monotone. --reuse 1
reads runs already in OUT_DIR instead of running them again (peak memory is then not known).
"""
import csv
import json
import math
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
MARKS = [2e-3, 3e-3, 5e-3]
REUSE = False


def scene(h, extent):
    s = json.load(open(os.path.join(HERE, "..", "api", "examples", "cavity_injection.json")))
    s["name"] = "seed_h%g_%s" % (h, extent)
    s["mesh"] = {"size_near": h, "size_far": 4 * h, "grading_start": 0.02, "grading_end": 0.12}
    if extent == "all":
        s["breakable"] = {"type": "all"}
    else:
        s["breakable"]["distance"] = float(extent)
    s["run"]["history_interval"] = 2e-5
    s["run"]["output_interval"] = 5e-3
    return s


def wall_distance(x, y, z, a=0.01, half=0.025):
    """Distance of a point from the cylindrical cavity (radius a, ends at z = +-half)."""
    dr, dz = math.hypot(x, y) - a, abs(z) - half
    return math.hypot(max(dr, 0), max(dz, 0))


def run(fdem, out, h, extent, threads):
    d = os.path.join(out, "h%g_%s" % (h, extent))
    os.makedirs(d, exist_ok=True)
    path = os.path.join(d, "scene.json")
    json.dump(scene(h, extent), open(path, "w"), indent=1)
    rss = float("nan")
    if not (REUSE and os.path.exists(os.path.join(d, "summary.json"))):
        p = subprocess.Popen([fdem, "run", path, "--out", d, "--quiet", "--threads", str(threads)],
                             stdout=subprocess.DEVNULL)
        _, status, usage = os.wait4(p.pid, 0)
        rss = usage.ru_maxrss / 1024.0
    s = json.load(open(os.path.join(d, "summary.json")))
    hist = list(csv.DictReader(open(os.path.join(d, "history.csv"))))
    ev = list(csv.DictReader(open(os.path.join(d, "events.csv"))))
    t = [float(r["time"]) for r in hist]
    P = [float(r["pressure"]) for r in hist]
    at = []
    for m in MARKS:
        k = min(range(len(t)), key=lambda i: abs(t[i] - m))
        at.append(P[k] if abs(t[k] - m) < 1e-4 else float("nan"))
    extent_m = max((wall_distance(float(e["x"]), float(e["y"]), float(e["z"])) for e in ev), default=0.0)
    return {"h": h, "extent": extent, "status": s["status"], "tets": s["mesh"]["tets"],
            "cracks": s["mesh"]["crack_elements"], "Pb": s.get("breakdown_pressure") or float("nan"),
            "first": s.get("first_crack_pressure") or float("nan"), "at": at,
            "broken": sum(s["broken"].values()), "reach": extent_m, "steps": s["steps"], "wall": s["wall_time"],
            "rss": rss, "edge": s["quality"]["breakable_edge"]["broken"], "phases": s["phase_seconds"],
            "balance": s["energy_balance_error_max"]}


def table(rows, title):
    print("\n### %s\n" % title)
    print("| h (mm) | breakable | tets | crack el. | P_b (MPa) | first crack (MPa) | P 2 ms | P 3 ms | P 5 ms | "
          "broken | at the edge | crack reach (mm) | steps | wall (s) | step (ms) | peak RSS (MB) |")
    print("|" + "---|" * 16)
    for r in rows:
        ext = "whole block" if r["extent"] == "all" else "%g mm" % (1e3 * float(r["extent"]))
        print("| %g | %s | %d | %d | %.4f | %.4f | %.4f | %.4f | %.4f | %d | %d | %.0f | %d | %.1f | %.3f | %.0f |" % (
            1e3 * r["h"], ext, r["tets"], r["cracks"], r["Pb"] / 1e6, r["first"] / 1e6, r["at"][0] / 1e6,
            r["at"][1] / 1e6, r["at"][2] / 1e6, r["broken"], r["edge"], 1e3 * r["reach"], r["steps"], r["wall"],
            1e3 * r["wall"] / max(r["steps"], 1), r["rss"]))


def phases(rows, title):
    print("\n### %s: where the step time goes (share of the run's wall time)\n" % title)
    names = ["elements", "cracks", "contact", "nodes", "loads", "energy", "output"]
    print("| h (mm) | breakable | " + " | ".join(names) + " |")
    print("|" + "---|" * (len(names) + 2))
    for r in rows:
        ext = "whole block" if r["extent"] == "all" else "%g mm" % (1e3 * float(r["extent"]))
        print("| %g | %s | " % (1e3 * r["h"], ext) + " | ".join("%.1f%%" % (100 * r["phases"][n] / r["wall"]) for n in names) + " |")


def richardson(rows):
    if len(rows) < 3:
        return
    h = [r["h"] for r in rows[-3:]]
    f = [r["Pb"] for r in rows[-3:]]
    if (f[0] - f[1]) * (f[1] - f[2]) <= 0:
        print("\nP_b is not monotone over the three finest meshes: no order or extrapolation.")
        return
    lo, hi = 0.05, 8.0
    ratio = (f[0] - f[1]) / (f[1] - f[2])
    for _ in range(200):
        p = 0.5 * (lo + hi)
        g = (h[0] ** p - h[1] ** p) / (h[1] ** p - h[2] ** p)
        lo, hi = (p, hi) if g < ratio else (lo, p)
    limit = f[2] + (f[2] - f[1]) / ((h[1] / h[2]) ** p - 1)
    gci = 1.25 * abs((f[2] - f[1]) / f[2]) / ((h[1] / h[2]) ** p - 1)
    print("\nP_b: observed order %.2f, Richardson's limit %.4f MPa, GCI of the finest %.1f%%." % (p, limit / 1e6, 100 * gci))


def main():
    if len(sys.argv) < 3:
        print(__doc__)
        sys.exit(1)
    fdem, out = sys.argv[1], sys.argv[2]
    opts = dict(zip(sys.argv[3::2], sys.argv[4::2]))
    sizes = [float(x) for x in opts.get("--sizes", "0.008,0.005").split(",")]
    extents = opts.get("--extents", "0.06,0.1,all").split(",")
    threads = int(opts.get("--threads", "2"))
    global REUSE
    REUSE = opts.get("--reuse", "0") == "1"
    sizes.sort(reverse=True)
    mesh_rows = [run(fdem, out, h, "0.06", threads) for h in sizes]
    table(mesh_rows, "Mesh family (breakable within 60 mm of the cavity wall)")
    richardson(mesh_rows)
    ext_rows = [r for r in mesh_rows if r["h"] == sizes[0] and r["extent"] == "0.06"]
    ext_rows += [run(fdem, out, sizes[0], e, threads) for e in extents if e != "0.06"]
    table(ext_rows, "Breakable extent (h = %g mm)" % (1e3 * sizes[0]))
    phases(mesh_rows + ext_rows[1:], "All runs")


if __name__ == "__main__":
    main()
