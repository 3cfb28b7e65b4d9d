#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# it_figures.sh BUILD - tools/figures.py on a synthetic campaign with known
# values (tests/make_synthetic_history.py): known means, known bootstrap
# interval bounds, the --compare table's (with the specialists' cross
# scores), fixed-seed reproducibility, one-line refusals.
set -u
here=$(cd "$(dirname "$0")" && pwd)
top=$(cd "$here/.." && pwd)
# shellcheck source=lib.sh
source "$here/lib.sh"
PY=/usr/bin/python3
tmp=$(mktemp -d /tmp/mm-it-figures-XXXXXX)
trap 'rm -rf "$tmp"' EXIT

camp=$tmp/campaign
out=$tmp/fig
$PY "$here/make_synthetic_history.py" "$camp" || { echo "cannot make the synthetic campaign"; exit 1; }

figures_runs() {
    $PY "$top/tools/figures.py" "$camp" --out "$out" >"$tmp/stdout" 2>"$tmp/stderr" ||
        { cat "$tmp/stderr"; return 1; }
    local f
    for f in fig6_fitness.png fig7_distances.png fig8_cells_removed.png fig9_cells_added.png \
        size_ratio.png series.csv final_stats.csv final_stats.md; do
        [ -s "$out/$f" ] || { echo "    $f missing or empty"; return 1; }
        grep -qx "$out/$f" "$tmp/stdout" || { echo "    $f not printed"; return 1; }
    done
    for f in "$out"/*.png; do
        [ "$(head -c 8 "$f" | od -An -tx1 | tr -d ' \n')" = 89504e470d0a1a0a ] ||
            { echo "    $f is not a PNG"; return 1; }
    done
}

# Checks series.csv / final_stats.csv against the generator's formulas.
check_py() { # what
    PYTHONPATH=$here $PY - "$out" "$1" <<'PYEOF'
import csv, math, sys
import make_synthetic_history as syn
out, what = sys.argv[1], sys.argv[2]
rows = list(csv.DictReader(open(f"{out}/series.csv")))
bad = []
seen = 0
# sd of the offsets -9.5..9.5 (population), and the bootstrap sd of a mean of 20
sd = math.sqrt((syn.N_W2L ** 2 - 1) / 12.0)
for r in rows:
    s, m, g = r["scenario"], r["metric"], int(r["generation"])
    if s not in syn.LINES:
        bad.append(f"unexpected scenario {s}")
        continue
    if m not in syn.metrics_of(s):
        continue
    mean, lo, hi, n = float(r["mean"]), float(r["ci_lo"]), float(r["ci_hi"]), int(r["n_runs"])
    seen += 1
    if s == "water2land":
        want = syn.base(m, g)
        se = syn.scale(m) * sd / math.sqrt(syn.N_W2L)
        if what == "means" and (n != syn.N_W2L or mean != want):
            # exact: every value and partial sum is a multiple of 1/2 below 2^52
            bad.append(f"{s} {m} g={g}: mean {mean} n {n}, want {want} n {syn.N_W2L}")
        # the normal-bound check on the 1-D metrics only: its tolerance is one
        # metric's Monte Carlo error, and each metric is one draw (the same
        # resample indices serve all its generations); the per-stage columns
        # are checked exactly (means here, the two-run lines' intervals)
        if what == "ci_normal" and m in syn.METRICS_F + syn.METRICS_I:
            # The bootstrap distribution of a mean of 20 near-uniform values is
            # close to normal: the 95 % bounds are mean -/+ 1.96 se. Tolerance
            # 0.15 se: Monte Carlo error of a 2.5 % quantile from 2000
            # resamples is ~0.06 se (sqrt(p(1-p)/B) / pdf(1.96)), plus the
            # lattice of a finite population (~0.02 se), with margin.
            for b, w in ((lo, want - 1.96 * se), (hi, want + 1.96 * se)):
                if abs(b - w) > 0.15 * se:
                    bad.append(f"{s} {m} g={g}: bound {b}, want {w} +- {0.15 * se}")
            if not lo < mean < hi:
                bad.append(f"{s} {m} g={g}: mean {mean} outside [{lo}, {hi}]")
    elif s in ("land2water", syn.CYCLE):
        a, b = syn.lo_hi(m, g)
        if what == "means" and (n != 2 or mean != (a + b) / 2):
            bad.append(f"{s} {m} g={g}: mean {mean}, want {(a + b) / 2}")
        if what == "ci_exact" and (lo != a or hi != b):
            # resamples are all-a / mixed / all-b with probability 1/4, 1/2,
            # 1/4, so the 2.5 % and 97.5 % points are exactly a and b
            bad.append(f"{s} {m} g={g}: CI [{lo}, {hi}], want exactly [{a}, {b}]")
want_rows = sum(len(syn.metrics_of(s)) * syn.G for s in syn.LINES)
if seen != want_rows:
    bad.append(f"{seen} series rows for the synthetic metrics, want {want_rows}")
if what == "final":
    fin = list(csv.DictReader(open(f"{out}/final_stats.csv")))
    got = {(r["scenario"], r["metric"]): r for r in fin}
    for m in syn.metrics_of("water2land"):
        r = got.get(("water2land", m))
        if r is None or int(r["generation"]) != syn.G - 1 or float(r["mean"]) != syn.base(m, syn.G - 1):
            bad.append(f"final water2land {m}: {r}")
    for line in ("land2water", syn.CYCLE):
        for m in syn.metrics_of(line):
            r = got.get((line, m))
            a, b = syn.lo_hi(m, syn.G - 1)
            if r is None or (float(r["ci_lo"]), float(r["ci_hi"])) != (a, b) or int(r["n_runs"]) != 2:
                bad.append(f"final {line} {m}: {r}")
    md = open(f"{out}/final_stats.md").read()
    if "| water2land | best_fitness |" not in md:
        bad.append("final_stats.md lacks the water2land best_fitness row")
for b in bad[:10]:
    print("    " + b)
sys.exit(1 if bad else 0)
PYEOF
}

same_seed_same_numbers() {
    $PY "$top/tools/figures.py" "$camp" --out "$tmp/again" >/dev/null 2>&1 &&
        cmp -s "$out/series.csv" "$tmp/again/series.csv" || { echo "    same seed, other series.csv"; return 1; }
    $PY "$top/tools/figures.py" "$camp" --out "$tmp/seed2" --seed 7 >/dev/null 2>&1 || return 1
    if cmp -s "$out/series.csv" "$tmp/seed2/series.csv"; then
        echo "    --seed changes nothing: the bootstrap ignores its seed"
        return 1
    fi
}

# --compare on the synthetic campaign: one row per line and scored stage
# at the last generation, the 20-run line's mean exactly its base and the
# two-run lines' intervals exactly [LO, HI]; without --compare no
# comparison is written.
compare_has_known_values() {
    [ ! -e "$out/compare_distances.csv" ] || { echo "    a comparison without --compare"; return 1; }
    $PY "$top/tools/figures.py" "$camp" --out "$tmp/cmp" --compare >/dev/null 2>"$tmp/cmp.err" ||
        { cat "$tmp/cmp.err"; return 1; }
    cmp -s "$out/series.csv" "$tmp/cmp/series.csv" || { echo "    --compare changed series.csv"; return 1; }
    for f in compare_distances.png compare_distances.csv compare_distances.md; do
        [ -s "$tmp/cmp/$f" ] || { echo "    $f missing"; return 1; }
    done
    PYTHONPATH=$here $PY - "$tmp/cmp" <<'PYEOF'
import csv, sys
import make_synthetic_history as syn
rows = list(csv.DictReader(open(f"{sys.argv[1]}/compare_distances.csv")))
g = syn.G - 1
want = [("water2land", "water", "larva", 1), ("water2land", "land", "adult", 2),
        ("land2water", "land", "larva", 1), ("land2water", "water", "adult", 2),
        (syn.CYCLE, "water (stage 1)", "larva", 1), (syn.CYCLE, "land", "stage 2", 2),
        (syn.CYCLE, "water (stage 3)", "adult", 3)]
bad = []
got = [(r["method"], r["environment"], r["stage"]) for r in rows]
if got != [w[:3] for w in want]:
    bad.append(f"rows {got}")
for r, (line, _env, _st, k) in zip(rows, want):
    m = f"best_stage_distance_{k}"
    mean, lo, hi = float(r["mean"]), float(r["ci_lo"]), float(r["ci_hi"])
    if int(r["generation"]) != g:
        bad.append(f"{line} {k}: generation {r['generation']}, want {g}")
    if line == "water2land":
        if int(r["n_runs"]) != syn.N_W2L or mean != syn.base(m, g) or not lo < mean < hi:
            bad.append(f"{line} stage {k}: {r}, want mean {syn.base(m, g)}")
    else:
        a, b = syn.lo_hi(m, g)
        if int(r["n_runs"]) != 2 or mean != (a + b) / 2 or (lo, hi) != (a, b):
            bad.append(f"{line} stage {k}: {r}, want mean {(a + b) / 2} CI [{a}, {b}]")
md = open(f"{sys.argv[1]}/compare_distances.md").read()
if "| metamorph water -> land | water | larva | 39 | 20 | 87 |" not in md:
    bad.append("compare_distances.md lacks the water2land larva row")
for x in bad[:10]:
    print("    " + x)
sys.exit(1 if bad else 0)
PYEOF
}

# The specialists' cross scores (each run's cross_score.csv): a "cross" row
# right after the specialist's own, in the other environment, with the mean
# and interval of the two files' values exactly; every other row as
# figures.py draws it without the files (which then gives one line each).
compare_cross_scores() {
    local c=$tmp/spec
    $PY "$here/make_synthetic_history.py" "$c" --specialists || return 1
    $PY "$top/tools/figures.py" "$c" --out "$tmp/spec-fig" --compare >/dev/null 2>"$tmp/spec.err" ||
        { cat "$tmp/spec.err"; return 1; }
    [ ! -s "$tmp/spec.err" ] || { echo "    warnings with every cross file in place:"; cat "$tmp/spec.err"; return 1; }
    cp -r "$c" "$tmp/spec-none"
    rm "$tmp/spec-none"/*/seed-*/cross_score.csv
    $PY "$top/tools/figures.py" "$tmp/spec-none" --out "$tmp/spec-none-fig" --compare >/dev/null \
        2>"$tmp/none.err" || { cat "$tmp/none.err"; return 1; }
    [ "$(grep -cE '^figures.py: warning: .*/(water|land)/seed-[12]/cross_score.csv: missing \(tools/cross_score.py writes it\): no cross score for this run$' "$tmp/none.err")" = 4 ] &&
        [ "$(wc -l <"$tmp/none.err")" = 4 ] || { echo "    without the files:"; cat "$tmp/none.err"; return 1; }
    PYTHONPATH=$here $PY - "$tmp/spec-fig" "$tmp/spec-none-fig" <<'PYEOF'
import csv, sys
import make_synthetic_history as syn
rows = list(csv.DictReader(open(f"{sys.argv[1]}/compare_distances.csv")))
none = list(csv.DictReader(open(f"{sys.argv[2]}/compare_distances.csv")))
bad = []
want = [("water2land", "water", "larva"), ("water2land", "land", "adult"),
        ("land2water", "land", "larva"), ("land2water", "water", "adult"),
        ("water", "water", "specialist"), ("water", "land", "cross"),
        ("land", "land", "specialist"), ("land", "water", "cross"),
        (syn.CYCLE, "water (stage 1)", "larva"), (syn.CYCLE, "land", "stage 2"),
        (syn.CYCLE, "water (stage 3)", "adult")]
got = [(r["method"], r["environment"], r["stage"]) for r in rows]
if got != want:
    bad.append(f"rows {got}")
for r in rows:
    if r["stage"] != "cross":
        continue
    a, b = syn.CROSS[r["method"]]
    if (int(r["n_runs"]), float(r["mean"]), float(r["ci_lo"]), float(r["ci_hi"]), int(r["generation"])) != \
            (2, (a + b) / 2, a, b, syn.G - 1):
        bad.append(f"cross row {r}, want n 2 mean {(a + b) / 2} CI [{a}, {b}] generation {syn.G - 1}")
if [r for r in rows if r["stage"] != "cross"] != none:
    bad.append("the rows but the cross ones differ from the table without cross files")
if any(r["stage"] == "cross" for r in none):
    bad.append("a cross row without cross files")
md = open(f"{sys.argv[1]}/compare_distances.md").read()
for line in ("| water specialist | land | cross score (evolved in water) | 39 | 2 | 2.5 | [1.5, 3.5] |",
             "| land specialist | water | cross score (evolved on land) | 39 | 2 | 0.5 | [0.25, 0.75] |"):
    if line not in md:
        bad.append(f"compare_distances.md lacks {line!r}")
for x in bad[:10]:
    print("    " + x)
sys.exit(1 if bad else 0)
PYEOF
}

