#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# campaign.sbatch - one task of a campaign job array: one evolution run
# (scenario x seed) in CAMPAIGN/<scenario>/seed-<n>/. Submitted by
# slurm/submit, which sets the array, --ntasks, --time and
# --signal=B:USR1@MARGIN on the command line and exports MM_CAMPAIGN (the
# campaign folder), MM_TASKS (this submission's task table: "index
# scenario seed config generations" per line) and MM_CONF (this
# submission's settings, CAMPAIGN/tasks/<stamp>.conf).
#
# What a task does:
#   - CAMPAIGN/<scenario>/seed-<n>/COMPLETE records the generations reached;
#     at least this submission's target -> nothing (exit 0), so re-submitting
#     is safe; a higher target (a pilot, then the full campaign) -> resume;
#   - checkpoint.h5 exists -> `metamorph evolve ... --resume`, else a fresh
#     run; launched with `srun -K0 [--mpi=TYPE]` (the site's MpiDefault
#     unless --mpi was given; mpirun when there is no srun, or as
#     MM_LAUNCHER says);
#   - SIGUSR1 (the time-limit warning, or a preemption with
#     PreemptParameters=send_user_signal), SIGTERM or SIGINT reaching this
#     shell is forwarded to the launcher as SIGUSR1 (srun turns TERM into
#     KILL, mpirun aborts on TERM/INT), which passes it to every rank: the
#     master finishes its generation, checkpoints and exits 99. The shell
#     also creates the run's stop file (.stop, `evolve --stop-file`,
#     removed before each attempt starts), which the master honours the
#     same way: a signal srun drops while it is still starting the tasks,
#     or that reaches the program before its handler is installed, still
#     stops the run. A signal that arrives before the program started
#     stops the task before it starts;
#   - exit 99, or death by a signal after a forwarded one (137 included: a
#     KILL after the grace time; the last checkpoint is intact, written to
#     a temporary file and renamed) -> `scontrol requeue ARRAY_INDEX` (the
#     array task itself, never the whole array): it keeps its job id and
#     resumes from the checkpoint. When Slurm is preempting the job
#     (PreemptTime set) it requeues or cancels the job itself: the task
#     then waits for that instead of racing it. When the requeue is refused
#     (the job's requeue flag is 0, a site plugin), the task submits a
#     one-task continuation (the same task table, afterany on this job),
#     adds it to the summary's dependency and exits 0;
#   - exit 74 (a checkpoint or timings.csv write failed: disk full, quota,
#     I/O error; the last checkpoint is intact) -> the task fails with 74
#     and is never requeued: a resume would fail the same way until there
#     is room; re-submit then;
#   - exit 0 and checkpoint.h5 at the target generation (`metamorph
#     inspect`) -> COMPLETE (generations, config hash, job). Exit 0 short
#     of the target (srun returns 0 for a step whose tasks never
#     launched: "task 0 launch failed") fails the task (exit 1, one event
#     saying so), never requeued; anything else fails the task too (see
#     run.log).
# Logs: CAMPAIGN/<scenario>/seed-<n>/events.log (one line per event, every
# attempt, with SLURM_RESTART_COUNT and the continuation count),
# .../run.log (the program's output, appended across attempts), and
# Slurm's CAMPAIGN/logs/<array>_<index>.out.
#
#SBATCH --job-name=metamorph
#SBATCH --requeue
#SBATCH --open-mode=append
set -u

# Signals are recorded from the first line on: one that arrives before the
# program runs must not kill this shell (USR1's default action) or be lost.
child=
pending=
signalled=0
forwarded=0
stopfile=
forward() { # WHAT: USR1 to the launcher, logged and counted
    forwarded=1
    event "$1: forwarding USR1 to the launcher (pid $child)"
    kill -USR1 "$child" 2>/dev/null
}
on_signal() { # SIGNAL
    signalled=1
    # once armed (just before the launch), the request that cannot be lost
    [ -z "$stopfile" ] || : >"$stopfile"
    if [ -n "$child" ]; then
        forward "signal $1"
    else
        pending=${pending:-$1}
    fi
}
trap 'on_signal USR1' USR1
trap 'on_signal TERM' TERM
trap 'on_signal INT' INT

campaign=${MM_CAMPAIGN:?MM_CAMPAIGN is not set (use slurm/submit)}
tasks=${MM_TASKS:?MM_TASKS is not set (use slurm/submit)}
idx=${SLURM_ARRAY_TASK_ID:?not an array task (use slurm/submit)}
restart=${SLURM_RESTART_COUNT:-0}
cont=${MM_CONTINUATION:-0}
conf=${MM_CONF:-$campaign/campaign.conf}

