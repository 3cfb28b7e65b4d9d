#!/usr/bin/python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""figures.py - the paper's campaign plots (Figs. 6-9, the size ratio) and a
table of final statistics, from the /history datasets of a campaign's
checkpoints alone.

    /usr/bin/python3 tools/figures.py CAMPAIGN_DIR --out DIR [--boot N] [--seed S] [--compare]

CAMPAIGN_DIR holds CAMPAIGN/<scenario>/seed-<n>/checkpoint.h5 (any
checkpoint.h5 below it is found); each file's root attributes `scenario`
and `stages` say which line it belongs to: its scenario (water2land,
land2water, ...), or for a life cycle given as a stages list the list
(water:600, land:600, water:600 is the line water600-land600-water600);
a run whose [neat] selection is not the fitness (config_resolved) is a
line of its own, the key with -SELECTION (water2land-nsga2).
Per line and generation, the value is the mean over the runs that reached
that generation, and the band is the 95 % percentile bootstrap interval of
that mean (N resamples of the runs with replacement, numpy Generator PCG64
seeded with S: the same files give the same numbers).

Every plot: x = generation (numbered from 0), the line = the mean over
runs, the shaded band = its 95 % bootstrap interval (named in the legend),
one colour per line (water2land purple, land2water orange, others green,
brown, ...: never red or blue, which mean actuation in render's pictures),
distances in L (cell diameters); docs/pictures.md describes each figure.

Writes into DIR:
  fig6_fitness.png           best fitness (paper Fig. 6)
  fig7_distances.png         best individual's distance in each stage: larva
                             dashed, adult solid, stages between dash-dotted;
                             the legend names each stage's environment (Fig. 7),
                             a generalist's and a specialist's scenes by environment only
  fig8_cells_removed.png     cells removed at each stage transition: the
                             metamorphosis of a two-stage life (Fig. 8)
  fig9_cells_added.png       cells added at each stage transition (Fig. 9)
  size_ratio.png             adult / larva cell count of the best individual
  series.csv                 every plotted line: scenario, metric,
                             generation, n_runs, mean, ci_lo, ci_hi (a
                             per-stage metric as NAME_K, stage K = 1..)
  final_stats.csv / .md      per scenario and metric at the last
                             generation all runs reached: mean and CI
With --compare also (the cost of malleability, docs/baselines.md):
  compare_distances.png      per environment (water, land), each method's
                             best individual's distance at the last
                             generation all its runs reached: mean over
                             runs, 95 % bootstrap CI, every run a dot
  compare_distances.csv/.md  the same numbers: method, label, environment,
                             stage, generation, n_runs, mean, ci_lo, ci_hi
                             (stage "cross": a specialist's champion scored
                             in the other environment, from each run's
                             cross_score.csv, tools/cross_score.py)

Needs only Debian's python3-h5py, python3-numpy, python3-matplotlib.
A missing, foreign or truncated file stops with one line on stderr and
exit status 2; nothing is written then.
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
# no __pycache__ beside an installed copy (`make uninstall` removes exactly what it installed)
sys.dont_write_bytecode = True
import mm_schema as S  # noqa: E402  every name of the file: common/schema.h, mirrored

FORMAT = S.FORMAT
FORMAT_VERSION = S.FORMAT_VERSION
GEN = S.HISTORY_GENERATION

# metric -> (dataset under /history, axis label)
METRICS = [
    ("best_fitness", "best fitness"),
    ("mean_fitness", "mean fitness"),
    ("best_d1", "larva distance (best)"),
    ("best_d2", "adult distance (best)"),
    ("best_cells_added", "cells added (best)"),
    ("best_cells_removed", "cells removed (best)"),
    ("best_cells_larva", "larva cells (best)"),
    ("best_cells_adult", "adult cells (best)"),
    ("best_cells_created", "cells created in development (best)"),
    ("best_size_ratio", "adult/larva size (best)"),
    ("mean_cells_added", "cells added (mean)"),
    ("mean_cells_removed", "cells removed (mean)"),
    ("mean_size_ratio", "adult/larva size (mean)"),
    ("n_species", "species"),
    ("champion_step_error_d1", "champion's stage-1 change at a quarter of the step"),
    ("champion_step_error_d2", "champion's stage-2 change at a quarter of the step"),
]
STEP_GUARD = ["champion_step_error_d1", "champion_step_error_d2"]
REQUIRED = [GEN, "best_fitness", "best_d1", "best_d2", "best_cells_added",
            "best_cells_removed", "best_size_ratio"]
# per-stage datasets (generations x stages), read as NAME_1, NAME_2, ...
STAGE_METRICS = ["best_stage_distance", "best_stage_cells", "best_stage_added",
                 "best_stage_removed", "mean_stage_added", "mean_stage_removed",
                 "champion_step_error_stage"]
STAGE_REQUIRED = ["best_stage_distance", "best_stage_added", "best_stage_removed"]
# a name figures.py plots that the checkpoint does not write is a bug here
assert {m for m, _ in METRICS} <= set(S.HISTORY_COLUMNS), "figures.py: a metric not in mm_schema"
assert set(REQUIRED) <= set(S.HISTORY_COLUMNS), "figures.py: a required column not in mm_schema"
assert set(STAGE_METRICS) <= set(S.HISTORY_STAGE_COLUMNS), "figures.py: a stage metric not in mm_schema"
SCENARIO_LABEL = {"water2land": "water -> land", "land2water": "land -> water"}
# One colour per line (scenario or stages list) in every figure here; never
# red or blue, which mean actuation in render's pictures (docs/pictures.md).
SCENARIO_COLOUR = {"water2land": "tab:purple", "land2water": "tab:orange"}
LINE_COLOURS = ["tab:green", "tab:brown", "tab:pink", "tab:olive", "tab:cyan", "tab:gray"]
GEN_AXIS = "generation (numbered from 0)"
BAND_NOTE = "band: 95 % bootstrap CI of the mean over runs"


def line_colours(lines):
    """{line: colour} for the lines of one figure: the two scenarios their
    own, the others LINE_COLOURS in turn in the order given (distinct for up
    to len(LINE_COLOURS) of them, wherever the scenarios fall)."""
    others = [s for s in lines if s not in SCENARIO_COLOUR]
    return {s: SCENARIO_COLOUR.get(s) or LINE_COLOURS[others.index(s) % len(LINE_COLOURS)] for s in lines}


def scene_where(scene):
    """A scene as a place: "in water", "on land", ..."""
    return {"water": "in water", "land": "on land", "uphill": "uphill",
            "shore": "on the shore"}.get(scene, f"({scene})")


def stage_label(line_label, k, scored, stages):
    """Fig. 7's legend entry of scored stage k (index into stages) of a line
    whose scored stages are `scored`: which stage and its environment, e.g.
    "water -> land (n=5): larva in water"; a generalist's (one body, no
    metamorphosis: is_generalist) by its environment only, "generalist
    (water, land) (n=4): in water"."""
    where = scene_where(stages[k][0])
    if is_generalist(stages) or len(scored) == 1:  # a specialist: its one scene, not "stage 2"
        return f"{line_label}: {where}"
    if len(scored) == 2:
        return f"{line_label}: {'larva' if k == scored[0] else 'adult'} {where}"
    return f"{line_label}: stage {k + 1} {where}"


def transition_label(line_label, k, stages):
    """Figs. 8-9's legend entry of the development between stages k - 1 and
    k of a line: a two-stage life's metamorphosis by the line alone, a
    longer life's "stage k -> k + 1"; a generalist's scenes are one body
    (no development between them); after an unscored census (grow, as a
    specialist's) the body only grows on, with no change of scene."""
    before, after = stages[k - 1][0], stages[k][0]
    if is_generalist(stages):
        return f"{line_label}: {before} -> {after}, the same body (no development)"
    if before == "grow":
        return f"{line_label}: grown on before its {after} stage (no change of scene)"
    return line_label if len(stages) == 2 else f"{line_label} stage {k} -> {k + 1}"


class FigError(Exception):
    """One line for the user: which file, what was expected, what was found."""


def attr_str(v):
    if isinstance(v, bytes):
        return v.decode("utf-8", "replace")
    if hasattr(v, "item"):
        v = v.item()
        if isinstance(v, bytes):
            return v.decode("utf-8", "replace")
    return str(v)


def find_checkpoints(campaign):
    if not os.path.isdir(campaign):
        raise FigError(f"{campaign}: not a directory (expected CAMPAIGN/<scenario>/seed-<n>/checkpoint.h5)")
    found = []
    for root, _dirs, files in os.walk(campaign):
        if "checkpoint.h5" in files:
            found.append(os.path.join(root, "checkpoint.h5"))
    if not found:
        raise FigError(f"{campaign}: no checkpoint.h5 found below it "
                       "(expected CAMPAIGN/<scenario>/seed-<n>/checkpoint.h5)")
    return sorted(found)


def parse_stages(path, text):
    """[(scene, steps), ...] of a stages attribute ("water:600, land:600")."""
    out = []
    for item in text.split(","):
        scene, _, steps = item.strip().partition(":")
        if not scene or not steps.strip().isdigit():
            raise FigError(f"{path}: root attribute {S.ATTR_STAGES} = {text!r}: expected SCENE:STEPS, ...")
        out.append((scene.strip(), int(steps)))
    return out


def line_key(scenario, stages, selection="fitness"):
    """The line a run belongs to: its scenario, or its stages list; and its
    selection when that is not the fitness (water2land-nsga2)."""
    key = scenario if scenario != "stages" else "-".join(f"{scene}{steps}" for scene, steps in stages)
    return key if selection == "fitness" else f"{key}-{selection}"


def config_value(resolved, section, key):
    """The value of [section] key in a resolved config text, or None."""
    here = ""
    for line in resolved.splitlines():
        line = line.split(";", 1)[0].strip()
        if line.startswith("["):
            here = line
        elif here == f"[{section}]" and line.partition("=")[0].strip() == key:
            return line.partition("=")[2].strip()
    return None


def selection_of(resolved):
    """[neat] selection of a resolved config text (the key is left out at its
    default, fitness)."""
    return config_value(resolved, "neat", "selection") or "fitness"


def read_history(path):
    """(line key, stages, {dataset: 1-D numpy array}) of one checkpoint; a
    per-stage dataset NAME is split into NAME_1, NAME_2, ..."""
    import h5py
    import numpy as np
    try:
        f = h5py.File(path, "r")
    except OSError as e:
        raise FigError(f"{path}: not a readable HDF5 file ({e})")
    with f:
        fmt = attr_str(f.attrs[S.ATTR_FORMAT]) if S.ATTR_FORMAT in f.attrs else None
        if fmt != FORMAT:
            raise FigError(f"{path}: root attribute format is {fmt!r}, expected {FORMAT!r}")
        ver = int(f.attrs[S.ATTR_FORMAT_VERSION]) if S.ATTR_FORMAT_VERSION in f.attrs else None
        if ver != FORMAT_VERSION:
            raise FigError(f"{path}: format_version is {ver}, expected {FORMAT_VERSION}")
        if S.ATTR_SCENARIO not in f.attrs:
            raise FigError(f"{path}: root attribute {S.ATTR_SCENARIO} is missing")
        scenario = attr_str(f.attrs[S.ATTR_SCENARIO])
        if S.ATTR_STAGES not in f.attrs:
            raise FigError(f"{path}: root attribute {S.ATTR_STAGES} is missing")
        stages = parse_stages(path, attr_str(f.attrs[S.ATTR_STAGES]))
        selection = (selection_of(attr_str(f.attrs[S.ATTR_CONFIG_RESOLVED]))
                     if S.ATTR_CONFIG_RESOLVED in f.attrs else "fitness")
        if S.GROUP_HISTORY not in f:
            raise FigError(f"{path}: group /{S.GROUP_HISTORY} is missing")
        h = f[S.GROUP_HISTORY]
        data = {}
        for name in REQUIRED:
            if name not in h:
                raise FigError(f"{path}: dataset /history/{name} is missing")
        for name in [GEN] + [m for m, _ in METRICS]:
            if name in h:
                if not isinstance(h[name], h5py.Dataset) or h[name].ndim != 1:
                    raise FigError(f"{path}: /history/{name} is not a 1-D dataset")
                data[name] = np.asarray(h[name][()], dtype=np.float64)
        for name in STAGE_REQUIRED:
            if name not in h:
                raise FigError(f"{path}: dataset /history/{name} is missing")
        for name in STAGE_METRICS:
            if name in h:
                if (not isinstance(h[name], h5py.Dataset) or h[name].ndim != 2 or
                        h[name].shape[1] != len(stages)):
                    raise FigError(f"{path}: /history/{name} is not a 2-D dataset of "
                                   f"{len(stages)} stages (the stages attribute's)")
                a = np.asarray(h[name][()], dtype=np.float64)
                for k in range(len(stages)):
                    data[f"{name}_{k + 1}"] = a[:, k]
        n = len(data[GEN])
        for name, a in data.items():
            if len(a) != n:
                raise FigError(f"{path}: /history/{name} has {len(a)} rows, /history/generation has {n}")
        if n == 0:
            raise FigError(f"{path}: /history has no rows (no completed generation)")
        g = data[GEN]
        if np.any(np.diff(g) <= 0):
            raise FigError(f"{path}: /history/generation is not strictly increasing")
    return line_key(scenario, stages, selection), stages, selection, data


def bootstrap_ci(values, n_boot, rng, level=0.95):
    """values: (G, R) array (NaN = run did not reach that generation).
    Returns (n, mean, lo, hi), each of length G: the mean over the runs
    present and the percentile bootstrap interval of that mean."""
    import numpy as np
    G, R = values.shape
    n = np.sum(~np.isnan(values), axis=1)
    mean = np.full(G, np.nan)
    lo = np.full(G, np.nan)
    hi = np.full(G, np.nan)
    q = [100 * (1 - level) / 2, 100 * (1 + level) / 2]
    # Runs have equal lengths in a finished campaign: one resample index
    # matrix per distinct run count serves every generation with that count.
    for k in sorted(set(n.tolist())):
        if k == 0:
            continue
        rows = np.nonzero(n == k)[0]
        sub = values[rows]
        # the k present runs of each row, in run order
        present = np.array([r[~np.isnan(r)] for r in sub])
        idx = rng.integers(0, k, size=(n_boot, k))
        mean[rows] = present.mean(axis=1)
        # generations in chunks: (chunk, n_boot, k) stays below ~4e6 values
        # (2000 generations x 2000 resamples x 20 runs at once is 640 MB)
        step = max(1, int(4e6 // (n_boot * k)))
        for a in range(0, len(rows), step):
            boots = present[a:a + step][:, idx].mean(axis=2)  # (chunk, n_boot)
            lo[rows[a:a + step]], hi[rows[a:a + step]] = np.percentile(boots, q, axis=1)
    return n, mean, lo, hi


def collect(campaign):
    import numpy as np
    runs = {}
    stages_of = {}
    selection_of_line = {}
    for path in find_checkpoints(campaign):
        key, stages, selection, data = read_history(path)
        selection_of_line[key] = selection
        if key in stages_of and stages_of[key] != stages:
            raise FigError(f"{path}: stages {stages} differ from another {key} run's {stages_of[key]}")
        stages_of[key] = stages
        runs.setdefault(key, []).append((path, data))
    table = {}
    for scenario, lst in sorted(runs.items()):
        gens = np.unique(np.concatenate([d[GEN] for _, d in lst]))
        per = {}
        names = [m for m, _label in METRICS]
        names += [f"{m}_{k + 1}" for m in STAGE_METRICS for k in range(len(stages_of[scenario]))]
        for m in names:
            if not all(m in d for _, d in lst):
                continue
            v = np.full((len(gens), len(lst)), np.nan)
            for j, (_, d) in enumerate(lst):
                pos = np.searchsorted(gens, d[GEN])
                v[pos, j] = d[m]
            per[m] = v
        # last generation every run reached
        common = min(d[GEN][-1] for _, d in lst)
        table[scenario] = {"gens": gens, "values": per, "n_runs": len(lst), "final_gen": common,
                           "stages": stages_of[scenario], "selection": selection_of_line[scenario],
                           "runs": lst}
    return table


def stage_style(k, n):
    """Line style of stage k of n: the first (larva) dashed, the last (adult)
    solid, the ones between dash-dotted and dotted in turn."""
    if k == 0 and n > 1:
        return "--"
    if k == n - 1:
        return "-"
    return "-." if k % 2 else ":"


def band_legend(ax, extra=None):
    """The legend, with one grey entry saying what the shaded bands are."""
    from matplotlib.patches import Patch
    handles, labels = ax.get_legend_handles_labels()
    handles.append(Patch(facecolor="0.6", alpha=0.35, linewidth=0))
    labels.append(BAND_NOTE)
    ax.legend(handles, labels, fontsize=7, title=extra, title_fontsize=7)


def plot_metric(ax, gens, stats, colour, label, dashed=False, style=None):
    n, mean, lo, hi = stats
    ax.fill_between(gens, lo, hi, color=colour, alpha=0.25, linewidth=0)
    ax.plot(gens, mean, color=colour, linestyle=style or ("--" if dashed else "-"), label=label)


def main(argv):
    ap = argparse.ArgumentParser(description="campaign figures (paper Figs. 6-9) from history datasets")
    ap.add_argument("campaign", help="CAMPAIGN_DIR holding <scenario>/seed-<n>/checkpoint.h5")
    ap.add_argument("--out", required=True, help="output directory (created)")
    ap.add_argument("--boot", type=int, default=2000, help="bootstrap resamples (default 2000)")
    ap.add_argument("--seed", type=int, default=12345, help="bootstrap seed (default 12345)")
    ap.add_argument("--compare", action="store_true",
                    help="also the methods' distances per environment (compare_distances.*)")
    args = ap.parse_args(argv)
    if args.boot < 10:
        raise FigError(f"--boot {args.boot}: need at least 10 resamples")

    import numpy as np
    table = collect(args.campaign)
    # the cross scores are read (and a broken file refused) before anything is written
    cross = cross_scores(table, sys.stderr) if args.compare else {}
    rng = np.random.default_rng(args.seed)
    stats = {}
    for scenario in sorted(table):
        t = table[scenario]
        for m in sorted(t["values"]):
            stats[(scenario, m)] = bootstrap_ci(t["values"][m], args.boot, rng)

    os.makedirs(args.out, exist_ok=True)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    written = []

    def save(fig, name):
        p = os.path.join(args.out, name)
        fig.tight_layout()
        fig.savefig(p, dpi=110)
        plt.close(fig)
        written.append(p)

    def label_of(s):
        return f"{line_name(table, s)} (n={table[s]['n_runs']})"

    colour = line_colours(sorted(table))

    single = [("best_fitness", "fig6_fitness.png", "fitness of the best individual",
               "fitness = sqrt(d1 d2) (L = cell diameters)"),
              ("best_size_ratio", "size_ratio.png", "adult / larva size (best individual)",
               "adult cells / larva cells (ratio)")]
    for m, name, title, ylabel in single:
        fig, ax = plt.subplots(figsize=(6, 4))
        for s in sorted(table):
            if (s, m) in stats:
                plot_metric(ax, table[s]["gens"], stats[(s, m)], colour[s], label_of(s))
        ax.set_xlabel(GEN_AXIS)
        ax.set_ylabel(ylabel)
        ax.set_title(title + "; line: mean over runs", fontsize=9)
        band_legend(ax)
        save(fig, name)

    # Figs. 8 and 9: cells removed / added at each stage transition k -> k + 1
    # (the development before stage k + 1): a two-stage life's metamorphosis
    transition = [("best_stage_removed", "fig8_cells_removed.png", "cells removed during metamorphosis"),
                  ("best_stage_added", "fig9_cells_added.png", "cells added during metamorphosis")]
    for m, name, title in transition:
        fig, ax = plt.subplots(figsize=(6, 4))
        many = False
        for s in sorted(table):
            n_st = len(table[s]["stages"])
            many |= n_st > 2
            for k in range(1, n_st):
                key = (s, f"{m}_{k + 1}")
                if key not in stats:
                    continue
                lab = transition_label(label_of(s), k, table[s]["stages"])
                plot_metric(ax, table[s]["gens"], stats[key], colour[s], lab,
                            style=stage_style(k - 1, n_st - 1) if n_st > 2 else "-")
        ax.set_xlabel(GEN_AXIS)
        ax.set_ylabel("cells (count)")
        ax.set_title((title.replace("during metamorphosis", "at each stage transition") if many else title)
                     + " (best individual); line: mean over runs", fontsize=9)
        band_legend(ax)
        save(fig, name)

    # Fig. 7: the best individual's distance in each scored stage
    fig, ax = plt.subplots(figsize=(6, 4))
    for s in sorted(table):
        c = colour[s]
        st = table[s]["stages"]
        scored = [k for k, (scene, _steps) in enumerate(st) if scene != "grow"]
        for j, k in enumerate(scored):
            key = (s, f"best_stage_distance_{k + 1}")
            if key not in stats:
                continue
            n_sc = len(scored)
            lab = stage_label(label_of(s), k, scored, st)
            plot_metric(ax, table[s]["gens"], stats[key], c, lab, style=stage_style(j, n_sc))
    ax.set_xlabel(GEN_AXIS)
    ax.set_ylabel("distance (L = cell diameters)")
    ax.set_title("best individual's distance in each stage; line: mean over runs", fontsize=9)
    gen_note = "; a generalist: first scene dashed" if any(is_generalist(table[s]["stages"]) for s in table) else ""
    band_legend(ax, "colour: scenario; larva dashed, adult solid, between dash-dotted" + gen_note)
    save(fig, "fig7_distances.png")

    series = os.path.join(args.out, "series.csv")
    with open(series, "w") as f:
        f.write("scenario,metric,generation,n_runs,mean,ci_lo,ci_hi\n")
        for (s, m), (n, mean, lo, hi) in sorted(stats.items()):
            for g, k, a, b, c in zip(table[s]["gens"], n, mean, lo, hi):
                f.write(f"{s},{m},{int(g)},{int(k)},{a:.17g},{b:.17g},{c:.17g}\n")
    written.append(series)

    rows = []
    for (s, m), (n, mean, lo, hi) in sorted(stats.items()):
        g = table[s]["final_gen"]
        i = int(np.searchsorted(table[s]["gens"], g))
        rows.append((s, m, int(g), int(n[i]), mean[i], lo[i], hi[i]))
    csv = os.path.join(args.out, "final_stats.csv")
    with open(csv, "w") as f:
        f.write("scenario,metric,generation,n_runs,mean,ci_lo,ci_hi\n")
        for r in rows:
            f.write(f"{r[0]},{r[1]},{r[2]},{r[3]},{r[4]:.17g},{r[5]:.17g},{r[6]:.17g}\n")
    md = os.path.join(args.out, "final_stats.md")
    with open(md, "w") as f:
        f.write("| scenario | metric | generation | runs | mean | 95 % CI |\n|---|---|---|---|---|---|\n")
        for r in rows:
            f.write(f"| {r[0]} | {r[1]} | {r[2]} | {r[3]} | {r[4]:.4g} | [{r[5]:.4g}, {r[6]:.4g}] |\n")
    written += [csv, md]
    if args.compare:
        written += write_comparison(table, cross, args.out, args.boot, rng, plt)
    for p in written:
        print(p)
    for line in step_guard_lines(table):
        print(line)
    return 0


def line_name(table, s):
    """A line's name in legends: its scenario's (water -> land, water
    specialist), a generalist's, or its stages' scenes; with the selection
    when it is not the fitness."""
    t = table[s]
    sel = t["selection"]
    base = s if sel == "fitness" else s.rsplit("-", 1)[0]
    scored = [scene for scene, _ in t["stages"] if scene != "grow"]
    name = SCENARIO_LABEL.get(base) or SPECIALIST_LABEL.get(base)
    if not name and is_generalist(t["stages"]):
        name = "generalist (" + ", ".join(scored) + ")"
    name = name or " -> ".join(scene for scene, _ in t["stages"])
    return name if sel == "fitness" else f"{name} ({sel})"


# ---- the comparison of methods (--compare; docs/baselines.md) -------------

# the study's methods in the order the figure and the table show them; any
# other line follows in key order
METHOD_ORDER = ["water2land", "land2water", "water2land-nsga2", "land2water-nsga2", "water", "land"]
SPECIALIST_LABEL = {"water": "water specialist", "land": "land specialist"}


def is_generalist(stages):
    """One body developed once and scored in several scenes: every stage after
    the first develops 0 steps, two or more are scored."""
    return (len([1 for scene, _ in stages if scene != "grow"]) >= 2 and
            all(steps == 0 for _, steps in stages[1:]))


def method_label(table, s):
    """line_name, a life cycle of several developments called a metamorph."""
    t = table[s]
    base = s if t["selection"] == "fitness" else s.rsplit("-", 1)[0]
    plain = base in SPECIALIST_LABEL or is_generalist(t["stages"])
    return line_name(table, s) if plain else "metamorph " + line_name(table, s)


def method_order(table):
    known = [s for s in METHOD_ORDER if s in table]
    gen = sorted(s for s in table if s not in known and is_generalist(table[s]["stages"]))
    return known + gen + sorted(s for s in table if s not in known and s not in gen)


# ---- cross scores: a specialist's champion in the other environment ------

# Written by tools/cross_score.py next to each specialist run's checkpoint.h5
# (docs/baselines.md, "Cross scores"): a header and one row.
CROSS_FILE = "cross_score.csv"
CROSS_GENOME = "cross_score.genome"
CROSS_COLUMNS = ["method", "seed", "generation", "genome_id", "config_hash", "scene", "distance",
                 "cross_scene", "cross_distance", "cross_flags", "cells", "masses"]
CROSS_INTS = ["seed", "generation", "genome_id", "cross_flags", "cells", "masses"]
OTHER_SCENE = {"water": "land", "land": "water"}


def read_cross(path):
    """The row of a cross_score.csv as a dict (CROSS_INTS as int, the
    distances as float); FigError (one line) for a file that is not one."""
    import math
    header = ",".join(CROSS_COLUMNS)
    try:
        with open(path, encoding="utf-8") as f:
            lines = f.read().splitlines()
    except (OSError, UnicodeDecodeError) as e:
        raise FigError(f"{path}: cannot be read ({e})")

    def bad(why):
        return FigError(f"{path}: not a cross-score file ({why}; expected the header '{header}' "
                        "and one row); left as it is: remove it and run tools/cross_score.py again")
    if not lines or lines[0] != header:
        raise bad("another header" if lines else "empty")
    if len(lines) != 2:
        raise bad(f"{len(lines) - 1} rows")
    cells = lines[1].split(",")
    if len(cells) != len(CROSS_COLUMNS):
        raise bad(f"{len(cells)} fields in its row")
    row = dict(zip(CROSS_COLUMNS, cells))
    for k in CROSS_INTS:
        try:
            row[k] = int(row[k])
        except ValueError:
            raise bad(f"{k} = {row[k]!r} is not an integer")
    for k in ("distance", "cross_distance"):
        try:
            row[k] = float(row[k])
        except ValueError:
            raise bad(f"{k} = {row[k]!r} is not a number")
        if not math.isfinite(row[k]) or row[k] < 0:
            raise bad(f"{k} = {row[k]!r} is not a distance")
    if row["scene"] not in OTHER_SCENE or row["cross_scene"] != OTHER_SCENE[row["scene"]]:
        raise bad(f"scene {row['scene']!r}, cross_scene {row['cross_scene']!r}: expected water and land")
    return row


def specialist_stage(t):
    """The one scored stage (index) of a water or land specialist's line, else None."""
    base = t["key"] if t["selection"] == "fitness" else t["key"].rsplit("-", 1)[0]
    scored = [k for k, (scene, _) in enumerate(t["stages"]) if scene != "grow"]
    if base not in SPECIALIST_LABEL or len(scored) != 1 or t["stages"][scored[0]][0] != base:
        return None
    return scored[0]


def cross_scores(table, warn):
    """{line: [cross distance of each run]} of the water and land
    specialists: each run's cross_score.csv when it scores the champion the
    history ends with (the generation and own distance of its last row) and
    that generation is the line's final one. A missing, stale or
    out-of-step file gives one line on `warn` and leaves that run out; a
    broken one raises FigError."""
    out = {}
    for s in sorted(table):
        t = dict(table[s], key=s)
        k = specialist_stage(t)
        if k is None:
            continue
        vals = []
        for path, data in t["runs"]:
            cf = os.path.join(os.path.dirname(path), CROSS_FILE)
            if not os.path.exists(cf):
                print(f"figures.py: warning: {cf}: missing (tools/cross_score.py writes it): "
                      "no cross score for this run", file=warn)
                continue
            r = read_cross(cf)
            gen = int(data[GEN][-1])
            own = float(data[f"best_stage_distance_{k + 1}"][-1])
            if r["method"] != s or r["generation"] != gen or r["distance"] != own:
                print(f"figures.py: warning: {cf}: scores {r['method']} generation {r['generation']} "
                      f"({r['scene']} {r['distance']!r}), the checkpoint's last champion is {s} "
                      f"generation {gen} ({t['stages'][k][0]} {own!r}): stale, left out "
                      "(run tools/cross_score.py again)", file=warn)
                continue
            if gen != t["final_gen"]:
                print(f"figures.py: warning: {cf}: generation {gen}, the comparison's is "
                      f"{int(t['final_gen'])} (the last every {s} run reached): left out", file=warn)
                continue
            vals.append(r["cross_distance"])
        out[s] = vals
    return out


def comparison_rows(table, cross, n_boot, rng):
    """One row per method and scored stage: the environment, the stage's role,
    the last generation every run of the method reached, the runs' values of
    the best individual's distance there, and the bootstrap mean and CI;
    after all of them (so their resamples are the same with or without),
    each specialist's cross score (`cross`, stage "cross"), placed after the
    specialist's own row."""
    import numpy as np
    rows = []
    for s in method_order(table):
        t = table[s]
        scored = [k for k, (scene, _) in enumerate(t["stages"]) if scene != "grow"]
        scenes = [t["stages"][k][0] for k in scored]
        gen = t["final_gen"]
        i = int(np.searchsorted(t["gens"], gen))
        for j, k in enumerate(scored):
            m = f"best_stage_distance_{k + 1}"
            if m not in t["values"]:
                continue
            scene = scenes[j]
            env = scene if scenes.count(scene) == 1 else f"{scene} (stage {k + 1})"
            if len(scored) == 1:
                role = "specialist"
            elif is_generalist(t["stages"]):
                role = "generalist"
            else:
                role = "larva" if j == 0 else "adult" if j == len(scored) - 1 else f"stage {k + 1}"
            runs = t["values"][m][i]
            runs = runs[~np.isnan(runs)]
            n, mean, lo, hi = bootstrap_ci(runs[None, :], n_boot, rng)
            rows.append({"method": s, "label": method_label(table, s), "environment": env,
                         "stage": role, "generation": int(gen), "n_runs": int(n[0]),
                         "mean": mean[0], "ci_lo": lo[0], "ci_hi": hi[0], "runs": runs})
    for s in method_order(table):
        if not cross.get(s):
            continue
        t = table[s]
        runs = np.asarray(cross[s], dtype=np.float64)
        n, mean, lo, hi = bootstrap_ci(runs[None, :], n_boot, rng)
        own = next(i for i, r in enumerate(rows) if r["method"] == s)
        rows.insert(own + 1, {"method": s, "label": method_label(table, s),
                              "environment": OTHER_SCENE[t["stages"][specialist_stage(dict(t, key=s))][0]],
                              "stage": "cross", "generation": int(t["final_gen"]), "n_runs": int(n[0]),
                              "mean": mean[0], "ci_lo": lo[0], "ci_hi": hi[0], "runs": runs})
    return rows


def cross_note(table, r):
    """The markdown's stage cell: a cross row says where its body was evolved."""
    if r["stage"] != "cross":
        return r["stage"]
    return f"cross score (evolved {scene_where(OTHER_SCENE[r['environment']])})"


def write_comparison(table, cross, out, n_boot, rng, plt):
    """compare_distances.png / .csv / .md (module docstring); returns their paths."""
    import numpy as np
    from matplotlib.patches import Patch
    rows = comparison_rows(table, cross, n_boot, rng)
    if not rows:
        raise FigError("--compare: no run has a scored stage's distance (/history/best_stage_distance)")
    csv = os.path.join(out, "compare_distances.csv")
    import csv as csvmod
    with open(csv, "w", newline="") as f:
        w = csvmod.writer(f, lineterminator="\n")  # a label may hold a comma: quoted
        w.writerow(["method", "label", "environment", "stage", "generation", "n_runs", "mean",
                    "ci_lo", "ci_hi"])
        for r in rows:
            w.writerow([r["method"], r["label"], r["environment"], r["stage"], r["generation"],
                        r["n_runs"], f"{r['mean']:.17g}", f"{r['ci_lo']:.17g}", f"{r['ci_hi']:.17g}"])
    md = os.path.join(out, "compare_distances.md")
    with open(md, "w") as f:
        f.write("| method | environment | stage | generation | runs | distance (mean) | 95 % CI |\n"
                "|---|---|---|---|---|---|---|\n")
        for r in rows:
            f.write(f"| {r['label']} | {r['environment']} | {cross_note(table, r)} | {r['generation']} | "
                    f"{r['n_runs']} | {r['mean']:.4g} | [{r['ci_lo']:.4g}, {r['ci_hi']:.4g}] |\n")
    envs = []
    for r in rows:
        if r["environment"] not in envs:
            envs.append(r["environment"])
    methods = method_order(table)
    # the two scenarios their own colours, the others LINE_COLOURS in turn (never red or blue)
    colour = line_colours(methods)
    fig, ax = plt.subplots(figsize=(max(6.5, 2.2 * len(envs)), 4.8))
    handles = {}
    for e, env in enumerate(envs):
        here = [r for s in methods for r in rows if r["method"] == s and r["environment"] == env]
        width = 0.8 / len(here)
        for j, r in enumerate(here):
            x = e - 0.4 + width * (j + 0.5)
            is_cross = r["stage"] == "cross"
            bar = ax.bar(x, r["mean"], width * 0.9, color=colour[r["method"]], alpha=0.75,
                         yerr=[[r["mean"] - r["ci_lo"]], [r["ci_hi"] - r["mean"]]], capsize=3,
                         error_kw={"linewidth": 1}, hatch="///" if is_cross else None,
                         edgecolor="black" if is_cross else None, linewidth=0.6 if is_cross else 0)
            if not is_cross:
                handles.setdefault(r["method"], (bar, f"{r['label']} (n={r['n_runs']})"))
            ax.plot(np.full(len(r["runs"]), x), r["runs"], "o", color="black", markersize=3.5,
                    markerfacecolor="none", markeredgewidth=0.8)
    ax.set_xticks(range(len(envs)))
    ax.set_xticklabels(envs)
    ax.set_xlabel("environment")
    ax.set_ylabel("distance of the best individual (L, cell diameters)")
    gens = sorted({r["generation"] for r in rows})
    ax.set_title("best individual's distance per environment, generation "
                 + "/".join(str(g) for g in gens) + "\nbars: mean over runs (circles), "
                 "whiskers: 95 % bootstrap CI", fontsize=9)
    order = [s for s in methods if s in handles]
    hs, ls = [handles[s][0] for s in order], [handles[s][1] for s in order]
    crossed = [r for r in rows if r["stage"] == "cross"]
    if crossed:
        hs.append(Patch(facecolor="white", edgecolor="black", hatch="///", linewidth=0.6))
        ls.append("hatched: cross score, a specialist's champion in the other environment ("
                  + ", ".join(f"{scene_where(r['environment'])} n={r['n_runs']}" for r in crossed) + ")")
    # below the axes, so that no entry covers a bar or a whisker
    leg = ax.legend(hs, ls, fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=1,
                    frameon=False)
    png = os.path.join(out, "compare_distances.png")
    fig.tight_layout()
    fig.savefig(png, dpi=110, bbox_extra_artists=[leg], bbox_inches="tight")
    plt.close(fig)
    return [png, csv, md]


def step_guard_lines(table):
    """One line per scenario: how far the champions' scores move at a quarter
    of the step (/history/champion_step_error_*; [run] step_guard), so a
    campaign whose scores are numerical artefacts says so."""
    import numpy as np
    out = []
    for s in sorted(table):
        v = table[s]["values"]
        if not all(m in v for m in STEP_GUARD):
            out.append(f"step guard: {s}: no champion_step_error columns (runs without [run] step_guard)")
            continue
        parts = []
        for k, m in enumerate(STEP_GUARD):
            a = np.abs(v[m][np.isfinite(v[m])])
            if a.size == 0:
                parts.append(f"stage {k + 1}: off")
                continue
            parts.append(f"stage {k + 1}: median {100 * np.median(a):.1f} %, 90th percentile "
                         f"{100 * np.percentile(a, 90):.1f} %, largest {100 * a.max():.1f} %")
        out.append(f"step guard: {s} ({table[s]['n_runs']} runs, every generation's champion at a "
                   f"quarter of the step): " + "; ".join(parts))
    return out


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv[1:]))
    except FigError as e:
        print(f"figures.py: {e}", file=sys.stderr)
        sys.exit(2)
    except ImportError as e:
        print(f"figures.py: {e} (install python3-h5py python3-numpy python3-matplotlib)", file=sys.stderr)
        sys.exit(2)
