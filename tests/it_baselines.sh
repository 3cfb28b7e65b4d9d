#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# it_baselines.sh BUILD - the comparison of docs/baselines.md end to end at
# a tiny scale: tools/study.sh OUT --baselines --seeds 1-2 (population 6,
# 2 generations, by --set / --generations) runs the seven methods, and
# figures.py --compare writes the figure and the table, whose rows are
# the right methods, environments and stages and whose numbers are the
# checkpoints' (read here with h5py, not with figures.py's code); every
# method's config has the same NEAT settings and budget; each specialist's
# cross score (cross_score.csv) is what an independent `metamorph export`
# + `metamorph eval configs/study-OTHER.ini` of its champion gives. A
# second sitting keeps every run and cross score and redraws the same
# table; a missing or stale cross score is rescored, a broken one refused
# with one line and left as it is; the study without --baselines runs
# exactly the runs it ran before (the same checkpoint bytes as the
# --baselines study's, the same folders and study.log lines).
set -u
build=${1:-build}
here=$(cd "$(dirname "$0")" && pwd)
top=$(cd "$here/.." && pwd)
# shellcheck source=lib.sh
source "$here/lib.sh"
[ -d "$build" ] || build=$top/$build
bin=$build/metamorph
PY=/usr/bin/python3
[ -x "$PY" ] || PY=python3
tmp=$(mktemp -d /tmp/mm-it-baselines-XXXXXX)
trap 'rm -rf "$tmp"' EXIT

METHODS="water2land land2water water land generalist water2land-nsga2 land2water-nsga2"
sets=(--set neat.population=6 --set neat.min_species=1 --set neat.max_species=3)
tiny=(--ranks 2 --generations 2 "${sets[@]}")
base=$tmp/base
plain=$tmp/plain

study_baselines_runs() {
    PYTHON=$PY bash "$top/tools/study.sh" "$base" --baselines --seeds 1-2 --bin "$bin" "${tiny[@]}" \
        >"$tmp/base.out" 2>&1 || { tail -n 20 "$tmp/base.out"; return 1; }
    local m s
    for m in $METHODS; do
        for s in 1 2; do
            [ -s "$base/$m/seed-$s/checkpoint.h5" ] || { echo "    no $m/seed-$s/checkpoint.h5"; return 1; }
            [ "$("$bin" inspect "$base/$m/seed-$s/checkpoint.h5" | awk '$1 == "generations" {print $2}')" = 2 ] ||
                { echo "    $m seed $s: not at generation 2"; return 1; }
        done
    done
    [ "$(wc -l <"$base/study.log")" = 14 ] || { echo "    study.log: $(wc -l <"$base/study.log") lines, want 14"; return 1; }
    # the specialists' cross scores, and no one else's
    [ "$(cd "$base" && find . -name 'cross_score.*' | sort | tr '\n' ' ')" = \
        "./land/seed-1/cross_score.csv ./land/seed-1/cross_score.genome ./land/seed-2/cross_score.csv ./land/seed-2/cross_score.genome ./water/seed-1/cross_score.csv ./water/seed-1/cross_score.genome ./water/seed-2/cross_score.csv ./water/seed-2/cross_score.genome " ] ||
        { echo "    cross files: $(cd "$base" && find . -name 'cross_score.*' | sort | tr '\n' ' ')"; return 1; }
    [ "$(grep -cE '^cross: .*/(water|land)/seed-[12]/cross_score.csv: generation 1.s champion \(genome [0-9]+\) [0-9.e-]+ L (in water|on land), [0-9.e-]+ L (on land|in water) \(cross score\)$' "$tmp/base.out")" = 4 ] ||
        { echo "    cross lines:"; grep '^cross' "$tmp/base.out"; return 1; }
    for f in compare_distances.png compare_distances.csv compare_distances.md fig7_distances.png final_stats.csv; do
        [ -s "$base/figures/$f" ] || { echo "    figures/$f missing"; return 1; }
    done
    [ "$(head -c 8 "$base/figures/compare_distances.png" | od -An -tx1 | tr -d ' \n')" = 89504e470d0a1a0a ] ||
        { echo "    compare_distances.png is not a PNG"; return 1; }
}