if [ ! -f "$conf" ]; then
    echo "campaign.sbatch: $conf: missing (use slurm/submit)" >&2
    exit 1
fi
# MM_BIN, MM_LAUNCHER, MM_MPI, MM_SETUP, MM_MAX_RESTARTS, MM_ROOT,
# MM_GENERATIONS, MM_JOB_ARGS (for a continuation), MM_DEPS (summary file)
# shellcheck source=/dev/null
source "$conf"

read -r _ scenario seed config target < <(awk -v i="$idx" '$1 == i' "$tasks")
if [ -z "${config:-}" ]; then
    echo "campaign.sbatch: $tasks: no task $idx" >&2
    exit 1
fi
target=${target:-${MM_GENERATIONS:-}}
rundir=$campaign/$scenario/seed-$seed
mkdir -p "$rundir" || exit 1
events=$rundir/events.log

event() {
    local line
    line="$(date -u +%Y-%m-%dT%H:%M:%SZ) job=${SLURM_JOB_ID:-?} task=${SLURM_ARRAY_JOB_ID:-?}_$idx cont=$cont restart=$restart $*"
    echo "$line" >>"$events"
    echo "campaign: $scenario seed $seed: $line"
}

if [ -f "$rundir/COMPLETE" ]; then
    reached=$(sed -n 's/^generations=//p' "$rundir/COMPLETE")
    if [ -z "$target" ] || { [ -n "$reached" ] && [ "$reached" -ge "$target" ]; } ||
        { [ -z "$reached" ] && [ ! -f "$rundir/checkpoint.h5" ]; }; then
        event "skip: already complete${reached:+ ($reached generations)}"
        exit 0
    fi
    event "COMPLETE at ${reached:-an unrecorded number of} generations, target $target: resuming"
    mv -f "$rundir/COMPLETE" "$rundir/COMPLETE.prev"
fi

# Site setup (module load openmpi ...) before anything MPI.
if [ -n "${MM_SETUP:-}" ]; then
    # shellcheck source=/dev/null
    source "$MM_SETUP" || {
        event "fail: setup file $MM_SETUP returned nonzero"
        exit 1
    }
fi
# Readers (inspect, figures) may open a checkpoint while the master writes
# the next one, and parallel file systems often cannot lock at all.
export HDF5_USE_FILE_LOCKING=FALSE

# Two tasks of two submissions must never drive one run: hold a lock on
# the run folder for the whole task. Only "held by another" (exit 200
# after 60 s: a requeued attempt may start while the last processes of
# the one before are still exiting on a busy node) counts as held; a file
# system without flock (Lustre mounted noflock: an error) gets a warning
# and no lock.
lock_holders() { # FILE -> " pid N (COMMAND)" for each other process here that has it open
    local pid
    for pid in $(find /proc/[0-9]*/fd -maxdepth 1 -lname "$1" 2>/dev/null | cut -d/ -f3 | sort -un); do
        [ "$pid" != $$ ] || continue
        printf ' pid %s (%s)' "$pid" "$(tr '\0' ' ' 2>/dev/null <"/proc/$pid/cmdline" | cut -c1-60)"
    done | head -c 300
}
if command -v flock >/dev/null 2>&1; then
    exec 9>"$rundir/.lock"
    flock -w 60 -E 200 9 2>"$rundir/.lock.err"
    lrc=$?
    if [ $lrc = 200 ]; then
        holders=$(exec 9>&-; lock_holders "$rundir/.lock")
        event "fail: another task holds $rundir/.lock (${holders:+held here by$holders; }waited 60 s)"
        exit 1
    elif [ $lrc != 0 ]; then
        event "warning: flock on $rundir/.lock failed ($(head -c 200 "$rundir/.lock.err" | tr '\n' ' ')): running without the lock"
    fi
    rm -f "$rundir/.lock.err"
fi

ntasks=${SLURM_NTASKS:-1}
launcher=${MM_LAUNCHER:-auto}
if [ "$launcher" = auto ]; then
    if command -v srun >/dev/null 2>&1; then launcher=srun; else launcher=mpirun; fi
