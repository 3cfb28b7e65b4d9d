#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# it_evolve.sh BUILD - `metamorph evolve` end to end (configs/tiny.ini):
# identical checkpoints with 1, 2, 3 and 5 ranks; SIGKILL at a random
# moment + --resume == the uninterrupted run; signals give exit 99 and a
# valid checkpoint; refused starts say one line and change nothing; h5py
# reads every dataset of the documented schema; inspect and export.
# Every run is under `timeout`.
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
# configs/tiny.ini is small enough for sanitized builds too; extra --set
# overrides for every run can go here.
extra=()
G=5

evolve1() { timeout -k 5 300 "$bin" evolve "$cfg" "${extra[@]}" --quiet "$@"; }
evolven() { # ranks, args...
    local n=$1
    shift
    ASAN_OPTIONS=$mpi_asan timeout -k 5 300 mpirun -n "$n" "$bin" evolve "$cfg" "${extra[@]}" --quiet "$@"
}
digest() { (cd "$1" && find . -type f | sort | xargs sha256sum); }

# The reference: serial, G generations.
evolve1 --out "$tmp/ref" --generations $G >/dev/null 2>"$tmp/ref.err"
ref_rc=$?

reference_run_finishes() {
    [ $ref_rc = 0 ] && [ -f "$tmp/ref/checkpoint.h5" ] && [ -f "$tmp/ref/checkpoint.prev.h5" ] &&
        [ "$(wc -l <"$tmp/ref/timings.csv")" = $((G + 1)) ] || { cat "$tmp/ref.err"; return 1; }
}

# One numbering (docs/evolve.md, "Generations"): the progress line, the
# history, timings.csv and inspect all name generation g the same; counts
# are counts.
one_generation_numbering() {
    local d=$tmp/num out
    out=$(timeout -k 5 300 "$bin" evolve "$cfg" "${extra[@]}" --out "$d" --generations 2 2>"$d.err") ||
        { cat "$d.err"; return 1; }
    [ "$(awk '{print $1, $2, $3}' <<<"$out")" = "gen 0 (1/2)"$'\n'"gen 1 (2/2)" ] ||
        { echo "    progress lines: $out"; return 1; }
    [ "$(cut -d, -f1 "$d/timings.csv" | tail -n +2 | tr '\n' ' ')" = "0 1 " ] ||
        { echo "    timings.csv generations:"; cat "$d/timings.csv"; return 1; }
    /usr/bin/python3 - "$d/checkpoint.h5" <<'PYEOF' || return 1
import sys, h5py
with h5py.File(sys.argv[1], "r") as f:
    assert list(f["history/generation"][:]) == [0, 1], f["history/generation"][:]
    assert int(f.attrs["generation"]) == 2, f.attrs["generation"]
    assert 0 <= int(f["champion/generation"][0]) <= 1
PYEOF
    "$bin" inspect "$d/checkpoint.h5" | grep -qx 'generations      2 (0..1 done)' ||
        { echo "    inspect: $("$bin" inspect "$d/checkpoint.h5")"; return 1; }
    out=$(timeout -k 5 300 "$bin" evolve "$cfg" "${extra[@]}" --out "$d" --generations 2 --resume 2>&1)
    grep -q "has 2 generations done (0..1), the run stops at 2: nothing to do" <<<"$out" ||
        { echo "    resume at the end: $out"; return 1; }
}

ranks_give_identical_checkpoints() {
    local n
    for n in 2 3 5; do
        evolven $n --out "$tmp/r$n" --generations $G >/dev/null 2>"$tmp/r$n.err" ||
            { echo "    $n ranks failed:"; cat "$tmp/r$n.err"; return 1; }
        cmp "$tmp/ref/checkpoint.h5" "$tmp/r$n/checkpoint.h5" || { echo "    $n ranks differ"; return 1; }
        cmp "$tmp/ref/checkpoint.prev.h5" "$tmp/r$n/checkpoint.prev.h5" || return 1
    done
}

# Waits (up to 60 s) for DIR/checkpoint.h5: then every rank is past its
# start-up (a generation was evaluated), so a signal meets the handlers.
wait_for_checkpoint() {
    local i
    for i in $(seq 600); do
        [ -f "$1/checkpoint.h5" ] && return 0
        sleep 0.1
    done
    return 1
}