# A stale cross file (of another generation than the history's last) and a
# missing one: one line each, that run left out of its cross row; a broken
# one: one line, exit 2, nothing written.
compare_cross_file_checks() {
    local c=$tmp/spec-bad
    rm -rf "$c"
    cp -r "$tmp/spec" "$c" || return 1
    rm "$c/water/seed-1/cross_score.csv"
    sed -i "2s/^land,1,39,/land,1,38,/" "$c/land/seed-1/cross_score.csv"
    $PY "$top/tools/figures.py" "$c" --out "$tmp/spec-bad-fig" --compare >/dev/null 2>"$tmp/bad.err" ||
        { cat "$tmp/bad.err"; return 1; }
    grep -qE '^figures.py: warning: .*/water/seed-1/cross_score.csv: missing ' "$tmp/bad.err" &&
        grep -qE '^figures.py: warning: .*/land/seed-1/cross_score.csv: scores land generation 38 \(land 85.0\), the checkpoint.s last champion is land generation 39 \(land 85.0\): stale, left out' "$tmp/bad.err" &&
        [ "$(wc -l <"$tmp/bad.err")" = 2 ] || { echo "    warnings:"; cat "$tmp/bad.err"; return 1; }
    grep -q '^water,water specialist,land,cross,39,1,3.5,3.5,3.5$' "$tmp/spec-bad-fig/compare_distances.csv" &&
        grep -q '^land,land specialist,water,cross,39,1,0.75,0.75,0.75$' "$tmp/spec-bad-fig/compare_distances.csv" ||
        { echo "    cross rows:"; grep cross "$tmp/spec-bad-fig/compare_distances.csv"; return 1; }
    cp "$tmp/spec/water/seed-1/cross_score.csv" "$c/water/seed-1/" &&
        cp "$tmp/spec/land/seed-1/cross_score.csv" "$c/land/seed-1/" || return 1
    printf 'method,seed\nwater,2\n' >"$c/water/seed-2/cross_score.csv"
    it_expect_fail 2 "water/seed-2/cross_score.csv: not a cross-score file \(another header; expected the header 'method,seed,generation," \
        $PY "$top/tools/figures.py" "$c" --out "$tmp/o6" --compare || return 1
    [ ! -e "$tmp/o6" ] || { echo "    output written for a broken cross file"; return 1; }
    [ "$(cat "$c/water/seed-2/cross_score.csv")" = "$(printf 'method,seed\nwater,2')" ] ||
        { echo "    the broken file was changed"; return 1; }
}