fi
case "$launcher" in
# -K0: a worker's nonzero exit must not make KillOnBadExit=1 sites kill
# the step (the master's 99 would become 137).
srun) launch=(srun -K0 --ntasks="$ntasks" ${MM_MPI:+--mpi="$MM_MPI"}) ;;
mpirun) launch=(mpirun -np "$ntasks") ;;
*)
    event "fail: unknown launcher '$launcher' (auto, srun, mpirun)"
    exit 1
    ;;
esac

args=(evolve "$config" --out "$rundir" --seed "$seed" --quiet --stop-file "$rundir/.stop")
[ -n "$target" ] && args+=(--generations "$target")
if [ -f "$rundir/checkpoint.h5" ]; then
    args+=(--resume)
    mode=resume
else
    mode=fresh
fi

# The generation of the run's checkpoint (`metamorph inspect`), or nothing
# when there is none or it cannot be read.
checkpoint_generation() {
    [ -f "$rundir/checkpoint.h5" ] || return 0
    "$MM_BIN" inspect "$rundir/checkpoint.h5" 2>/dev/null | awk '$1 == "generations" && $2 ~ /^[0-9]+$/ {print $2; exit}'
}

# Is Slurm preempting this job? Then it requeues (PreemptMode=REQUEUE) or
# cancels it itself when the grace time ends.
preempt_time() {
    local t
    t=$(scontrol -o show job "${SLURM_JOB_ID:-0}" 2>/dev/null | tr ' ' '\n' | sed -n 's/^PreemptTime=//p' | head -1)
    case "$t" in '' | None | Unknown | 0) return 1 ;; esac
    echo "$t"
}

# One-task continuation when `scontrol requeue` is refused: the same task
# table and settings, after this job ends; the summary waits for it too.
continuation() {
    local out id envclean=() v
    for v in $(compgen -e); do
        case "$v" in SLURM_CONF) ;; SLURM_* | SBATCH_*) envclean+=(-u "$v") ;; esac
    done
    out=$(env "${envclean[@]}" sbatch --parsable "${MM_JOB_ARGS[@]}" --array="$idx" \
        --dependency=afterany:"${SLURM_JOB_ID:?}" \
        --export=ALL,MM_CAMPAIGN="$campaign",MM_TASKS="$tasks",MM_CONF="$conf",MM_CONTINUATION=$((cont + 1)) \
        "$MM_ROOT/slurm/campaign.sbatch" 2>&1) || {
        event "fail: continuation refused by sbatch: $(echo "$out" | tr '\n' ' ')"
        return 1
    }
    id=${out%%;*}
    echo "$(date -u +%Y%m%dT%H%M%SZ) array=$id tasks=$tasks continuation-of=${SLURM_ARRAY_JOB_ID:-?}_$idx" \
        >>"$campaign/submissions.log"
    event "continuation: job $id submitted (afterany:${SLURM_JOB_ID})"
    [ -n "${MM_DEPS:-}" ] && [ -f "$MM_DEPS" ] || return 0
    (
        flock -w 30 8 2>/dev/null
        local sum deps
        sum=$(sed -n 's/^summary=//p' "$MM_DEPS")
        deps=$(sed -n 's/^deps=//p' "$MM_DEPS")
        [ -n "$sum" ] || exit 0
        deps=$deps:$id
        if scontrol update JobId="$sum" Dependency="afterok:$deps" 2>"$rundir/.dep.err"; then
            printf 'summary=%s\ndeps=%s\n' "$sum" "$deps" >"$MM_DEPS.tmp" && mv -f "$MM_DEPS.tmp" "$MM_DEPS"
            event "summary $sum now waits for afterok:$deps"
        else
            event "warning: summary $sum not updated ($(tr '\n' ' ' <"$rundir/.dep.err")): it may start before continuation $id"
        fi
        rm -f "$rundir/.dep.err"
    ) 8>>"$MM_DEPS.lock"
    return 0
}

# A stop file left by an earlier attempt is not this attempt's request.
# Armed from here on: a signal from now until the launcher has its pid
# (which `pending` alone would miss once the program is launched) leaves
# the file, and the program stops at its first generation.
rm -f "$rundir/.stop"
stopfile=$rundir/.stop
if [ -n "$pending" ]; then
    rc=0
    what="signal $pending before the program started"
    event "$what"
