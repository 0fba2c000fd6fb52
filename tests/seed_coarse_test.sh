#!/usr/bin/env bash
# The coarse seed case end to end (fdem run on api/examples/cavity_injection_coarse.json):
# the qualitative behaviour of the seed paper's Figure 2b and 3, asserted, and stored reference
# values. The run is deterministic (the same bits on any thread count), so the references move only
# when the physics or the numerics change; the tolerances are how far such a change may move them
# before it must be looked at and the reference updated with the reason (docs/seed-case.md): 1% for
# what happens before breakdown (below the mesh's own error: a 1% shift is a change of model, not
# noise), 5% for the late-time pressure and 10% for the broken count, which follow the crack paths.
# usage: seed_coarse_test.sh FDEM_BINARY SOURCE_DIR
set -eu
fdem=$1 src=$2
out=$(mktemp -d) && trap 'rm -rf "$out"' EXIT
"$fdem" run "$src/api/examples/cavity_injection_coarse.json" --out "$out" --quiet >/dev/null
python3 - "$out" <<'PY'
import csv, json, math, sys
out = sys.argv[1]
s = json.load(open(out + "/summary.json"))
h = list(csv.DictReader(open(out + "/history.csv")))
ev = list(csv.DictReader(open(out + "/events.csv")))
P = [float(r["pressure"]) for r in h]; t = [float(r["time"]) for r in h]
fails = []
def check(ok, what):
    print(("ok: " if ok else "FAILED: ") + what)
    if not ok: fails.append(what)
check(s["status"] == "successful", "run finished")
check(s["energy_balance_error_max"] < 0.01, "energy balance error %.2g < 1%%" % s["energy_balance_error_max"])
Pb, tb = s["breakdown_pressure"], s["breakdown_time"]
check(Pb is not None and Pb > 0, "a breakdown pressure is reported")
# Linear rise before breakdown: the pressure at half the breakdown time is half of it (10%).
i_half = min(range(len(t)), key=lambda i: abs(t[i] - tb / 2))
check(abs(P[i_half] / (Pb * t[i_half] / tb) - 1) < 0.1, "linear rise: P(t_b/2) = %.3g MPa vs %.3g" % (P[i_half] / 1e6, Pb * t[i_half] / tb / 1e6))
check(Pb == s["max_pressure"] or Pb > 0.95 * s["max_pressure"], "breakdown is the pressure maximum")
first = ev[0]
r = math.hypot(float(first["x"]), float(first["y"]))
check(first["mode"] == "I", "the first crack is Mode I")
check(r < 0.01 + 0.02 and abs(float(first["z"])) < 0.025, "the first crack is at the cavity wall (r = %.1f mm)" % (1e3 * r))
check(s["final_pressure"] < 0.6 * Pb, "pressure drops after breakdown: final %.3g MPa vs %.3g" % (s["final_pressure"] / 1e6, Pb / 1e6))
b = s["broken"]
check(b["mode_I"] > 0.8 * (b["mode_I"] + b["mode_II"] + b["mixed"]), "cracks are mostly Mode I: %s" % b)
check(s["wet_crack_elements"] > 0.8 * len(ev), "broken cracks are wet (connected to the cavity)")
# Radial cracks grow outward: the last breaks are farther out than the first.
rs = [math.hypot(float(e["x"]), float(e["y"])) for e in ev]
k = max(1, len(rs) // 5)
check(sum(rs[-k:]) / k > 1.1 * sum(rs[:k]) / k and max(rs) > 0.025,
      "cracks grow outward: mean radius %.1f mm -> %.1f mm, farthest %.1f mm" % (1e3 * sum(rs[:k]) / k, 1e3 * sum(rs[-k:]) / k, 1e3 * max(rs)))
# Stored references (2026-12-17, docs/seed-case.md "Coarse mesh").
ref = {"breakdown_pressure": (767692.6, 0.01), "breakdown_time": (7.3967e-4, 0.01),
       "first_crack_pressure": (764769.5, 0.01), "final_pressure": (315306.2, 0.05)}
for k, (want, tol) in ref.items():
    got = s[k] or 0
    check(abs(got / want - 1) <= tol, "%s %.6g within %g%% of the reference %.6g (%+.2f%%)" % (k, got, 100 * tol, want, 100 * (got / want - 1)))
nb = b["mode_I"] + b["mode_II"] + b["mixed"]
check(abs(nb / 123 - 1) <= 0.1, "broken elements %d within 10%% of the reference 123" % nb)
# Breaks at the edge of the breakable region (tets within 60 mm of the cavity wall): the first one
# counted must lie, by its own position, near that edge, less than an element (<= 40 mm) inside it.
edge = s["quality"]["breakable_edge"]
if edge["broken"] > 0:
    e0 = min(ev, key=lambda e: abs(float(e["time"]) - edge["first_time"]))
    x, y, z = (float(e0[k]) for k in "xyz")
    dr, dz = math.hypot(x, y) - 0.01, abs(z) - 0.025
    d = math.hypot(max(dr, 0), max(dz, 0))
    check(0.02 < d < 0.07, "the first break counted at the breakable edge lies %.1f mm from the cavity wall" % (1e3 * d))
    check(edge["first_time"] > tb, "the edge is reached after breakdown")
# The quality block: the cavity (radius 10 mm) meshed at size_near 8 mm, the cohesive zone of Table 1's
# rock (l_ch = E' G_Ic / f_t^2 = 4.3 mm) smaller than the elements: the run must say both.
q = s["quality"]
check(1.0 < q["cavity"]["a_over_h"] < 1.6, "cavity a/h %.2f near 10 mm / 8 mm" % q["cavity"]["a_over_h"])
check(any("a/h" in w for w in s["warnings"]) and any("cohesive zone" in w for w in s["warnings"]),
      "the warnings name the coarse cavity and the unresolved cohesive zone")
check(0.5 < q["crack_compliance"]["compliance_factor"] < 1, "compliance factor %.3f" % q["crack_compliance"]["compliance_factor"])
check(s["energy_balance_error_max"] < 1e-3, "energy balance error %.2g below 1e-3 (reference 3.2e-4)" % s["energy_balance_error_max"])
print("breakdown %.3f MPa at %.3f ms, final %.3f MPa, %d cracks" % (Pb / 1e6, tb * 1e3, s["final_pressure"] / 1e6, len(ev)))
sys.exit(1 if fails else 0)
PY
