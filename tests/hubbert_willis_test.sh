#!/usr/bin/env bash
# Breakdown under an in-situ stress (the coarse seed case, cavity axis z): Hubbert-Willis,
# P_b = 3 s_h - s_H + T (compression positive), in trend, and the cracks open against the least
# compressive horizontal stress. T is this mesh's own breakdown pressure without in-situ stress.
# The mesh is the coarse example's with SIZE_NEAR at the cavity wall (default 4 mm, a/h = 2.5: an
# 8 mm mesh cannot carry the Kirsch stress gradient at a 10 mm cavity).
# usage: hubbert_willis_test.sh FDEM_BINARY SOURCE_DIR [SIZE_NEAR] [TOLERANCE]
set -eu
fdem=$1 src=$2 size_near=${3:-0.004} tol=${4:-0.2}
out=$(mktemp -d) && trap 'rm -rf "$out"' EXIT
python3 - "$src/api/examples/cavity_injection_coarse.json" "$out" "$size_near" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
s["mesh"].update(size_near=float(sys.argv[3]), grading_start=0.005, size_far=0.03)
# The seed's mu read literally, as this test was set up with (the example now uses damping_ratio 1;
# with that, T = 0.725 MPa and the states +21.1% and +15.5%: docs/verification.md).
s["material"].pop("damping_ratio", None)
s["material"]["damping_coefficient"] = 4.3e6
# Breakdown comes by ~1 ms without in-situ stress, by ~2.5 ms with it (a rate of ~1.2 MPa/ms).
states = {"free": (None, 1.4e-3), "x_max": ([-2e6, -1e6, -1.5e6], 2.8e-3), "y_max": ([-1e6, -2e6, -1.5e6], 2.8e-3)}
for name, (p, end) in states.items():
    c = json.loads(json.dumps(s))
    c["run"].update(end_time=end, output_interval=end)
    if p:
        c["in_situ_stress"] = {"principal_stresses": p}
    json.dump(c, open("%s/%s.json" % (sys.argv[2], name), "w"))
PY
for name in free x_max y_max; do
  "$fdem" run "$out/$name.json" --out "$out/$name" --quiet >/dev/null
done
python3 - "$out" "$tol" <<'PY'
import csv, json, sys
out, tol = sys.argv[1], float(sys.argv[2])
fails = []
def check(ok, what):
    print(("ok: " if ok else "FAILED: ") + what)
    if not ok: fails.append(what)
S = {"free": (0, 0), "x_max": (2e6, 1e6), "y_max": (2e6, 1e6)}  # (s_H, s_h), compression positive
Pb = {}
for name in S:
    s = json.load(open("%s/%s/summary.json" % (out, name)))
    check(s["status"] == "successful" and s["breakdown_pressure"], "%s: breaks down (%s)" % (name, s["status"]))
    Pb[name] = s["breakdown_pressure"] or 0
T = Pb["free"]
for name, (sH, sh) in S.items():
    hw = 3 * sh - sH + T
    print("%-6s P_b = %.3f MPa, Hubbert-Willis 3 s_h - s_H + T = %.3f MPa (%+.1f%%)" % (name, Pb[name] / 1e6, hw / 1e6, 100 * (Pb[name] / hw - 1)))
    if name != "free":
        check(abs(Pb[name] / hw - 1) < tol, "%s: P_b within %g%% of Hubbert-Willis" % (name, 100 * tol))
check(abs(Pb["x_max"] / Pb["y_max"] - 1) < 0.05, "the two anisotropic states (rotated by 90 degrees) agree within 5%")
# Cracks open against the least compressive horizontal stress: they run along the largest.
for name, along in (("x_max", "x"), ("y_max", "y")):
    ev = [e for e in csv.DictReader(open("%s/%s/events.csv" % (out, name)))][:40]
    across = "y" if along == "x" else "x"
    n_along = sum(abs(float(e[along])) > abs(float(e[across])) for e in ev)
    check(len(ev) >= 10 and n_along >= 0.8 * len(ev), "%s: %d of the first %d cracks lie along %s (s_H)" % (name, n_along, len(ev), along))
sys.exit(1 if fails else 0)
PY
