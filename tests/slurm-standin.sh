#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# slurm-standin.sh - a stand-in for `metamorph evolve` with the same
# command line and the same contract on signals, used by tests/it_slurm.sh
# only while the real evolve is not built (and with MM_IT_SLURM_STANDIN=1):
#
#   slurm-standin.sh evolve CONFIG --out DIR [--resume] [--generations N]
#                    [--seed S] [--quiet] [--stop-file PATH]
#
# Rank 0 (SLURM_PROCID / OMPI_COMM_WORLD_RANK) "evolves": each generation
# sleeps MM_STANDIN_SLEEP seconds (default 0.2) and advances a number chain
# seeded by S, then writes DIR/checkpoint.h5 (a text file: generation and
# state, written to a temporary file and renamed). The generation count is
# --generations or [run] generations of CONFIG. SIGUSR1/SIGTERM/SIGINT ->
# checkpoint after the current generation, exit 99; finished -> exit 0;
# --resume continues from the checkpoint, so an interrupted and resumed run
# ends with the same final file as an uninterrupted one. Other ranks exit 0.
# --stop-file PATH existing is a stop request like a signal (checked with
# the signal flag). MM_STANDIN_HOLD=S (fresh runs only): after the first
# generation, wait up to S seconds for a stop request before going on, so
# that a test can give a signal from Slurm all the time it needs to arrive
# (checked every 0.1 s). MM_STANDIN_DEAF=1: the three signals are ignored,
# as by a launcher that drops a signal while it starts its tasks or a
# program that gets one before its handler is installed; only the stop
# file stops it then.
#
#   slurm-standin.sh inspect CHECKPOINT
#
# prints "generations N (0..N-1 done)" as `metamorph inspect` does (campaign.sbatch reads
# it before it writes COMPLETE); exit 1 when the file is not a stand-in's.
set -u
if [ "${1:-}" = inspect ]; then
    g=$(awk '$1 == "generation" {print $2}' "${2:?checkpoint}" 2>/dev/null)
    [ -n "$g" ] || { echo "standin: ${2}: not a stand-in checkpoint" >&2; exit 1; }
    printf 'file             %s\ngenerations      %s (0..%s done)\n' "$2" "$g" "$((g - 1))"
    exit 0
fi
if [ $# = 0 ]; then # the command list, as `metamorph` prints it
    echo "usage: slurm-standin.sh evolve CONFIG --out DIR [--resume] [--generations N] [--seed S] [--quiet] [--stop-file PATH]"
    echo "       slurm-standin.sh inspect CHECKPOINT"
    exit 1
fi
rank=${SLURM_PROCID:-${OMPI_COMM_WORLD_RANK:-0}}
[ "$rank" = 0 ] || exit 0
[ "${1:-}" = evolve ] || { echo "standin: only 'evolve' and 'inspect'" >&2; exit 2; }
config=${2:?config}
shift 2
out='' resume=0 gens='' seed=1 stopfile=''
while [ $# -gt 0 ]; do
    case "$1" in
    --out) out=$2; shift ;;
    --resume) resume=1 ;;
    --generations) gens=$2; shift ;;
    --seed) seed=$2; shift ;;
    --quiet) ;;
    --stop-file) stopfile=$2; shift ;;
    *) echo "standin: unknown option $1" >&2; exit 2 ;;
    esac
    shift
done
[ -n "$out" ] || { echo "standin: --out DIR needed" >&2; exit 2; }
if [ -z "$gens" ]; then
    gens=$(awk -F'[=;]' '/^\[/ {s=$0} s=="[run]" && $1 ~ /^[ \t]*generations[ \t]*$/ {gsub(/[ \t]/,"",$2); print $2}' "$config")
fi
[ -n "$gens" ] || { echo "standin: $config: no [run] generations" >&2; exit 2; }
mkdir -p "$out"
ck=$out/checkpoint.h5

gen=0
# The state is a 63-bit LCG chain computed in the shell itself: a signal
# forwarded to the process group would kill a $(...) pipeline half-way.
state=$(((seed * 6364136223846793005 + 1442695040888963407) & 0x7fffffffffffffff))
if [ $resume = 1 ]; then
    [ -f "$ck" ] || { echo "standin: $ck: no checkpoint to resume" >&2; exit 1; }
    gen=$(awk '$1 == "generation" {print $2}' "$ck")
    state=$(awk '$1 == "state" {print $2}' "$ck")
fi

stop=0
if [ "${MM_STANDIN_DEAF:-0}" = 1 ]; then
    trap '' USR1 TERM INT
else
    trap 'stop=1' USR1 TERM INT
fi
stop_requested() {
    [ $stop = 1 ] && return 0
    [ -n "$stopfile" ] && [ -e "$stopfile" ] && { echo "standin: $stopfile exists"; stop=1; }
    [ $stop = 1 ]
}
write_ck() {
    printf 'standin checkpoint\nseed %s\ngeneration %s\nstate %s\n' "$seed" "$gen" "$state" >"$ck.tmp"
    mv "$ck.tmp" "$ck"
}
echo "standin: seed $seed from generation $gen to $gens"
hold=0
[ $resume = 0 ] && [ -n "${MM_STANDIN_HOLD:-}" ] && hold=$MM_STANDIN_HOLD
while [ "$gen" -lt "$gens" ]; do
    sleep "${MM_STANDIN_SLEEP:-0.2}"
    if [ "$gen" = 1 ] && [ "$hold" != 0 ]; then
        held=$SECONDS
        echo "standin: holding for a signal (at most $hold s)"
        while ! stop_requested && [ $((SECONDS - held)) -lt "$hold" ]; do sleep 0.1; done
        echo "standin: held $((SECONDS - held)) s, signal: $stop"
    fi
    state=$(((state * 6364136223846793005 + gen + 1442695040888963407) & 0x7fffffffffffffff))
    gen=$((gen + 1))
    write_ck
    if stop_requested && [ "$gen" -lt "$gens" ]; then
        echo "standin: signal: checkpointed at generation $gen"
        exit 99
    fi
done
echo "standin: finished at generation $gen"
exit 0
