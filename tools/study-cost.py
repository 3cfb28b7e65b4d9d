#!/usr/bin/python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""study-cost.py - what a study's runs cost, from their timings.csv and
/history alone.

    /usr/bin/python3 tools/study-cost.py STUDY_DIR --out DIR [--block N]

STUDY_DIR holds <scenario>/seed-<n>/{checkpoint.h5,timings.csv} (the layout
tools/study.sh writes). For every run and every block of N generations
(default 10) it writes the mean CPU time of one evaluation (the workers'
evaluation CPU seconds over the evaluations, timings.csv), the best
individual's adult and larva cell counts and the population's mean cells
added (/history), so the cost of an evaluation can be read against body
size as evolution grows the bodies.

Writes into DIR:
  cost_by_block.csv   scenario, seed, first and last generation of the
                      block, evaluations, eval CPU s, ms per evaluation,
                      best adult cells, best larva cells, mean cells added
  cost.md             per run: generations, evaluations, eval CPU s, mean
                      ms per evaluation, first and last block's ms per
                      evaluation with the best adult's cells then

A run folder without timings.csv or checkpoint.h5 is skipped and named on
stderr; a file that cannot be read stops with one line and exit status 2.
"""
import argparse
import csv
import glob
import os
import sys

sys.dont_write_bytecode = True
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))


class CostError(Exception):
    pass


def read_timings(path):
    rows = {}
    with open(path, newline="") as f:
        r = csv.DictReader(f)
        need = {"generation", "evaluations", "eval_cpu_s"}
        if r.fieldnames is None or not need <= set(r.fieldnames):
            raise CostError(f"{path}: expected the columns {sorted(need)}, got {r.fieldnames}")
        for row in r:
            try:
                rows[int(row["generation"])] = (int(row["evaluations"]), float(row["eval_cpu_s"]))
            except ValueError as e:
                raise CostError(f"{path}: line {r.line_num}: {e}") from None
    return rows  # a resumed run may repeat a generation: the last row wins


def read_history(path):
    """/history of one checkpoint through figures.py's reader, which checks the
    file (format, version, datasets) the same way for both tools."""
    import figures
    try:
        return figures.read_history(path)[3]
    except figures.FigError as e:
        raise CostError(str(e)) from None


def main(argv):
    ap = argparse.ArgumentParser(description="a study's cost per evaluation against body size")
    ap.add_argument("study")
    ap.add_argument("--out", required=True)
    ap.add_argument("--block", type=int, default=10)
    a = ap.parse_args(argv)
    if a.block < 1:
        raise CostError(f"--block {a.block}: expected a positive number of generations")
    runs = sorted(glob.glob(os.path.join(a.study, "*", "seed-*")))
    if not runs:
        raise CostError(f"{a.study}: no <scenario>/seed-<n> run folders")
    os.makedirs(a.out, exist_ok=True)
    blocks, summary = [], []
    for d in runs:
        tp, cp = os.path.join(d, "timings.csv"), os.path.join(d, "checkpoint.h5")
        if not (os.path.isfile(tp) and os.path.isfile(cp)):
            print(f"study-cost: {d}: no timings.csv or checkpoint.h5, skipped", file=sys.stderr)
            continue
        sc, seed = os.path.basename(os.path.dirname(d)), os.path.basename(d)[len("seed-"):]
        t, h = read_timings(tp), read_history(cp)
        hist = {int(g): i for i, g in enumerate(h["generation"])}
        gens = sorted(g for g in t if g in hist)
        if not gens:
            print(f"study-cost: {d}: no generation in both files, skipped", file=sys.stderr)
            continue
        mine = []
        for b0 in range(gens[0], gens[-1] + 1, a.block):
            gs = [g for g in gens if b0 <= g < b0 + a.block]
            if not gs:
                continue
            ev = sum(t[g][0] for g in gs)
            cpu = sum(t[g][1] for g in gs)
            idx = [hist[g] for g in gs]
            row = (sc, seed, gs[0], gs[-1], ev, cpu, 1e3 * cpu / ev if ev else float("nan"),
                   sum(float(h["best_cells_adult"][i]) for i in idx) / len(idx),
                   sum(float(h["best_cells_larva"][i]) for i in idx) / len(idx),
                   sum(float(h["mean_cells_added"][i]) for i in idx) / len(idx))
            mine.append(row)
        blocks += mine
        ev = sum(t[g][0] for g in gens)
        cpu = sum(t[g][1] for g in gens)
        summary.append((sc, seed, len(gens), ev, cpu, 1e3 * cpu / ev, mine[0], mine[-1]))
    with open(os.path.join(a.out, "cost_by_block.csv"), "w") as f:
        f.write("scenario,seed,gen_first,gen_last,evaluations,eval_cpu_s,ms_per_eval,"
                "best_cells_adult,best_cells_larva,mean_cells_added\n")
        for r in blocks:
            f.write(f"{r[0]},{r[1]},{r[2]},{r[3]},{r[4]},{r[5]:.3f},{r[6]:.3f},{r[7]:.1f},{r[8]:.1f},{r[9]:.2f}\n")
    with open(os.path.join(a.out, "cost.md"), "w") as f:
        f.write(f"| run | generations | evaluations | eval CPU s | ms / evaluation | first {a.block} generations "
                f"| last {a.block} generations |\n|---|---|---|---|---|---|---|\n")
        for sc, seed, n, ev, cpu, ms, b0, b1 in summary:
            f.write(f"| {sc} seed {seed} | {n} | {ev} | {cpu:.0f} | {ms:.1f} | {b0[6]:.1f} ms, best adult "
                    f"{b0[7]:.0f} cells | {b1[6]:.1f} ms, best adult {b1[7]:.0f} cells |\n")
    for p in ("cost_by_block.csv", "cost.md"):
        print(os.path.join(a.out, p))
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv[1:]))
    except CostError as e:
        print(f"study-cost: {e}", file=sys.stderr)
        sys.exit(2)