refuses_missing_dir() {
    it_expect_fail 2 "no-such-campaign: not a directory" \
        $PY "$top/tools/figures.py" "$tmp/no-such-campaign" --out "$tmp/o1" || return 1
    [ ! -e "$tmp/o1" ] || { echo "    output written for a refused input"; return 1; }
}

refuses_foreign_file() {
    local c=$tmp/foreign
    mkdir -p "$c/water2land/seed-1" "$c/water2land/seed-2"
    cp "$camp/water2land/seed-1/checkpoint.h5" "$c/water2land/seed-1/"
    $PY -c "import h5py,sys; f=h5py.File(sys.argv[1],'w'); f.attrs['format']='something-else'" \
        "$c/water2land/seed-2/checkpoint.h5" || return 1
    it_expect_fail 2 "seed-2/checkpoint.h5: root attribute format is 'something-else', expected 'metamorph-checkpoint'" \
        $PY "$top/tools/figures.py" "$c" --out "$tmp/o2" || return 1
    [ ! -e "$tmp/o2" ] || { echo "    output written for a refused input"; return 1; }
}

refuses_old_version() {
    local c=$tmp/old
    mkdir -p "$c/land2water/seed-1"
    cp "$camp/land2water/seed-1/checkpoint.h5" "$c/land2water/seed-1/"
    $PY -c "import h5py,sys; f=h5py.File(sys.argv[1],'a'); f.attrs['format_version']=2" \
        "$c/land2water/seed-1/checkpoint.h5" || return 1
    it_expect_fail 2 "seed-1/checkpoint.h5: format_version is 2, expected 3" \
        $PY "$top/tools/figures.py" "$c" --out "$tmp/o5" || return 1
}