# Each method's config reached its checkpoint: the life cycle and the
# selection the comparison is about.
configs_reach_the_runs() {
    $PY - "$base" <<'PYEOF'
import sys
import h5py
base = sys.argv[1]
want = {"water2land": "water:600, land:600", "land2water": "land:600, water:600",
        "water2land-nsga2": "water:600, land:600", "land2water-nsga2": "land:600, water:600",
        "water": "grow:600, water:600", "land": "grow:600, land:600", "generalist": "water:1200, land:0"}
bad = []
for m, stages in want.items():
    with h5py.File(f"{base}/{m}/seed-1/checkpoint.h5", "r") as f:
        got = f.attrs["stages"]
        got = got.decode() if isinstance(got, bytes) else str(got)
        if got != stages:
            bad.append(f"{m}: stages '{got}', want '{stages}'")
        pareto = "pareto" in f["history"]
        if pareto != m.endswith("-nsga2"):
            bad.append(f"{m}: /history/pareto {'present' if pareto else 'absent'}")
for x in bad:
    print("    " + x)
sys.exit(1 if bad else 0)
PYEOF
}

# Same NEAT settings and budget everywhere: each study-METHOD.ini resolves
# to study-water2land.ini's values but for its life cycle or selection, and
# paper-METHOD.ini to study-METHOD.ini's but for the 2000 generations.
configs_same_settings() {
    dump() { "$bin" config "$top/configs/$1.ini" --dump | sed 's/ *;.*//'; }
    delta() { diff <(dump "$1") <(dump "$2") | grep '^[<>]' | tr '\n' '|'; }
    local m want got
    for m in $METHODS; do
        got=$(delta "study-$m" "paper-$m")
        [ "$got" = "< generations = 200|> generations = 2000|" ] || { echo "    paper-$m against study-$m: $got"; return 1; }
        case $m in
        water2land) want= ;;
        land2water) want="< scenario = water2land|> scenario = land2water|" ;;
        water | land) want="< scenario = water2land|> scenario = $m|" ;;
        generalist) want="< scenario = water2land|< stages =|> scenario = stages|> stages = water:1200, land:0|" ;;
        water2land-nsga2) want="< selection = fitness|> selection = nsga2|" ;;
        land2water-nsga2) want="< selection = fitness|> selection = nsga2|< scenario = water2land|> scenario = land2water|" ;;
        esac
        got=$(delta study-water2land "study-$m")
        [ "$got" = "$want" ] || { echo "    study-$m against study-water2land: '$got', want '$want'"; return 1; }
    done
    # no developer note in a config a user gets
    ! grep -l 'NOTES' "$top"/configs/study-*.ini "$top"/configs/paper-*.ini || { echo "    a config cites a developer note"; return 1; }
}

