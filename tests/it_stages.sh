#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# it_stages.sh BUILD - life cycles of any length end to end: the paper's
# scenario and its [eval] stages list write byte-identical checkpoints; a
# short evolve of each shipped life-cycle config (paper-water2land,
# paper-land2water, cycle-water-land-water, flat-uphill; tiny population)
# gives the same checkpoint with 1 and 3 ranks and after a resume, and
# inspect and eval show its stages. Every run is under `timeout`.
set -u
build=${1:-build}
bin=$(cd "$(dirname "$build/metamorph")" && pwd)/metamorph
here=$(cd "$(dirname "$0")" && pwd)
source "$here/lib.sh"
source "$here/../tools/mpi-env.sh"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cd "$here/.." || exit 1
G=3
# a campaign config at test size: tiny.ini's population and species bounds
small=(--set neat.population=12 --set neat.min_species=2 --set neat.max_species=4
       --set run.checkpoint_every=1)

evolve1() { timeout -k 5 300 "$bin" evolve "$@" --quiet; }
evolve3() { ASAN_OPTIONS=$mpi_asan timeout -k 5 300 mpirun -n 3 "$bin" evolve "$@" --quiet; }

# `scenario = water2land` (tiny.ini's default) and the same life written as
# a stages list are one run: the same checkpoint, byte for byte (the list
# resolves to its scenario); likewise land2water, under mpirun.
scenario_and_its_list_are_byte_identical() {
    local c=configs/tiny.ini
    evolve1 "$c" --out "$tmp/w2l" --generations $G 2>/dev/null || return 1
    evolve1 "$c" --out "$tmp/w2l-list" --generations $G --set eval.stages="water:600, land:600" 2>/dev/null ||
        return 1
    cmp "$tmp/w2l/checkpoint.h5" "$tmp/w2l-list/checkpoint.h5" || return 1
    evolve1 "$c" --out "$tmp/l2w" --generations $G --set eval.scenario=land2water 2>/dev/null || return 1
    evolve3 "$c" --out "$tmp/l2w-list" --generations $G --set eval.stages=land:600,water:600 2>/dev/null ||
        return 1
    cmp "$tmp/l2w/checkpoint.h5" "$tmp/l2w-list/checkpoint.h5" || return 1
    ! cmp -s "$tmp/w2l/checkpoint.h5" "$tmp/l2w/checkpoint.h5" # the two orders differ
}

# CONFIG STAGES: serial reference; 3 ranks; 2 generations then --resume to G.
config_runs() {
    local c=configs/$1.ini want=$2 d=$tmp/$1
    evolve1 "$c" "${small[@]}" --out "$d/ref" --generations $G 2>"$d.err" || { cat "$d.err"; return 1; }
    evolve3 "$c" "${small[@]}" --out "$d/mpi" --generations $G 2>"$d.err" || { cat "$d.err"; return 1; }
    cmp "$d/ref/checkpoint.h5" "$d/mpi/checkpoint.h5" || { echo "    1 and 3 ranks differ"; return 1; }
    cmp "$d/ref/checkpoint.prev.h5" "$d/mpi/checkpoint.prev.h5" || return 1
    evolve1 "$c" "${small[@]}" --out "$d/res" --generations $((G - 1)) 2>"$d.err" || { cat "$d.err"; return 1; }
    evolve3 "$c" "${small[@]}" --out "$d/res" --generations $G --resume 2>"$d.err" || { cat "$d.err"; return 1; }
    cmp "$d/ref/checkpoint.h5" "$d/res/checkpoint.h5" || { echo "    resume differs"; return 1; }
    local out n
    out=$("$bin" inspect "$d/ref/checkpoint.h5") || return 1
    grep -qx "stages  *$want" <<<"$out" || { echo "    inspect: $out"; return 1; }
    n=$(awk -F, '{print NF}' <<<"$want")
    [ "$(grep -c '^stage [0-9] ' <<<"$out")" = "$n" ] || { echo "    inspect: not $n stage lines: $out"; return 1; }
    # the per-stage datasets have the life's stages as columns
    /usr/bin/python3 - "$d/ref/checkpoint.h5" "$n" <<'PYEOF' || return 1
import sys, h5py
f = h5py.File(sys.argv[1], 'r'); S = int(sys.argv[2])
assert f['population/stage_distance'].shape[1] == S, f['population/stage_distance'].shape
assert f['history/best_stage_distance'].shape == (f['history/generation'].shape[0], S)
PYEOF
    # eval of the champion prints the same stages and fitness
    "$bin" export "$d/ref/checkpoint.h5" --out "$d/champ.genome" >/dev/null || return 1
    local e best
    e=$("$bin" eval "$c" "${small[@]}" --genome "$d/champ.genome" 2>/dev/null) || return 1
    grep -qx "stages=$want" <<<"$e" || { echo "    eval: $(grep stages <<<"$e")"; return 1; }
    best=$(awk '/^best fitness/ {print $3}' <<<"$out")
    grep -qx "fitness=$best" <<<"$e" || { echo "    champion $best, eval $(grep '^fitness' <<<"$e")"; return 1; }
}