refuses_truncated_file() {
    local c=$tmp/trunc
    mkdir -p "$c/land2water/seed-1"
    head -c 2000 "$camp/land2water/seed-1/checkpoint.h5" >"$c/land2water/seed-1/checkpoint.h5"
    it_expect_fail 2 "seed-1/checkpoint.h5: not a readable HDF5 file" \
        $PY "$top/tools/figures.py" "$c" --out "$tmp/o3" || return 1
}

refuses_missing_history() {
    local c=$tmp/nohist
    mkdir -p "$c/land2water/seed-1"
    $PY -c "
import h5py,sys
f=h5py.File(sys.argv[1],'w'); f.attrs['format']='metamorph-checkpoint'; f.attrs['format_version']=3
f.attrs['scenario']='land2water'; f.attrs['stages']='land:600, water:600'; f.create_group('history')" "$c/land2water/seed-1/checkpoint.h5" || return 1
    it_expect_fail 2 "dataset /history/generation is missing" \
        $PY "$top/tools/figures.py" "$c" --out "$tmp/o4" || return 1
}

# Fig. 7's legend names each stage's environment, and the lines' colours
# are never actuation's red or blue (docs/pictures.md), one per line.
legend_and_colours() {
    PYTHONPATH=$top/tools $PY - <<'PYEOF'
import sys
sys.dont_write_bytecode = True
import figures as F
from matplotlib.colors import to_rgb
w2l = [("water", 600), ("land", 600)]
got = [F.stage_label("water -> land (n=5)", k, [0, 1], w2l) for k in (0, 1)]
want = ["water -> land (n=5): larva in water", "water -> land (n=5): adult on land"]
cyc = [("water", 600), ("land", 600), ("water", 600)]
got.append(F.stage_label("w-l-w (n=2)", 1, [0, 1, 2], cyc))
want.append("w-l-w (n=2): stage 2 on land")
grow = [("grow", 300), ("shore", 600), ("uphill", 600)]
got += [F.stage_label("g (n=1)", k, [1, 2], grow) for k in (1, 2)]
want += ["g (n=1): larva on the shore", "g (n=1): adult uphill"]
# a generalist has one body and no metamorphosis: its scenes by environment
gen = [("water", 1200), ("land", 0)]
got += [F.stage_label("generalist (water, land) (n=4)", k, [0, 1], gen) for k in (0, 1)]
want += ["generalist (water, land) (n=4): in water", "generalist (water, land) (n=4): on land"]
got.append(F.stage_label("land specialist (n=4)", 1, [1], [("grow", 600), ("land", 600)]))
want.append("land specialist (n=4): on land")
# Figs. 8-9: a specialist's census -> scene is growth, not metamorphosis
got += [F.transition_label("land specialist (n=4)", 1, [("grow", 600), ("land", 600)]),
        F.transition_label("water -> land (n=5)", 1, w2l),
        F.transition_label("w-l-w (n=2)", 2, cyc),
        F.transition_label("generalist (water, land) (n=4)", 1, gen)]
want += ["land specialist (n=4): grown on before its land stage (no change of scene)",
         "water -> land (n=5)", "w-l-w (n=2) stage 2 -> 3",
         "generalist (water, land) (n=4): water -> land, the same body (no development)"]
bad = [f"{g!r} != {w!r}" for g, w in zip(got, want) if g != w]
# figures.py draws its lines in sorted order, wherever the two scenarios fall in it:
# the baselines study's seven methods, and six lines besides the scenarios
for lines in (sorted(["water2land", "land2water", "water", "land", "generalist",
                      "water2land-nsga2", "land2water-nsga2"]),
              ["water2land", "land2water", "water600-land600-water600", "a", "b", "c", "d", "e"],
              ["a", "b", "c", "d", "e", "f", "land2water", "water2land"]):
    colour = F.line_colours(lines)
    cols = [to_rgb(colour[s]) for s in lines]
    for s, (r, g, b) in zip(lines, cols):
        if (r > 0.7 and g < 0.35 and b < 0.35) or (b > 0.7 and r < 0.35 and g < 0.5):
            bad.append(f"{s}: colour {(r, g, b)} is red or blue")
    if len(set(cols)) != len(cols):
        bad.append(f"colours repeat: {dict(zip(lines, cols))}")
print("\n".join("    " + x for x in bad))
sys.exit(1 if bad else 0)
PYEOF
}

it_check figures_writes_every_figure_and_table figures_runs
it_check figures_fig7_legend_names_the_environment_and_colours_are_not_actuation legend_and_colours
it_check figures_means_are_the_known_means check_py means
it_check figures_two_run_ci_is_exactly_the_two_values check_py ci_exact
it_check figures_twenty_run_ci_matches_normal_bounds check_py ci_normal
it_check figures_final_table_has_known_values check_py final
it_check figures_fixed_seed_reproduces_and_seed_matters same_seed_same_numbers
it_check figures_compare_has_known_values compare_has_known_values
it_check figures_compare_cross_scores_known_values compare_cross_scores
it_check figures_compare_cross_file_stale_missing_broken compare_cross_file_checks
it_check figures_refuses_missing_dir refuses_missing_dir
it_check figures_refuses_foreign_file refuses_foreign_file
it_check figures_refuses_old_version refuses_old_version
it_check figures_refuses_truncated_file refuses_truncated_file
it_check figures_refuses_missing_history refuses_missing_history
it_summary