sigkill_then_resume_is_identical() {
    local t d rc GK=12
    # its own, longer reference, so a random moment falls inside the run
    evolve1 --out "$tmp/ref12" --generations $GK >/dev/null 2>&1 || return 1
    for t in 1 2 3; do
        d=$tmp/kill$t
        ASAN_OPTIONS=$mpi_asan setsid timeout -k 5 300 mpirun -n 3 "$bin" evolve "$cfg" "${extra[@]}" \
            --quiet --out "$d" --generations $GK >/dev/null 2>&1 &
        local pg=$!
        # a random moment: during start-up or the first generation (t = 1),
        # else up to 0.6 s after the first checkpoint (12 generations take
        # about 1 s under mpirun here)
        local at
        if [ $t = 1 ]; then
            at=$(awk -v r=$RANDOM 'BEGIN {printf "%.2f", 0.8 * r / 32768}')
        else
            wait_for_checkpoint "$d"
            at=$(awk -v r=$RANDOM 'BEGIN {printf "%.2f", 0.6 * r / 32768}')
        fi
        sleep "$at"
        kill -KILL -- -"$pg" 2>/dev/null
        wait "$pg" 2>/dev/null
        # every rank of the killed group gone (at most 10 s), not a fixed pause
        local k
        for k in $(seq 100); do
            pgrep -g "$pg" >/dev/null 2>&1 || break
            sleep 0.1
        done
        pgrep -g "$pg" >/dev/null 2>&1 && { echo "    kill $t: processes of group $pg still alive after 10 s"; return 1; }
        local gen_at_kill="none"
        [ -f "$d/checkpoint.h5" ] && gen_at_kill=$("$bin" inspect "$d/checkpoint.h5" | awk '$1 == "generations" {print $2}')
        echo "    kill $t at +${at}s (checkpoint on disk: generation $gen_at_kill)"
        evolven 2 --out "$d" --generations $GK --resume >/dev/null 2>"$d.err"
        rc=$?
        [ $rc = 0 ] || { echo "    resume exit $rc:"; cat "$d.err"; return 1; }
        cmp "$tmp/ref12/checkpoint.h5" "$d/checkpoint.h5" || return 1
        [ ! -e "$d/checkpoint.h5.tmp" ] || { echo "    temporary file left"; return 1; }
    done
}

signal_gives_99_and_valid_checkpoint() {
    local sig d rc gen
    for sig in USR1 TERM INT; do
        d=$tmp/sig$sig
        if [ $sig = USR1 ]; then # under mpirun (it forwards USR1 to the ranks)
            ASAN_OPTIONS=$mpi_asan timeout -k 5 300 mpirun -n 3 "$bin" evolve "$cfg" "${extra[@]}" --quiet \
                --out "$d" --generations 100000 >/dev/null 2>"$d.err" &
        else # one process (mpirun itself aborts the job on TERM / INT: see docs/evolve.md, Signals)
            timeout -k 5 300 "$bin" evolve "$cfg" "${extra[@]}" --quiet --out "$d" --generations 100000 \
                >/dev/null 2>"$d.err" &
        fi
        local t=$!
        wait_for_checkpoint "$d" || { echo "    SIG$sig: no checkpoint within 60 s"; kill $t; return 1; }
        kill -$sig "$(pgrep -P $t)"
        wait $t
        rc=$?
        [ $rc = 99 ] || { echo "    SIG$sig: exit $rc"; cat "$d.err"; return 1; }
        gen=$("$bin" inspect "$d/checkpoint.h5" | awk '$1 == "generations" {print $2}')
        [ -n "$gen" ] && [ "$gen" -ge 1 ] && [ "$gen" -lt 100000 ] || { echo "    SIG$sig: generation '$gen'"; return 1; }
        grep -q "stop requested: checkpoint after generation $((gen - 1)) written ($gen of [0-9]* generations done)" "$d.err" || { cat "$d.err"; return 1; }
        echo "    SIG$sig: exit 99, checkpoint of $gen generations"
    done
}

