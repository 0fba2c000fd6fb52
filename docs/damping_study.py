#!/usr/bin/env python3
"""How the seed's damping is read, measured: the coarse seed case under four dampings and three
injection rates, the pressure against the injected volume Q t (a quasi-static response does not
depend on Q and collapses on one curve).

usage: docs/damping_study.py FDEM_BINARY OUT_DIR [--svg docs/figures/damping.svg] [--end-volume V]

Dampings: the seed's mu = 4.3e6 read as the viscosity eta of eta D (Pa s), a tenth of it, Munjiza's
element-scale critical value (damping_ratio 1), and mass-proportional damping only (ratio 1 at
5 kHz, no viscosity). Rates Q: 3e-6, 1e-5 (the seed's), 3e-5 m^3/s; each run lasts until Q t =
end volume (default 5e-8 m^3, 5 ms at the seed's rate). Prints a markdown table: breakdown (the
curve's maximum) and first-crack pressures, the injected volume at breakdown, the pressure at
Q t = 2e-8, 3e-8 and 5e-8 m^3, broken elements, wall time; and the spread across Q per damping.
"""
import csv
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
DAMPINGS = [
    ("eta 4.3e6 Pa s (seed, literal)", {"damping_coefficient": 4.3e6}, None),
    ("eta 4.3e5 Pa s", {"damping_coefficient": 4.3e5}, None),
    ("damping_ratio 1 (eta = 2 h sqrt(E rho))", {"damping_ratio": 1.0}, None),
    ("mass-proportional only (1 at 5 kHz)", {}, {"mass_proportional_ratio": 1.0, "mass_proportional_frequency": 5000}),
]
RATES = [3e-6, 1e-5, 3e-5]
MARKS = [2e-8, 3e-8, 5e-8]
COLOURS = ["#1f77b4", "#d62728", "#2ca02c"]


def run(fdem, out, label, mat, damp, Q, end_volume):
    s = json.load(open(os.path.join(HERE, "..", "api", "examples", "cavity_injection_coarse.json")))
    s["material"].pop("damping_coefficient", None)
    s["material"].pop("damping_ratio", None)
    s["material"].update(mat)
    if damp:
        s["damping"] = damp
    s["fluid"]["injection"] = {"type": "rate", "rate": Q}
    end = end_volume / Q
    s["run"].update({"end_time": end, "history_interval": end / 250, "output_interval": end})
    tag = "%s-%g" % (DAMPINGS.index((label, mat, damp)), Q)
    path = os.path.join(out, tag + ".json")
    json.dump(s, open(path, "w"))
    d = os.path.join(out, tag)
    if not os.path.exists(os.path.join(d, "summary.json")):
        subprocess.run([fdem, "run", path, "--out", d, "--quiet"], check=True, stdout=subprocess.DEVNULL)
    summ = json.load(open(os.path.join(d, "summary.json")))
    hist = [(float(r["time"]) * Q, float(r["pressure"])) for r in csv.DictReader(open(os.path.join(d, "history.csv")))]
    return summ, hist


def at(hist, v):
    return min(hist, key=lambda r: abs(r[0] - v))[1]


def svg(results, path):
    W, H, m = 360, 240, 40
    vmax = max(h[-1][0] for _, _, h in results[0]) * 1e8
    pmax = 1.4
    parts = ['<svg xmlns="http://www.w3.org/2000/svg" width="%d" height="%d" font-family="sans-serif">' % (2 * W, 2 * H)]
    for k, (label, runs) in enumerate(results_by_damping(results)):
        ox, oy = (k % 2) * W, (k // 2) * H
        sx = lambda v: ox + m + (W - 1.5 * m) * v * 1e8 / vmax
        sy = lambda p: oy + H - m + (-(H - 1.7 * m)) * p / 1e6 / pmax
        parts.append('<rect x="%g" y="%g" width="%g" height="%g" fill="none" stroke="#999"/>' % (ox + m, oy + 0.7 * m, W - 1.5 * m, H - 1.7 * m))
        parts.append('<text x="%g" y="%g" font-size="11" text-anchor="middle">%s</text>' % (ox + W / 2, oy + 0.55 * m, label))
        parts.append('<text x="%g" y="%g" font-size="10" text-anchor="middle">injected volume Q t (1e-8 m^3), 0 to %g</text>' % (ox + W / 2, oy + H - 0.3 * m, vmax))
        parts.append('<text x="%g" y="%g" font-size="10">P (MPa) to %g</text>' % (ox + 4, oy + 0.7 * m - 3, pmax))
        for j, (Q, summ, hist) in enumerate(runs):
            pts = " ".join("%.1f,%.1f" % (sx(v), sy(p)) for v, p in hist)
            parts.append('<polyline points="%s" fill="none" stroke="%s" stroke-width="1.3"/>' % (pts, COLOURS[j]))
            parts.append('<text x="%g" y="%g" font-size="10" fill="%s">Q = %g</text>' % (ox + W - 1.4 * m, oy + m + 12 * j, COLOURS[j], Q))
    parts.append("</svg>")
    open(path, "w").write("\n".join(parts))


def results_by_damping(results):
    return [(DAMPINGS[k][0], runs) for k, runs in enumerate(results)]


def main(argv):
    if len(argv) < 3:
        print(__doc__)
        return 1
    fdem, out = argv[1], argv[2]
    svg_path = argv[argv.index("--svg") + 1] if "--svg" in argv else None
    end_volume = float(argv[argv.index("--end-volume") + 1]) if "--end-volume" in argv else 5e-8
    os.makedirs(out, exist_ok=True)
    results = []
    print("| damping | Q (m^3/s) | P_b (MPa) | first crack (MPa) | Q t at P_b (1e-8 m^3) | P at Q t = 2, 3, 5e-8 (MPa) | broken | wall (s) |")
    print("|---|---|---|---|---|---|---|---|")
    for label, mat, damp in DAMPINGS:
        runs = []
        for Q in RATES:
            summ, hist = run(fdem, out, label, mat, damp, Q, end_volume)
            runs.append((Q, summ, hist))
            b = summ["broken"]
            print("| %s | %g | %.3f | %.3f | %.2f | %s | %d | %.0f |" % (
                label, Q, (summ["breakdown_pressure"] or 0) / 1e6, (summ["first_crack_pressure"] or 0) / 1e6,
                (summ["breakdown_time"] or 0) * Q * 1e8, ", ".join("%.3f" % (at(hist, v) / 1e6) for v in MARKS if v <= end_volume * 1.001),
                b["mode_I"] + b["mode_II"] + b["mixed"], summ["wall_time"]))
        results.append(runs)
    print()
    print("Spread across Q (largest - smallest, relative to the mean):")
    print()
    print("| damping | P_b | P at Q t = 3e-8 | P at Q t = 5e-8 |")
    print("|---|---|---|---|")
    for (label, _, _), runs in zip(DAMPINGS, results):
        def spread(vals):
            return (max(vals) - min(vals)) / (sum(vals) / len(vals))
        pb = [r[1]["breakdown_pressure"] or 0 for r in runs]
        p3 = [at(r[2], 3e-8) for r in runs]
        p5 = [at(r[2], 5e-8) for r in runs]
        print("| %s | %.1f%% | %.1f%% | %.1f%% |" % (label, 100 * spread(pb), 100 * spread(p3), 100 * spread(p5)))
    if svg_path:
        svg(results, svg_path)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