# The table's rows and numbers against the checkpoints: the final
# generation's champion's distance per scored stage (/history/
# best_stage_distance), mean over the two seeds exactly, the CI inside
# [min, max] of the two values and around the mean; a specialist's cross
# row the same of its runs' cross_score.csv (checked against metamorph eval
# by baselines_cross_scores_are_metamorph_eval's); the markdown names
# every method.
table_holds_the_right_numbers() {
    $PY - "$base" <<'PYEOF'
import csv, sys
import h5py
import numpy as np
base = sys.argv[1]
want = {  # method -> [(environment, stage, stage column)]
    "water2land": [("water", "larva", 0), ("land", "adult", 1)],
    "land2water": [("land", "larva", 0), ("water", "adult", 1)],
    "water2land-nsga2": [("water", "larva", 0), ("land", "adult", 1)],
    "land2water-nsga2": [("land", "larva", 0), ("water", "adult", 1)],
    "water": [("water", "specialist", 1), ("land", "cross", None)],
    "land": [("land", "specialist", 1), ("water", "cross", None)],
    "water1200-land0": [("water", "generalist", 0), ("land", "generalist", 1)],
}
folder = {"water1200-land0": "generalist"}
rows = list(csv.DictReader(open(f"{base}/figures/compare_distances.csv")))
bad = []
got = [(r["method"], r["environment"], r["stage"]) for r in rows]
exp = [(m, e, s) for m in want for e, s, _ in want[m]]
if got != exp:
    bad.append(f"rows {got}, want {exp}")
for r in rows:
    m = r["method"]
    if m not in want:
        continue
    col = next(c for e, s, c in want[m] if e == r["environment"] and s == r["stage"])
    vals, gens = [], []
    for seed in (1, 2):
        with h5py.File(f"{base}/{folder.get(m, m)}/seed-{seed}/checkpoint.h5", "r") as f:
            h = f["history"]
            gens.append(int(h["generation"][-1]))
            if col is not None:
                vals.append(float(h["best_stage_distance"][-1, col]))
        if col is None:  # the cross score: the file's (its numbers are eval's: another check)
            cross = list(csv.DictReader(open(f"{base}/{m}/seed-{seed}/cross_score.csv")))
            vals.append(float(cross[0]["cross_distance"]))
    mean, lo, hi = float(r["mean"]), float(r["ci_lo"]), float(r["ci_hi"])
    if int(r["n_runs"]) != 2 or int(r["generation"]) != min(gens):
        bad.append(f"{m} {r['environment']}: n_runs {r['n_runs']} generation {r['generation']}, want 2 {min(gens)}")
    # the mean of two doubles as numpy takes it: (a + b) / 2, exactly
    if mean != np.mean(vals):
        bad.append(f"{m} {r['environment']}: mean {mean!r}, checkpoints' {np.mean(vals)!r} of {vals}")
    if not (min(vals) <= lo <= mean <= hi <= max(vals)):
        bad.append(f"{m} {r['environment']}: CI [{lo}, {hi}] not around {mean} within {vals}")
md = open(f"{base}/figures/compare_distances.md").read()
for label in ("metamorph water -> land", "metamorph land -> water", "metamorph water -> land (nsga2)",
              "metamorph land -> water (nsga2)", "water specialist", "land specialist", "generalist (water, land)"):
    if f"| {label} |" not in md:
        bad.append(f"compare_distances.md has no row '{label}'")
for label, env, where in (("water specialist", "land", "in water"), ("land specialist", "water", "on land")):
    if f"| {label} | {env} | cross score (evolved {where}) | 1 | 2 |" not in md:
        bad.append(f"compare_distances.md has no cross row for the {label}")
if md.count("\n") != 2 + len(exp):
    bad.append(f"compare_distances.md: {md.count(chr(10))} lines, want {2 + len(exp)}")
for b in bad[:10]:
    print("    " + b)
sys.exit(1 if bad else 0)
PYEOF
}