# The step guard warns when any stage of the champion changes past [run]
# step_guard_warn at a quarter of the step, the stages between the first
# and the last too (d1 and d2 are those two only): with a bound between
# the middle stage's change and the others', a warning per such
# generation, naming the stages' distances.
step_guard_warns_on_a_middle_stage() {
    local c=configs/tiny.ini d=$tmp/guard
    evolve1 "$c" --out "$d/ref" --generations $G --set eval.stages=water:600,land:600,water:600 2>/dev/null ||
        return 1
    local bound
    bound=$(/usr/bin/python3 - "$d/ref/checkpoint.h5" <<'PYEOF'
import sys, h5py, numpy as np
e = np.abs(h5py.File(sys.argv[1], 'r')['history/champion_step_error_stage'][()])
gaps = [(e[g, 1] - max(e[g, 0], e[g, 2]), g) for g in range(len(e))]
gap, g = max(gaps)
if gap <= 0:
    sys.exit("no generation's middle stage changes most at a quarter of the step: the test shows nothing")
b = 0.5 * (e[g, 1] + max(e[g, 0], e[g, 2]))
n = int(np.sum(np.any(e > b, axis=1)))
print(b, n)
PYEOF
) || { echo "    $bound"; return 1; }
    local b n
    read -r b n <<<"$bound"
    evolve1 "$c" --out "$d/warn" --generations $G --set eval.stages=water:600,land:600,water:600 \
        --set run.step_guard_warn="$b" 2>"$d/warn.err" || return 1
    local got
    got=$(grep -c "the champion's distances change by .*(stage 2 .*) at a quarter of the step" "$d/warn.err")
    [ "$got" = "$n" ] || { echo "    bound $b: $got warnings, want $n:"; cat "$d/warn.err"; return 1; }
}

paper_water2land() { config_runs paper-water2land "water:600, land:600"; }
paper_land2water() { config_runs paper-land2water "land:600, water:600"; }
cycle_water_land_water() { config_runs cycle-water-land-water "water:600, land:600, water:600"; }
flat_uphill() { config_runs flat-uphill "land:600, uphill:600"; }

it_check test_stages_scenario_and_its_list_are_byte_identical scenario_and_its_list_are_byte_identical
it_check test_stages_step_guard_warns_on_a_middle_stage step_guard_warns_on_a_middle_stage
it_check test_stages_paper_water2land_ranks_resume paper_water2land
it_check test_stages_paper_land2water_ranks_resume paper_land2water
it_check test_stages_cycle_water_land_water_ranks_resume cycle_water_land_water
it_check test_stages_flat_uphill_ranks_resume flat_uphill
it_summary
