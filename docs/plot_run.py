#!/usr/bin/env python3
"""Figures of an injection run as SVG, with nothing beyond the standard library.

usage: docs/plot_run.py RUN_DIR OUT_PREFIX [--times T1,T2,...] [--extent M]

From RUN_DIR/history.csv and events.csv (what `fdem run` writes):
  OUT_PREFIX-pressure.svg  pressure and fluid volume against time (the seed's Figure 2b), with the
                           breakdown marked and the count of broken crack elements;
  OUT_PREFIX-cracks.svg    the broken crack elements (centroids, coloured by mode) at several times,
                           seen along the cavity axis (z) and from the side (y), the seed's Figure 3;
and prints the pressure rise before breakdown, dP/d(ln m) fitted over 20-80% of the breakdown time,
against K Kc/(K + Kc) with Kc = G (a long cylinder) and Kc = 4G/3 (a sphere), from RUN_DIR/scene.json.
--times: the crack-pattern times in seconds (default: four times spread over the fracturing);
--extent: half-width of the crack views in metres (default: the farthest crack, rounded up).
"""
import csv
import json
import math
import os
import sys

MODE_COLOUR = {"I": "#1f77b4", "II": "#d62728", "mixed": "#2ca02c"}


def read(run_dir):
    hist = list(csv.DictReader(open(os.path.join(run_dir, "history.csv"))))
    events = list(csv.DictReader(open(os.path.join(run_dir, "events.csv"))))
    summary = {}
    path = os.path.join(run_dir, "summary.json")
    if os.path.exists(path):
        summary = json.load(open(path))
    return hist, events, summary


def nice_max(v):
    if v <= 0:
        return 1.0
    e = 10 ** math.floor(math.log10(v))
    for m in (1, 1.2, 1.5, 2, 2.5, 3, 4, 5, 6, 8, 10):
        if m * e >= v * (1 - 1e-4):  # 5.00005 ms is a 5 ms run
            return m * e
    return 10 * e


def polyline(xs, ys, sx, sy, colour, width=1.5, dash=None):
    pts = " ".join("%.1f,%.1f" % (sx(x), sy(y)) for x, y in zip(xs, ys))
    d = ' stroke-dasharray="%s"' % dash if dash else ""
    return '<polyline fill="none" stroke="%s" stroke-width="%s"%s points="%s"/>' % (colour, width, d, pts)


def text(x, y, s, anchor="middle", size=12, colour="#222", rotate=None):
    r = ' transform="rotate(%d %.1f %.1f)"' % (rotate, x, y) if rotate is not None else ""
    return '<text x="%.1f" y="%.1f" font-size="%d" font-family="sans-serif" text-anchor="%s" fill="%s"%s>%s</text>' % (
        x, y, size, anchor, colour, r, s)


def pressure_plot(hist, summary, path):
    t = [1e3 * float(r["time"]) for r in hist]
    P = [float(r["pressure"]) / 1e6 for r in hist]
    V0 = float(hist[0]["volume"])
    dV = [(float(r["volume"]) - V0) * 1e9 for r in hist]  # mm^3
    broken = [int(r["broken_I"]) + int(r["broken_II"]) + int(r["broken_mixed"]) for r in hist]
    W, H, L, R, T, B = 760, 420, 70, 80, 30, 60
    tmax, pmax, vmax = nice_max(max(t)), nice_max(max(P)), nice_max(max(dV) if max(dV) > 0 else 1)
    sx = lambda x: L + (W - L - R) * x / tmax
    sy = lambda y: H - B - (H - T - B) * y / pmax
    sv = lambda y: H - B - (H - T - B) * y / vmax
    out = ['<svg xmlns="http://www.w3.org/2000/svg" width="%d" height="%d" viewBox="0 0 %d %d">' % (W, H, W, H),
           '<rect width="100%" height="100%" fill="white"/>']
    for k in range(6):  # grid and ticks
        x, y = tmax * k / 5, pmax * k / 5
        out.append('<line x1="%.1f" y1="%d" x2="%.1f" y2="%d" stroke="#ddd"/>' % (sx(x), T, sx(x), H - B))
        out.append('<line x1="%d" y1="%.1f" x2="%d" y2="%.1f" stroke="#ddd"/>' % (L, sy(y), W - R, sy(y)))
        out.append(text(sx(x), H - B + 18, "%g" % round(x, 6)))
        out.append(text(L - 8, sy(y) + 4, "%g" % round(y, 6), anchor="end"))
        out.append(text(W - R + 8, sv(vmax * k / 5) + 4, "%g" % round(vmax * k / 5, 6), anchor="start", colour="#e377c2"))
    out.append('<rect x="%d" y="%d" width="%d" height="%d" fill="none" stroke="#444"/>' % (L, T, W - L - R, H - T - B))
    out.append(polyline(t, dV, sx, sv, "#e377c2", 1.2, "5,3"))
    out.append(polyline(t, P, sx, sy, "#1f77b4", 2))
    if summary.get("breakdown_time"):
        tb, pb = 1e3 * summary["breakdown_time"], summary["breakdown_pressure"] / 1e6
        out.append('<circle cx="%.1f" cy="%.1f" r="4" fill="none" stroke="#d62728" stroke-width="2"/>' % (sx(tb), sy(pb)))
        out.append(text(sx(tb) + 8, sy(pb) - 8, "P_b = %.3g MPa at %.3g ms" % (pb, tb), anchor="start", colour="#d62728"))
    out.append(text((L + W - R) / 2, H - 18, "time (ms)"))
    out.append(text(18, (T + H - B) / 2, "pressure (MPa)", rotate=-90, colour="#1f77b4"))
    out.append(text(W - 18, (T + H - B) / 2, "fluid volume change (mm^3)", rotate=90, colour="#e377c2"))
    out.append(text(L + 8, T + 16, "broken crack elements at the end: %d" % broken[-1], anchor="start", size=11))
    out.append("</svg>")
    open(path, "w").write("\n".join(out) + "\n")


