#!/usr/bin/env bash
# Breakdown under an in-situ stress (the coarse seed case, cavity axis z) against Hubbert-Willis,
# P_b = 3 s_h - s_H + T (compression positive), T this mesh's own breakdown pressure without in-situ
# stress; the cracks open against the least compressive horizontal stress; and adaptive insertion
# breaks where the continuum does. Initial insertion's crack elements make the rock within 60 mm of
# the cavity about 27% softer, a soft annulus that draws part of the in-situ stress away from the
# wall: it breaks 10% lower. The continuum's value is stored: initial insertion with a 10 times
# stiffer penalty (fracture_penalty 1e12, 3.6% softer), x_max at 4 mm, 3.356 MPa (2026-12-18; the
# x_max scene below with that penalty, 227 s). Adaptive insertion must give it within 5%.
# Hubbert-Willis is a lower bound here: at the least compressed point the Kirsch compression rises
# away from the wall (to 1.375 times the wall's at r = 1.41 a), and both the linear tets at the wall
# (radial size h) and the cohesive zone ahead of the crack see it. The stress term's cost,
# P_b - T, is expected near the Kirsch field averaged over r in [a, a + h]: the mean compression
# over the mean hoop stress per unit pressure (both closed forms, computed below; 1.79 MPa at
# h = 4 mm against Hubbert-Willis's 1 MPa). Asserted: between 1 and TOLERANCE (default 1.25) times
# that estimate. Mesh: the coarse example's with SIZE_NEAR at the wall (default 4 mm, a/h = 2.5).
# ROTATED (1; default 0, which the suite runs) adds y_max, x_max turned by 90 degrees about the
# cavity's axis: the two must agree within 5% and its cracks run along y (a mesh-bias check that
# costs a quarter of the test; docs/verification.md has its figures).
# INITIAL (default 1; 0 leaves it out, a third shorter) runs x_max with initial insertion: its cost
# checked as the others', its cracks along x (ROTATED implies it). Adaptive insertion's cracks are
# checked along x in every case.
# usage: hubbert_willis_test.sh FDEM_BINARY SOURCE_DIR [SIZE_NEAR] [TOLERANCE] [ROTATED] [INITIAL]
set -eu
fdem=$1 src=$2 size_near=${3:-0.004} tol=${4:-1.25} rotated=${5:-0} initial=${6:-1}
[ "$rotated" = 1 ] && initial=1
out=$(mktemp -d) && trap 'rm -rf "$out"' EXIT
python3 - "$src/api/examples/cavity_injection_coarse.json" "$out" "$size_near" "$rotated" "$initial" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
s["mesh"].update(size_near=float(sys.argv[3]), grading_start=0.005, size_far=0.03)
# The seed's mu read literally, as this test was set up with (the example now uses damping_ratio 1;
# with that, T = 0.725 MPa and the states +21.1% and +15.5%: docs/verification.md).
s["material"].pop("damping_ratio", None)
s["material"]["damping_coefficient"] = 4.3e6
# Breakdown comes by ~1 ms without in-situ stress, by ~2.5 ms with it (a rate of ~1.2 MPa/ms).
states = {"free": (None, 1.4e-3, "initial"), "x_max": ([-2e6, -1e6, -1.5e6], 3.4e-3, "initial"),
          "x_max_adaptive": ([-2e6, -1e6, -1.5e6], 3.4e-3, "adaptive")}
if sys.argv[4] == "1":
    states["y_max"] = ([-1e6, -2e6, -1.5e6], 3.4e-3, "initial")
if sys.argv[5] != "1":
    del states["x_max"]
for name, (p, end, insertion) in states.items():
    c = json.loads(json.dumps(s))
    # P_b is the curve's peak, and the checks read the first 40 breaks: the run ends once the
    # pressure has fallen to 90% of its peak (x_max: at ~3.0 ms, 60-70 broken).
    c["run"].update(end_time=end, output_interval=end, stop_after_breakdown=0.9)
    c["breakable"]["insertion"] = insertion
    if p:
        c["in_situ_stress"] = {"principal_stresses": p}
    json.dump(c, open("%s/%s.json" % (sys.argv[2], name), "w"))
