#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# it_select.sh BUILD - `[neat] selection` end to end (configs/tiny.ini):
# nsga2 and novelty runs give identical checkpoints with 1 and 3 ranks and
# after a stop + --resume or a SIGKILL + --resume; /history/pareto is the run's
# Pareto front (non-dominated, covering every generation's results, its
# genomes exportable and scoring what it says), of as many objectives as
# the life has stages; /novelty is the archive, its behaviours those the
# workers measured (and `eval` prints); `selection = fitness`
# written out is the run without the key, byte for byte; a bad value is
# one line. Every run is under `timeout`.
set -u
build=${1:-build}
bin=$(cd "$(dirname "$build/metamorph")" && pwd)/metamorph
here=$(cd "$(dirname "$0")" && pwd)
source "$here/lib.sh"
source "$here/../tools/mpi-env.sh"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
py=/usr/bin/python3
cfg=configs/tiny.ini
cd "$here/.." || exit 1
G=6

evolve1() { timeout -k 5 300 "$bin" evolve "$cfg" --quiet "$@"; }
evolven() { # ranks, args...
    local n=$1
    shift
    ASAN_OPTIONS=$mpi_asan timeout -k 5 300 mpirun -n "$n" "$bin" evolve "$cfg" --quiet "$@"
}
nsga=(--set neat.selection=nsga2)
nov=(--set neat.selection=novelty)

evolve1 "${nsga[@]}" --out "$tmp/ref" --generations $G >/dev/null 2>"$tmp/ref.err"
ref_rc=$?
evolve1 "${nov[@]}" --out "$tmp/nref" --generations $G >/dev/null 2>"$tmp/nref.err"
nref_rc=$?

reference_runs_finish() {
    [ $ref_rc = 0 ] && [ -f "$tmp/ref/checkpoint.h5" ] || { cat "$tmp/ref.err"; return 1; }
    [ $nref_rc = 0 ] && [ -f "$tmp/nref/checkpoint.h5" ] || { cat "$tmp/nref.err"; return 1; }
}

ranks_give_identical_checkpoints() { # REF SELECTION
    local d=$tmp/r3-$2
    evolven 3 --set neat.selection=$2 --out "$d" --generations $G >/dev/null 2>"$d.err" ||
        { cat "$d.err"; return 1; }
    cmp "$tmp/$1/checkpoint.h5" "$d/checkpoint.h5" && cmp "$tmp/$1/checkpoint.prev.h5" "$d/checkpoint.prev.h5"
}

# Stopped after 3 generations (the front or the archive then read back
# from the file), continued to G: the same file as the run that never
# stopped.
stop_then_resume_is_identical() { # REF SELECTION
    local d=$tmp/st-$2
    evolve1 --set neat.selection=$2 --out "$d" --generations 3 >/dev/null 2>&1 || return 1
    evolven 2 --set neat.selection=$2 --out "$d" --generations $G --resume >/dev/null 2>"$d.err" ||
        { cat "$d.err"; return 1; }
    cmp "$tmp/$1/checkpoint.h5" "$d/checkpoint.h5"
}

# SIGKILL at a random moment after the first checkpoint, then --resume.
sigkill_then_resume_is_identical() { # REF SELECTION
    local d=$tmp/kill-$2 i
    ASAN_OPTIONS=$mpi_asan setsid timeout -k 5 300 mpirun -n 3 "$bin" evolve "$cfg" --set neat.selection=$2 \
        --quiet --out "$d" --generations $G >/dev/null 2>&1 &
    local pg=$!
    for i in $(seq 600); do
        [ -f "$d/checkpoint.h5" ] && break
        sleep 0.1
    done
    sleep "$(awk -v r=$RANDOM 'BEGIN {printf "%.2f", 0.4 * r / 32768}')"
    kill -KILL -- -"$pg" 2>/dev/null
    wait "$pg" 2>/dev/null
    for i in $(seq 100); do
        pgrep -g "$pg" >/dev/null 2>&1 || break
        sleep 0.1
    done
    pgrep -g "$pg" >/dev/null 2>&1 && { echo "    processes of group $pg still alive after 10 s"; return 1; }
    echo "    killed at generation $("$bin" inspect "$d/checkpoint.h5" | awk '$1 == "generations" {print $2}') of $G"
    evolve1 --set neat.selection=$2 --out "$d" --generations $G --resume >/dev/null 2>"$d.err" ||
        { cat "$d.err"; return 1; }
    cmp "$tmp/$1/checkpoint.h5" "$d/checkpoint.h5"
}

