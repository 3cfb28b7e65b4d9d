#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# it_study_cost.sh BUILD - tools/study-cost.py on a synthetic study
# (tests/make_synthetic_history.py plus timings.csv files with known costs):
# the cost per evaluation and the cell counts of each block are the known
# values, runs without timings are skipped by name, a bad file is refused
# with one line.
set -u
here=$(cd "$(dirname "$0")" && pwd)
top=$(cd "$here/.." && pwd)
# shellcheck source=lib.sh
source "$here/lib.sh"
PY=/usr/bin/python3
tmp=$(mktemp -d /tmp/mm-it-study-cost-XXXXXX)
trap 'rm -rf "$tmp"' EXIT

camp=$tmp/study
$PY "$here/make_synthetic_history.py" "$camp" || { echo "cannot make the synthetic study"; exit 1; }
# water2land seeds 1 and 2: generation g costs (g + 1) ms per evaluation for
# seed 1 and 2 (g + 1) ms for seed 2, 300 evaluations each
for s in 1 2; do
    awk -v s=$s 'BEGIN { print "generation,wall_s,evaluations,evals_per_s,eval_cpu_s,max_eval_s,master_s,workers,guard_s";
        for (g = 0; g < 40; g++) printf "%d,1,300,300,%.3f,0.1,0,2,0\n", g, 0.3 * s * (g + 1) }' \
        >"$camp/water2land/seed-$s/timings.csv"
done

known_blocks() {
    $PY "$top/tools/study-cost.py" "$camp" --out "$tmp/out" >"$tmp/stdout" 2>"$tmp/stderr" ||
        { cat "$tmp/stderr"; return 1; }
    grep -q "land2water/seed-1: no timings.csv or checkpoint.h5, skipped" "$tmp/stderr" ||
        { echo "    a run without timings.csv was not named as skipped"; return 1; }
    PYTHONPATH=$here $PY - "$tmp/out" <<'PYEOF'
import csv, sys
import make_synthetic_history as syn
rows = list(csv.DictReader(open(f"{sys.argv[1]}/cost_by_block.csv")))
bad = []
if len(rows) != 8:
    bad.append(f"{len(rows)} blocks, want 8 (2 runs x 4 blocks of 10)")
for r in rows:
    s, g0, g1 = int(r["seed"]), int(r["gen_first"]), int(r["gen_last"])
    ms = s * (g0 + g1 + 2) / 2            # mean of s (g + 1) over the block
    cells = sum(syn.base("best_cells_adult", g) + 2 * syn.offset(s) for g in range(g0, g1 + 1)) / (g1 - g0 + 1)
    if r["scenario"] != "water2land" or int(r["evaluations"]) != 3000 or g1 - g0 != 9:
        bad.append(f"block {r}: want water2land, 3000 evaluations, 10 generations")
    if abs(float(r["ms_per_eval"]) - ms) > 1e-3:
        bad.append(f"seed {s} generations {g0}-{g1}: {r['ms_per_eval']} ms per evaluation, want {ms}")
    if abs(float(r["best_cells_adult"]) - cells) > 0.051:
        bad.append(f"seed {s} generations {g0}-{g1}: best adult {r['best_cells_adult']} cells, want {cells}")
md = open(f"{sys.argv[1]}/cost.md").read()
if "| water2land seed 1 | 40 | 12000 | 246 | 20.5 |" not in md:
    bad.append("cost.md lacks seed 1's whole-run row (40 generations, 12000 evaluations, 246 s, 20.5 ms)")
for b in bad[:10]:
    print("    " + b)
sys.exit(1 if bad else 0)
PYEOF
}

refuses_bad_timings() {
    local c=$tmp/bad
    mkdir -p "$c/water2land/seed-1"
    cp "$camp/water2land/seed-1/checkpoint.h5" "$c/water2land/seed-1/"
    echo "gen,seconds" >"$c/water2land/seed-1/timings.csv"
    it_expect_fail 2 "seed-1/timings.csv: expected the columns" \
        $PY "$top/tools/study-cost.py" "$c" --out "$tmp/o1" || return 1
}

refuses_foreign_checkpoint() {
    local c=$tmp/foreign
    mkdir -p "$c/water2land/seed-1"
    cp "$camp/water2land/seed-1/timings.csv" "$c/water2land/seed-1/"
    $PY -c "import h5py,sys; f=h5py.File(sys.argv[1],'w'); f.attrs['format']='something-else'; f.create_group('history')" \
        "$c/water2land/seed-1/checkpoint.h5" || return 1
    it_expect_fail 2 "seed-1/checkpoint.h5: root attribute format is 'something-else', expected 'metamorph-checkpoint'" \
        $PY "$top/tools/study-cost.py" "$c" --out "$tmp/o3" || return 1
}

refuses_empty_study() {
    mkdir -p "$tmp/empty"
    it_expect_fail 2 "no <scenario>/seed-<n> run folders" \
        $PY "$top/tools/study-cost.py" "$tmp/empty" --out "$tmp/o2" || return 1
}

it_check study_cost_blocks_are_the_known_costs known_blocks
it_check study_cost_refuses_bad_timings refuses_bad_timings
it_check study_cost_refuses_foreign_checkpoint refuses_foreign_checkpoint
it_check study_cost_refuses_empty_study refuses_empty_study
it_summary