PY
pairs=("free x_max_adaptive")
[ "$initial" = 1 ] && pairs=("free x_max" "x_max_adaptive")
[ "$rotated" = 1 ] && pairs=("free x_max" "y_max x_max_adaptive")
for pair in "${pairs[@]}"; do
  for name in $pair; do "$fdem" run "$out/$name.json" --out "$out/$name" --quiet --threads 1 >/dev/null & done
  wait
done
python3 - "$out" "$tol" "$size_near" <<'PY'
import csv, json, os, sys
fails = []
def check(ok, what):
    print(("ok: " if ok else "FAILED: ") + what)
    if not ok: fails.append(what)
out, tol, h = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
S = {"free": (0, 0), "x_max": (2e6, 1e6), "y_max": (2e6, 1e6), "x_max_adaptive": (2e6, 1e6)}  # (s_H, s_h), compression positive
S = {k: v for k, v in S.items() if os.path.exists("%s/%s.json" % (out, k))}
Pb = {}
for name in S:
    s = json.load(open("%s/%s/summary.json" % (out, name)))
    check(s["status"] == "successful" and s["breakdown_pressure"], "%s: breaks down (%s)" % (name, s["status"]))
    Pb[name] = s["breakdown_pressure"] or 0
T = Pb["free"]
# The Kirsch field at the least compressed point (theta = 0), averaged over r in [a, a + h]:
# hoop compression (s_H + s_h)/2 (1 + x) - (s_H - s_h)/2 (1 + 3 x^2), x = (a/r)^2, and the hoop
# tension per unit cavity pressure x.
a = 0.01
m2 = (1 - a / (a + h)) * a / h
m4 = (1 - (a / (a + h)) ** 3) * a / (3 * h)
for name, (sH, sh) in S.items():
    hw = 3 * sh - sH + T
    print("%-14s P_b = %.3f MPa, Hubbert-Willis 3 s_h - s_H + T = %.3f MPa (%+.1f%%)" % (name, Pb[name] / 1e6, hw / 1e6, 100 * (Pb[name] / hw - 1)))
    if name == "free":
        continue
    estimate = ((sH + sh) / 2 * (1 + m2) - (sH - sh) / 2 * (1 + 3 * m4)) / m2
    cost = Pb[name] - T
    check(3 * sh - sH <= cost <= tol * estimate,
          "%s: the stress costs %.3f MPa of pressure, between Hubbert-Willis's %.3f and %g x the wall element's Kirsch mean %.3f" %
          (name, cost / 1e6, (3 * sh - sH) / 1e6, tol, estimate / 1e6))
if abs(h - 0.004) < 1e-12:
    ref = 3.3562e6
    check(abs(Pb["x_max_adaptive"] / ref - 1) < 0.05,
          "adaptive insertion breaks where the stiff-penalty continuum does: %.3f against %.3f MPa (%+.1f%%, tolerance 5%%"
          "%s)" % (Pb["x_max_adaptive"] / 1e6, ref / 1e6, 100 * (Pb["x_max_adaptive"] / ref - 1),
                   "; initial insertion %+.1f%%" % (100 * (Pb["x_max"] / ref - 1)) if "x_max" in Pb else ""))
if "y_max" in S:
    check(abs(Pb["x_max"] / Pb["y_max"] - 1) < 0.05, "the two anisotropic states (rotated by 90 degrees) agree within 5%")
# Cracks open against the least compressive horizontal stress: they run along the largest.
for name, along in (("x_max", "x"), ("y_max", "y"), ("x_max_adaptive", "x")):
    if name not in S:
        continue
    ev = [e for e in csv.DictReader(open("%s/%s/events.csv" % (out, name)))][:40]
    across = "y" if along == "x" else "x"
    n_along = sum(abs(float(e[along])) > abs(float(e[across])) for e in ev)
    check(len(ev) >= 10 and n_along >= 0.8 * len(ev), "%s: %d of the first %d cracks lie along %s (s_H)" % (name, n_along, len(ev), along))
sys.exit(1 if fails else 0)
PY
