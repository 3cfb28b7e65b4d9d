#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# it_slurm.sh BUILD - slurm/ against a real Slurm on this machine.
#
# Starts slurmctld + slurmd under a temporary folder (slurm/local-cluster.sh,
# MaxArraySize=3, MaxJobCount=60), then:
#   - a second cluster side by side shares no port, name, job id or pmix
#     folder (a 2-rank srun evolve in each at once), and a third on the
#     first one's ports refuses;
#   - refusals (nothing submitted): a margin that leaves no time, more runs
#     than MaxJobCount, and a preflight whose MPI plugin makes singletons;
#   - --methods all (the comparison, docs/baselines.md) as a dry run: every
#     method x seed in the task tables of the arrays MaxArraySize splits;
#   - `evolve` itself refuses to run as a singleton in a 2-task srun step;
#   - with slurm/submit, a 2 x 2 pilot (--generations 2) of
#     configs/tiny.ini, 2 ranks per run; an open-ended submission
#     (--generations 1000000 --max-restarts 1: no run can end before its
#     signal) split into two arrays by MaxArraySize resumes every pilot
#     run; each run's batch shell gets USR1 (even runs) or TERM (odd runs)
#     once its attempt wrote a checkpoint, in its first and its requeued
#     attempt: checkpoint (exit 99), requeue, resume, and the restart cap;
#     then the full campaign to the furthest generation + 3 completes every
#     run; final checkpoints byte-identical (cmp) to uninterrupted mpirun
#     runs to that generation (no Slurm); the summary after both arrays;
#     slurm/status; a re-submission skips every run;
#   - --methods "water land" (tiny specialists): the summary scores each
#     champion in the other environment with the campaign's --bin before
#     figures.py --compare (the cross rows); at a re-submission, one line
#     for an unfinished run, a cross score kept, another run's refused;
#   - a requeued attempt whose srun launch fails (srun exits 0) fails with
#     one event, no COMPLETE; with the fault gone a re-submission completes;
#   - a run whose requeue Slurm refuses (--no-requeue) gets SIGINT, submits
#     a continuation that the summary waits for, and ends identical;
#   - a run on a full tmpfs that cannot write its first checkpoint exits 74
#     and fails, never requeued;
#   - a run preempted by a job of a higher partition (GraceTime, USR1 at
#     preemption) leaves the requeue to Slurm and ends identical;
#   - the real time-limit signal from slurmctld (stand-in program);
#   - every daemon started here is gone afterwards.
# Every wait polls for the event it needs, with a bound
# (MM_IT_SLURM_TIMEOUT seconds per campaign, default 420), never a fixed
# sleep; a signalled run's work lasts until its signal has come (an
# open-ended target, or the stand-in holding for it, bounded). The
# daemons are stopped on every exit path.
#
# Uses BUILD/metamorph evolve; with MM_IT_SLURM_STANDIN=1 it uses
# tests/slurm-standin.sh instead and says so.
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
skipped=0
run_test() { echo "[ RUN      ] $1"; }
ok() { echo "[       OK ] $1"; passed=$((passed + 1)); }
bad() { echo "it_slurm: $1: $2"; echo "[  FAILED  ] $1"; failed+=("$1"); }
finish() {
    local n=$((passed + ${#failed[@]}))
    echo "[==========] $n test(s) run."
    echo "[  PASSED  ] $passed test(s)."
    [ $skipped = 0 ] || echo "[  SKIPPED ] $skipped test(s)."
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
cluster2=$tmp/cluster2 # a second one, side by side, for one test
cluster3=$tmp/cluster3 # one that must not start on cluster's ports
daemon_pids=()
# Kills the daemons this test started by the pids it noted at start (the
# folder with their pid files may be gone), then their job steps.
kill_daemons() {
    local p _
    for p in "${daemon_pids[@]}"; do
        tr '\0' ' ' 2>/dev/null <"/proc/$p/cmdline" | grep -qE "$tmp/cluster[23]?/slurm.conf" || continue
        kill -TERM "$p" 2>/dev/null
        for _ in $(seq 1 20); do kill -0 "$p" 2>/dev/null || break; sleep 0.25; done
        kill -KILL "$p" 2>/dev/null
    done
}
cleanup() {
    mountpoint -q "$tmp/writefail-mnt" 2>/dev/null && umount -l "$tmp/writefail-mnt"
    if [ -n "${SLURM_CONF:-}" ] && [ -f "$SLURM_CONF" ]; then
        scancel --quiet --full "${array_ids[@]:-0}" 2>/dev/null
    fi
    bash "$root/slurm/local-cluster.sh" stop "$cluster" >/dev/null 2>&1
    for c in "$cluster2" "$cluster3"; do
        [ -d "$c" ] && bash "$root/slurm/local-cluster.sh" stop "$c" >/dev/null 2>&1
    done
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
# Bounded like a campaign (MM_IT_SLURM_TIMEOUT): with two suites at once
# (load 18), four side by side took over 120 s to 45 generations.
reference() { # SCENARIO SEED GENERATIONS -> ref/SCENARIO/seed-N/checkpoint.h5
    local d=$tmp/ref/$1/seed-$2 limit=${MM_IT_SLURM_TIMEOUT:-420} rc
    rm -rf "$d"
    mkdir -p "$d"
    timeout --kill-after=5 "$limit" mpirun -np $ranks "$prog" evolve "${cfg[$1]}" --out "$d" \
        --seed "$2" --generations "$3" --quiet >"$d.log" 2>&1
    rc=$?
    [ $rc = 0 ] || echo "reference $1 seed $2 to $3 generations: exit $rc$([ $rc = 124 ] && echo ", not done in $limit s")" >>"$d.log"
    return $rc
}

# ---- the cluster -----------------------------------------------------------
run_test test_slurm_cluster_starts
# MaxArraySize=3 splits the 4-run campaign into two arrays; MaxJobCount=60
# lets submit refuse an 80-run campaign (the test submits ~30 jobs);
# partition "high" preempts "debug" (only the preemption test uses it).
if out=$(MM_SLURM_MAX_ARRAY=3 MM_SLURM_MAX_JOBS=60 MM_SLURM_PREEMPT=1 bash "$root/slurm/local-cluster.sh" start "$cluster" 2>&1); then
    export SLURM_CONF=$cluster/slurm.conf
    read -r -a daemon_pids <<<"$(cat "$cluster"/run/slurmctld.pid "$cluster"/run/slurmd.pid | tr '\n' ' ')"
    # A SIGKILL (the suite's timeout --kill-after) skips the EXIT trap: a
    # watchdog stops the daemons when this shell is gone.
    me=$$
    (
        trap '' INT TERM
        while kill -0 "$me" 2>/dev/null; do sleep 2; done
        bash "$root/slurm/local-cluster.sh" stop "$cluster" >/dev/null 2>&1
        for c in "$cluster2" "$cluster3"; do
            [ -d "$c" ] && bash "$root/slurm/local-cluster.sh" stop "$c" >/dev/null 2>&1
        done
        kill_daemons
        umount -l "$tmp/writefail-mnt" 2>/dev/null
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
submit() { # CAMPAIGN extra args...
    local c=$1
    shift
    bash "$root/slurm/submit" --campaign "$c" --scenarios "$scenarios" \
        --config water2land="${cfg[water2land]}" --config land2water="${cfg[land2water]}" \
        --seeds "${seeds// /,}" --tasks-per-run $ranks --time 00:10:00 \
        --signal-margin 60 --launcher srun \
        --setup "$root/tools/mpi-env.sh" --bin "$prog" "$@"
}
job_field() { # JOBSPEC FIELD -> value from scontrol -o show job (first record)
    scontrol -o show job "$1" 2>/dev/null | head -1 | tr ' ' '\n' | sed -n "s/^$2=//p"
}
ids_of() { # submit output, WHAT (array|summary) -> job ids
    local ids
    ids=$(sed -n "s/^$2 \([0-9]*\):.*/\1/p" <<<"$1")
    echo $ids
}
ntask=$(($(echo $scenarios | wc -w) * $(echo $seeds | wc -w)))
epoch_of() { date -d "$1" +%s 2>/dev/null || echo "${2:-0}"; }

# Waits until no job of JOBS (array or plain ids) is pending or running.
# With SIGNALS (a list, one per run folder in RUNDIRS order, or "-"), sends
# each run's batch shell that signal once in each attempt of ATTEMPTS
# ("CONT.RESTART" labels of events.log, default "0.0"), when that attempt
# is RUNNING and has written a checkpoint of its own (so the program's
# handlers are installed): one whose inode (a checkpoint is renamed into
# place: a new one, a new inode) differs from the one there before the
# attempt started. That one is ck_base[RUN]: set by note_checkpoints
# before a submission, and on every look at a run whose last event is not
# a start (the checkpoint is read before the event, so it predates the
# start). A task requeued by Slurm waits ~120 s before it may start
# (BeginTime); it is started as soon as slurmd has finished the killed
# attempt (the job no longer COMPLETING) and the clock has passed the
# second of that event (slurmd refuses a launch whose credential is not
# newer, in whole seconds, than the kill: "already killed, do not launch
# batch job"). nudge_extra: more fields for that update. A signal whose
# scancel failed (or hung: it is given 10 s) is sent again while the
# attempt's last event is still its start. wait_hook: a function called
# on every look, before the nudges (so before a requeued task can start).
nudge_extra=
wait_hook=
rundirs=()
declare -A ck_base=()
ck_id() { stat -c %i "$1" 2>/dev/null || echo none; }
note_checkpoints() { # ck_base of every run in RUNDIRS = its checkpoint now
    local d
    for d in "${rundirs[@]}"; do ck_base[$d]=$(ck_id "$d/checkpoint.h5"); done
}
checkpoint_gen() { # RUN -> the generation of its checkpoint (prog inspect)
    "$prog" inspect "$1/checkpoint.h5" 2>/dev/null | awk '$1 == "generations" {print $2; exit}'
}
wait_campaign() { # "JOBS" "SIGNALS" ["ATTEMPTS"] -> 0, or 1 on timeout
    local jobs=$1 sigs=$2 attempts=" ${3:-0.0} " deadline i d st reason task cur last label sig sigdir
    local -a siglist
    read -r -a siglist <<<"$sigs"
    deadline=$((SECONDS + ${MM_IT_SLURM_TIMEOUT:-420}))
    declare -A seen=()
    sigdir=$(mktemp -d "$tmp/signals.XXXXXX") # RUN.LABEL: sent (or being sent)
    while [ $SECONDS -lt $deadline ]; do
        if [ "$sigs" != - ]; then
            for i in "${!rundirs[@]}"; do
                d=${rundirs[$i]}
                cur=$(ck_id "$d/checkpoint.h5")
                last=$(tail -n 1 "$d/events.log" 2>/dev/null)
                label=$(sed -n 's/.* cont=\([0-9]*\) restart=\([0-9]*\) start: .*/\1.\2/p' <<<"$last")
                if [ -z "$label" ]; then
                    ck_base[$d]=$cur
                    continue
                fi
                [[ $attempts == *" $label "* ]] && [ ! -e "$sigdir/$i.$label" ] || continue
                [ "$cur" != none ] && [ "$cur" != "${ck_base[$d]:-none}" ] || continue
                task=$(sed -n 's/.* task=\([0-9_]*\) cont=.*/\1/p' <<<"$last")
                [ "$(timeout 10 squeue -h -j "$task" -o '%T' 2>/dev/null)" = RUNNING ] || continue
                : >"$sigdir/$i.$label"
                sig=${siglist[$i]:-USR1}
                # in the background: scancel may go on retrying after it
                # delivered, and the loop must keep watching the others
                echo "it_slurm: sending SIG$sig to the batch shell of $task, attempt $label ($d)"
                {
                    timeout 10 scancel --batch --signal="$sig" "$task" >>"$tmp/scancel.log" 2>&1 ||
                        rm -f "$sigdir/$i.$label"
                } &
            done
        fi
        [ -z "$wait_hook" ] || "$wait_hook"
        while read -r id st reason; do
            [ -n "$id" ] || continue
            if [ "$st" = PENDING ] && [ "$reason" = "(BeginTime)" ]; then
                [ -n "${seen[$id]:-}" ] || seen[$id]=$(date +%s)
                if [ "$(date +%s)" -gt "${seen[$id]}" ]; then
                    timeout 10 scontrol update jobid="$id" StartTime=now $nudge_extra >/dev/null 2>&1
                    unset "seen[$id]"
                fi
            fi
        done < <(timeout 10 squeue -h -o '%i %T %R' 2>/dev/null)
        # finished = every record in a final state (squeue can miss a
        # task for a moment while it is being requeued)
        local all=
        for i in $jobs; do all+=$(timeout 10 scontrol -o show job "$i" 2>/dev/null)$'\n'; done
        if [ -n "${all//$'\n'/}" ] && ! grep -oE 'JobState=[A-Z_]+' <<<"$all" |
            grep -qvE '=(COMPLETED|FAILED|CANCELLED|TIMEOUT|NODE_FAIL|OUT_OF_MEMORY|BOOT_FAIL|DEADLINE)$'; then
            return 0
        fi
        sleep 0.5
    done
    echo "it_slurm: timeout; queue:"
    squeue 2>&1
    return 1
}
for s in $scenarios; do for n in $seeds; do rundirs+=("$camp/$s/seed-$n"); done; done
dump_runs() { # CAMPAIGN
    local f
    for f in "$1"/*/seed-*/events.log; do echo "== $f"; cat "$f"; done
    for f in "$1"/*/seed-*/run.log; do echo "== $f"; tail -n 5 "$f"; done
}

# ---- two clusters side by side ---------------------------------------------
run_test test_slurm_two_clusters_side_by_side
# Two suites at once mean two clusters on one machine. They must share
# nothing a job step uses: ports (picked free), job ids (Open MPI names its
# shared-memory files /dev/shm/vader_segment.HOST.JOBID.RANK and session
# folders after a hash of the PMIx namespace slurm.pmix.JOB.STEP, and the
# pmix plugin creates TmpFS/spmix_appdir_UID_JOB.STEP, failing the launch
# when it exists), the pmix client folder (TmpFS). A second cluster beside
# the first, before either ran a job (clusters numbering from 1 would give
# both steps the same names here); a 2-rank srun evolve in each at once:
# both reach the target, identical to each other; each cluster's first job
# has its FirstJobId and its pmix folder in its TmpFS. A third cluster
# told to use the first one's ports (as if another had taken a picked pair
# meanwhile) must refuse with one line, leave no daemon, and the first
# must still run a step. The second one's daemons stop.
msg=
if out=$(bash "$root/slurm/local-cluster.sh" start "$cluster2" 2>&1); then
    read -r -a p2 <<<"$(cat "$cluster2"/run/slurmctld.pid "$cluster2"/run/slurmd.pid | tr '\n' ' ')"
    daemon_pids+=("${p2[@]}")
    conf_of() { sed -n "s/^$2=//p" "$1/slurm.conf"; }
    f1=$(conf_of "$cluster" FirstJobId) f2=$(conf_of "$cluster2" FirstJobId)
    [ -n "$f1" ] && [ -n "$f2" ] && [ $((f1 > f2 ? f1 - f2 : f2 - f1)) -ge 1000 ] ||
        msg+=" FirstJobId $f1 and $f2: not 1000 apart;"
    [ "$(conf_of "$cluster" SlurmctldPort)" != "$(conf_of "$cluster2" SlurmctldPort)" ] || msg+=" one port for both;"
    [ "$(conf_of "$cluster" ClusterName)" != "$(conf_of "$cluster2" ClusterName)" ] || msg+=" one cluster name for both;"
    [ "$(conf_of "$cluster" TmpFS)" = "$cluster/tmp" ] && [ "$(conf_of "$cluster2" TmpFS)" = "$cluster2/tmp" ] ||
        msg+=" TmpFS not each cluster's own;"
    side=()
    for c in "$cluster" "$cluster2"; do
        # each task says its step and whether the pmix folder is the cluster's
        SLURM_CONF=$c/slurm.conf timeout 120 srun --ntasks=$ranks -K0 bash -c \
            'd=$1/tmp/spmix_appdir_$(id -u)_$SLURM_JOB_ID.$SLURM_STEP_ID; [ -d "$d" ] && w=own || w=elsewhere
             echo "step $SLURM_JOB_ID.$SLURM_STEP_ID pmix folder $w"; shift; exec "$@"' _ "$c" \
            "$prog" evolve "$config" --out "$c-side" --seed 4 --generations 3 --quiet >"$c-side.log" 2>&1 &
        side+=($!)
    done
    for k in 0 1; do
        wait "${side[$k]}" || msg+=" srun in cluster $((k + 1)): exit $?;"
    done
    for c in "$cluster" "$cluster2"; do
        [ "$(checkpoint_gen "$c-side")" = 3 ] ||
            msg+=" $(basename "$c"): checkpoint at generation $(checkpoint_gen "$c-side"), not 3: $(tr '\n' ' ' <"$c-side.log");"
        j=$(grep -m1 '^step ' "$c-side.log")
        [ "$j" = "step $(conf_of "$c" FirstJobId).0 pmix folder own" ] || msg+=" $(basename "$c"): '$j';"
    done
    cmp -s "$cluster-side/checkpoint.h5" "$cluster2-side/checkpoint.h5" || msg+=" the two runs differ;"
    p1=$(conf_of "$cluster" SlurmctldPort)
    out=$(MM_SLURM_PORT=$p1 bash "$root/slurm/local-cluster.sh" start "$cluster3" 2>&1)
    rc=$?
    [ $rc = 1 ] && [ "$(wc -l <<<"$out")" = 1 ] &&
        grep -q "^local-cluster: port $p1 or $((p1 + 1)) is in use by another process" <<<"$out" ||
        msg+=" a cluster on taken ports: exit $rc, '$(tr '\n' ' ' <<<"$out")';"
    for f in "$cluster3"/run/*.pid; do
        [ -f "$f" ] && kill -0 "$(cat "$f")" 2>/dev/null && msg+=" cluster 3's $(basename "$f" .pid) alive;"
    done
    out=$(timeout 60 srun --ntasks=1 bash -c 'echo "$SLURM_CLUSTER_NAME $SLURM_JOB_ID"' 2>&1)
    [ "${out% *}" = "$(conf_of "$cluster" ClusterName)" ] || msg+=" the first cluster after that: '$out';"
    bash "$root/slurm/local-cluster.sh" stop "$cluster2" >/dev/null 2>&1 || msg+=" cluster 2 did not stop;"
    for p in "${p2[@]}"; do kill -0 "$p" 2>/dev/null && msg+=" daemon $p of cluster 2 alive;"; done
else
    msg+=" the second cluster did not start: $out;"
fi
if [ -z "$msg" ]; then ok test_slurm_two_clusters_side_by_side; else bad test_slurm_two_clusters_side_by_side "$msg"; fi

# ---- refusals: one line, nothing submitted ---------------------------------
run_test test_slurm_submit_refuses_margin_and_size
msg=
njobs=$(squeue -h | wc -l)
out=$(submit "$tmp/refused" --time 2 --signal-margin 30 2>&1)
rc=$?
[ $rc = 2 ] && grep -q 'signal-margin 30: must be below --time (120 s) minus 90 s' <<<"$out" ||
    msg+=" margin 30 with --time 2: exit $rc, '$out';"
out=$(submit "$tmp/refused" --seeds 1-40 2>&1)
rc=$?
[ $rc = 2 ] && grep -q '80 runs (+ summary) exceed the site.s MaxJobCount=60' <<<"$out" ||
    msg+=" 80 runs: exit $rc, '$out';"
# a build whose evolve has no --stop-file (before 3ca31d4): every task would fail
printf '#!/bin/sh\necho "usage:"\necho "  metamorph evolve CONFIG --out DIR [--resume] [--generations N] [--seed S] [--quiet]"\nexit 2\n' >"$tmp/old-metamorph"
chmod +x "$tmp/old-metamorph"
out=$(submit "$tmp/refused" --bin "$tmp/old-metamorph" 2>&1)
rc=$?
[ $rc = 2 ] && grep -q 'old-metamorph: its evolve has no --stop-file' <<<"$out" ||
    msg+=" a build without --stop-file: exit $rc, '$out';"
[ "$(squeue -h | wc -l)" = "$njobs" ] || msg+=" a job was submitted;"
[ ! -e "$tmp/refused/submissions.log" ] || msg+=" a refused submission wrote submissions.log;"
if [ -z "$msg" ]; then ok test_slurm_submit_refuses_margin_and_size; else
    bad test_slurm_submit_refuses_margin_and_size "$msg"
fi

run_test test_slurm_methods_reach_the_array
# --methods all (docs/baselines.md) as a dry run against this controller:
# every method x seed is a line of the task tables the arrays read
# (index, method, seed, its config in the campaign, the paper config's
# 2000 generations), split by MaxArraySize=3, and the summary makes the
# comparison (MM_COMPARE=1); nothing is submitted or written. (A real
# submission would run seven paper-scale configs: the tables are what
# campaign.sbatch reads, the rest of the path is the campaign tests'.)
msg=
njobs=$(squeue -h | wc -l)
methods="water2land land2water water land generalist water2land-nsga2 land2water-nsga2"
out=$(bash "$root/slurm/submit" --campaign "$tmp/methods" --methods all --seeds 1-2 --dry-run \
    --bin "$bin" 2>&1)
rc=$?
[ $rc = 0 ] || msg+=" exit $rc: $(tail -n 3 <<<"$out" | tr '\n' ' ');"
want=
for m in $methods; do for sd in 1 2; do want+="$m $sd $tmp/methods/$m/config.ini 2000;"; done; done
got=$(sed -n 's#^task [0-9]*/5: [0-9]* ##p' <<<"$out" | tr '\n' ';')
[ "$got" = "$want" ] || msg+=" task tables '$got', want '$want';"
# each part's indices 0..k-1 and its array's --array=0-(k-1): 3, 3, 3, 3, 2
for p in 1 2 3 4 5; do
    k=$(grep -c "^task $p/5: " <<<"$out")
    idx=$(sed -n "s#^task $p/5: \([0-9]*\) .*#\1#p" <<<"$out" | tr '\n' ' ')
    [ "$k" = "$([ $p = 5 ] && echo 2 || echo 3)" ] && [ "$idx" = "$(seq -s ' ' 0 $((k - 1))) " ] ||
        msg+=" part $p: $k tasks, indices '$idx';"
    grep -q "^sbatch .*--array=0-$((k - 1)) .*MM_TASKS=$tmp/methods/tasks/[^ ]*\.p$((p - 1))\.tsv" <<<"$out" ||
        msg+=" part $p: no sbatch --array=0-$((k - 1)) with its table;"
done
grep -q '^sbatch .*summary.*MM_COMPARE=1 ' <<<"$out" || msg+=" the summary does not compare;"
[ "$(squeue -h | wc -l)" = "$njobs" ] || msg+=" a job was submitted;"
[ ! -e "$tmp/methods" ] || msg+=" the dry run wrote $tmp/methods;"
out=$(bash "$root/slurm/submit" --campaign "$tmp/methods" --methods "water frog" --dry-run --bin "$bin" 2>&1)
rc=$?
[ $rc = 2 ] && [ "$(wc -l <<<"$out")" = 1 ] && grep -q "unknown method 'frog'" <<<"$out" ||
    msg+=" --methods frog: exit $rc, '$out';"
if [ -z "$msg" ]; then ok test_slurm_methods_reach_the_array; else bad test_slurm_methods_reach_the_array "$msg"; fi

run_test test_slurm_singleton_refused
# srun --mpi=none starts Open MPI ranks as singletons: two masters in one
# folder. evolve must refuse (exit 2, one line naming the MPI plugin,
# nothing written), and submit's 2-rank preflight must catch it first.
msg=
if [ "$prog" = "$bin" ]; then
    out=$(timeout 120 srun --ntasks=2 --mpi=none "$bin" evolve "$config" --out "$tmp/single" \
        --generations 2 --quiet 2>&1)
    rc=$?
    n=$(grep -c 'metamorph: .*MPI world of 1 process in a 2-task Slurm step.*--mpi' <<<"$out")
    [ $rc = 2 ] && [ "$n" = 1 ] || msg+=" srun --mpi=none evolve: exit $rc, $n refusal lines: $(tr '\n' ' ' <<<"$out");"
    [ ! -e "$tmp/single/checkpoint.h5" ] || msg+=" a singleton wrote a checkpoint;"
    njobs=$(squeue -h | wc -l)
    out=$(submit "$tmp/single-camp" --mpi none 2>&1)
    rc=$?
    [ $rc = 2 ] && grep -q 'preflight (srun --ntasks=2 --mpi=none .*MPI world of 1' <<<"$out" ||
        msg+=" submit --mpi none: exit $rc, '$out';"
    [ "$(squeue -h | wc -l)" = "$njobs" ] || msg+=" submit --mpi none submitted a job;"
else
    msg="needs the real evolve (stand-in in use)"
fi
if [ -z "$msg" ]; then ok test_slurm_singleton_refused; else bad test_slurm_singleton_refused "$msg"; fi

# ---- a pilot, an open-ended campaign, then the full one ---------------------
run_test test_slurm_pilot_then_full_campaign_finish
# 1. a pilot (--generations 2) completes every run;
# 2. an open-ended submission (--generations $big: no run can end before
#    its signal) resumes them; each run's batch shell gets USR1 (even runs)
#    or TERM (odd runs) in its first attempt and again in its requeued one,
#    once that attempt wrote a checkpoint of its own; --max-restarts 1
#    ends the run after the second (not requeued, re-submit to continue);
# 3. the full campaign, to T = the furthest run's generation + 3, resumes
#    every run and completes it; the uninterrupted references go to T.
figs=--no-figures
[ "$prog" = "$bin" ] && [ -f "$root/tools/figures.py" ] && figs=
big=1000000
msg=
out=$(submit "$camp" --generations 2 --no-summary 2>&1)
echo "$out"
pilot=$(ids_of "$out" array)
[ "$(wc -w <<<"$pilot")" = 2 ] || msg+=" pilot: not two arrays (MaxArraySize=3): $out;"
array_ids+=($pilot)
wait_campaign "$pilot" - || msg+=" pilot did not finish;"
for d in "${rundirs[@]}"; do
    grep -qx 'generations=2' "$d/COMPLETE" 2>/dev/null || msg+=" $d: pilot COMPLETE without generations=2;"
done
note_checkpoints
out=$(submit "$camp" --generations $big --max-restarts 1 --no-summary --no-preflight 2>&1)
echo "$out"
open_arr=$(ids_of "$out" array)
array_ids+=($open_arr)
[ "$(wc -w <<<"$open_arr")" = 2 ] || msg+=" open-ended submission: not two arrays: $out;"
wait_campaign "$open_arr" "USR1 TERM USR1 TERM" "0.0 0.1" || msg+=" open-ended submission did not end;"
gmax=0
declare -A gen_open=()
for d in "${rundirs[@]}"; do
    grep -q "COMPLETE at 2 generations, target $big: resuming" "$d/events.log" 2>/dev/null ||
        msg+=" $d: the open-ended submission did not resume the pilot;"
    [ ! -e "$d/COMPLETE" ] || msg+=" $d: COMPLETE after the open-ended submission: $(tr '\n' ' ' <"$d/COMPLETE");"
    g=$(checkpoint_gen "$d")
    gen_open[$d]=$g
    [ "${g:-0}" -gt 2 ] || msg+=" $d: no progress past the pilot (generation ${g:-none});"
    [ "${g:-0}" -le "$gmax" ] || gmax=$g
done
T=$((gmax + 3))
echo "it_slurm: the signalled runs stopped at generations $(for d in "${rundirs[@]}"; do printf '%s ' "${gen_open[$d]:-?}"; done); the full campaign goes to $T"
# the references, side by side while the campaign runs (the result does
# not depend on load)
ref_pids=()
for s in $scenarios; do
    for n in $seeds; do
        reference "$s" "$n" "$T" &
        ref_pids+=($!)
    done
done
out=$(submit "$camp" --generations "$T" --no-preflight $figs 2>&1)
echo "$out"
arr=$(ids_of "$out" array)
sum=$(ids_of "$out" summary)
array_ids+=($arr $sum)
if [ "$(wc -w <<<"$arr")" != 2 ] || [ -z "$sum" ]; then
    bad test_slurm_pilot_then_full_campaign_finish "submit printed no arrays/summary: $out"
    finish
fi
wait_campaign "$arr $sum" -
waited=$?
for d in "${rundirs[@]}"; do
    grep -qx "generations=$T" "$d/COMPLETE" 2>/dev/null || msg+=" $d: no COMPLETE with generations=$T;"
    grep -q '^config_hash=[0-9a-f]\{16\}$' "$d/COMPLETE" 2>/dev/null || [ "$prog" != "$bin" ] ||
        msg+=" $d: COMPLETE without the config hash;"
    [ "$(checkpoint_gen "$d")" = "$T" ] || msg+=" $d: checkpoint at generation $(checkpoint_gen "$d"), not $T;"
    # one completion per submission, nothing refused, failed or skipped
    [ "$(grep -c " complete ($T generations)\$" "$d/events.log" 2>/dev/null)" = 1 ] ||
        msg+=" $d: not exactly one completion at $T;"
    ! grep -qE '(refused|fail:|skip:)' "$d/events.log" 2>/dev/null ||
        msg+=" $d: $(grep -E 'refused|fail:|skip:' "$d/events.log" | head -1);"
done
for a in $arr; do
    for st in $(scontrol -o show job "$a" 2>/dev/null | grep -oE 'JobState=[A-Z_]+'); do
        [ "$st" = JobState=COMPLETED ] || msg+=" array $a: $st;"
    done
done
[ $waited = 0 ] || msg+=" campaign did not finish in ${MM_IT_SLURM_TIMEOUT:-420} s;"
if [ -z "$msg" ]; then ok test_slurm_pilot_then_full_campaign_finish; else
    bad test_slurm_pilot_then_full_campaign_finish "$msg"
    dump_runs "$camp"
fi

run_test test_slurm_usr1_and_term_checkpoint_requeue_resume
# Each run of the open-ended submission: the forwarded signal (USR1 for
# USR1 and TERM alike) and exit 99 in attempt 0, a requeue, a resume with
# restart 1 (Slurm counts it too), the signal and exit 99 again, and no
# requeue past --max-restarts 1 (the task fails with 99); then the full
# campaign resumed it once more.
msg=
want=(USR1 TERM USR1 TERM)
for i in "${!rundirs[@]}"; do
    e=${rundirs[$i]}/events.log
    for p in "restart=0 signal ${want[$i]}: forwarding USR1 to the launcher" 'restart=0 checkpointed \(exit 99\): requeue job' \
        "restart=1 start: resume, .*, $big generations" "restart=1 signal ${want[$i]}: forwarding USR1 to the launcher" \
        'restart=1 checkpointed \(exit 99\) but restart 1 \+ continuation 0 >= max 1: not requeued' \
        "restart=0 start: resume, .*, $T generations"; do
        grep -qE "$p" "$e" 2>/dev/null || msg+=" $e: no event '$p';"
    done
    task=$(grep -m1 'restart=1 checkpointed' "$e" 2>/dev/null | sed 's/.* task=\([0-9_]*\) .*/\1/')
    if [ -n "$task" ]; then
        [ "$(job_field "$task" Restarts)" = 1 ] || msg+=" $task: Slurm shows Restarts=$(job_field "$task" Restarts);"
        [ "$(job_field "$task" JobState) $(job_field "$task" ExitCode)" = "FAILED 99:0" ] ||
            msg+=" $task: $(job_field "$task" JobState) $(job_field "$task" ExitCode), not FAILED 99:0 at the restart cap;"
    fi
done
if [ -z "$msg" ]; then ok test_slurm_usr1_and_term_checkpoint_requeue_resume; else
    bad test_slurm_usr1_and_term_checkpoint_requeue_resume "$msg"
fi

run_test test_slurm_reference_runs
ref_ok=1
for p in "${ref_pids[@]}"; do wait "$p" || ref_ok=0; done
if [ $ref_ok = 1 ]; then ok test_slurm_reference_runs; else
    bad test_slurm_reference_runs "an uninterrupted run failed: $(tail -n 3 "$tmp"/ref/*/*.log | tr '\n' ' ')"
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

run_test test_slurm_summary_after_both_arrays
# afterok on both arrays: the summary starts only after the last task ended.
msg=
st=$(job_field "$sum" JobState)
[ "$st" = COMPLETED ] || msg+=" summary state '$st';"
[ "$(grep -c ' complete ' "$camp/summary.txt" 2>/dev/null)" = "$ntask" ] ||
    msg+=" summary.txt does not list $ntask complete runs;"
if [ -z "$figs" ] && [ ! -s "$camp/figures/fig6_fitness.png" ]; then
    msg+=" no figures/fig6_fitness.png from tools/figures.py ($(tail -n 2 "$camp"/logs/summary-*.out | tr '\n' ' '));"
fi
sstart=$(epoch_of "$(job_field "$sum" StartTime)")
for a in $arr; do
    while read -r end; do
        [ "$sstart" -ge "$(epoch_of "$end" 9999999999)" ] || msg+=" summary started before a task of $a ended;"
    done < <(scontrol -o show job "$a" | tr ' ' '\n' | sed -n 's/^EndTime=//p')
done
if [ -z "$msg" ]; then ok test_slurm_summary_after_both_arrays; else
    bad test_slurm_summary_after_both_arrays "$msg"
fi

run_test test_slurm_status_lists_every_run
msg=
out=$(bash "$root/slurm/status" "$camp" 2>&1)
rc=$?
echo "$out" | sed 's/^/    /'
[ $rc = 0 ] || msg+=" exit $rc;"
for s in $scenarios; do
    for n in $seeds; do
        grep -qE "^$s seed=$n complete gen=$T best=[0-9.e+-]+ restarts=2 last: .* complete \\($T generations\\)\$" <<<"$out" ||
            msg+=" no 'complete gen=$T ... restarts=2' line for $s seed $n;"
    done
done
[ "$(grep -c ' seed=' <<<"$out")" = "$ntask" ] || msg+=" not $ntask run lines;"
grep -q '^attempts' <<<"$out" || msg+=" no attempts (sacct) section;"
if [ -z "$msg" ]; then ok test_slurm_status_lists_every_run; else bad test_slurm_status_lists_every_run "$msg"; fi

run_test test_slurm_resubmit_skips_complete
starts_before=$(cat "$camp"/*/seed-*/events.log | grep -c ' start: ')
sums_before=$(md5sum "$camp"/*/seed-*/checkpoint.h5)
msg=
out=$(submit "$camp" --generations "$T" --only-unfinished --no-preflight 2>&1)
grep -q 'every run of .* is complete at this target; nothing submitted' <<<"$out" ||
    msg+=" --only-unfinished: '$out';"
out=$(submit "$camp" --generations "$T" --no-figures --no-preflight 2>&1)
arr2=$(ids_of "$out" array)
sum2=$(ids_of "$out" summary)
if [ -z "$arr2" ] || [ -z "$sum2" ]; then
    msg+=" re-submit printed no ids: $out"
else
    array_ids+=($arr2 $sum2)
    wait_campaign "$arr2 $sum2" - || msg+=" re-submitted campaign did not finish;"
    [ "$(cat "$camp"/*/seed-*/events.log | grep -c " skip: already complete ($T generations)")" = "$ntask" ] ||
        msg+=" not every run was skipped;"
    [ "$(cat "$camp"/*/seed-*/events.log | grep -c ' start: ')" = "$starts_before" ] ||
        msg+=" a finished run was started again;"
    [ "$(md5sum "$camp"/*/seed-*/checkpoint.h5)" = "$sums_before" ] || msg+=" a checkpoint changed;"
    [ "$(job_field "$sum2" JobState)" = COMPLETED ] || msg+=" second summary did not complete;"
fi
if [ -z "$msg" ]; then ok test_slurm_resubmit_skips_complete; else
    bad test_slurm_resubmit_skips_complete "$msg"
fi

# ---- the comparison: the summary's cross scores ----------------------------
run_test test_slurm_methods_summary_cross_scores
# slurm/submit --methods "water land": the specialists of the comparison
# (tiny.ini with [eval] scenario = water|land, specialist_stage = adult),
# seed 1, 2 generations, --bin a wrapper of the real binary that logs each
# command. The summary scores both champions in the other environment
# with that binary before figures.py --compare: cross_score.csv and
# cross_score.genome beside each checkpoint, byte-identical to
# tools/cross_score.py run by hand on a copy of it (as tools/study.sh
# runs it), and the table's two cross rows (n_runs 1) are those files'
# cross distances. A re-submission, with an unfinished water run beside
# (seed 2, 1 generation by mpirun, no COMPLETE) and land's cross score
# replaced by water's (another run's file): one line for the unfinished
# run and nothing written in it; water's file kept, not scored again;
# land's refused with one line and left as it is; no figures drawn over
# the first ones; the summary fails.
camp_x=$tmp/campaign-methods
xbin=$tmp/xbin/metamorph
msg=
if [ "$prog" != "$bin" ] || ! /usr/bin/python3 -c 'import h5py, matplotlib' 2>/dev/null; then
    echo "[ SKIPPED  ] test_slurm_methods_summary_cross_scores: needs the real evolve and /usr/bin/python3 with h5py and matplotlib"
    skipped=$((skipped + 1))
    msg=skip
else
    mkdir -p "$tmp/xbin"
    printf '#!/bin/sh\necho "$1" >>%q\nexec %q "$@"\n' "$tmp/xbin/calls" "$bin" >"$xbin"
    chmod +x "$xbin"
    declare -A xcfg=()
    for m in water land; do
        xcfg[$m]=$tmp/tiny-$m.ini
        printf '%s\n\n[eval]\nscenario = %s\nspecialist_stage = adult\n' "$(cat "$config")" "$m" >"${xcfg[$m]}"
    done
    x_run() { # submits the campaign and waits: 0 when its array and summary $s (log $log) ended
        local out a
        out=$(bash "$root/slurm/submit" --campaign "$camp_x" --methods "water land" \
            --config water="${xcfg[water]}" --config land="${xcfg[land]}" --seeds 1 --generations 2 \
            --tasks-per-run $ranks --time 00:10:00 --signal-margin 60 --launcher srun \
            --setup "$root/tools/mpi-env.sh" --bin "$xbin" --no-preflight 2>&1)
        echo "$out"
        a=$(ids_of "$out" array) s=$(ids_of "$out" summary)
        array_ids+=($a $s)
        [ -n "$a" ] && [ -n "$s" ] || { msg+=" submit printed no array/summary: $out;"; return 1; }
        log=$camp_x/logs/summary-$s.out
        wait_campaign "$a $s" - || { msg+=" submission $a did not finish;"; return 1; }
    }
    if x_run; then
        [ "$(job_field "$s" JobState)" = COMPLETED ] || msg+=" summary: $(job_field "$s" JobState): $(tail -n 3 "$log" 2>/dev/null | tr '\n' ' ');"
        [ "$(grep -cx export "$tmp/xbin/calls" 2>/dev/null)" = 2 ] ||
            msg+=" $(grep -cx export "$tmp/xbin/calls" 2>/dev/null) exports by the campaign's --bin, not 2;"
        for m in water land; do
            d=$camp_x/$m/seed-1
            h=$tmp/x-hand/$m
            mkdir -p "$h" && cp "$d/checkpoint.h5" "$h/" &&
                /usr/bin/python3 "$root/tools/cross_score.py" "$h/checkpoint.h5" --bin "$bin" >"$h.log" 2>&1 ||
                msg+=" cross_score.py by hand on $m: $(tr '\n' ' ' <"$h.log");"
            for f in cross_score.csv cross_score.genome; do
                cmp -s "$d/$f" "$h/$f" || msg+=" $m: $f is not cross_score.py's by hand;"
            done
            [ "$(grep -c "^cross: $d/cross_score.csv: generation 1's champion (genome [0-9]*) .* (cross score)\$" "$log")" = 1 ] ||
                msg+=" $m: no one cross line in the summary's log;"
        done
        /usr/bin/python3 - "$camp_x" >"$tmp/x-rows.txt" 2>&1 <<'PYEOF' || msg+=" $(tr '\n' ' ' <"$tmp/x-rows.txt");"
import csv, sys
camp = sys.argv[1]
rows = {(r["method"], r["environment"], r["stage"]): r
        for r in csv.DictReader(open(f"{camp}/figures/compare_distances.csv"))}
bad = []
for m, other in (("water", "land"), ("land", "water")):
    c = next(csv.DictReader(open(f"{camp}/{m}/seed-1/cross_score.csv")))
    r = rows.get((m, other, "cross"))
    if r is None or r["n_runs"] != "1" or float(r["mean"]) != float(c["cross_distance"]):
        bad.append(f"{m}'s cross row {r}, its file's cross_distance {c['cross_distance']}")
print("; ".join(bad))
sys.exit(1 if bad else 0)
PYEOF
        # the re-submission: an unfinished run, another run's cross score
        u=$camp_x/water/seed-2
        timeout 300 mpirun -np $ranks "$bin" evolve "${xcfg[water]}" --out "$u" --seed 2 --generations 1 \
            --quiet >"$tmp/x-unfinished.log" 2>&1 || msg+=" the unfinished run: $(tail -n 1 "$tmp/x-unfinished.log");"
        cp "$camp_x/water/seed-1/cross_score.csv" "$camp_x/land/seed-1/cross_score.csv"
        sums=$(md5sum "$camp_x"/*/seed-1/cross_score.* "$camp_x"/figures/*)
        exports=$(grep -cx export "$tmp/xbin/calls")
        if x_run; then
            [ "$(job_field "$s" JobState)" = FAILED ] || msg+=" second summary: $(job_field "$s" JobState), not FAILED;"
            for p in '^summary: water seed 2: not finished \(no COMPLETE\): no cross score$' \
                "^cross: $camp_x/water/seed-1/cross_score.csv: scores generation 1's champion \\(genome [0-9]+\\): kept\$" \
                "^cross_score.py: $camp_x/land/seed-1/cross_score.csv: scores water generation 1 of config [0-9a-f]+, not this checkpoint \\(land, .*\\): left as it is\$" \
                '^summary: land seed 1: no cross score \(the line above says why\)$' '^summary: no figures: '; do
                [ "$(grep -cE "$p" "$log")" = 1 ] || msg+=" not one line '$p' in the summary's log;"
            done
            [ -z "$(find "$u" -name 'cross_score.*')" ] || msg+=" a cross score in the unfinished run;"
            [ "$(md5sum "$camp_x"/*/seed-1/cross_score.* "$camp_x"/figures/*)" = "$sums" ] ||
                msg+=" a cross score or a figure changed;"
            [ "$(grep -cx export "$tmp/xbin/calls")" = "$exports" ] || msg+=" a kept cross score was scored again;"
        fi
    fi
fi
if [ -z "$msg" ]; then ok test_slurm_methods_summary_cross_scores; elif [ "$msg" != skip ]; then
    bad test_slurm_methods_summary_cross_scores "$msg"
    tail -n 20 "$camp_x"/logs/summary-*.out 2>/dev/null
fi

# ---- a requeued attempt whose launch fails --------------------------------
run_test test_slurm_launch_failure_not_complete
# srun returns 0 for a step whose tasks never launched ("task 0 launch
# failed: Unspecified error"): the task must read the checkpoint's
# generation, not write COMPLETE, and fail with one event. Made to happen
# as on a node with a leftover step folder: the pmix plugin cannot create
# its per-step folder TmpFS/spmix_appdir_UID_JOB.0 when it exists (a
# requeued task keeps its job id, and its step is .0 again). An
# open-ended run (the real evolve, srun, 2 ranks) gets USR1 once it wrote
# a checkpoint of its own, checkpoints (exit 99) and is requeued; the
# folder is made once the job is pending again (wait_hook: before the
# nudge that starts it). The requeued attempt: "launch failed", srun exit
# 0 -> one 'fail:' event naming the generation G and the target, the task
# FAILED 1:0 with 1 restart, no COMPLETE, the checkpoint untouched,
# status "failed". The folder removed, a re-submission to G + 3 resumes
# and completes byte-identical to an uninterrupted run.
camp_lf=$tmp/campaign-launch
d=$camp_lf/water2land/seed-3
e=$d/events.log
lf_fault='' lf_job='' lf_sum='' lf_err=''
msg=
lf_run() { # GENERATIONS submit-args... -> submit's output
    local g=$1
    shift
    bash "$root/slurm/submit" --campaign "$camp_lf" --scenarios water2land \
        --config water2land="${cfg[water2land]}" --seeds 3 --tasks-per-run $ranks --time 00:10:00 \
        --signal-margin 60 --launcher srun --setup "$root/tools/mpi-env.sh" --bin "$prog" \
        --generations "$g" --no-summary --no-preflight "$@" 2>&1
}
lf_make_fault() { # wait_hook: once attempt 0 is requeued and pending again
    [ -z "$lf_fault$lf_err" ] || return 0
    lf_job=$(sed -n 's/.* job=\([0-9]*\) .*restart=0 checkpointed (exit 99): requeue job.*/\1/p' "$e" 2>/dev/null)
    [ -n "$lf_job" ] || return 0
    [ "$(job_field "$lf_job" JobState) $(job_field "$lf_job" Restarts)" = "PENDING 1" ] || return 0
    lf_sum=$(md5sum <"$d/checkpoint.h5")
    if mkdir "$cluster/tmp/spmix_appdir_$(id -u)_$lf_job.0" 2>"$tmp/lf-mkdir.err"; then
        lf_fault=$cluster/tmp/spmix_appdir_$(id -u)_$lf_job.0
        echo "it_slurm: made $lf_fault before job $lf_job's requeued attempt"
    else
        lf_err="cannot make the step folder: $(head -1 "$tmp/lf-mkdir.err")"
    fi
}
if [ "$prog" != "$bin" ]; then
    echo "[ SKIPPED  ] test_slurm_launch_failure_not_complete: needs the real evolve under srun --mpi=pmix"
    skipped=$((skipped + 1))
    msg=skip
else
    saved=("${rundirs[@]}")
    rundirs=("$d")
    note_checkpoints
    out=$(lf_run $big)
    echo "$out"
    a=$(ids_of "$out" array)
    array_ids+=($a)
    wait_hook=lf_make_fault
    wait_campaign "$a" USR1 "0.0" || msg+=" the open-ended run did not end;"
    wait_hook=
    rundirs=("${saved[@]}")
    g=$(checkpoint_gen "$d")
    if [ -n "$lf_err" ] || [ -z "$lf_fault" ]; then
        msg+=" ${lf_err:-the requeued attempt was never seen pending};"
    else
        [ "$(job_field "$lf_job" JobState) $(job_field "$lf_job" ExitCode) $(job_field "$lf_job" Restarts)" = "FAILED 1:0 1" ] ||
            msg+=" job $lf_job: $(job_field "$lf_job" JobState) $(job_field "$lf_job" ExitCode) restarts $(job_field "$lf_job" Restarts), not FAILED 1:0 1;"
        for p in 'restart=0 signal USR1: forwarding USR1' 'restart=0 checkpointed \(exit 99\): requeue job' \
            "restart=1 start: resume, srun x $ranks, .*, $big generations"; do
            grep -qE "$p" "$e" 2>/dev/null || msg+=" no event '$p';"
        done
        lf_line="restart=1 fail: srun exit 0, but checkpoint.h5 has $g generations done, not the target $big: the program did not run to the end \\(a failed launch\\? see $d/run.log\\); not complete, not requeued\$"
        tail -n 1 "$e" 2>/dev/null | grep -qE "$lf_line" || msg+=" last event '$(tail -n 1 "$e" 2>/dev/null)', not the one fail line;"
        [ "$(grep -c 'fail:' "$e" 2>/dev/null)" = 1 ] || msg+=" $(grep -c 'fail:' "$e" 2>/dev/null) fail events;"
        ! grep -qE ' complete \(' "$e" 2>/dev/null || msg+=" a completion was logged;"
        [ ! -e "$d/COMPLETE" ] || msg+=" COMPLETE written: $(tr '\n' ' ' <"$d/COMPLETE");"
        [ "$(md5sum <"$d/checkpoint.h5")" = "$lf_sum" ] || msg+=" the checkpoint changed;"
        grep -q 'launch failed' "$d/run.log" 2>/dev/null || msg+=" run.log shows no launch failure;"
        status_line=$(bash "$root/slurm/status" "$camp_lf" --bin "$bin" 2>&1 | grep '^water2land seed=3 ')
        grep -qE "^water2land seed=3 failed gen=$g .* restarts=1 last: .*fail: srun exit 0" <<<"$status_line" ||
            msg+=" status: '$status_line';"
        rmdir "$lf_fault"
        reference water2land 3 $((g + 3)) || msg+=" the uninterrupted run to $((g + 3)) failed;"
        out=$(lf_run $((g + 3)))
        a=$(ids_of "$out" array)
        array_ids+=($a)
        wait_campaign "$a" - || msg+=" the re-submission did not end;"
        grep -q "restart=0 start: resume, .*, $((g + 3)) generations" "$e" 2>/dev/null || msg+=" the re-submission did not resume;"
        grep -qx "generations=$((g + 3))" "$d/COMPLETE" 2>/dev/null || msg+=" no COMPLETE at $((g + 3)) after the re-submission;"
        cmp -s "$d/checkpoint.h5" "$tmp/ref/water2land/seed-3/checkpoint.h5" ||
            msg+=" final checkpoint differs from the uninterrupted run;"
    fi
fi
if [ -z "$msg" ]; then ok test_slurm_launch_failure_not_complete; elif [ "$msg" != skip ]; then
    bad test_slurm_launch_failure_not_complete "$msg"
    cat "$e" 2>/dev/null
    tail -n 20 "$d/run.log" 2>/dev/null
fi

# ---- the stand-in: a run that holds until its signal -----------------------
# The stand-in, 20 generations of 0.2 s, holding after the first until a
# signal comes (at most HOLD s): a signalled run cannot end first.
standin_reference() { # DIR SEED
    MM_STANDIN_SLEEP=0 "$here/slurm-standin.sh" evolve "$config" --out "$1" --seed "$2" \
        --generations 20 >/dev/null 2>&1
}
standin_submit() { # CAMPAIGN SEED HOLD submit-args... (mpirun unless the args say otherwise)
    local c=$1 seed=$2 hold=$3
    shift 3
    MM_STANDIN_SLEEP=0.2 MM_STANDIN_HOLD=$hold bash "$root/slurm/submit" --campaign "$c" \
        --scenarios water2land --config water2land="$config" --seeds "$seed" --generations 20 \
        --launcher mpirun --setup "$root/tools/mpi-env.sh" --bin "$here/slurm-standin.sh" \
        --no-preflight "$@" 2>&1
}

# ---- requeue refused -> continuation ---------------------------------------
run_test test_slurm_refused_requeue_continues
# --no-requeue: `scontrol requeue` is refused ("Requested operation is
# presently disabled"). SIGINT to the batch shell -> USR1 to the program
# -> exit 99 -> refused -> a one-task continuation (afterany on the job),
# added to the summary's dependency -> it resumes and ends identical.
# The stand-in under srun, holding until the signal.
camp_nr=$tmp/campaign-norequeue
ref_nr=$tmp/ref-norequeue
e=$camp_nr/water2land/seed-3/events.log
msg=
standin_reference "$ref_nr" 3 || msg+=" stand-in reference failed;"
saved=("${rundirs[@]}")
rundirs=("$camp_nr/water2land/seed-3")
note_checkpoints
out=$(standin_submit "$camp_nr" 3 120 --launcher srun --tasks-per-run 1 --time 00:10:00 \
    --signal-margin 60 --no-figures --sbatch-arg --no-requeue)
echo "$out"
a_nr=$(ids_of "$out" array)
s_nr=$(ids_of "$out" summary)
grep -q 'warning: job .* has Requeue=0' <<<"$out" || msg+=" submit did not warn of Requeue=0;"
if [ -z "$a_nr" ] || [ -z "$s_nr" ]; then
    msg+=" submit printed no ids;"
else
    array_ids+=($a_nr $s_nr)
    # the continuation's id is known once it is submitted: wait for the
    # first array, then for the continuation and the summary
    wait_campaign "$a_nr" INT || msg+=" first job did not end;"
    c_nr=$(sed -n 's/.* continuation: job \([0-9]*\) submitted.*/\1/p' "$e" 2>/dev/null | head -1)
    if [ -z "$c_nr" ]; then
        msg+=" no continuation submitted;"
    else
        array_ids+=("$c_nr")
        wait_campaign "$c_nr $s_nr" - || msg+=" continuation/summary did not finish;"
    fi
    for p in 'cont=0 restart=0 signal INT: forwarding USR1 to the launcher' 'cont=0 restart=0 checkpointed \(exit 99\): requeue' \
        'cont=0 restart=0 requeue refused \(.*disabled.*\): submitting a continuation' \
        "summary $s_nr now waits for afterok:$a_nr:${c_nr:-X}" 'cont=1 restart=0 start: resume' 'cont=1 restart=0 complete \(20 generations\)'; do
        grep -qE "$p" "$e" 2>/dev/null || msg+=" no event '$p';"
    done
    cmp -s "$camp_nr/water2land/seed-3/checkpoint.h5" "$ref_nr/checkpoint.h5" ||
        msg+=" final checkpoint differs from the uninterrupted run;"
    [ "$(job_field "$s_nr" JobState)" = COMPLETED ] || msg+=" summary: $(job_field "$s_nr" JobState);"
    [ -n "$c_nr" ] && [ "$(epoch_of "$(job_field "$s_nr" StartTime)")" -ge "$(epoch_of "$(job_field "$c_nr" EndTime)" 9999999999)" ] ||
        msg+=" summary started before the continuation ended;"
fi
rundirs=("${saved[@]}")
if [ -z "$msg" ]; then ok test_slurm_refused_requeue_continues; else
    bad test_slurm_refused_requeue_continues "$msg"
    cat "$e" 2>/dev/null
fi
# ---- a signal the program never gets ---------------------------------------
run_test test_slurm_lost_signal_still_stops_the_run
# srun drops a signal that comes while it is still starting the step's
# tasks, and a program gets one before its handler is installed: here
# the stand-in ignores all three (MM_STANDIN_DEAF=1) and holds after its
# first generation. USR1 to the batch shell must still stop it through
# the stop file: exit 99, requeue, the resumed attempt (which removes the
# old file) runs to the end, identical to the uninterrupted run. Without
# the stop file the deaf stand-in holds 120 s, goes on and completes in
# attempt 0.
camp_ls=$tmp/campaign-lostsignal
ref_ls=$tmp/ref-lostsignal
e=$camp_ls/water2land/seed-5/events.log
msg=
standin_reference "$ref_ls" 5 || msg+=" stand-in reference failed;"
saved=("${rundirs[@]}")
rundirs=("$camp_ls/water2land/seed-5")
note_checkpoints
out=$(MM_STANDIN_DEAF=1 standin_submit "$camp_ls" 5 120 --launcher srun --tasks-per-run 1 \
    --time 00:10:00 --signal-margin 60 --no-summary)
echo "$out"
a_ls=$(ids_of "$out" array)
if [ -z "$a_ls" ]; then
    msg+=" submit printed no ids;"
else
    array_ids+=($a_ls)
    wait_campaign "$a_ls" USR1 || msg+=" the run did not end;"
    for p in 'restart=0 signal USR1: forwarding USR1 to the launcher' 'restart=0 checkpointed \(exit 99\): requeue' \
        'restart=1 start: resume' 'restart=1 complete \(20 generations\)'; do
        grep -qE "$p" "$e" 2>/dev/null || msg+=" no event '$p';"
    done
    grep -q "standin: $camp_ls/water2land/seed-5/.stop exists" "$camp_ls/water2land/seed-5/run.log" 2>/dev/null ||
        msg+=" run.log does not show the stop file;"
    [ ! -e "$camp_ls/water2land/seed-5/.stop" ] || msg+=" the stop file outlived the resumed attempt;"
    cmp -s "$camp_ls/water2land/seed-5/checkpoint.h5" "$ref_ls/checkpoint.h5" ||
        msg+=" final checkpoint differs from the uninterrupted run;"
fi
rundirs=("${saved[@]}")
if [ -z "$msg" ]; then ok test_slurm_lost_signal_still_stops_the_run; else
    bad test_slurm_lost_signal_still_stops_the_run "$msg"
    cat "$e" 2>/dev/null
fi
# ---- a run that cannot write: failed, never requeued ------------------------
run_test test_slurm_write_failure_not_requeued
# The campaign on a 1 MB tmpfs filled to 48 kB left before submission:
# room for the logs, not for the first checkpoint. The program exits 74
# with one line in run.log; the task must fail with 74, not be requeued.
# (A file-size limit cannot stand in: it kills the MPI start-up itself,
# whose shared-memory files are larger.)
msg=
wf_mnt=$tmp/writefail-mnt
wf_mounted=0
if [ "$prog" != "$bin" ]; then
    echo "[ SKIPPED  ] test_slurm_write_failure_not_requeued: needs the real evolve (the stand-in writes no HDF5)"
    skipped=$((skipped + 1))
    msg=skip
elif ! mkdir -p "$wf_mnt" || ! mount -t tmpfs -o size=1m tmpfs "$wf_mnt" 2>"$tmp/wf-mount.err"; then
    echo "[ SKIPPED  ] test_slurm_write_failure_not_requeued: cannot mount a tmpfs: $(head -1 "$tmp/wf-mount.err")"
    skipped=$((skipped + 1))
    msg=skip
else
    wf_mounted=1
    camp_wf=$wf_mnt/campaign
    mkdir -p "$camp_wf"
    avail=$(df -k --output=avail "$wf_mnt" | tail -1)
    dd if=/dev/zero of="$wf_mnt/fill" bs=1k count=$((avail - 48)) 2>/dev/null
    out=$(bash "$root/slurm/submit" --campaign "$camp_wf" --scenarios water2land \
        --config water2land="${cfg[water2land]}" --seeds 1 --tasks-per-run $ranks --time 00:10:00 \
        --signal-margin 60 --launcher srun --setup "$root/tools/mpi-env.sh" --bin "$prog" \
        --generations 3 --no-summary --no-preflight 2>&1)
    echo "$out"
    a_wf=$(ids_of "$out" array)
    if [ -z "$a_wf" ]; then
        msg+=" submit printed no id;"
    else
        array_ids+=($a_wf)
        wait_campaign "$a_wf" - || msg+=" the job did not end;"
        d=$camp_wf/water2land/seed-1
        e=$d/events.log
        task=$(sed -n 's/.* task=\([0-9_]*\) .* start: .*/\1/p' "$e" 2>/dev/null | head -1)
        [ "$(job_field "$task" JobState)" = FAILED ] && [ "$(job_field "$task" ExitCode)" = 74:0 ] ||
            msg+=" job ${task:-?}: $(job_field "$task" JobState) $(job_field "$task" ExitCode);"
        [ "$(job_field "$task" Restarts)" = 0 ] || msg+=" restarts $(job_field "$task" Restarts);"
        [ "$(grep -c ' start: ' "$e" 2>/dev/null)" = 1 ] || msg+=" $(grep -c ' start: ' "$e" 2>/dev/null) start(s);"
        grep -q 'restart=0 fail: the run could not write its files (exit 74' "$e" 2>/dev/null || msg+=" no exit-74 event;"
        ! grep -qE ': requeue job|requeue refused|continuation' "$e" 2>/dev/null || msg+=" requeued;"
        grep -q "^metamorph: $d/checkpoint.h5.tmp: cannot write: No space left on device$" "$d/run.log" 2>/dev/null ||
            msg+=" run.log lacks the one line;"
        [ -z "$(find "$d" -name '*.tmp*')" ] && [ ! -e "$d/checkpoint.h5" ] || msg+=" files left: $(ls "$d");"
    fi
fi
if [ -z "$msg" ]; then ok test_slurm_write_failure_not_requeued; elif [ "$msg" != skip ]; then
    bad test_slurm_write_failure_not_requeued "$msg"
    cat "$camp_wf"/water2land/seed-1/events.log "$camp_wf"/water2land/seed-1/run.log 2>/dev/null
fi
[ $wf_mounted = 1 ] && { umount "$wf_mnt" 2>/dev/null || umount -l "$wf_mnt"; }

# ---- preemption: Slurm's requeue, not the task's --------------------------
run_test test_slurm_preemption_waits_for_slurms_requeue
# A job of partition "high" preempts the run (PreemptMode=REQUEUE,
# GraceTime 15 s, preempt_send_user_signal): USR1 at preemption -> exit 99
# -> the task sees PreemptTime and does not requeue itself -> Slurm
# requeues it at the end of the grace time -> it resumes and ends
# identical. Stand-in, holding until the signal.
camp_pr=$tmp/campaign-preempt
ref_pr=$tmp/ref-preempt
msg=
standin_reference "$ref_pr" 5 || msg+=" stand-in reference failed;"
out=$(standin_submit "$camp_pr" 5 120 --tasks-per-run "$(nproc)" --time 10 --signal-margin 60 --no-summary)
arr4=$(ids_of "$out" array)
e=$camp_pr/water2land/seed-5/events.log
if [ -z "$arr4" ]; then
    msg+=" submit printed no array id: $out"
else
    array_ids+=($arr4)
    # the preemptor, once the run is past its first generation
    for _ in $(seq 600); do
        [ -f "$camp_pr/water2land/seed-5/checkpoint.h5" ] && break
        sleep 0.1
    done
    hi=$(sbatch --parsable --partition=high --ntasks="$(nproc)" --output=/dev/null --wrap true 2>&1)
    array_ids+=("$hi")
    wait_campaign "$arr4 $hi" - || msg+=" did not finish;"
    for p in 'restart=0 signal USR1: forwarding USR1' 'restart=0 checkpointed \(exit 99\); preempted at .*not requeued here' \
        'restart=1 start: resume' 'restart=1 complete \(20 generations\)'; do
        grep -qE "$p" "$e" 2>/dev/null || msg+=" no event '$p';"
    done
    ! grep -q 'requeue job' "$e" 2>/dev/null || msg+=" the task requeued itself while preempted;"
    [ "$(job_field "$hi" JobState)" = COMPLETED ] || msg+=" preemptor: $(job_field "$hi" JobState);"
    grep -q "preempted JobId=${arr4}_0.* has been requeued" "$cluster/log/slurmctld.log" || msg+=" slurmctld did not requeue it;"
    cmp -s "$camp_pr/water2land/seed-5/checkpoint.h5" "$ref_pr/checkpoint.h5" ||
        msg+=" final checkpoint differs from the uninterrupted run;"
fi
if [ -z "$msg" ]; then ok test_slurm_preemption_waits_for_slurms_requeue; else
    bad test_slurm_preemption_waits_for_slurms_requeue "$msg"
    cat "$e" 2>/dev/null
fi

# ---- the real time-limit signal ------------------------------------------
run_test test_slurm_time_limit_signal_requeues
# Slurm itself sends --signal=B:USR1@MARGIN. slurmctld checks time limits
# once every 30 s (PERIODIC_TIMEOUT in its background loop) and sends the
# signal at the first check where now + MARGIN + 30 >= the end time (the
# start plus the limit, in whole minutes): so anywhere in the 30 s before
# the asked-for moment. A limit fixed at submission ties that moment to
# the job's start, not to the program's: with limit 60 s and margin 25 s
# (the signal 5-36 s after the start) a batch script that was not up 5 s
# after the start (load 30) took the signal before the program started.
# So the job is submitted with --time 10 --signal-margin 90 (no signal for
# 8 minutes), and once the stand-in runs and holds for its signal (its
# "holding" line in run.log), the limit is cut with scontrol to the whole
# minutes that end 60-120 s from now: now + 90 + 30 >= the end, so
# slurmctld sends the signal at its next check (within 30 s), at least
# 30 s before the limit. The stand-in holds until it comes (at most 300 s:
# the cut limit ends the job first). The requeued attempt gets a 10-minute
# limit (no signal in it). Launched with mpirun, the fallback. Always the
# stand-in: the real evolve would need a reference as long as the wait.
camp_tl=$tmp/campaign-tl
ref_tl=$tmp/ref-tl
d=$camp_tl/water2land/seed-7
e=$d/events.log
msg=
standin_reference "$ref_tl" 7 || msg+=" stand-in reference failed;"
out=$(standin_submit "$camp_tl" 7 300 --tasks-per-run 1 --time 10 --signal-margin 90 --no-summary)
arr3=$(ids_of "$out" array)
if [ -z "$arr3" ]; then
    msg+=" submit printed no array id: $out"
else
    array_ids+=($arr3)
    deadline=$((SECONDS + ${MM_IT_SLURM_TIMEOUT:-420}))
    until grep -q '^standin: holding for a signal' "$d/run.log" 2>/dev/null || [ $SECONDS -ge $deadline ]; do
        sleep 0.2
    done
    started=$(epoch_of "$(job_field "${arr3}_0" StartTime)")
    cut_at=$(date +%s)
    lim=$(((cut_at - started + 120) / 60))
    if ! grep -q '^standin: holding for a signal' "$d/run.log" 2>/dev/null; then
        msg+=" the stand-in never held for its signal;"
    elif ! timeout 10 scontrol update JobId="${arr3}_0" TimeLimit="$lim" 2>"$tmp/tl-update.err"; then
        msg+=" cannot cut the limit to $lim min: $(head -1 "$tmp/tl-update.err");"
    fi
    nudge_extra=TimeLimit=10
    wait_campaign "$arr3" - || msg+=" did not finish;"
    nudge_extra=
    grep -q 'restart=0 start: fresh, mpirun x 1' "$e" 2>/dev/null || msg+=" not launched with mpirun;"
    grep -q 'restart=0 signal USR1: forwarding' "$e" 2>/dev/null || msg+=" no USR1 from the time limit in attempt 0;"
    grep -q 'restart=0 checkpointed (exit 99): requeue' "$e" 2>/dev/null || msg+=" attempt 0 did not checkpoint and requeue;"
    grep -qE 'restart=[1-9][0-9]* start: resume' "$e" 2>/dev/null || msg+=" no resumed attempt;"
    [ -f "$d/COMPLETE" ] || msg+=" not complete;"
    cmp -s "$d/checkpoint.h5" "$ref_tl/checkpoint.h5" || msg+=" final checkpoint differs from the uninterrupted run;"
    # slurmctld's own time-limit warning, not a signal from this test
    sent_at=$(grep -m1 "send_job_warn_signal: warning signal 10 to JobId=$arr3" "$cluster/log/slurmctld.log" | cut -c2-24)
    [ -n "$sent_at" ] || msg+=" slurmctld logged no time-limit warning signal;"
    t1=$(epoch_of "$(sed -n 's/^\([^ ]*\) .*restart=0 signal USR1.*/\1/p' "$e" | head -1)")
    echo "it_slurm: time-limit USR1 reached the batch shell $((t1 - cut_at)) s after the limit was cut to $lim min, $((cut_at - started)) s after the start (slurmctld sent it at ${sent_at:-?})"
fi
if [ -z "$msg" ]; then ok test_slurm_time_limit_signal_requeues; else
    bad test_slurm_time_limit_signal_requeues "$msg"
    cat "$e" 2>/dev/null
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
