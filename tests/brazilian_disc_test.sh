#!/usr/bin/env bash
# Brazilian tensile-splitting test (fdem run on api/examples/brazilian_disc.json): the disc splits
# along its loaded diameter, in Mode I, at a load within 15% of the closed form.
# usage: brazilian_disc_test.sh FDEM_BINARY SOURCE_DIR
set -eu
fdem=$1 src=$2
out=$(mktemp -d) && trap 'rm -rf "$out"' EXIT
"$fdem" run "$src/api/examples/brazilian_disc.json" --out "$out" --quiet >/dev/null
python3 - "$out" "$src/api/examples/brazilian_disc.json" <<'PY'
import csv, json, math, sys
out, scene = sys.argv[1], json.load(open(sys.argv[2]))
s = json.load(open(out + "/summary.json"))
h = list(csv.DictReader(open(out + "/history.csv")))
ev = list(csv.DictReader(open(out + "/events.csv")))
g, m = scene["geometry"], scene["material"]
R, t, a, ft = g["radius"], g["thickness"], math.radians(g["strip_half_angle_deg"]), m["tensile_strength"]
# Hondros: the strips' pressure P / (2 a R t) gives sigma_xx = P (sin 2a - a) / (pi a R t) at the centre.
P_c = math.pi * 2 * R * t * ft / 2 * a / (math.sin(2 * a) - a)
fails = []
def check(ok, what):
    print(("ok: " if ok else "FAILED: ") + what)
    if not ok: fails.append(what)
check(s["status"] == "successful", "run finished")
check(s["energy_balance_error_max"] < 0.005, "energy balance error %.2g < 0.5%%" % s["energy_balance_error_max"])
# Contact between the split halves: a penalty the stability cap lowered is said, with its size.
c = s["contact"]
if c["penalty_capped_pairs"] > 0:
    check(c["penalty_capped_fraction"] < 1 and any("contact penalties" in w and "%.3g" % c["penalty_capped_fraction"] in w for w in s["warnings"]),
          "the lowered contact penalty (%d pairs, down to %.3g) is in the warnings" % (c["penalty_capped_pairs"], c["penalty_capped_fraction"]))
else:
    check(not any("contact penalties" in w for w in s["warnings"]), "no contact warning without a lowered penalty")
F = [float(r["reaction_disc_strip_ymin_y"]) for r in h]  # the fixed strip pushes up (+y) on the disc
i = max(range(len(F)), key=lambda k: F[k])
print("peak load %.1f N at %.3g ms; closed form %.1f N; ratio %.3f" % (F[i], 1e3 * float(h[i]["time"]), P_c, F[i] / P_c))
check(abs(F[i] / P_c - 1) < 0.15, "peak load within 15% of the tensile-splitting value")
check(F[-1] < 0.8 * F[i], "the load drops after the split (%.0f N at the end)" % F[-1])
first = ev[:100]
check(len(first) == 100, "the disc breaks (%d crack elements)" % len(ev))
if first:
    modes = sum(e["mode"] == "I" for e in first)
    check(modes >= 95, "the first 100 breaks are Mode I (%d)" % modes)
    xs = sorted(abs(float(e["x"])) for e in first)
    ys = [float(e["y"]) for e in first]
    # The split runs along the loaded diameter x = 0 (within ~1.5 elements), from near the centre outward.
    check(xs[len(xs) // 2] < 0.1 * R and xs[-1] < 0.25 * R, "along the loaded diameter: median |x| %.2g mm, max %.2g mm" % (1e3 * xs[len(xs) // 2], 1e3 * xs[-1]))
    check(min(ys) < -0.5 * R and max(ys) > 0.3 * R, "the split spans the diameter: y from %.1f to %.1f mm" % (1e3 * min(ys), 1e3 * max(ys)))
    t0 = float(first[0]["time"])
    check(abs(float(h[i]["time"]) - t0) < 0.05e-3, "it starts at the peak load (first break %.3g ms)" % (1e3 * t0))
sys.exit(1 if fails else 0)
PY
