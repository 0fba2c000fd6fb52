#!/usr/bin/env bash
# Breakdown pressure of a spherical cavity against mesh size: the wall's hoop stress is P/2, so a
# brittle rock (G_Ic = 0.01 J/m^2, l_ch = E G / f_t^2 = 0.4 mm) breaks at P_b -> 2 f_t as h -> 0.
# A 10 mm sphere in a 0.12 m cube, crack elements within 12 mm of the wall, water injected at 2e-6 m^3/s.
# usage: breakdown_convergence_test.sh FDEM_BINARY SOURCE_DIR [SIZES (near-wall h, m, coarse first)]
set -eu
fdem=$1 src=$2 sizes=${3:-"0.004 0.003"}
out=$(mktemp -d) && trap 'rm -rf "$out"' EXIT
for h in $sizes; do
  python3 - "$src/api/examples/cavity_injection_coarse.json" "$out/s$h.json" "$h" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
s["geometry"] = {"type": "box_with_cavity", "size": [0.12, 0.12, 0.12], "cavity": {"shape": "sphere", "radius": 0.01}}
s["mesh"] = {"size_near": float(sys.argv[3]), "size_far": 0.02, "grading_start": 0.012, "grading_end": 0.05}
s["material"]["mode_I_fracture_energy"] = 0.01
s["breakable"] = {"type": "distance", "surfaces": ["cavity"], "distance": 0.012}
s["boundary_conditions"] = []
s["fluid"]["injection"] = {"type": "rate", "rate": 2e-6}
s["run"] = {"end_time": 1.4e-3, "safety_factor": 0.5, "history_interval": 1e-5, "output_interval": 1.4e-3}
json.dump(s, open(sys.argv[2], "w"))
PY
  "$fdem" run "$out/s$h.json" --out "$out/o$h" --quiet >/dev/null
done
python3 - "$out" $sizes <<'PY'
import json, sys
out, sizes = sys.argv[1], sys.argv[2:]
fails = []
def check(ok, what):
    print(("ok: " if ok else "FAILED: ") + what)
    if not ok: fails.append(what)
ft, a = 0.5e6, 0.01
err = []
for h in sizes:
    s = json.load(open("%s/o%s/summary.json" % (out, h)))
    Pb = s["breakdown_pressure"]
    check(s["status"] == "successful" and Pb, "h = %s m: breaks down" % h)
    e = (Pb or 0) / (2 * ft) - 1
    err.append(abs(e))
    print("h = %s m (a/h = %.2g, %d tets): P_b = %.4f MPa = %.3f f_t (%+.2f%% from 2 f_t), first Mode I crack at %.3g ms"
          % (h, a / float(h), s["mesh"]["tets"], (Pb or 0) / 1e6, (Pb or 0) / ft, 100 * e, 1e3 * (s["breakdown_time"] or 0)))
check(all(err[i + 1] < err[i] for i in range(len(err) - 1)), "the error falls as the mesh is refined")
check(err[-1] < 0.03, "the finest mesh breaks within 3% of 2 f_t")
sys.exit(1 if fails else 0)
PY