def crack_plot(events, times, extent, path):
    panel, gap, top = 200, 20, 40
    W = len(times) * (panel + gap) + gap
    H = top + 2 * (panel + gap) + 40
    out = ['<svg xmlns="http://www.w3.org/2000/svg" width="%d" height="%d" viewBox="0 0 %d %d">' % (W, H, W, H),
           '<rect width="100%" height="100%" fill="white"/>']
    views = (("x", "y", "along the axis (x-y)"), ("x", "z", "from the side (x-z)"))
    for i, tt in enumerate(times):
        x0 = gap + i * (panel + gap)
        shown = [e for e in events if float(e["time"]) <= tt]
        out.append(text(x0 + panel / 2, top - 12, "t = %.3g ms: %d broken" % (1e3 * tt, len(shown)), size=12))
        for j, (a, b, label) in enumerate(views):
            y0 = top + j * (panel + gap)
            out.append('<rect x="%d" y="%d" width="%d" height="%d" fill="none" stroke="#444"/>' % (x0, y0, panel, panel))
            s = lambda v: panel / 2 * v / extent
            for e in shown:
                u, w = float(e[a]), float(e[b])
                if abs(u) > extent or abs(w) > extent:
                    continue
                out.append('<circle cx="%.1f" cy="%.1f" r="1.3" fill="%s"/>' % (
                    x0 + panel / 2 + s(u), y0 + panel / 2 - s(w), MODE_COLOUR.get(e["mode"], "#000")))
            if i == 0:
                out.append(text(x0 + 4, y0 + 14, label, anchor="start", size=10, colour="#666"))
    y = H - 14
    out.append(text(gap, y, "views %.0f mm wide; broken crack elements (centroids) by mode:" % (2e3 * extent), anchor="start", size=11))
    for k, (m, c) in enumerate(MODE_COLOUR.items()):
        out.append('<circle cx="%d" cy="%d" r="4" fill="%s"/>' % (400 + 80 * k, y - 4, c))
        out.append(text(408 + 80 * k, y, "Mode " + m if m != "mixed" else m, anchor="start", size=11))
    out.append("</svg>")
    open(path, "w").write("\n".join(out) + "\n")


def pressure_rise(run_dir, hist, summary):
    """Least-squares dP/d(ln m) before breakdown, against the closed forms."""
    tb = summary.get("breakdown_time")
    scene_path = os.path.join(run_dir, "scene.json")
    if not tb or not os.path.exists(scene_path):
        return
    rows = [r for r in hist if 0.2 * tb <= float(r["time"]) <= 0.8 * tb]
    if len(rows) < 3:
        return
    x = [math.log(float(r["mass"])) for r in rows]
    y = [float(r["pressure"]) for r in rows]
    mx, my = sum(x) / len(x), sum(y) / len(y)
    slope = sum((a - mx) * (b - my) for a, b in zip(x, y)) / sum((a - mx) ** 2 for a in x)
    scene = json.load(open(scene_path))
    E, nu, K = scene["material"]["youngs_modulus"], scene["material"]["poissons_ratio"], scene["fluid"]["bulk_modulus"]
    G = E / (2 * (1 + nu))
    for name, Kc in (("long cylinder, Kc = G", G), ("sphere, Kc = 4G/3", 4 * G / 3)):
        want = K * Kc / (K + Kc)
        print("dP/d(ln m) before breakdown %.4g Pa; %s: %.4g Pa (%+.1f%%)" % (slope, name, want, 100 * (slope / want - 1)))


def main(argv):
    if len(argv) < 3 or argv[1] in ("-h", "--help"):
        print(__doc__.strip())
        return 0 if len(argv) > 1 else 1
    run_dir, prefix = argv[1], argv[2]
    times, extent = None, None
    for i, a in enumerate(argv):
        if a == "--times":
            times = [float(v) for v in argv[i + 1].split(",")]
        if a == "--extent":
            extent = float(argv[i + 1])
    hist, events, summary = read(run_dir)
    pressure_plot(hist, summary, prefix + "-pressure.svg")
    pressure_rise(run_dir, hist, summary)
    if events:
        t_first, t_last = float(events[0]["time"]), float(events[-1]["time"])
        if times is None:
            times = [t_first + (t_last - t_first) * f for f in (0.05, 0.2, 0.5, 1.0)]
        if extent is None:
            far = max(max(abs(float(e[k])) for k in ("x", "y", "z")) for e in events)
            extent = nice_max(far * 1.05)
        crack_plot(events, times, extent, prefix + "-cracks.svg")
    print("wrote %s-pressure.svg%s" % (prefix, " and %s-cracks.svg" % prefix if events else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
