#!/usr/bin/python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""Work-precision diagram from `metamorph bench workprecision --csv`.

usage: plot_workprecision.py CSV PNG

One panel per scene (water, land, uphill, shore; two per row): x = median distance error / population spread (log),
y = CPU seconds per simulated second (log), one line per integrator, one
marker per step (labelled in ms), blow-ups as red crosses on the right
edge, the reference-halving and 1e-9-nudge (chaos) levels as bands, and
the defaults an evaluation uses as a star.
"""
import csv
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

STYLE = {
    "symplectic_euler": ("tab:blue", "o"),
    "rk4": ("tab:green", "s"),
    "backward_euler": ("tab:purple", "^"),
}


def num(s):
    try:
        v = float(s)
    except ValueError:
        return math.nan
    return v


def main():
    if len(sys.argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    rows = list(csv.DictReader(open(sys.argv[1])))
    scenes = [s for s in ("water", "land", "uphill", "shore") if any(r["scene"] == s for r in rows)]
    if not scenes:
        print("plot_workprecision: no rows in " + sys.argv[1], file=sys.stderr)
        return 1
    cols = min(2, len(scenes))
    nrows = (len(scenes) + cols - 1) // cols
    fig, axes = plt.subplots(nrows, cols, figsize=(6.2 * cols, 4.8 * nrows), squeeze=False)
    for ax in axes.flat[len(scenes):]:
        ax.set_visible(False)
    for ax, scene in zip(axes.flat, scenes):
        sr = [r for r in rows if r["scene"] == scene]
        finite = [num(r["fitness_err_med_over_spread"]) for r in sr]
        finite = [v for v in finite if v > 0 and math.isfinite(v)]
        xmax = max(finite) * 3 if finite else 1.0
        xmin = min(finite) / 3 if finite else 1e-6
        for name, (color, marker) in STYLE.items():
            pts = [r for r in sr if r["integrator"] == name]
            good = [r for r in pts if int(r["bodies_blown"]) == 0]
            xs = [num(r["fitness_err_med_over_spread"]) for r in good]
            ys = [num(r["cpu_s_per_sim_s"]) for r in good]
            ax.plot(xs, ys, marker=marker, color=color, label=name.replace("_", " "))
            for r, x, y in zip(good, xs, ys):
                ax.annotate("%.3g" % (1e3 * num(r["dt"])), (x, y), textcoords="offset points",
                            xytext=(4, 3), fontsize=6, color=color)
            bad = [r for r in pts if int(r["bodies_blown"]) > 0]
            for r in bad:
                y = num(r["cpu_s_per_sim_s"])
                ax.plot([xmax], [y], marker="x", color="red", markersize=8)
                ax.annotate("%s %.3g ms: %s/%s blew up" % (name[:3], 1e3 * num(r["dt"]), r["bodies_blown"],
                                                           r["bodies"]),
                            (xmax, y), textcoords="offset points", xytext=(-4, 3), fontsize=6,
                            color="red", ha="right")
        for tag, color, label in (("chaos_1e-9", "orange", "1e-9 nudge of the start"),
                                  ("reference_halving", "grey", "reference step halved")):
            for r in sr:
                if r["integrator"] == tag:
                    v = num(r["fitness_err_p95_over_spread"])
                    if v > 0 and math.isfinite(v):
                        ax.axvspan(xmin / 10, v, color=color, alpha=0.2, label=label)
        for r in sr:
            if r["integrator"].startswith("default_auto"):
                ax.plot([num(r["fitness_err_med_over_spread"])], [num(r["cpu_s_per_sim_s"])], marker="*",
                        color="black", markersize=12, linestyle="none",
                        label="default (auto step, median %.3g ms)" % (1e3 * num(r["dt"])))
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlim(xmin / 2, xmax * 1.5)
        ax.set_xlabel("median |distance error| / population spread")
        ax.set_ylabel("CPU s per simulated s (one core)")
        nbod = max(int(r["bodies"]) for r in sr)
        ax.set_title("%s: %d random bodies, step in ms at each marker" % (scene, nbod))
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    fig.savefig(sys.argv[2], dpi=110)
    return 0


if __name__ == "__main__":
    sys.exit(main())
