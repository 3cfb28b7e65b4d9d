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


def n_stages(line):
    return len(LINES[line].split(","))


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
        f.attrs["stages"] = LINES[line]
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


def main(out):
    for s in range(1, N_W2L + 1):
        vals = {m: [base(m, g) + scale(m) * offset(s) for g in range(G)] for m in metrics_of("water2land")}
        write_run(os.path.join(out, "water2land", f"seed-{s}", "checkpoint.h5"), "water2land", vals)
    for line in ("land2water", CYCLE):
        for j in range(2):
            vals = {m: [lo_hi(m, g)[j] for g in range(G)] for m in metrics_of(line)}
            write_run(os.path.join(out, line, f"seed-{j + 1}", "checkpoint.h5"), line, vals)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