# --stop-file: the file appearing stops the run as a signal does (exit 99,
# a checkpoint after the generation), and it is honoured even when it is
# there before the first generation (a signal that came too early for a
# handler); removed, the run resumes to the same checkpoint as the
# uninterrupted reference. The file is never touched by evolve.
stop_file_gives_99_and_resumes_identical() {
    local d=$tmp/stopfile f=$tmp/stopfile.stop rc gen sum
    evolven 3 --out "$d" --generations 100000 --stop-file "$f" >/dev/null 2>"$d.err" &
    local t=$!
    wait_for_checkpoint "$d" || { echo "    no checkpoint within 60 s"; kill $t; return 1; }
    : >"$f"
    wait $t
    rc=$?
    [ $rc = 99 ] || { echo "    exit $rc"; cat "$d.err"; return 1; }
    [ -e "$f" ] || { echo "    the stop file was removed"; return 1; }
    gen=$("$bin" inspect "$d/checkpoint.h5" | awk '$1 == "generations" {print $2}')
    [ -n "$gen" ] && [ "$gen" -ge 1 ] && [ "$gen" -lt 100000 ] || { echo "    generation '$gen'"; return 1; }
    grep -q "stop requested ($f exists): checkpoint after generation $((gen - 1)) written ($gen of 100000 generations done)" "$d.err" ||
        { cat "$d.err"; return 1; }
    # there at the start: nothing done, the checkpoint as it was
    sum=$(digest "$d")
    evolve1 --out "$d" --generations 100000 --resume --stop-file "$f" >/dev/null 2>"$d.err"
    rc=$?
    [ $rc = 99 ] && [ "$(digest "$d")" = "$sum" ] || { echo "    resume with the file: exit $rc"; cat "$d.err"; return 1; }
    grep -q "stop requested ($f exists) before generation $gen: the checkpoint stands" "$d.err" || { cat "$d.err"; return 1; }
    evolve1 --out "$tmp/stopfresh" --generations $G --stop-file "$f" >/dev/null 2>"$tmp/stopfresh.err"
    rc=$?
    [ $rc = 99 ] && [ ! -e "$tmp/stopfresh/checkpoint.h5" ] &&
        grep -q "stop requested ($f exists) before the first generation: no checkpoint written" "$tmp/stopfresh.err" ||
        { echo "    fresh run with the file: exit $rc"; cat "$tmp/stopfresh.err"; return 1; }
    rm -f "$f"
    evolve1 --out "$d" --generations $((gen + 2)) --resume --stop-file "$f" >/dev/null 2>"$d.err" ||
        { cat "$d.err"; return 1; }
    evolve1 --out "$tmp/stopref" --generations $((gen + 2)) >/dev/null 2>"$tmp/stopref.err" ||
        { cat "$tmp/stopref.err"; return 1; }
    cmp "$tmp/stopref/checkpoint.h5" "$d/checkpoint.h5" || return 1
}

# refused starts: one line, exit 2, nothing on disk changed
refuse_case() { # dir pattern args...
    local d=$1 pat=$2
    shift 2
    local before after
    before=$(digest "$d")
    it_expect_fail 2 "$pat" "$bin" evolve "$cfg" "${extra[@]}" --quiet --out "$d" "$@" || return 1
    after=$(digest "$d")
    [ "$before" = "$after" ] || { echo "    files changed"; return 1; }
}

