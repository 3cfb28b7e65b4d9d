#!/usr/bin/python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""Work-precision diagram from `metamorph bench workprecision --csv`.

usage: plot_workprecision.py CSV PNG

One panel per scene (water, land, uphill, shore; two per row): x = median
distance error / population spread (log, dimensionless), y = CPU seconds
per simulated second on one core (log), one line per integrator (colour,
marker), each marker labelled with its step in ms (labels that would
overlap move aside), blow-ups as crosses on the right edge in the
integrator's colour with one note listing them, the default an evaluation
uses as a black star. The shaded bands are error floors: below the grey
band's right edge an error cannot be told from the reference's own (the
p95 change when the reference step is halved), below the olive one from
chaos (the p95 change after a 1e-9 nudge of the start). No red or blue:
those mean actuation in render's pictures (docs/pictures.md).
"""
import csv
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

STYLE = {
    "symplectic_euler": ("tab:orange", "o", "semi-implicit (symplectic) Euler"),
    "rk4": ("tab:green", "s", "RK4"),
    "backward_euler": ("tab:purple", "^", "backward Euler"),
}
FLOORS = (("reference_halving", "0.55", "error floor: reference step halved (p95)"),
          ("chaos_1e-9", "tab:olive", "error floor: 1e-9 nudge of the start (p95)"))


class Labels:
    """Marker labels of one panel placed where they overlap no marker and no
    earlier label (in display pixels): tried to the right, below right,
    left, below left, above, then the same further out; the first free
    place wins, else the least crowded."""

    made = []  # every panel's Labels of the last main() (tests/it_plots.sh reads them)

    def __init__(self, ax):
        self.ax, self.boxes, self.placed = ax, [], []
        Labels.made.append(self)

    def occupy(self, x, y, r=4):
        """A marker at data point (x, y): no label over it."""
        px, py = self.ax.transData.transform((x, y))
        self.boxes.append((px - r, py - r, px + r, py + r))

    def add(self, text, x, y, colour):
        px, py = self.ax.transData.transform((x, y))
        w, h = 4.2 * len(text) + 2, 8
        best = None
        places = [(4, 3), (4, -10), (-4 - w, 3), (-4 - w, -10), (4, 12), (-4 - w, 12)]
        places += [(dx, dy) for r in (1.8, 2.6) for dx, dy in
                   ((4, 12 * r), (4, -10 * r), (-4 - w, 12 * r), (-4 - w, -10 * r), (4 * r + 4, 3),
                    (-4 * r - w, 3))]
        for dx, dy in places:
            box = (px + dx, py + dy, px + dx + w, py + dy + h)
            hits = sum(1 for b in self.boxes if not (box[2] < b[0] or b[2] < box[0] or box[3] < b[1] or b[3] < box[1]))
            if best is None or hits < best[0]:
                best = (hits, dx, dy, box)
            if hits == 0:
                break
        _, dx, dy, box = best
        self.boxes.append(box)
        self.placed.append(box)
        self.ax.annotate(text, (x, y), textcoords="offset points", xytext=(dx * 0.75, dy * 0.75),
                         fontsize=6, color=colour)


def num(s):
    try:
        v = float(s)
    except ValueError:
        return math.nan
    return v


def main():
    Labels.made = []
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
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlim(xmin / 2, xmax * 1.5)
        for tag, color, label in FLOORS:
            for r in sr:
                if r["integrator"] == tag:
                    v = num(r["fitness_err_p95_over_spread"])
                    if v > 0 and math.isfinite(v):
                        ax.axvspan(xmin / 10, v, color=color, alpha=0.2, label=label, linewidth=0)
        blown = []
        pending = []
        for name, (color, marker, label) in STYLE.items():
            pts = [r for r in sr if r["integrator"] == name]
            good = [r for r in pts if int(r["bodies_blown"]) == 0]
            xs = [num(r["fitness_err_med_over_spread"]) for r in good]
            ys = [num(r["cpu_s_per_sim_s"]) for r in good]
            ax.plot(xs, ys, marker=marker, color=color, label=label)
            pending += [("%.3g" % (1e3 * num(r["dt"])), x, y, color) for r, x, y in zip(good, xs, ys)]
            for r in pts:
                if int(r["bodies_blown"]) > 0:
                    ax.plot([xmax], [num(r["cpu_s_per_sim_s"])], marker="x", color=color, markersize=8,
                            linestyle="none")
                    blown.append("%s %.3g ms (%s/%s)" % (label, 1e3 * num(r["dt"]), r["bodies_blown"], r["bodies"]))
        for r in sr:
            if r["integrator"].startswith("default_auto"):
                ax.plot([num(r["fitness_err_med_over_spread"])], [num(r["cpu_s_per_sim_s"])], marker="*",
                        color="black", markersize=12, linestyle="none",
                        label="default (auto step, median %.3g ms)" % (1e3 * num(r["dt"])))
        lo, hi = ax.get_ylim()
        ax.set_ylim(lo, hi * 1.6)  # room for the top markers' labels
        ax.figure.canvas.draw()  # the final transforms, for the label placement
        labels = Labels(ax)
        for _text, x, y, _color in pending:
            labels.occupy(x, y)
        for text, x, y, color in pending:
            labels.add(text, x, y, color)
        if blown:
            ax.text(0.01, 0.99, "x at the right edge: blew up\n" + "\n".join(blown), transform=ax.transAxes,
                    ha="left", va="top", fontsize=6, color="0.2",
                    bbox=dict(facecolor="white", edgecolor="0.7", alpha=0.9))
        ax.set_xlabel("median |distance error| / population spread (dimensionless)")
        ax.set_ylabel("CPU s per simulated s (one core)")
        nbod = max(int(r["bodies"]) for r in sr)
        ax.set_title("%s: %d random bodies; marker labels: step in ms" % (scene, nbod), fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7, loc="lower left")
    fig.text(0.5, 0.005, "Shaded: error floors. An error left of the grey band's edge cannot be told from the "
             "reference's own (halving its step moves distances that much, p95 over bodies); left of the olive "
             "band's edge, from chaos (a 1e-9 nudge of the start moves them that much).",
             ha="center", va="bottom", fontsize=7, wrap=True)
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    fig.savefig(sys.argv[2], dpi=110)
    return 0


if __name__ == "__main__":
    sys.exit(main())
