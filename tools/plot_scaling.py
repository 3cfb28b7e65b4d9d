#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""Plot `metamorph bench scaling --csv FILE`: best distance against body size.

usage: plot_scaling.py CSV PNG

One line per scene (water, land), log-log, with the fitted slope alpha over
16..256 cells in the legend and guide lines of slope 0.25 and 0.5 (a force
balance with drag on the cross-section; geometrically similar kinematics).
Distances are in L (cell diameters) travelled in the evaluation time."""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def main(argv):
    if len(argv) != 3:
        sys.stderr.write("usage: plot_scaling.py CSV PNG\n")
        return 2
    rows = {}
    with open(argv[1], newline="") as f:
        for r in csv.DictReader(f):
            rows.setdefault(r["scene"], []).append((int(r["cells"]), float(r["best_distance"]),
                                                     int(r["n_strain"]) + int(r["n_nonfinite"])))
    fig, ax = plt.subplots(figsize=(6, 4.2))
    colours = {"water": "tab:blue", "land": "tab:brown"}
    for scene, pts in rows.items():
        pts.sort()
        n = np.array([p[0] for p in pts], float)
        d = np.array([p[1] for p in pts], float)
        fit = (n >= 16) & (d > 0)
        alpha = np.polyfit(np.log(n[fit]), np.log(d[fit]), 1)[0] if fit.sum() >= 2 else float("nan")
        ax.plot(n, d, "o-", color=colours.get(scene, None), label=f"{scene} (alpha = {alpha:.2f})")
        for ni, di, bad in pts:
            if bad:
                ax.annotate(f"{bad} torn", (ni, di), textcoords="offset points", xytext=(4, -10),
                            fontsize=7, color=colours.get(scene, "k"))
    n0 = 16.0
    ymin = min(p[1] for pts in rows.values() for p in pts if p[1] > 0)
    for slope, style in ((0.25, ":"), (0.5, "--")):
        xs = np.array([n0, 256.0])
        ax.plot(xs, ymin * (xs / n0) ** slope, "k" + style, lw=0.8, label=f"slope {slope}")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xticks([8, 16, 32, 64, 128, 256])
    ax.set_xticklabels(["8", "16", "32", "64", "128", "256"])
    ax.set_xlabel("body size (cells)")
    ax.set_ylabel("best distance over the gait grid (L = cell diameters)")
    ax.set_title("Does a bigger body go further? (bench scaling)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(argv[2], dpi=110)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