# /history/pareto: mutually non-dominated, no point twice, none at the
# origin; every genome of the last generation (/population, its distances
# with the fitness's penalties) is dominated by or equal to one of its
# points; found in generations 0..G-1; its genome with the largest d1
# exported and evaluated scores its recorded distances bit for bit.
pareto_front_is_the_runs_front() {
    local pen
    pen=$("$bin" config "$cfg" --dump | awk '$1 == "cell_limit_penalty" {print $3}')
    $py - "$tmp/ref/checkpoint.h5" $G "$pen" >"$tmp/front.txt" <<'PYEOF' || return 1
import sys, h5py, numpy as np
f = h5py.File(sys.argv[1], 'r'); G = int(sys.argv[2]); pen = float(sys.argv[3])
h, p = f['history'], f['population']
front = h['pareto/stage_distance'][()]
st = f.attrs['stages']
S = (st.decode() if isinstance(st, bytes) else st).count(':')   # "water:600, land:600"
assert front.ndim == 2 and front.shape[1] == S, front.shape
gen, ids = h['pareto/generation'][()], h['pareto/genome_id'][()]
n = len(front)
assert n >= 2 and len(gen) == n and len(h['pareto/node_offset']) == n + 1, n
assert np.all((gen >= 0) & (gen < G))
dom = lambda a, b: np.all(a >= b) and np.any(a > b)
for i in range(n):
    assert np.any(front[i] > 0), 'a point at the origin'
    for j in range(n):
        assert i == j or not (dom(front[j], front[i]) or np.all(front[j] == front[i])), (i, j)
flags = p['flags'][()]
bad = (flags & (1 | 2)) != 0                   # non-finite, strained: objectives 0
over = np.where((flags & 16) != 0, pen, 1.0)   # over the cell limit: x the penalty
pts = (p['stage_distance'][()] * over[:, None])[~bad]
for q in pts:
    assert any(dom(a, q) or np.all(a == q) for a in front) or np.all(q == 0), q
k = int(np.argmax(front[:, 0]))
print('%d %s' % (ids[k], ','.join(repr(float(v)) for v in front[k])))
sys.stderr.write('    front of %d genomes, found in generations %s\n' % (n, sorted(set(gen.tolist()))))
PYEOF
    local id dist out
    read -r id dist <"$tmp/front.txt"
    "$bin" export "$tmp/ref/checkpoint.h5" --genome "$id" --out "$tmp/front.genome" >/dev/null || return 1
    out=$("$bin" eval "$cfg" --genome "$tmp/front.genome" 2>/dev/null) || return 1
    $py - "$dist" "$out" <<'PYEOF'
import sys
kv = dict(l.split('=', 1) for l in sys.argv[2].split() if '=' in l)
want = [float(v) for v in sys.argv[1].split(',')]
got = [float(kv['stage%d_distance' % (k + 1)]) for k in range(len(want))]
assert want == got, 'front %r, eval %r' % (want, got)
PYEOF
}

# A life of three scored stages: three objectives, a front of n x 3.
nsga2_three_stages_front() {
    evolve1 "${nsga[@]}" --set "eval.stages=water:300, land:300, water:300" --out "$tmp/s3" \
        --generations 4 >/dev/null 2>"$tmp/s3.err" || { cat "$tmp/s3.err"; return 1; }
    $py - "$tmp/s3/checkpoint.h5" <<'PYEOF'
import sys, h5py, numpy as np
front = h5py.File(sys.argv[1], 'r')['history/pareto/stage_distance'][()]
assert front.ndim == 2 and front.shape[1] == 3 and len(front) >= 2, front.shape
dom = lambda a, b: np.all(a >= b) and np.any(a > b)
assert not any(dom(a, b) for a in front for b in front)
sys.stderr.write('    front of %d genomes over 3 stages\n' % len(front))
PYEOF
}

# /novelty: the archive of generations 0..G-2 (a checkpoint holds it as
# it was before its last generation was scored), grown from empty, its
# threshold stepped; its entries of generation G-2 are the behaviours
# (stage_dx, stage_dy) /population of checkpoint.prev.h5 (generation
# G-1, so the population of G-2) holds for those genomes, bit for bit.
novelty_archive_is_in_the_checkpoint() {
    $py - "$tmp/nref/checkpoint.h5" "$tmp/nref/checkpoint.prev.h5" $G <<'PYEOF'
import sys, h5py, numpy as np
f, prev, G = h5py.File(sys.argv[1], 'r'), h5py.File(sys.argv[2], 'r'), int(sys.argv[3])
v = f['novelty']
beh, ids, gen = v['behaviour'][()], v['genome_id'][()], v['generation'][()]
S = f['population/stage_distance'].shape[1]
assert beh.ndim == 2 and beh.shape == (len(ids), 2 * S) and len(gen) == len(ids), beh.shape
assert len(ids) >= 2 and np.all((gen >= 0) & (gen <= G - 2)) and np.all(np.diff(gen) >= 0)
assert len(v['threshold']) == 1 and v['threshold'][0] > 0 and len(v['stall']) == 1
pp = prev['population']
row = {int(g): i for i, g in enumerate(pp['genome_id'][()])}
last = np.flatnonzero(gen == G - 2)
for a in last:
    i = row[int(ids[a])]
    want = np.ravel(np.c_[pp['stage_dx'][i], pp['stage_dy'][i]])
    assert np.array_equal(beh[a], want), (ids[a], beh[a], want)
assert f['population/stage_dx'].shape == f['population/stage_distance'].shape
sys.stderr.write('    %d behaviours archived (%d in generation %d), threshold %.3g\n'
                 % (len(ids), len(last), G - 2, v['threshold'][0]))
PYEOF
}