refuses_existing_run_without_resume() {
    cp -r "$tmp/ref" "$tmp/ex"
    refuse_case "$tmp/ex" "holds a checkpoint.*--resume.*nothing was overwritten"
}
refuses_other_config() {
    cp -r "$tmp/ref" "$tmp/oc"
    refuse_case "$tmp/oc" "config hash [0-9a-f]{16}, this run's config hashes to [0-9a-f]{16}" \
        --resume --set run.seed=77
}
refuses_truncated_and_offers_previous() {
    cp -r "$tmp/ref" "$tmp/tr"
    truncate -s $(($(stat -c %s "$tmp/tr/checkpoint.h5") / 2)) "$tmp/tr/checkpoint.h5"
    refuse_case "$tmp/tr" "checkpoint.h5: truncated.*previous checkpoint .*checkpoint.prev.h5 \($((G - 1)) generations done\) is intact" \
        --resume
}
refuses_flipped_bytes() {
    cp -r "$tmp/ref" "$tmp/fl"
    local size
    size=$(stat -c %s "$tmp/fl/checkpoint.h5")
    $py - "$tmp/fl/checkpoint.h5" "$size" <<'PYEOF'
import sys
p, n = sys.argv[1], int(sys.argv[2])
with open(p, 'r+b') as f:
    for at in (n // 3, n // 2, n - 10):
        f.seek(at); b = f.read(1); f.seek(at); f.write(bytes([b[0] ^ 0x5a]))
PYEOF
    refuse_case "$tmp/fl" "checkpoint.h5: corrupt: checksum.*previous checkpoint" --resume
}
# A checkpoint of the format before per-stage results (version 2): sealed
# and intact, refused with one line naming both versions.
refuses_older_format_version() {
    cp -r "$tmp/ref" "$tmp/ov"
    $py - "$tmp/ov/checkpoint.h5" <<'PYEOF' || return 1
import sys, h5py
p = sys.argv[1]
with h5py.File(p, 'r+') as f:
    f.attrs.modify('format_version', 2)
img = bytearray(open(p, 'rb').read())
h = 0xcbf29ce484222325
for b in img[512:]:  # the seal: FNV-1a 64 of every byte after the 512-byte user block
    h = ((h ^ b) * 0x100000001b3) & 0xffffffffffffffff
seal = b'metamorph-seal 1\nsize %d\nfnv1a64 %016x\n' % (len(img), h)
img[:512] = seal + bytes(512 - len(seal))
open(p, 'wb').write(img)
PYEOF
    refuse_case "$tmp/ov" "checkpoint.h5: checkpoint format version 2, this build reads version 3" --resume
}
refuses_foreign_hdf5() {
    mkdir -p "$tmp/fo"
    $py -c "import h5py, numpy; f = h5py.File('$tmp/fo/checkpoint.h5', 'w'); f['x'] = numpy.arange(5); f.attrs['format'] = 'somebody-else'" ||
        return 1
    refuse_case "$tmp/fo" "checkpoint.h5: an HDF5 file of another format \(format 'somebody-else'" --resume
}

h5py_reads_every_dataset_of_the_schema() {
    $py - "$tmp/ref/checkpoint.h5" $G <<'PYEOF'
import sys, h5py, numpy as np
f = h5py.File(sys.argv[1], 'r'); G = int(sys.argv[2])
n = [0]
def visit(name, obj):
    if isinstance(obj, h5py.Dataset):
        obj[()]; n[0] += 1
f.visititems(visit)
a = f.attrs
assert a['format'] in (b'metamorph-checkpoint', 'metamorph-checkpoint')
assert int(a['format_version']) == 3 and int(a['generation']) == G
for k in ('config_hash', 'config_text', 'config_resolved', 'git_rev', 'scenario', 'stages'):
    assert k in a, k
st = a['stages'].decode() if isinstance(a['stages'], bytes) else str(a['stages'])
S = len(st.split(','))
assert S == 2, a['stages']
tables = ['node_offset', 'conn_offset', 'node_id', 'node_kind', 'node_act', 'conn_innov', 'conn_in',
          'conn_out', 'conn_weight', 'conn_enabled', 'genome_id']
p = f['population']; N = len(p['genome_id'])
for k in tables + ['fitness', 'd1', 'd2', 'flags', 'cells_larva', 'cells_adult', 'cells_added',
                   'cells_removed', 'cells_created', 'size_ratio', 'species']:
    assert k in p, 'population/' + k
for k in ['fitness', 'd1', 'd2', 'flags', 'species', 'size_ratio']:
    assert len(p[k]) == N, k
# per stage: genomes x stages; stage 1 is the larva, stage 2 the adult
for k in ['stage_distance', 'stage_cells', 'stage_added', 'stage_removed', 'stage_flags']:
    assert p[k].shape == (N, S), 'population/' + k
assert np.array_equal(p['stage_distance'][:, 0], p['d1'][()]) and np.array_equal(p['stage_distance'][:, 1], p['d2'][()])
assert np.array_equal(p['stage_cells'][:, 0], p['cells_larva'][()]) and np.array_equal(p['stage_added'][:, 1], p['cells_added'][()])
assert np.array_equal(p['stage_removed'][:, 1], p['cells_removed'][()])
assert np.array_equal(p['stage_added'][()].sum(axis=1) + 1, p['cells_created'][()])
assert len(p['node_offset']) == N + 1 and p['node_offset'][-1] == len(p['node_id'])
c = f['champion']
for k in tables + ['fitness', 'd1', 'd2']:
    assert k in c, 'champion/' + k
assert c['stage_distance'].shape == (1, S)
h = f['history']
for k in ['generation', 'best_fitness', 'mean_fitness', 'best_d1', 'best_d2', 'n_species',
          'best_cells_larva', 'best_cells_adult', 'best_cells_added', 'best_cells_removed',
          'best_cells_created', 'best_size_ratio', 'mean_cells_added', 'mean_cells_removed',
          'mean_size_ratio', 'champion_quarter_d1', 'champion_quarter_d2', 'champion_step_error_d1',
          'champion_step_error_d2']:
    assert len(h[k]) == G, 'history/' + k
assert list(h['generation'][()]) == list(range(G))
for k in ['best_stage_distance', 'best_stage_cells', 'best_stage_added', 'best_stage_removed',
          'mean_stage_added', 'mean_stage_removed', 'champion_quarter_stage_distance',
          'champion_step_error_stage']:
    assert h[k].shape == (G, S), 'history/' + k
assert np.array_equal(h['best_stage_added'][:, 1], h['best_cells_added'][()])
assert np.array_equal(h['mean_stage_added'][:, 1], h['mean_cells_added'][()])
assert np.array_equal(h['champion_quarter_stage_distance'][:, 0], h['champion_quarter_d1'][()])
for k in tables:
    assert k in h['champion'], 'history/champion/' + k
assert len(h['champion/genome_id']) == G and len(h['champion/node_offset']) == G + 1
assert abs(c['fitness'][0] - h['best_fitness'][()].max()) == 0  # the best-ever is a generation's best
assert np.all(h['best_fitness'][()] >= h['mean_fitness'][()])
assert len(f['neat']) > 0
print('    %d datasets read' % n[0])
PYEOF
}

inspect_prints_the_summary() {
    local out
    out=$("$bin" inspect "$tmp/ref/checkpoint.h5") || return 1
    for k in "format +metamorph-checkpoint 3" "generations +$G \\(0\\.\\.$((G - 1)) done\\)" "config hash +[0-9a-f]{16}" \
        "best fitness +[0-9.e+-]+" "population size +[0-9]+" "history length +$G" \
        "stages +water:600, land:600" "stage 1 water +champion distance [0-9.e+-]+; last generation's best: [0-9]+ cells \(\+[0-9]+, -[0-9]+\), step error [0-9.e+-]+" \
        "stage 2 land +champion distance .*"; do
        grep -qE "^$k\$" <<<"$out" || { echo "    no line '$k' in: $out"; return 1; }
    done
    it_expect_fail 1 "none.h5: cannot open" "$bin" inspect "$tmp/none.h5" || return 1
    printf 'not hdf5\n' >"$tmp/text.h5"
    it_expect_fail 2 "text.h5: no metamorph seal" "$bin" inspect "$tmp/text.h5"
}

export_then_eval_gives_the_champion_fitness() {
    "$bin" export "$tmp/ref/checkpoint.h5" --out "$tmp/champ.genome" >/dev/null || return 1
    it_expect_fail 2 "exists; not overwritten" "$bin" export "$tmp/ref/checkpoint.h5" --out "$tmp/champ.genome" || return 1
    local want got
    want=$("$bin" inspect "$tmp/ref/checkpoint.h5" | awk '/^best fitness/ {print $3}')
    got=$("$bin" eval "$cfg" "${extra[@]}" --genome "$tmp/champ.genome" 2>/dev/null | awk -F= '/^fitness=/ {print $2}')
    # both printed with %.17g: the same double prints the same text
    [ -n "$want" ] && [ "$want" = "$got" ] || { echo "    champion $want, eval $got"; return 1; }
}

# The step guard: every row of /history holds the generation's champion
# re-scored at a quarter of the step, and that is what `eval` gives the
# champion with [sim] dt_scale = 0.25, bit for bit; the rank-count and
# resume tests above cover these columns too (they cmp whole files).
step_guard_is_a_quarter_step_eval() {
    local g=$((G - 1))
    $py - "$tmp/ref/checkpoint.h5" $g > "$tmp/guard.txt" <<'PYEOF' || return 1
import sys, h5py, numpy as np
h = h5py.File(sys.argv[1], 'r')['history']
for k in ('champion_quarter_d1', 'champion_quarter_d2', 'champion_step_error_d1', 'champion_step_error_d2',
          'champion_quarter_stage_distance', 'champion_step_error_stage'):
    assert len(h[k]) == len(h['generation']) and np.all(~np.isnan(h[k][()])), k + ' missing or NaN'
g = int(sys.argv[2])
q = h['champion_quarter_stage_distance'][g]
print('%r %r %d %r %r' % (float(h['champion_quarter_d1'][g]), float(h['champion_quarter_d2'][g]),
                          int(h['champion/genome_id'][g]), float(q[0]), float(q[1])))
PYEOF
    local q1 q2 id s1 s2
    read -r q1 q2 id s1 s2 < "$tmp/guard.txt"
    "$bin" export "$tmp/ref/checkpoint.h5" --genome "$id" --out "$tmp/guard.genome" >/dev/null || return 1
    local out
    out=$("$bin" eval "$cfg" "${extra[@]}" --genome "$tmp/guard.genome" --set sim.dt_scale=0.25 2>/dev/null) || return 1
    $py - "$q1" "$q2" "$out" "$s1" "$s2" <<'PYEOF' || return 1
import sys
q1, q2, s1, s2 = float(sys.argv[1]), float(sys.argv[2]), float(sys.argv[4]), float(sys.argv[5])
kv = dict(l.split('=', 1) for l in sys.argv[3].split('\n') if '=' in l)
d1, d2 = float(kv['d1']), float(kv['d2'])
assert (d1, d2) == (q1, q2), 'history %r %r, eval at dt_scale 0.25 %r %r' % (q1, q2, d1, d2)
e1, e2 = float(kv['stage1_distance']), float(kv['stage2_distance'])
assert (e1, e2) == (s1, s2), 'history stages %r %r, eval at dt_scale 0.25 %r %r' % (s1, s2, e1, e2)
PYEOF
}

# A run whose champion changes by more than [run] step_guard_warn says so
# in one line per generation; the warning changes nothing in the files.
step_guard_warns_past_its_bound() {
    evolve1 --out "$tmp/warn" --generations $G --set run.step_guard_warn=1e-12 >/dev/null 2>"$tmp/warn.err" || return 1
    [ "$(grep -c 'at a quarter of the step: its score is partly a numerical artefact' "$tmp/warn.err")" -ge 1 ] ||
        { echo "    no warning:"; cat "$tmp/warn.err"; return 1; }
    cmp "$tmp/ref/checkpoint.h5" "$tmp/warn/checkpoint.h5" || { echo "    the bound changed the checkpoint"; return 1; }
}

invalid_bodies_score_zero_and_the_run_goes_on() {
    $py - "$tmp/ref/checkpoint.h5" <<'PYEOF'
import sys, h5py, numpy as np
p = h5py.File(sys.argv[1], 'r')['population']
flags, fit = p['flags'][()], p['fitness'][()]
invalid = (flags & (4 | 8)) == (4 | 8)   # neither larva nor adult is a body
assert invalid.any(), 'no invalid body in this population: the test shows nothing'
assert np.all(fit[invalid] == 0) and np.all(np.isfinite(fit))
print('    %d of %d genomes had no valid body' % (invalid.sum(), len(fit)))
PYEOF
}

it_check test_evolve_reference_run_finishes reference_run_finishes
it_check test_evolve_one_generation_numbering one_generation_numbering
it_check test_evolve_ranks_give_identical_checkpoints ranks_give_identical_checkpoints
it_check test_evolve_sigkill_then_resume_is_identical sigkill_then_resume_is_identical
it_check test_evolve_signal_gives_99_and_valid_checkpoint signal_gives_99_and_valid_checkpoint
it_check test_evolve_stop_file_gives_99_and_resumes_identical stop_file_gives_99_and_resumes_identical
it_check test_evolve_refuses_existing_run_without_resume refuses_existing_run_without_resume
it_check test_evolve_refuses_other_config refuses_other_config
it_check test_evolve_refuses_truncated_and_offers_previous refuses_truncated_and_offers_previous
it_check test_evolve_refuses_flipped_bytes refuses_flipped_bytes
it_check test_evolve_refuses_older_format_version refuses_older_format_version
it_check test_evolve_refuses_foreign_hdf5 refuses_foreign_hdf5
it_check test_evolve_h5py_reads_every_dataset_of_the_schema h5py_reads_every_dataset_of_the_schema
it_check test_evolve_inspect_prints_the_summary inspect_prints_the_summary
it_check test_evolve_export_then_eval_gives_the_champion_fitness export_then_eval_gives_the_champion_fitness
it_check test_evolve_step_guard_is_a_quarter_step_eval step_guard_is_a_quarter_step_eval
it_check test_evolve_step_guard_warns_past_its_bound step_guard_warns_past_its_bound
it_check test_evolve_invalid_bodies_score_zero_and_the_run_goes_on invalid_bodies_score_zero_and_the_run_goes_on
it_summary
