#!/usr/bin/env bash
# it_slurm.sh BUILD - slurm/ against a real Slurm on this machine.
#
# Starts slurmctld + slurmd under a temporary folder (slurm/local-cluster.sh),
# runs an uninterrupted reference of every (scenario, seed) directly with
# mpirun (no Slurm), submits a tiny campaign (2 scenarios x 2 seeds,
# configs/tiny.ini, 2 ranks per run) with slurm/submit, sends every run the
# batch-shell USR1 that --signal=B:USR1@margin sends at a time limit
# (`scancel --batch --signal=USR1`, once its first checkpoint exists), skips
# the ~120 s requeue delay, waits, and checks: every run complete; at least
# one run checkpointed on the signal (exit 99), was requeued by
# `scontrol requeue` and resumed with SLURM_RESTART_COUNT >= 1; each final
# checkpoint byte-identical (cmp) to the reference of its seed; the summary
# job ran after the array (afterok); a re-submission skips every finished
# run and changes nothing; every daemon started here is gone afterwards.
#
# Uses BUILD/metamorph evolve; while evolve is not built (or with
# MM_IT_SLURM_STANDIN=1) it uses tests/slurm-standin.sh instead and says so.
# Every wait is bounded (MM_IT_SLURM_TIMEOUT seconds for the campaign,
# default 420); the daemons are stopped on every exit path.
# Prints cmocka-style summary lines for tests/run.sh.
set -u
build=${1:-build}
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/.." && pwd)
# shellcheck source=../tools/mpi-env.sh
source "$root/tools/mpi-env.sh"
# With a sanitizer build: Open MPI's own allocations are reported as leaks
# at exit (every frame in libmpi/libopen-pal), which would fail every run;
# metamorph's leaks are the unit tests' business. Later options win.
export ASAN_OPTIONS=${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0
[ -d "$build" ] || build=$root/$build
build=$(cd "$build" 2>/dev/null && pwd) || { echo "it_slurm: no build folder $1" >&2; exit 1; }

passed=0
failed=()
run_test() { echo "[ RUN      ] $1"; }
ok() { echo "[       OK ] $1"; passed=$((passed + 1)); }
bad() { echo "it_slurm: $1: $2"; echo "[  FAILED  ] $1"; failed+=("$1"); }
finish() {
    local n=$((passed + ${#failed[@]}))
    echo "[==========] $n test(s) run."
    echo "[  PASSED  ] $passed test(s)."
    if [ ${#failed[@]} -gt 0 ]; then
        echo "[  FAILED  ] ${#failed[@]} test(s), listed below:"
        printf '[  FAILED  ] %s\n' "${failed[@]}"
        exit 1
    fi
    exit 0
}

if [ "$(id -u)" != 0 ]; then
    echo "it_slurm: skipped: slurmd must run as root and this is uid $(id -u)"
    echo "[==========] 0 test(s) run."
    echo "[  PASSED  ] 0 test(s)."
    exit 0
fi

tmp=$(mktemp -d /tmp/mm-it-slurm.XXXXXX)
cluster=$tmp/cluster
daemon_pids=()
# Kills the daemons this test started by the pids it noted at start (the
# folder with their pid files may be gone), then their job steps.
kill_daemons() {
    local p _
    for p in "${daemon_pids[@]}"; do
        tr '\0' ' ' 2>/dev/null <"/proc/$p/cmdline" | grep -q "$cluster/slurm.conf" || continue
        kill -TERM "$p" 2>/dev/null
        for _ in $(seq 1 20); do kill -0 "$p" 2>/dev/null || break; sleep 0.25; done
        kill -KILL "$p" 2>/dev/null
    done
}
cleanup() {
    if [ -n "${SLURM_CONF:-}" ] && [ -f "$SLURM_CONF" ]; then
        scancel --quiet --full "${array_ids[@]:-0}" 2>/dev/null
    fi
    bash "$root/slurm/local-cluster.sh" stop "$cluster" >/dev/null 2>&1
    kill_daemons
    [ -n "$watchdog" ] && kill -KILL "$watchdog" 2>/dev/null
    [ -n "${MM_IT_SLURM_KEEP:-}" ] || rm -rf "$tmp"
}
watchdog=
trap cleanup EXIT
trap 'exit 1' INT TERM
array_ids=()

# ---- the program -----------------------------------------------------------
bin=$build/metamorph
prog=$bin
if [ -n "${MM_IT_SLURM_STANDIN:-}" ] || "$bin" evolve 2>&1 | grep -q 'not built yet'; then
    prog=$here/slurm-standin.sh
    echo "it_slurm: NOTE: using the stand-in tests/slurm-standin.sh (metamorph evolve is not built)"
fi
config=$root/configs/tiny.ini
ranks=2
scenarios="water2land land2water"
seeds="1 2"
# One config per scenario: tiny.ini, and for land2water tiny.ini with
# [eval] scenario = land2water (when this binary has that key).
declare -A cfg=([water2land]=$config [land2water]=$config)
if [ "$prog" = "$bin" ] && "$bin" config "$config" --dump 2>/dev/null | grep -q '^scenario = '; then
    cfg[land2water]=$tmp/tiny-land2water.ini
    awk 'BEGIN {done = 0}
         /^\[/ {sec = $0}
         sec == "[eval]" && /^[ \t]*scenario[ \t]*=/ {next}
         {print}
         $0 == "[eval]" && !done {print "scenario = land2water"; done = 1}
         END {if (!done) print "\n[eval]\nscenario = land2water"}' "$config" >"${cfg[land2water]}"
    "$bin" config "${cfg[land2water]}" --dump 2>/dev/null | grep -q '^scenario = land2water' || {
        echo "it_slurm: cannot make a land2water variant of $config"
        exit 1
    }
fi

# ---- references: uninterrupted, no Slurm, same rank count ------------------
reference() { # SCENARIO SEED GENERATIONS -> ref/SCENARIO/seed-N/checkpoint.h5
    local d=$tmp/ref/$1/seed-$2
    rm -rf "$d"
    mkdir -p "$d"
    timeout --kill-after=5 120 mpirun -np $ranks "$prog" evolve "${cfg[$1]}" --out "$d" \
        --seed "$2" --generations "$3" --quiet >"$d.log" 2>&1
}

run_test test_slurm_reference_runs
# Calibrate the length so that a run is still going when its signal
# arrives: about 4 s between the first checkpoint and the end (at most 80
# generations), from the mean generation time in timings.csv (else the
# whole run's time). The signal takes well under 1 s to arrive.
gens=${MM_IT_SLURM_GENERATIONS:-6}
t0=$(date +%s.%N)
reference water2land 1 "$gens"
rc=$?
t1=$(date +%s.%N)
per=$(awk -F, 'NR > 1 {s += $2; n++} END {if (n) printf "%.6f", s / n}' \
    "$tmp/ref/water2land/seed-1/timings.csv" 2>/dev/null)
[ -n "$per" ] || per=$(echo "($t1 - $t0) / $gens" | bc -l)
if [ -z "${MM_IT_SLURM_GENERATIONS:-}" ]; then
    want=$(echo "g = 4 / $per + 2; if (g > 80) g = 80; scale = 0; g / 1" | bc -l)
    if [ "$want" -gt "$gens" ]; then
        gens=$want
        reference water2land 1 "$gens"
        rc=$?
    fi
fi
echo "it_slurm: $gens generations per run (about $(printf '%.3f' "$per") s each)"
ref_ok=1
[ $rc = 0 ] || ref_ok=0
# the other references side by side (the result does not depend on load)
ref_pids=()
for s in $scenarios; do
    for n in $seeds; do
        [ "$s/$n" = water2land/1 ] && continue
        reference "$s" "$n" "$gens" &
        ref_pids+=($!)
    done
done
for p in "${ref_pids[@]}"; do wait "$p" || ref_ok=0; done
if [ $ref_ok = 1 ]; then ok test_slurm_reference_runs; else
    bad test_slurm_reference_runs "an uninterrupted run failed: $(tail -n 3 "$tmp"/ref/*/*.log | tr '\n' ' ')"
    finish
fi

# ---- the cluster -----------------------------------------------------------
run_test test_slurm_cluster_starts
if out=$(bash "$root/slurm/local-cluster.sh" start "$cluster" 2>&1); then
    export SLURM_CONF=$cluster/slurm.conf
    read -r -a daemon_pids <<<"$(cat "$cluster"/run/slurmctld.pid "$cluster"/run/slurmd.pid | tr '\n' ' ')"
    # A SIGKILL (the suite's timeout --kill-after) skips the EXIT trap: a
    # watchdog stops the daemons when this shell is gone.
    me=$$
    (
        trap '' INT TERM
        while kill -0 "$me" 2>/dev/null; do sleep 2; done
        bash "$root/slurm/local-cluster.sh" stop "$cluster" >/dev/null 2>&1
        kill_daemons
        [ -n "${MM_IT_SLURM_KEEP:-}" ] || rm -rf "$tmp"
    ) </dev/null >/dev/null 2>&1 &
    watchdog=$!
    disown "$watchdog" 2>/dev/null  # no "Killed" job report when cleanup stops it
    ok test_slurm_cluster_starts
else
    bad test_slurm_cluster_starts "$out"
    finish
fi

camp=$tmp/campaign
submit() { # extra args...
    bash "$root/slurm/submit" --campaign "$camp" --scenarios "$scenarios" \
        --config water2land="${cfg[water2land]}" --config land2water="${cfg[land2water]}" \
        --seeds "${seeds// /,}" --tasks-per-run $ranks --time 00:10:00 \
        --signal-margin 60 --generations "$gens" --launcher srun \
        --setup "$root/tools/mpi-env.sh" --bin "$prog" "$@"
}
job_field() { # JOBSPEC FIELD -> value from scontrol -o show job (first record)
    scontrol -o show job "$1" 2>/dev/null | head -1 | tr ' ' '\n' | sed -n "s/^$2=//p"
}
rundir() { # INDEX -> run folder of array index INDEX (scenario-major order)
    local i=$1 ns k=0
    ns=$(echo $seeds | wc -w)
    set -- $scenarios
    shift $((i / ns))
    k=$((i % ns + 1))
    echo "$camp/$1/seed-$(echo $seeds | cut -d' ' -f$k)"
}
ntask=$(($(echo $scenarios | wc -w) * $(echo $seeds | wc -w)))

# Waits until neither the array nor the summary job is pending or running;
# sends each run one USR1 (if SIGNAL=1) once its first checkpoint exists;
# lets requeued tasks start after 5 s instead of after ~120 s.
# Extra fields for that update (the time-limit test gives the resumed
# attempt a longer limit): nudge_extra.
nudge_extra=
wait_campaign() { # ARRAY SUMMARY SIGNAL -> 0, or 1 on timeout
    local arr=$1 sum=$2 sig=$3 deadline i d st reason
    deadline=$((SECONDS + ${MM_IT_SLURM_TIMEOUT:-420}))
    declare -A sent=() seen=()
    while [ $SECONDS -lt $deadline ]; do
        if [ "$sig" = 1 ]; then
            # Signal a run once, while its first attempt is RUNNING and
            # past its first checkpoint (the program's handlers are
            # installed by then). scancel retries "job can not be altered
            # now" for minutes, hence the timeout.
            for i in $(seq 0 $((ntask - 1))); do
                d=$(rundir "$i")
                [ -n "${sent[$i]:-}" ] && continue
                [ -f "$d/checkpoint.h5" ] && [ ! -f "$d/COMPLETE" ] || continue
                [ "$(tail -n 1 "$d/events.log" 2>/dev/null | grep -c 'restart=0 start: ')" = 1 ] || continue
                [ "$(timeout 10 squeue -h -j "${arr}_$i" -o '%T' 2>/dev/null)" = RUNNING ] || continue
                sent[$i]=1
                # in the background: scancel may go on retrying after it
                # delivered, and the loop must keep watching the others
                echo "it_slurm: sending USR1 to the batch shell of ${arr}_$i"
                timeout 10 scancel --batch --signal=USR1 "${arr}_$i" >>"$tmp/scancel.log" 2>&1 &
            done
        fi
        while read -r id st reason; do
            [ -n "$id" ] || continue
            # Not at once: slurmd refuses to launch a job it killed
            # moments ago ("Job N already killed, do not launch batch
            # job") and the task would fail; 5 s is enough.
            if [ "$st" = PENDING ] && [ "$reason" = "(BeginTime)" ]; then
                [ -n "${seen[$id]:-}" ] || seen[$id]=$SECONDS
                if [ $((SECONDS - seen[$id])) -ge 5 ]; then
                    timeout 10 scontrol update jobid="$id" StartTime=now $nudge_extra >/dev/null 2>&1
                    unset "seen[$id]"
                fi
            fi
        done < <(timeout 10 squeue -h -o '%i %T %R' 2>/dev/null)
        # finished = every record in a final state (squeue can miss a
        # task for a moment while it is being requeued)
        if [ -n "$(timeout 10 scontrol -o show job "$arr" 2>/dev/null)" ] &&
            ! { timeout 10 scontrol -o show job "$arr"; [ -z "$sum" ] || timeout 10 scontrol -o show job "$sum"; } 2>/dev/null |
            grep -oE 'JobState=[A-Z_]+' | grep -qvE '=(COMPLETED|FAILED|CANCELLED|TIMEOUT|NODE_FAIL|OUT_OF_MEMORY|BOOT_FAIL|DEADLINE)$'; then
            return 0
        fi
        sleep 0.5
    done
    echo "it_slurm: timeout; queue:"
    squeue 2>&1
    return 1
}

# ---- the campaign ----------------------------------------------------------
run_test test_slurm_campaign_runs_finish
# The summary makes the figures when tools/figures.py exists (not from the
# stand-in's text "checkpoints").
figs=--no-figures
[ "$prog" = "$bin" ] && [ -f "$root/tools/figures.py" ] && figs=
out=$(submit $figs 2>&1)
echo "$out"
arr=$(echo "$out" | sed -n 's/^array \([0-9]*\):.*/\1/p')
sum=$(echo "$out" | sed -n 's/^summary \([0-9]*\):.*/\1/p')
if [ -z "$arr" ] || [ -z "$sum" ]; then
    bad test_slurm_campaign_runs_finish "submit printed no array/summary id"
    finish
fi
array_ids+=("$arr" "$sum")
wait_campaign "$arr" "$sum" 1
waited=$?
msg=
for i in $(seq 0 $((ntask - 1))); do
    d=$(rundir "$i")
    st=$(job_field "${arr}_$i" JobState)
    [ "$st" = COMPLETED ] || msg+=" task $i: state '$st';"
    [ -f "$d/COMPLETE" ] || msg+=" $d: no COMPLETE;"
    # one completion per run, nothing refused, failed or run twice (a
    # requeue of the whole array would restart finished tasks)
    [ "$(grep -c "task=${arr}_$i .* complete\$" "$d/events.log" 2>/dev/null)" = 1 ] ||
        msg+=" task $i: not exactly one 'complete' event;"
    ! grep -qE "task=${arr}_$i .*(refused|fail:|skip:)" "$d/events.log" 2>/dev/null ||
        msg+=" task $i: $(grep -E 'refused|fail:|skip:' "$d/events.log" | head -1);"
done
[ $waited = 0 ] || msg+=" campaign did not finish in ${MM_IT_SLURM_TIMEOUT:-420} s;"
if [ -z "$msg" ]; then ok test_slurm_campaign_runs_finish; else
    bad test_slurm_campaign_runs_finish "$msg"
    for f in "$camp"/*/seed-*/events.log; do echo "== $f"; cat "$f"; done
    for f in "$camp"/*/seed-*/run.log; do echo "== $f"; tail -n 5 "$f"; done
fi

run_test test_slurm_signal_checkpoints_requeues_resumes
# A run that took the signal: its events show the forwarded signal, exit
# 99 and a requeue in attempt 0, then a resume with restart >= 1, then
# complete; Slurm counts the restart too.
n_resumed=0
msg=
for i in $(seq 0 $((ntask - 1))); do
    e=$(rundir "$i")/events.log
    grep -q 'restart=0 checkpointed (exit 99): requeue' "$e" 2>/dev/null || continue
    if ! grep -q 'restart=0 signal USR1: forwarding' "$e"; then
        msg+=" task $i: exit 99 without a forwarded signal;"
        continue
    fi
    if ! grep -qE 'restart=[1-9][0-9]* start: resume' "$e"; then
        msg+=" task $i: requeued but no resume;"
        continue
    fi
    r=$(job_field "${arr}_$i" Restarts)
    if [ "${r:-0}" -lt 1 ]; then
        msg+=" task $i: Slurm shows Restarts=${r:-none};"
        continue
    fi
    n_resumed=$((n_resumed + 1))
done
echo "it_slurm: $n_resumed of $ntask runs checkpointed on USR1, were requeued and resumed"
if [ $n_resumed -ge 1 ] && [ -z "$msg" ]; then ok test_slurm_signal_checkpoints_requeues_resumes; else
    bad test_slurm_signal_checkpoints_requeues_resumes "${msg:- no run was interrupted (runs too short? set MM_IT_SLURM_GENERATIONS)}"
fi

run_test test_slurm_checkpoints_match_uninterrupted
msg=
for s in $scenarios; do
    for n in $seeds; do
        cmp -s "$camp/$s/seed-$n/checkpoint.h5" "$tmp/ref/$s/seed-$n/checkpoint.h5" ||
            msg+=" $s seed $n differs from its uninterrupted run;"
    done
done
if [ -z "$msg" ]; then ok test_slurm_checkpoints_match_uninterrupted; else
    bad test_slurm_checkpoints_match_uninterrupted "$msg"
fi

run_test test_slurm_summary_after_array
# afterok: the summary starts only after the last array task ended.
msg=
st=$(job_field "$sum" JobState)
[ "$st" = COMPLETED ] || msg+=" summary state '$st';"
[ "$(grep -c ' complete ' "$camp/summary.txt" 2>/dev/null)" = "$ntask" ] ||
    msg+=" summary.txt does not list $ntask complete runs;"
if [ -z "$figs" ] && [ ! -s "$camp/figures/fig6_fitness.png" ]; then
    msg+=" no figures/fig6_fitness.png from tools/figures.py ($(tail -n 2 "$camp"/logs/summary-*.out | tr '\n' ' '));"
fi
sstart=$(date -d "$(job_field "$sum" StartTime)" +%s 2>/dev/null || echo 0)
for i in $(seq 0 $((ntask - 1))); do
    tend=$(date -d "$(job_field "${arr}_$i" EndTime)" +%s 2>/dev/null || echo 9999999999)
    [ "$sstart" -ge "$tend" ] || msg+=" summary started before task $i ended;"
done
if [ -z "$msg" ]; then ok test_slurm_summary_after_array; else
    bad test_slurm_summary_after_array "$msg"
fi

run_test test_slurm_resubmit_skips_complete
starts_before=$(cat "$camp"/*/seed-*/events.log | grep -c ' start: ')
sums_before=$(md5sum "$camp"/*/seed-*/checkpoint.h5)
out=$(submit --no-figures 2>&1)
arr2=$(echo "$out" | sed -n 's/^array \([0-9]*\):.*/\1/p')
sum2=$(echo "$out" | sed -n 's/^summary \([0-9]*\):.*/\1/p')
msg=
if [ -z "$arr2" ] || [ -z "$sum2" ]; then
    msg="re-submit printed no ids: $out"
else
    array_ids+=("$arr2" "$sum2")
    wait_campaign "$arr2" "$sum2" 0 || msg+=" re-submitted campaign did not finish;"
    [ "$(cat "$camp"/*/seed-*/events.log | grep -c "task=${arr2}_.* skip: already complete")" = "$ntask" ] ||
        msg+=" not every run was skipped;"
    [ "$(cat "$camp"/*/seed-*/events.log | grep -c ' start: ')" = "$starts_before" ] ||
        msg+=" a finished run was started again;"
    [ "$(md5sum "$camp"/*/seed-*/checkpoint.h5)" = "$sums_before" ] || msg+=" a checkpoint changed;"
    [ "$(job_field "$sum2" JobState)" = COMPLETED ] || msg+=" second summary did not complete;"
fi
if [ -z "$msg" ]; then ok test_slurm_resubmit_skips_complete; else
    bad test_slurm_resubmit_skips_complete "$msg"
fi

run_test test_slurm_time_limit_signal_requeues
# The real thing: Slurm itself sends --signal=B:USR1@115 to a job with a
# 2-minute limit. slurmctld checks limits periodically (~30 s), and the
# signal was once seen later than 40 s after the start, so the stand-in
# needs 80 s of work (160 x 0.5 s): more than any delay seen, less than the
# limit (a run the signal never reaches finishes and fails the check). The
# requeued attempt gets a 5-minute limit so that it can finish. Launched
# with mpirun, the fallback (the campaign above uses srun --mpi=pmix).
# Always the stand-in: the real evolve would need a 40-s reference run.
camp_tl=$tmp/campaign-tl
ref_tl=$tmp/ref-tl
msg=
MM_STANDIN_SLEEP=0 "$here/slurm-standin.sh" evolve "$config" --out "$ref_tl" --seed 7 \
    --generations 160 >/dev/null 2>&1 || msg+=" stand-in reference failed;"
out=$(MM_STANDIN_SLEEP=0.5 bash "$root/slurm/submit" --campaign "$camp_tl" \
    --scenarios water2land --config water2land="$config" --seeds 7 --tasks-per-run 1 \
    --time 2 --signal-margin 115 --generations 160 --launcher mpirun \
    --setup "$root/tools/mpi-env.sh" --bin "$here/slurm-standin.sh" --no-summary 2>&1)
arr3=$(echo "$out" | sed -n 's/^array \([0-9]*\):.*/\1/p')
if [ -z "$arr3" ]; then
    msg+=" submit printed no array id: $out"
else
    array_ids+=("$arr3")
    nudge_extra=TimeLimit=5
    wait_campaign "$arr3" "" 0 || msg+=" did not finish;"
    nudge_extra=
    e=$camp_tl/water2land/seed-7/events.log
    grep -q 'restart=0 start: fresh, mpirun x 1' "$e" 2>/dev/null || msg+=" not launched with mpirun;"
    grep -q 'restart=0 signal USR1: forwarding' "$e" 2>/dev/null || msg+=" no USR1 from the time limit in attempt 0;"
    grep -q 'restart=0 checkpointed (exit 99): requeue' "$e" 2>/dev/null || msg+=" attempt 0 did not checkpoint and requeue;"
    grep -qE 'restart=[1-9][0-9]* start: resume' "$e" 2>/dev/null || msg+=" no resumed attempt;"
    [ -f "$camp_tl/water2land/seed-7/COMPLETE" ] || msg+=" not complete;"
    cmp -s "$camp_tl/water2land/seed-7/checkpoint.h5" "$ref_tl/checkpoint.h5" ||
        msg+=" final checkpoint differs from the uninterrupted run;"
fi
if [ -z "$msg" ]; then ok test_slurm_time_limit_signal_requeues; else
    bad test_slurm_time_limit_signal_requeues "$msg"
    cat "$camp_tl"/water2land/seed-7/events.log 2>/dev/null
fi

run_test test_slurm_daemons_stopped
pids=$(cat "$cluster"/run/*.pid 2>/dev/null)
bash "$root/slurm/local-cluster.sh" stop "$cluster"
alive=
for p in $pids; do kill -0 "$p" 2>/dev/null && alive+=" $p"; done
for i in $(seq 1 20); do # a job step takes a moment to exit
    stepds=$(bash "$root/slurm/local-cluster.sh" stepds "$cluster")
    [ -z "$stepds" ] && break
    sleep 0.5
done
[ -z "$stepds" ] || alive+=" slurmstepd $stepds"
if [ -n "$pids" ] && [ -z "$alive" ]; then ok test_slurm_daemons_stopped; else
    bad test_slurm_daemons_stopped "pids '${pids}' alive '${alive}'"
fi
unset SLURM_CONF
finish
