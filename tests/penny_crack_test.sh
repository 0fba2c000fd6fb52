#!/usr/bin/env bash
# A pressurized penny-shaped crack against Sneddon (1946): an initial crack
# (a disc of crack elements that start broken, embedded in the mesh by Gmsh)
# of radius a = 50 mm at the centre of a 0.4 m cube, filled with fluid at a
# prescribed 1 MPa; at rest its volume (the closed wetted surface: both faces
# of every wet crack element, closed at the crack front) is
#   V = 16 (1 - nu^2) P a^3 / (3 E).
# Run at three mesh sizes (a/h = 5, 7, 10, the whole mesh scaled with h):
# the error must fall with h at an order between 0.5 and 2, and Richardson's
# extrapolation from the three must lie within 5% of Sneddon (measured:
# -22.6%, -16.2%, -11.7%, order 1.02, extrapolated -1.6%; the rest is the
# finite cube). Linear tetrahedra converge at first order here, so the finest
# CI mesh itself is 11.7% low (tolerance 13%); 5% needs a/h ~ 30, about a
# million tets (docs/verification.md).
# usage: penny_crack_test.sh FDEM_BINARY SOURCE_DIR [SIZES (m, coarse first)] [TOL]
set -eu
fdem=$1 src=$2 sizes=${3:-"0.01 0.007 0.005"} tol=${4:-0.13}
out=$(mktemp -d) && trap 'rm -rf "$out"' EXIT
for h in $sizes; do
  python3 - "$out/p$h.json" "$h" <<'PY'
import json, sys
h = float(sys.argv[2])
scene = {
    "name": "penny_crack",
    "geometry": {"type": "box", "size": [0.4, 0.4, 0.4]},
    # size h within 5 h of the disc (the opening varies through the thickness too), graded to 8 h:
    # the whole mesh refines with h, so the family converges to the body's answer
    "mesh": {"size_near": h, "size_far": 8 * h, "grading_start": 5 * h, "grading_end": 0.15},
    "material": {"density": 2300, "youngs_modulus": 10e9, "poissons_ratio": 0.25,
                 "tensile_strength": 0.5e6, "cohesion": 10e6, "mode_I_fracture_energy": 0.1,
                 "mode_II_fracture_energy": 10, "friction_angle_deg": 30, "normal_contact_penalty": 200e9,
                 "tangential_contact_penalty": 200e9, "fracture_penalty": 100e9},
    "initial_cracks": [{"center": [0, 0, 0], "normal": [0, 0, 1], "radius": 0.05}],
    "fluid": {"bulk_modulus": 2.2e9, "reference_density": 1000,
              "injection": {"type": "pressure", "pressure": {"times": [0, 3e-4], "values": [0, 1e6]}}},
    "damping": {"mass_proportional_ratio": 1.0, "mass_proportional_frequency": 2000},
    "run": {"end_time": 8e-4, "history_interval": 2e-5},
}
json.dump(scene, open(sys.argv[1], "w"))
PY
  "$fdem" run "$out/p$h.json" --out "$out/o$h" --quiet >/dev/null
done
python3 - "$out" "$tol" $sizes <<'PY'
import csv, json, math, sys
out, tol, sizes = sys.argv[1], float(sys.argv[2]), sys.argv[3:]
E, nu, P, a = 10e9, 0.25, 1e6, 0.05
V_sneddon = 16 * (1 - nu ** 2) * P * a ** 3 / (3 * E)
fails = []
def check(ok, what):
    print(("ok: " if ok else "FAILED: ") + what)
    if not ok: fails.append(what)
err = []
for h in sizes:
    s = json.load(open("%s/o%s/summary.json" % (out, h)))
    hist = list(csv.DictReader(open("%s/o%s/history.csv" % (out, h))))
    V, V_before = float(hist[-1]["volume"]), float(hist[-6]["volume"])
    check(s["status"] == "successful", "a/h = %.0f: runs" % (a / float(h)))
    check(abs(V / V_before - 1) < 1e-4, "a/h = %.0f: at rest (V changed %.1e over the last 0.1 ms)" % (a / float(h), V / V_before - 1))
    e = V / V_sneddon - 1
    err.append(e)
    print("a/h = %4.1f: %6d tets, %5d crack elements (all wet: %s), V = %.5g m^3, Sneddon %.5g m^3: %+.2f%%, balance error <= %.1e"
          % (a / float(h), s["mesh"]["tets"], s["mesh"]["crack_elements"], s["wet_crack_elements"] == s["mesh"]["crack_elements"],
             V, V_sneddon, 100 * e, s["energy_balance_error_max"]))
check(all(abs(err[i + 1]) < abs(err[i]) for i in range(len(err) - 1)), "the error falls as the mesh is refined")
check(abs(err[-1]) < tol, "the finest mesh is within %g%% of Sneddon's volume" % (100 * tol))
if len(err) >= 3:
    h = [float(x) for x in sizes[-3:]]; e = err[-3:]
    r = h[0] / h[1]
    if (e[0] - e[1]) * (e[1] - e[2]) > 0 and abs(h[0] / h[1] - h[1] / h[2]) < 0.2 * r:
        p = math.log(abs((e[0] - e[1]) / (e[1] - e[2]))) / math.log(r)
        limit = e[2] + (e[2] - e[1]) / ((h[1] / h[2]) ** p - 1)
        print("observed order %.2f, Richardson estimate of the limit %+.1f%%" % (p, 100 * limit))
        check(0.5 < p < 2, "the observed order %.2f lies between 0.5 and 2" % p)
        check(abs(limit) < 0.05, "the extrapolated volume is within 5%% of Sneddon's (%+.1f%%)" % (100 * limit))
    else:
        check(False, "the errors converge monotonically with a constant refinement ratio")
sys.exit(1 if fails else 0)
PY