else
    event "start: $mode, $launcher x $ntasks${MM_MPI:+ (--mpi=$MM_MPI)}, config $config${target:+, $target generations}"
    # In the background, so that this shell takes the signal now (a
    # foreground command would delay the trap until it ends).
    "${launch[@]}" "$MM_BIN" "${args[@]}" >>"$rundir/run.log" 2>&1 &
    child=$!
    # A signal after the check above and before child was set left only
    # the stop file: forward it now too, and count it as forwarded.
    [ -z "$pending" ] || forward "signal $pending while the launcher started"
    while :; do
        signalled=0
        wait "$child"
        rc=$?
        # A trap interrupts `wait` (status > 128): the program is still
        # checkpointing, so wait again for its real exit status.
        [ $signalled = 1 ] || break
    done
    child=
    case $rc in
    0)
        # The launcher's 0 is not the program's: srun returns 0 when the
        # step never launched ("task 0 launch failed"). Complete only when
        # the checkpoint really is at the target.
        want=${target:-$("$MM_BIN" config "$config" --dump 2>/dev/null | sed -n 's/^generations = \([0-9]*\).*/\1/p' | head -1)}
        reached=$(checkpoint_generation)
        if [ -n "$want" ] && [ -n "$reached" ] && [ "$reached" -ge "$want" ]; then
            hash=$("$MM_BIN" config "$config" --hash 2>/dev/null | head -1)
            {
                echo "finished=$(date -u +%Y-%m-%dT%H:%M:%SZ)"
                echo "job=${SLURM_JOB_ID:-?}"
                echo "generations=$reached"
                echo "config_hash=${hash:-unknown}"
            } >"$rundir/COMPLETE.tmp" && mv -f "$rundir/COMPLETE.tmp" "$rundir/COMPLETE"
            event "complete ($reached generations)"
            exit 0
        fi
        # Not COMPLETE, and not requeued: a launch that failed once
        # (a node's leftover step folder, a broken MPI) fails the same
        # way again; re-submit once it is mended and the run resumes.
        if [ -z "$want" ]; then
            event "fail: $launcher exit 0, but no target to check it against ($config has no [run] generations, none given); not complete"
        else
            event "fail: $launcher exit 0, but checkpoint.h5 has ${reached:-no (missing or unreadable)} generations done, not the target $want: the program did not run to the end (a failed launch? see $rundir/run.log); not complete, not requeued"
        fi
        exit 1
        ;;
    99) what="checkpointed (exit 99)" ;;
    74)
        event "fail: the run could not write its files (exit 74: disk full or I/O error, see $rundir/run.log); the last checkpoint stands; not requeued: make room, then re-submit"
        exit 74
        ;;
    130 | 137 | 138 | 143)
        if [ $forwarded = 0 ]; then
            event "fail: program killed (exit $rc) without a signal to this task (see $rundir/run.log)"
            exit "$rc"
        fi
        what="killed after the forwarded signal (exit $rc): the last checkpoint stands"
        ;;
    *)
        event "fail: program exit $rc (see $rundir/run.log)"
        exit "$rc"
        ;;
    esac
fi

if pt=$(preempt_time); then
    event "$what; preempted at $pt: Slurm requeues or cancels this job itself, not requeued here"
    # Until Slurm ends the job at the end of the grace time. The sleep
    # does not hold the run's lock: one that outlives this shell (a
    # process tracker that loses orphans: proctrack/linuxproc) would make
    # the requeued attempt fail on "another task holds the lock".
    while :; do
        sleep 30 9>&- &
        wait $!
    done
fi
if [ $((restart + cont)) -ge "${MM_MAX_RESTARTS:-100}" ]; then
    event "$what but restart $restart + continuation $cont >= max ${MM_MAX_RESTARTS:-100}: not requeued; re-submit to continue"
    exit 99
fi
# The task's own id: ARRAY_TASK. A bare $SLURM_JOB_ID is ambiguous for
# the array's last task, whose job id is also the array's id, and
# `scontrol requeue ARRAY` would requeue every task, finished or not.
self=${SLURM_ARRAY_JOB_ID:?}_${SLURM_ARRAY_TASK_ID:?}
event "$what: requeue job $self (job id ${SLURM_JOB_ID:-?})"
# Up to three tries, 1 and 2 s apart: a busy controller refuses a
# requeue now and then with no message (seen on the test suite's
# single-node cluster under load); a requeue the site disables is refused
# every time, and the continuation below takes over.
for try in 1 2 3; do
    if err=$(scontrol requeue "$self" 2>&1); then
        exit 0
    fi
    [ $try = 3 ] || {
        event "requeue refused ($(echo "$err" | tr '\n' ' ')), try $try of 3"
        sleep $try
    }
done
event "requeue refused ($(echo "$err" | tr '\n' ' ')): submitting a continuation"
continuation && exit 0
exit 99
