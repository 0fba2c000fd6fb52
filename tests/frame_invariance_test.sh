#!/usr/bin/env bash
# Frame invariance of the coupled problem: the coarse seed mesh, written by
# `fdem mesh --write`, run as it is and again with every node moved by 1 m
# and rotated by an arbitrary rotation (the scene's boundary conditions,
# breakable region and fluid are all tied to named surfaces, so nothing else
# changes). The answer cannot depend on the frame: the pressure, volume and
# broken counts of every history row, and the broken elements (where, when,
# which mode), agree to 1e-9 relative (the pressure: of its peak), before
# and after breakdown.
# With SCENE (default the coarse seed case) a scene with joints: its planes
# are embedded in the written mesh as surfaces initial_crack_I, and both runs
# name them as joints on those surfaces (a plane cannot follow the rotation).
# EXTRA_SCENE_JSON is merged into the scene (objects key by key), say
# '{"breakable": {"insertion": "adaptive"}}'.
# PRESSURE_TOL (default 1e-9) is the pressure's tolerance, of its peak.
# usage: frame_invariance_test.sh FDEM_BINARY SOURCE_DIR [END_TIME [SCENE [EXTRA_SCENE_JSON [PRESSURE_TOL]]]]
set -eu
fdem=$1 src=$2 end=${3:-0.0016} scene=${4:-$2/api/examples/cavity_injection_coarse.json} extra=${5:-"{}"}
export PRESSURE_TOL=${6:-1e-9}
out=$(mktemp -d) && trap 'rm -rf "$out"' EXIT
"$fdem" mesh "$scene" --write "$out/a.msh" >/dev/null
python3 - "$out" "$scene" "$end" "$extra" <<'PY'
import json, math, sys
out, scene, end = sys.argv[1], sys.argv[2], float(sys.argv[3])
def merge(a, b):
    for k, v in b.items():
        a[k] = merge(a.get(k, {}), v) if isinstance(v, dict) and isinstance(a.get(k), dict) else v
    return a
ax = [1, 2, 3]; n = math.sqrt(sum(a * a for a in ax)); ax = [a / n for a in ax]; th = 0.7
c, s = math.cos(th), math.sin(th)
K = [[0, -ax[2], ax[1]], [ax[2], 0, -ax[0]], [-ax[1], ax[0], 0]]
R = [[c * (i == j) + (1 - c) * ax[i] * ax[j] + s * K[i][j] for j in range(3)] for i in range(3)]
T = [1.0, 0.5, -0.3]
lines = open(out + "/a.msh").read().split("\n")
i = lines.index("$Nodes") + 1
blocks = int(lines[i].split()[0]); i += 1
for _ in range(blocks):
    cnt = int(lines[i].split()[3]); i += 1 + cnt
    for k in range(i, i + cnt):
        x = [float(v) for v in lines[k].split()]
        lines[k] = " ".join(repr(sum(R[a][b] * x[b] for b in range(3)) + T[a]) for a in range(3))
    i += cnt
open(out + "/b.msh", "w").write("\n".join(lines))
base = merge(json.load(open(scene)), json.loads(sys.argv[4]))
base["run"]["end_time"] = end
# Joint planes -> the written mesh's surfaces initial_crack_I (I counts the
# initial cracks' planes first, then each joint's planes in order).
plane = len(base.get("initial_cracks", []))
joints = []
for j in base.get("joints", []):
    props = {k: v for k, v in j.items() if k not in ("center", "normal", "radius", "count", "spacing")}
    for _ in range(j.get("count", 1)):
        joints.append(dict(props, surface="initial_crack_%d" % plane))
        plane += 1
if joints:
    base["joints"] = joints
for tag in "ab":
    base["geometry"] = {"type": "msh_file", "path": tag + ".msh"}
    json.dump(base, open("%s/%s.json" % (out, tag), "w"))
json.dump({"R": R, "T": T}, open(out + "/frame.json", "w"))
PY
"$fdem" run "$out/a.json" --out "$out/ra" --quiet >/dev/null
"$fdem" run "$out/b.json" --out "$out/rb" --quiet >/dev/null
python3 - "$out" <<'PY'
import csv, json, sys
out = sys.argv[1]
fr = json.load(open(out + "/frame.json")); R, T = fr["R"], fr["T"]
ha = list(csv.DictReader(open(out + "/ra/history.csv"))); hb = list(csv.DictReader(open(out + "/rb/history.csv")))
ea = list(csv.DictReader(open(out + "/ra/events.csv"))); eb = list(csv.DictReader(open(out + "/rb/events.csv")))
fails = []
def check(ok, what):
    print(("ok: " if ok else "FAILED: ") + what)
    if not ok: fails.append(what)
def rel(a, b, floor):
    return abs(a - b) / max(abs(a), abs(b), floor)
check(len(ha) == len(hb), "same number of history rows (%d, %d)" % (len(ha), len(hb)))
Pmax = max(float(r["pressure"]) for r in ha)
worst = {"pressure": 0, "volume": 0}
for a, b in zip(ha, hb):
    # P = P0 + K ln(m / (V rho0)) turns a round-off dV / V of 1e-14 into
    # K 1e-14 ~ 2e-5 Pa: early rows, where P is small, are compared
    # relative to the peak.
    worst["pressure"] = max(worst["pressure"], rel(float(a["pressure"]), float(b["pressure"]), Pmax))
    worst["volume"] = max(worst["volume"], rel(float(a["volume"]), float(b["volume"]), 0))
    for k in ("broken_I", "broken_II", "broken_mixed", "wet_cracks", "crack_elements"):
        if a[k] != b[k]: worst[k] = (a["time"], a[k], b[k])
print("worst relative differences:", worst)
import os
tol = float(os.environ["PRESSURE_TOL"])
check(worst["pressure"] <= tol, "pressure agrees to %g of the peak (%.3g)" % (tol, worst["pressure"]))
check(worst["volume"] <= 1e-9, "volume agrees to 1e-9 (%.3g)" % worst["volume"])
check(all(k in ("pressure", "volume") for k in worst), "broken and wet counts agree at every row")
broke = int(ha[-1]["broken_I"]) + int(ha[-1]["broken_II"]) + int(ha[-1]["broken_mixed"])
check(broke >= 20, "the run goes past breakdown (%d broken)" % broke)
# The broken elements: the moved run's centroids moved back; times to 1e-9.
def back(e):
    y = [float(e[k]) - T[i] for i, k in enumerate("xyz")]
    return [sum(R[j][i] * y[j] for j in range(3)) for i in range(3)]
pa = [[float(e[k]) for k in "xyz"] for e in ea]; pb = [back(e) for e in eb]
match, far = {}, 0.0
for i, p in enumerate(pa):
    j = min(range(len(pb)), key=lambda j: sum((p[d] - pb[j][d]) ** 2 for d in range(3)), default=None)
    if j is None: continue
    d = sum((p[k] - pb[j][k]) ** 2 for k in range(3)) ** 0.5
    far = max(far, d)
    if d < 1e-9: match[i] = j
check(len(ea) == len(eb) and len(match) == len(ea) and len(set(match.values())) == len(eb),
      "the same crack elements break (%d, %d; %d matched within 1e-9 m, farthest %.3g m)" % (len(ea), len(eb), len(match), far))
dt = max((rel(float(ea[i]["time"]), float(eb[j]["time"]), 0) for i, j in match.items()), default=0)
check(dt <= 1e-9, "break times agree to 1e-9 (%.3g)" % dt)
check(all(ea[i]["mode"] == eb[j]["mode"] for i, j in match.items()), "break modes agree")
sys.exit(1 if fails else 0)
PY
