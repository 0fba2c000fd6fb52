#!/usr/bin/env bash
# Adaptive against initial insertion on the coarse seed case (api/examples/cavity_injection_coarse.json
# with "breakable": {..., "insertion": "adaptive"}). The two must give the same answers within what
# separates them physically: initial insertion's crack elements make the breakable rock about 27%
# softer (docs/formulation.md), which moved the breakdown pressure by +4.3% when measured
# (2026-12-18), the mean pressure after breakdown (2-5 ms) by -0.9% and the broken count by 11%.
# The late pressure is compared as that mean: after breakdown it goes in steps as cracks jump
# (0.29-0.50 MPa over the last millisecond), so its value at one time says little. Tolerances:
# 5% on the breakdown and late pressure, 25% on the broken count (it follows the crack paths). And
# adaptive insertion's own stored references, as seed_coarse_test.sh keeps initial insertion's (1%
# before breakdown, 5% late, 10% on the count), plus what it must do: insert fewer elements than
# the region has, none of them past its strength, and close the energy balance. Last, the same adaptive
# run at a safety factor of 0.9 (api/examples/cavity_injection_adaptive.json's): 0.556 of the steps,
# and the same answers (measured 2026-12-24: P_b +0.65%, the late mean +0.3%, 127 broken against 136);
# tolerances 1.5% on P_b (the step's own error: it grows with the step, docs/seed-case.md), 5% on the
# late mean and 25% on the count, as against initial insertion.
# usage: insertion_compare_test.sh FDEM_BINARY SOURCE_DIR
set -eu
fdem=$1 src=$2
out=$(mktemp -d) && trap 'rm -rf "$out"' EXIT
python3 - "$src/api/examples/cavity_injection_coarse.json" "$out/adaptive.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
s["breakable"]["insertion"] = "adaptive"
json.dump(s, open(sys.argv[2], "w"))
s["run"]["safety_factor"] = 0.9
json.dump(s, open(sys.argv[2].replace(".json", "_fast.json"), "w"))
PY
"$fdem" run "$src/api/examples/cavity_injection_coarse.json" --out "$out/i" --quiet >/dev/null
"$fdem" run "$out/adaptive.json" --out "$out/a" --quiet >/dev/null
"$fdem" run "$out/adaptive_fast.json" --out "$out/f" --quiet >/dev/null
python3 - "$out" <<'PY'
import csv, json, sys
out = sys.argv[1]
i = json.load(open(out + "/i/summary.json")); a = json.load(open(out + "/a/summary.json"))
fails = []
def check(ok, what):
    print(("ok: " if ok else "FAILED: ") + what)
    if not ok: fails.append(what)
def close(k, tol, ref=None):
    want = ref if ref is not None else i[k]
    got = a[k]
    err = abs(got / want - 1)
    check(err <= tol, "%s: adaptive %.6g against %s %.6g (%+.2f%%, tolerance %g%%)" %
          (k, got, "stored" if ref is not None else "initial", want, 100 * (got / want - 1), 100 * tol))
def late_mean(run):
    rows = [r for r in csv.DictReader(open("%s/%s/history.csv" % (out, run))) if 2e-3 <= float(r["time"]) <= 5e-3]
    return sum(float(r["pressure"]) for r in rows) / len(rows)
i["late_mean_pressure"], a["late_mean_pressure"] = late_mean("i"), late_mean("a")
for k in ("breakdown_pressure", "late_mean_pressure"): close(k, 0.05)
bi, ba = sum(i["broken"].values()), sum(a["broken"].values())
check(abs(ba / bi - 1) <= 0.25, "broken: adaptive %d against initial %d" % (ba, bi))
# Stored references of adaptive insertion (2026-12-18, with the vertex stresses and the crack front's
# vertices freed, the step following the elements that exist: docs/formulation.md).
for k, ref, tol in (("breakdown_pressure", 800460.3, 0.01), ("first_crack_pressure", 797586.4, 0.01),
                    ("late_mean_pressure", 267605.9, 0.05)):
    close(k, tol, ref)
check(abs(ba / 136 - 1) <= 0.10, "broken %d against the stored 136 (10%%)" % ba)
ins = a["insertion"]
check(ins["mode"] == "adaptive" and i["insertion"]["mode"] == "initial", "the modes are reported")
check(0 < ins["inserted"] < i["insertion"]["crack_elements_live"],
      "inserted %d of the region's %d elements" % (ins["inserted"], i["insertion"]["crack_elements_live"]))
check(ins["inserted_late"] == 0, "none inserted past its strength (%d)" % ins["inserted_late"])
check(a["energy_balance_error_max"] < 0.01, "energy balance error %.2g < 1%%" % a["energy_balance_error_max"])
h = list(csv.DictReader(open(out + "/a/history.csv")))
live = [int(r["crack_elements"]) for r in h]
check(live[0] == 0 and live == sorted(live) and live[-1] == ins["crack_elements_live"],
      "the history's crack_elements grows from 0 to %d" % live[-1])
f = json.load(open(out + "/f/summary.json"))
f["late_mean_pressure"] = late_mean("f")
for k, tol in (("breakdown_pressure", 0.015), ("late_mean_pressure", 0.05)):
    err = f[k] / a[k] - 1
    check(abs(err) <= tol, "safety 0.9: %s %.6g against 0.5's %.6g (%+.2f%%, tolerance %g%%)" %
          (k, f[k], a[k], 100 * err, 100 * tol))
bf = sum(f["broken"].values())
check(abs(bf / ba - 1) <= 0.25, "safety 0.9: broken %d against 0.5's %d" % (bf, ba))
check(f["steps"] <= 0.6 * a["steps"], "safety 0.9: %d steps against 0.5's %d" % (f["steps"], a["steps"]))
check(f["energy_balance_error_max"] < 0.01, "safety 0.9: energy balance error %.2g < 1%%" % f["energy_balance_error_max"])
print("insertion_compare_test: %d failed" % len(fails))
sys.exit(1 if fails else 0)
PY