# Each specialist's cross score against an independent path: the last
# generation's champion (its id read here with h5py) exported with
# `metamorph export` is the cross_score.genome; `metamorph eval
# configs/study-OTHER.ini` of it, with the run's seed and the study's --set
# (the land scene's nudged runs draw from the run's seed), gives the
# cross_distance and `eval configs/study-OWN.ini` the distance, both to the
# last digit, the latter equal to the history's; the same cells and point
# masses in both scenes (the same development); the file's generation,
# genome, seed and config hash the checkpoint's.
cross_scores_are_metamorph_eval() {
    local m other s id x f got nonzero=0
    for m in water land; do
        other=land
        [ $m = water ] || other=water
        for s in 1 2; do
            f=$base/$m/seed-$s
            id=$($PY -c "import h5py,sys; print(h5py.File(sys.argv[1],'r')['history/champion/genome_id'][-1])" \
                "$f/checkpoint.h5") || return 1
            x=$tmp/x-$m-$s.genome
            rm -f "$x"
            "$bin" export "$f/checkpoint.h5" --genome "$id" --out "$x" >/dev/null || return 1
            cmp -s "$x" "$f/cross_score.genome" || { echo "    $m seed $s: cross_score.genome is not genome $id"; return 1; }
            "$bin" eval "$top/configs/study-$m.ini" --genome "$x" --set run.seed=$s "${sets[@]}" >"$tmp/own.txt" &&
                "$bin" eval "$top/configs/study-$other.ini" --genome "$x" --set run.seed=$s "${sets[@]}" >"$tmp/cross.txt" ||
                return 1
            val() { sed -n "s/^$1=//p" "$2"; }
            got=$(sed -n 2p "$f/cross_score.csv")
            local hash
            hash=$("$bin" inspect "$f/checkpoint.h5" | awk '$1 == "config" && $2 == "hash" {print $3}')
            local want="$m,$s,1,$id,$hash,$m,$(val stage2_distance "$tmp/own.txt"),$other,$(val stage2_distance "$tmp/cross.txt"),$(val stage2_flags "$tmp/cross.txt"),$(val stage2_cells "$tmp/own.txt"),$(val stage2_masses "$tmp/own.txt")"
            [ "$got" = "$want" ] || { echo "    $m seed $s: cross_score.csv row '$got', metamorph eval's '$want'"; return 1; }
            [ "$(val stage2_cells "$tmp/own.txt") $(val stage2_masses "$tmp/own.txt") $(val cells_created "$tmp/own.txt")" = \
                "$(val stage2_cells "$tmp/cross.txt") $(val stage2_masses "$tmp/cross.txt") $(val cells_created "$tmp/cross.txt")" ] ||
                { echo "    $m seed $s: another body in $other"; return 1; }
            [ "$(val stages "$tmp/cross.txt")" = "grow:600, $other:600" ] || { echo "    $m seed $s: cross life $(val stages "$tmp/cross.txt")"; return 1; }
            $PY - "$f/checkpoint.h5" "$(val stage2_distance "$tmp/own.txt")" <<'PYEOF' || { echo "    $m seed $s: eval's own distance is not the history's"; return 1; }
import sys, h5py
sys.exit(0 if float(h5py.File(sys.argv[1], "r")["history/best_stage_distance"][-1, 1]) == float(sys.argv[2]) else 1)
PYEOF
            [ "$(val stage2_distance "$tmp/cross.txt")" = 0 ] || nonzero=$((nonzero + 1))
        done
    done
    # a table of zeros would prove little: the tiny study's seed 2 moves in both
    [ $nonzero -ge 2 ] || { echo "    only $nonzero nonzero cross scores"; return 1; }
}

second_sitting_keeps_every_run() {
    cp "$base/figures/compare_distances.csv" "$tmp/first.csv"
    cp "$base/study.log" "$tmp/first.log"
    PYTHON=$PY bash "$top/tools/study.sh" "$base" --baselines --seeds 1-2 --bin "$bin" "${tiny[@]}" \
        >"$tmp/again.out" 2>&1 || { tail -n 20 "$tmp/again.out"; return 1; }
    [ "$(grep -c 'finished (generation 2 of 2): kept' "$tmp/again.out")" = 14 ] ||
        { echo "    not every run kept:"; grep '^study:' "$tmp/again.out" | head; return 1; }
    [ "$(grep -cE '^cross: .*/cross_score.csv: scores generation 1.s champion \(genome [0-9]+\): kept$' "$tmp/again.out")" = 4 ] ||
        { echo "    not every cross score kept:"; grep '^cross' "$tmp/again.out"; return 1; }
    [ "$(find "$base" -name 'cross_score.*' -newer "$tmp/first.csv" | wc -l)" = 0 ] ||
        { echo "    a cross file rewritten"; return 1; }
    cmp -s "$tmp/first.log" "$base/study.log" || { echo "    study.log changed"; return 1; }
    cmp -s "$tmp/first.csv" "$base/figures/compare_distances.csv" || { echo "    another table"; return 1; }
}