# What a worker measured travels exactly: `eval` of a genome of the last
# generation prints the stage_dx, stage_dy /population holds for it.
eval_prints_the_stored_behaviour() {
    local id
    id=$($py -c "import h5py; print(int(h5py.File('$tmp/nref/checkpoint.h5', 'r')['population/genome_id'][0]))") || return 1
    "$bin" export "$tmp/nref/checkpoint.h5" --genome "$id" --out "$tmp/nov.genome" >/dev/null || return 1
    "$bin" eval "$cfg" --genome "$tmp/nov.genome" >"$tmp/nov.eval" 2>/dev/null || return 1
    $py - "$tmp/nref/checkpoint.h5" "$tmp/nov.eval" <<'PYEOF'
import sys, h5py
p = h5py.File(sys.argv[1], 'r')['population']
kv = dict(l.split('=', 1) for l in open(sys.argv[2]).read().split() if '=' in l)
S = p['stage_dx'].shape[1]
got = [float(kv['stage%d_%s' % (k + 1, c)]) for k in range(S) for c in ('dx', 'dy')]
want = [float(p['stage_%s' % c][0][k]) for k in range(S) for c in ('dx', 'dy')]
assert got == want, (got, want)
assert any(w != 0 for w in want) or p['flags'][0] != 0, 'a clean run that did not move: shows nothing'
PYEOF
}

# The key's default written out is the run without it: the same hash, the
# same bytes, no front; nsga2 is another run identity.
fitness_default_is_the_run_without_the_key() {
    local h0 h1 h2
    h0=$("$bin" config "$cfg" --hash) && h1=$("$bin" config "$cfg" --hash --set neat.selection=fitness) &&
        h2=$("$bin" config "$cfg" --hash "${nsga[@]}") || return 1
    [ "$h0" = "$h1" ] && [ "$h0" != "$h2" ] || { echo "    hashes $h0 $h1 $h2"; return 1; }
    evolve1 --out "$tmp/f0" --generations 3 >/dev/null 2>&1 &&
        evolve1 --set neat.selection=fitness --out "$tmp/f1" --generations 3 >/dev/null 2>&1 || return 1
    cmp "$tmp/f0/checkpoint.h5" "$tmp/f1/checkpoint.h5" || return 1
    $py -c "
import h5py, sys
f = h5py.File('$tmp/f0/checkpoint.h5', 'r')
sys.exit('pareto' in f['history'] or 'novelty' in f or 'stage_dx' in f['population'])" ||
        { echo "    a fitness run has /history/pareto, /novelty or stage_dx"; return 1; }
    # a fitness run's checkpoint is not resumed as nsga2 (nor the other way)
    cp -r "$tmp/f0" "$tmp/f2"
    it_expect_fail 2 "config hash [0-9a-f]{16}, this run's config hashes to [0-9a-f]{16}" \
        "$bin" evolve "$cfg" --quiet "${nsga[@]}" --out "$tmp/f2" --resume
}

bad_values_are_one_line() {
    it_expect_fail 2 "\[neat\] selection: expected one of fitness\|nsga2\|novelty, found 'nsga3'" \
        "$bin" evolve "$cfg" --quiet --set neat.selection=nsga3 --out "$tmp/bad" || return 1
    it_expect_fail 2 "\[neat\] novelty_k: value 0 out of range \[1, 1e\+06\]" \
        "$bin" evolve "$cfg" --quiet "${nov[@]}" --set neat.novelty_k=0 --out "$tmp/bad" || return 1
    it_expect_fail 2 "\[neat\] novelty_threshold: expected a number, found 'far'" \
        "$bin" evolve "$cfg" --quiet "${nov[@]}" --set neat.novelty_threshold=far --out "$tmp/bad" || return 1
    [ ! -e "$tmp/bad/checkpoint.h5" ]
}

it_check test_select_reference_runs_finish reference_runs_finish
it_check test_select_nsga2_ranks_give_identical_checkpoints ranks_give_identical_checkpoints ref nsga2
it_check test_select_nsga2_stop_then_resume_is_identical stop_then_resume_is_identical ref nsga2
it_check test_select_nsga2_sigkill_then_resume_is_identical sigkill_then_resume_is_identical ref nsga2
it_check test_select_pareto_front_is_the_runs_front pareto_front_is_the_runs_front
it_check test_select_nsga2_three_stages_front nsga2_three_stages_front
it_check test_select_novelty_ranks_give_identical_checkpoints ranks_give_identical_checkpoints nref novelty
it_check test_select_novelty_stop_then_resume_is_identical stop_then_resume_is_identical nref novelty
it_check test_select_novelty_sigkill_then_resume_is_identical sigkill_then_resume_is_identical nref novelty
it_check test_select_novelty_archive_is_in_the_checkpoint novelty_archive_is_in_the_checkpoint
it_check test_select_eval_prints_the_stored_behaviour eval_prints_the_stored_behaviour
it_check test_select_fitness_default_is_the_run_without_the_key fitness_default_is_the_run_without_the_key
it_check test_select_bad_values_are_one_line bad_values_are_one_line
it_summary
