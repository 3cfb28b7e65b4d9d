#!/usr/bin/env bash
# campaign.sbatch - one task of a campaign job array: one evolution run
# (scenario x seed) in CAMPAIGN/<scenario>/seed-<n>/. Submitted by
# slurm/submit, which sets the array, --ntasks, --time and
# --signal=B:USR1@MARGIN on the command line and exports
# MM_CAMPAIGN (the campaign folder) and MM_TASKS (this submission's task
# table: "index scenario seed config" per line).
#
# What a task does:
#   - CAMPAIGN/<scenario>/seed-<n>/COMPLETE exists -> nothing (exit 0):
#     re-submitting a campaign is safe and only runs what is unfinished;
#   - checkpoint.h5 exists -> `metamorph evolve ... --resume`, else a fresh
#     run; launched with `srun --mpi=pmix` (or mpirun when srun has no
#     pmix plugin, or as MM_LAUNCHER says);
#   - SIGUSR1 (the time-limit warning), SIGTERM or SIGINT reaching this
#     shell is forwarded to the launcher, which forwards it to every rank;
#     the master checkpoints at the next safe point and exits 99;
#   - exit 99 -> `scontrol requeue ${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID}`
#     (the array task itself: it keeps its job id); the requeued task resumes from the checkpoint; exit 0 -> COMPLETE
#     is written; any other status fails the task (see run.log).
# Logs: CAMPAIGN/<scenario>/seed-<n>/events.log (one line per event, every
# attempt, with SLURM_RESTART_COUNT), .../run.log (the program's output,
# appended across attempts), and Slurm's CAMPAIGN/logs/<array>_<index>.out.
#
#SBATCH --job-name=metamorph
#SBATCH --requeue
#SBATCH --open-mode=append
set -u

campaign=${MM_CAMPAIGN:?MM_CAMPAIGN is not set (use slurm/submit)}
tasks=${MM_TASKS:?MM_TASKS is not set (use slurm/submit)}
idx=${SLURM_ARRAY_TASK_ID:?not an array task (use slurm/submit)}
restart=${SLURM_RESTART_COUNT:-0}

if [ ! -f "$campaign/campaign.conf" ]; then
    echo "campaign.sbatch: $campaign/campaign.conf: missing (use slurm/submit)" >&2
    exit 1
fi
# MM_BIN, MM_LAUNCHER, MM_GENERATIONS, MM_SETUP, MM_MAX_RESTARTS
# shellcheck source=/dev/null
source "$campaign/campaign.conf"

read -r _ scenario seed config < <(awk -v i="$idx" '$1 == i' "$tasks")
if [ -z "${config:-}" ]; then
    echo "campaign.sbatch: $tasks: no task $idx" >&2
    exit 1
fi
rundir=$campaign/$scenario/seed-$seed
mkdir -p "$rundir" || exit 1
events=$rundir/events.log

event() {
    local line
    line="$(date -u +%Y-%m-%dT%H:%M:%SZ) job=${SLURM_JOB_ID:-?} task=${SLURM_ARRAY_JOB_ID:-?}_$idx restart=$restart $*"
    echo "$line" >>"$events"
    echo "campaign: $scenario seed $seed: $line"
}

if [ -f "$rundir/COMPLETE" ]; then
    event "skip: already complete"
    exit 0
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
# the run folder for the whole task (where flock exists and the file
# system supports it).
if command -v flock >/dev/null 2>&1; then
    exec 9>"$rundir/.lock"
    if ! flock -n 9; then
        event "fail: another task holds $rundir/.lock"
        exit 1
    fi
fi

ntasks=${SLURM_NTASKS:-1}
launcher=${MM_LAUNCHER:-auto}
if [ "$launcher" = auto ]; then
    if command -v srun >/dev/null 2>&1 && srun --mpi=list 2>&1 | grep -qw pmix; then
        launcher=srun
    else
        launcher=mpirun
    fi
fi
case "$launcher" in
srun) launch=(srun --mpi=pmix --ntasks="$ntasks") ;;
mpirun) launch=(mpirun -np "$ntasks") ;;
*)
    event "fail: unknown launcher '$launcher' (auto, srun, mpirun)"
    exit 1
    ;;
esac

args=(evolve "$config" --out "$rundir" --seed "$seed" --quiet)
[ -n "${MM_GENERATIONS:-}" ] && args+=(--generations "$MM_GENERATIONS")
if [ -f "$rundir/checkpoint.h5" ]; then
    args+=(--resume)
    mode=resume
else
    mode=fresh
fi

# The program runs in the background so that this shell can take the
# signal (a foreground command would delay the trap until it ends) and
# forward it.
child=
signalled=0
forwarded=0
forward() { # SIGNAL
    signalled=1
    forwarded=1
    event "signal $1: forwarding to the launcher (pid ${child:-none})"
    [ -n "$child" ] && kill "-$1" "$child" 2>/dev/null
}
trap 'forward USR1' USR1
trap 'forward TERM' TERM
trap 'forward INT' INT

event "start: $mode, $launcher x $ntasks, config $config"
"${launch[@]}" "$MM_BIN" "${args[@]}" >>"$rundir/run.log" 2>&1 &
child=$!
while :; do
    signalled=0
    wait "$child"
    rc=$?
    # A trap interrupts `wait` (status > 128): the program is still
    # checkpointing, so wait again for its real exit status.
    [ $signalled = 1 ] || break
done
child=

# A signal that reached the program before it installed its handlers
# kills it (status 128 + signal); its last checkpoint is intact (written
# to a temporary file and renamed), so that attempt is requeued too.
requeue=0
case $rc in
99) requeue=1 ;;
130 | 138 | 143) [ $forwarded = 1 ] && requeue=1 ;;
esac

if [ $rc = 0 ]; then
    echo "finished $(date -u +%Y-%m-%dT%H:%M:%SZ) job ${SLURM_JOB_ID:-?}" >"$rundir/COMPLETE"
    event "complete"
    exit 0
fi
if [ $requeue = 0 ]; then
    event "fail: program exit $rc (see $rundir/run.log)"
    exit "$rc"
fi
if [ $rc = 99 ]; then
    what="checkpointed (exit 99)"
else
    what="killed by the forwarded signal before it could checkpoint (exit $rc)"
fi
if [ "$restart" -ge "${MM_MAX_RESTARTS:-100}" ]; then
    event "$what but restart $restart >= max ${MM_MAX_RESTARTS:-100}: not requeued; re-submit to continue"
    exit 99
fi
# The task's own id: ARRAY_TASK. A bare $SLURM_JOB_ID is ambiguous for
# the array's last task, whose job id is also the array's id, and
# `scontrol requeue ARRAY` would requeue every task, finished or not.
self=${SLURM_ARRAY_JOB_ID:?}_${SLURM_ARRAY_TASK_ID:?}
event "$what: requeue job $self (job id ${SLURM_JOB_ID:-?})"
if scontrol requeue "$self"; then
    exit 0
fi
event "requeue refused: re-submit the campaign to continue"
exit 99