# A missing cross score is written again (the same bytes), a stale one (of
# an earlier generation) replaced, a broken one refused with one line and
# left as it is (and the study stops before the figures, exit 1).
cross_scores_rescored_or_refused() {
    local w=$base/water/seed-2 l=$base/land/seed-1
    cp "$w/cross_score.csv" "$tmp/w.csv" && cp "$l/cross_score.csv" "$tmp/l.csv" || return 1
    rm "$w/cross_score.csv" "$w/cross_score.genome"
    sed -i '2s/^\(land,1,\)1,/\10,/' "$l/cross_score.csv"
    PYTHON=$PY bash "$top/tools/study.sh" "$base" --baselines --seeds 1-2 --bin "$bin" "${tiny[@]}" \
        >"$tmp/fix.out" 2>&1 || { tail -n 20 "$tmp/fix.out"; return 1; }
    cmp -s "$tmp/w.csv" "$w/cross_score.csv" && cmp -s "$tmp/l.csv" "$l/cross_score.csv" ||
        { echo "    rescored files differ"; return 1; }
    grep -qE "^cross: .*/land/seed-1/cross_score.csv: generation 1.s champion .*\(cross score\) \(it scored generation 0: replaced\)$" "$tmp/fix.out" ||
        { echo "    no line for the stale file:"; grep '^cross' "$tmp/fix.out"; return 1; }
    printf 'not,a,cross,score\n' >"$w/cross_score.csv"
    PYTHON=$PY bash "$top/tools/study.sh" "$base" --baselines --seeds 1-2 --bin "$bin" "${tiny[@]}" \
        >"$tmp/broken.out" 2>"$tmp/broken.err"
    local rc=$?
    [ $rc = 1 ] || { echo "    study.sh exit $rc on a broken cross file"; return 1; }
    [ "$(cat "$w/cross_score.csv")" = "not,a,cross,score" ] || { echo "    the broken file was changed"; return 1; }
    [ "$(grep -c 'cross_score.py: .*water/seed-2/cross_score.csv: not a cross-score file (another header' "$tmp/broken.err")" = 1 ] &&
        [ "$(grep -c '^study: water seed 2: no cross score' "$tmp/broken.err")" = 1 ] &&
        [ "$(wc -l <"$tmp/broken.err")" = 2 ] || { echo "    stderr:"; cat "$tmp/broken.err"; return 1; }
    cp "$tmp/w.csv" "$w/cross_score.csv"
}

# Without --baselines: the two scenarios only, in OUT/<scenario>/seed-<n>/,
# study.log lines as before, no comparison; and the same runs.
plain_study_unchanged() {
    PYTHON=$PY bash "$top/tools/study.sh" "$plain" --seeds 1-1 --bin "$bin" "${tiny[@]}" \
        >"$tmp/plain.out" 2>&1 || { tail -n 20 "$tmp/plain.out"; return 1; }
    [ "$(cd "$plain" && find . -name checkpoint.h5 | sort | tr '\n' ' ')" = \
        "./land2water/seed-1/checkpoint.h5 ./water2land/seed-1/checkpoint.h5 " ] ||
        { echo "    runs: $(cd "$plain" && find . -name checkpoint.h5 | sort | tr '\n' ' ')"; return 1; }
    local re='^(water2land|land2water) seed=1 start=[0-9T:Z-]+ wall_s=[0-9]+ ranks=2 core_s=[0-9]+ eval_cpu_s_total=[0-9.]+ exit=0$'
    [ "$(grep -cE "$re" "$plain/study.log")" = 2 ] && [ "$(wc -l <"$plain/study.log")" = 2 ] ||
        { echo "    study.log:"; cat "$plain/study.log"; return 1; }
    [ "$(sed 's/ .*//' "$plain/study.log" | tr '\n' ' ')" = "water2land land2water " ] ||
        { echo "    study.log order"; return 1; }
    [ ! -e "$plain/figures/compare_distances.csv" ] || { echo "    a comparison without --baselines"; return 1; }
    local sc
    for sc in water2land land2water; do
        cmp -s "$plain/$sc/seed-1/checkpoint.h5" "$base/$sc/seed-1/checkpoint.h5" ||
            { echo "    $sc seed 1: not the --baselines study's checkpoint"; return 1; }
    done
}

it_check baselines_study_runs_every_method study_baselines_runs
it_check baselines_configs_reach_the_runs configs_reach_the_runs
it_check baselines_configs_same_settings configs_same_settings
it_check baselines_table_holds_the_right_numbers table_holds_the_right_numbers
it_check baselines_cross_scores_are_metamorph_eval cross_scores_are_metamorph_eval
it_check baselines_second_sitting_keeps_every_run second_sitting_keeps_every_run
it_check baselines_cross_scores_rescored_or_refused cross_scores_rescored_or_refused
it_check baselines_plain_study_unchanged plain_study_unchanged
it_summary
