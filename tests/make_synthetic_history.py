#!/usr/bin/python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""make_synthetic_history.py CAMPAIGN_DIR - writes a campaign of checkpoint
files holding only what tools/figures.py reads (root attributes and
/history), with values whose means and bootstrap intervals are known:

  water2land: 20 runs (seed-1 .. seed-20), G generations. Run s has the
    offset o_s = s - 10.5 (-9.5 .. 9.5, sum 0, population standard
    deviation sqrt((20^2 - 1) / 12)); every metric m of run s at
    generation g is base_m(g) + scale_m * o_s. So the mean over runs is
    exactly base_m(g) (offsets are multiples of 1/2, bases integers: sums are exact), and
    the bootstrap distribution of the mean has standard deviation
    scale_m * sd / sqrt(20).
  land2water: 2 runs with values LO_m(g) and HI_m(g): the mean is their
    midpoint, and a 95 % percentile bootstrap interval is exactly
    [LO, HI] (each extreme resample has probability 1/4 > 2.5 %).
  a life of three stages (stages = water:600, land:600, water:600; the
    line water600-land600-water600): 2 runs like land2water's.
  Every run also has the per-stage datasets (generations x stages) of
  STAGE_F and STAGE_I: stage k of metric m is the metric "m_k" (k = 1..),
  built as the others from base(m_k, g).

make_synthetic_history.py CAMPAIGN_DIR --specialists writes, besides, the
water and land specialists (scenario water / land, stages grow:600,
SCENE:600), 2 runs each like land2water's, and beside each checkpoint a
cross_score.csv (tools/cross_score.py's layout) whose own distance is the
history's last and whose cross distance is CROSS[line][run]: the cross
row's mean is their midpoint and its interval exactly the two values.

The formulas are repeated in tests/it_figures.sh's checks through the
functions below (imported there), so the expected numbers have one
source: base(), scale(), lo_hi().
"""
import os
import sys

G = 40
N_W2L = 20
METRICS_F = ["best_fitness", "mean_fitness", "best_d1", "best_d2", "best_size_ratio",
             "mean_cells_added", "mean_cells_removed", "mean_size_ratio"]
METRICS_I = ["best_cells_larva", "best_cells_adult", "best_cells_added", "best_cells_removed",
             "best_cells_created", "n_species"]
STAGE_F = ["best_stage_distance", "mean_stage_added", "mean_stage_removed"]
STAGE_I = ["best_stage_cells", "best_stage_added", "best_stage_removed"]
CYCLE = "water600-land600-water600"
LINES = {"water2land": "water:600, land:600", "land2water": "land:600, water:600",
         CYCLE: "water:600, land:600, water:600"}
SPECIALISTS = {"water": "grow:600, water:600", "land": "grow:600, land:600"}
CROSS = {"water": (1.5, 3.5), "land": (0.25, 0.75)}  # exact in binary
CROSS_HEADER = ("method,seed,generation,genome_id,config_hash,scene,distance,cross_scene,"
                "cross_distance,cross_flags,cells,masses")


def n_stages(line):
    return len({**LINES, **SPECIALISTS}[line].split(","))


def metrics_of(line):
    """Every metric of a line as figures.py names them (a stage k of m: m_k)."""
    return METRICS_F + METRICS_I + [f"{m}_{k + 1}" for m in STAGE_F + STAGE_I
                                    for k in range(n_stages(line))]


def base(m, g):
    # distinct per metric, integers (exact in binary, and in int64 datasets)
    names = METRICS_F + METRICS_I + [f"{m}_{k + 1}" for m in STAGE_F + STAGE_I for k in range(3)]
    return 20.0 + 2.0 * names.index(m) + g


def is_float(m):
    return m in METRICS_F or m.rsplit("_", 1)[0] in STAGE_F


def scale(m):
    return 1.0 if is_float(m) else 2.0  # integer metrics stay integers: 2 * half-integer


def offset(s):
    return s - 10.5


def lo_hi(m, g):
    b = base(m, g)
    return b - 4.0, b + 6.0


def write_run(path, line, values):
    import h5py
    import numpy as np
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with h5py.File(path, "w") as f:
        f.attrs["format"] = "metamorph-checkpoint"
        f.attrs["format_version"] = np.int64(3)
        f.attrs["scenario"] = "stages" if line == CYCLE else line
        f.attrs["stages"] = {**LINES, **SPECIALISTS}[line]
        f.attrs["generation"] = np.int64(G)
        h = f.create_group("history")
        h["generation"] = np.arange(G, dtype=np.int64)
        for m in METRICS_F:
            h[m] = np.asarray(values[m], dtype=np.float64)
        for m in METRICS_I:
            h[m] = np.asarray(np.rint(values[m]), dtype=np.int64)
        ns = n_stages(line)
        for m in STAGE_F + STAGE_I:
            a = np.stack([np.asarray(values[f"{m}_{k + 1}"]) for k in range(ns)], axis=1)
            h[m] = a.astype(np.float64) if m in STAGE_F else np.rint(a).astype(np.int64)


def cross_row(line, j):
    """The cross_score.csv text of specialist `line`'s run j (0, 1)."""
    other = {"water": "land", "land": "water"}[line]
    own = lo_hi("best_stage_distance_2", G - 1)[j]
    return (f"{CROSS_HEADER}\n{line},{j + 1},{G - 1},{100 + j},00000000000000{j:02d},{line},{own!r},"
            f"{other},{CROSS[line][j]!r},0,40,40\n")


def main(out, specialists=False):
    for line in SPECIALISTS if specialists else ():
        for j in range(2):
            vals = {m: [lo_hi(m, g)[j] for g in range(G)] for m in metrics_of(line)}
            path = os.path.join(out, line, f"seed-{j + 1}", "checkpoint.h5")
            write_run(path, line, vals)
            with open(os.path.join(os.path.dirname(path), "cross_score.csv"), "w") as f:
                f.write(cross_row(line, j))
    for s in range(1, N_W2L + 1):
        vals = {m: [base(m, g) + scale(m) * offset(s) for g in range(G)] for m in metrics_of("water2land")}
        write_run(os.path.join(out, "water2land", f"seed-{s}", "checkpoint.h5"), "water2land", vals)
    for line in ("land2water", CYCLE):
        for j in range(2):
            vals = {m: [lo_hi(m, g)[j] for g in range(G)] for m in metrics_of(line)}
            write_run(os.path.join(out, line, f"seed-{j + 1}", "checkpoint.h5"), line, vals)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], "--specialists" in sys.argv[2:]))
