#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# local-cluster.sh - a real one-node Slurm (slurmctld + slurmd) on this
# machine, everything (config, state, spool, logs, pids) under one folder.
# For tests of slurm/ and for developers who want to try a campaign
# without a cluster (docs/slurm.md, "A local cluster").
#
#   slurm/local-cluster.sh start DIR   write DIR/slurm.conf, start both
#                                      daemons, wait until the node is idle
#   slurm/local-cluster.sh stop DIR    stop the daemons started in DIR
#   slurm/local-cluster.sh env DIR     print `export SLURM_CONF=...`
#   slurm/local-cluster.sh stepds DIR  pids of this cluster's slurmstepd
#
# Then: export SLURM_CONF=DIR/slurm.conf; sinfo; slurm/submit ...
#
# Needs root (slurmd runs jobs as their user) and Debian's slurmctld,
# slurmd and slurm-client. The node gets CPUs=$(nproc) (override with
# MM_SLURM_CPUS) and half the free memory; MM_SLURM_MAX_ARRAY and
# MM_SLURM_MAX_JOBS set MaxArraySize and MaxJobCount (defaults 1001, 10000).
# MM_SLURM_PREEMPT=1 adds partition "high" (PriorityTier 2), whose jobs
# preempt those of "debug" (PreemptMode=REQUEUE, GraceTime 15 s, the
# --signal sent at preemption: SlurmctldParameters=preempt_send_user_signal).
#
# Several clusters can run side by side (two test suites at once), sharing
# nothing: a free port pair picked at start (override with MM_SLURM_PORT,
# which uses PORT and PORT+1), and a start succeeds only once both daemons
# listen on them themselves (a pair taken meanwhile by another cluster:
# another pair, up to 5 tries); the cluster name mmPORT; job ids from
# 1000 + 1000 x PORT + 1 (Open MPI names its shared-memory files and
# session folders after the job id; the pmix plugin fails a step whose
# folder spmix_appdir_UID_JOB.STEP exists); TmpFS (where that folder goes)
# DIR/tmp; state, spool, pids and logs under DIR, one start at a time in a
# DIR. Auth is auth/none: the cluster trusts every local user, which is
# fine on a test machine and wrong anywhere else.
#
# Exit status: 0 ok; 1 failure with one line on stderr saying what (the
# daemons' logs are DIR/log/slurmctld.log and DIR/log/slurmd.log).
set -u

die() { echo "local-cluster: $*" >&2; exit 1; }

port_free() { # PORT -> 0 if nothing listens on it (TCP)
    ! (ss -Htln 2>/dev/null | awk '{print $4}' | grep -qE "[:.]$1\$")
}

pick_port() { # a free pair PORT, PORT+1 in 20000..59999
    local p
    for _ in $(seq 1 50); do
        p=$((20000 + (RANDOM * 32768 + RANDOM) % 40000))
        if port_free "$p" && port_free $((p + 1)); then
            echo "$p"
            return 0
        fi
    done
    return 1
}

our_stepds() { # DIR -> pids of the slurmstepd processes of the cluster in DIR
    local pid fd
    for pid in $(pgrep -x slurmstepd 2>/dev/null); do
        for fd in "/proc/$pid/fd"/*; do
            if [[ $(readlink "$fd" 2>/dev/null) == "$1/"* ]]; then
                echo "$pid"
                break
            fi
        done
    done
}

# First job id of the cluster on PORT: 1000 ids per port, at most
# 60,000,001 (below Slurm's default MaxJobId, 67,043,328). Two clusters
# running side by side hold different port pairs, so different ranges.
first_job_id() { # PORT
    echo $((1000 + ($1 % 60000) * 1000 + 1))
}

pid_alive() { [ -n "${1:-}" ] && kill -0 "$1" 2>/dev/null; }

write_conf() { # DIR PORT
    local dir=$1 port=$2 cpus mem
    cpus=${MM_SLURM_CPUS:-$(nproc)}
    mem=$(awk '/^MemAvailable:/ {printf "%d", $2 / 1024 / 2}' /proc/meminfo)
    [ "${mem:-0}" -gt 256 ] || mem=256
    cat >"$dir/slurm.conf" <<EOF
# Written by slurm/local-cluster.sh; a throw-away one-node cluster.
# Names of its own (the ports are this cluster's while it runs).
ClusterName=mm$port
SlurmctldHost=localhost
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/none
CredType=cred/none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
MpiDefault=pmix
SwitchType=switch/none
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/filetxt
JobCompLoc=$dir/log/jobcomp.log
EnforcePartLimits=ALL
ReturnToService=2
KillWait=5
MinJobAge=600
MaxArraySize=${MM_SLURM_MAX_ARRAY:-1001}
MaxJobCount=${MM_SLURM_MAX_JOBS:-10000}
# Job ids of their own: Open MPI names its shared-memory files and session
# folders (/dev/shm/vader_segment.HOST.JOBID.RANK, /tmp/ompi.HOST.UID/)
# after a hash of the PMIx namespace slurm.pmix.JOB.STEP, so two clusters
# on one machine that both number from 1 would share them.
FirstJobId=$(first_job_id "$port")
# srun --mpi=pmix's per-step client folder (TmpFS/spmix_appdir_UID_JOB.STEP)
# is this cluster's too.
TmpFS=$dir/tmp
SchedulerType=sched/backfill
SchedulerParameters=sched_interval=2
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/run/slurmctld.pid
SlurmdPidFile=$dir/run/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
# debug: the log shows each time-limit warning signal as it is sent
# ("send_job_warn_signal: warning signal 10 to JobId=...").
SlurmctldDebug=debug
SlurmdDebug=info
PlugStackConfig=$dir/plugstack.conf
NodeName=localhost CPUs=$cpus RealMemory=$mem State=UNKNOWN
EOF
    if [ "${MM_SLURM_PREEMPT:-0}" = 1 ]; then
        cat >>"$dir/slurm.conf" <<EOF
PreemptType=preempt/partition_prio
PreemptMode=REQUEUE
SlurmctldParameters=preempt_send_user_signal
PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP PriorityTier=1 PreemptMode=REQUEUE GraceTime=15
PartitionName=high Nodes=localhost MaxTime=INFINITE State=UP PriorityTier=2 PreemptMode=OFF
EOF
    else
        echo "PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP" >>"$dir/slurm.conf"
    fi
    : >"$dir/plugstack.conf"
}

# Is PID the process listening on TCP PORT? (The port was free when it was
# picked, but another cluster starting at the same moment may have taken
# it: then this daemon exits, and a client would reach the other one.)
listens() { # PORT PID
    ss -Htlnp "sport = :$1" 2>/dev/null | grep -q "pid=$2,"
}

log_size() { stat -c %s "$1" 2>/dev/null || echo 0; } # FILE

# Waits (at most 30 s) until the daemon NAME of DIR listens on PORT. 0 yes;
# 2 the port was taken (its log, from byte FROM on, says so); 1 it failed
# otherwise.
daemon_up() { # DIR NAME PORT FROM
    local pid='' log=$1/log/$2.log
    for _ in $(seq 1 150); do
        [ -n "$pid" ] || pid=$(cat "$1/run/$2.pid" 2>/dev/null)
        [ -n "$pid" ] && listens "$3" "$pid" && return 0
        tail -c +$(($4 + 1)) "$log" 2>/dev/null | grep -q 'Address already in use' && return 2
        [ -z "$pid" ] || pid_alive "$pid" || return 1
        sleep 0.2
    done
    return 1
}

# Starts both daemons of DIR on PORT, PORT+1 and waits until the node is
# idle. 0 ok; 2 a port was taken meanwhile (the caller stops what started
# and tries another pair); 1 failure, with one line on stderr.
start_daemons() { # DIR PORT
    local dir=$1 port=$2 sbin=/usr/sbin state rc from
    # A fresh cluster each time (slurmctld -i ignores the old state anyway).
    rm -rf "${dir:?}/state" "${dir:?}/spool" "${dir:?}/tmp" "$dir"/run/*.pid
    mkdir -p "$dir/state" "$dir/spool" "$dir/tmp"
    write_conf "$dir" "$port"
    export SLURM_CONF=$dir/slurm.conf
    # -i: ignore (there is no) saved state; both daemons fork into the
    # background and write their pid files.
    from=$(log_size "$dir/log/slurmctld.log")
    "$sbin/slurmctld" -f "$SLURM_CONF" -i >>"$dir/log/slurmctld.start" 2>&1 8>&- || {
        echo "local-cluster: slurmctld did not start (see $dir/log/slurmctld.log)" >&2
        return 1
    }
    daemon_up "$dir" slurmctld "$port" "$from"
    rc=$?
    [ $rc = 0 ] || {
        [ $rc = 2 ] || echo "local-cluster: slurmctld is not listening on port $port (see $dir/log/slurmctld.log)" >&2
        return $rc
    }
    from=$(log_size "$dir/log/slurmd.log")
    "$sbin/slurmd" -f "$SLURM_CONF" -N localhost >>"$dir/log/slurmd.start" 2>&1 8>&- || {
        echo "local-cluster: slurmd did not start (see $dir/log/slurmd.log)" >&2
        return 1
    }
    daemon_up "$dir" slurmd $((port + 1)) "$from"
    rc=$?
    [ $rc = 0 ] || {
        [ $rc = 2 ] || echo "local-cluster: slurmd is not listening on port $((port + 1)) (see $dir/log/slurmd.log)" >&2
        return $rc
    }
    # sinfo shows idle within ~2 s on an idle machine; allow 30 s on a busy one.
    for _ in $(seq 1 60); do
        state=$(sinfo -h -N -o '%T' 2>/dev/null | head -1)
        case "$state" in
        idle*) return 0 ;;
        esac
        sleep 0.5
    done
    echo "local-cluster: node not idle after 30 s (state '${state:-none}'; see $dir/log/)" >&2
    return 1
}

cmd_start() {
    local dir=$1 port tries=5 rc
    [ "$(id -u)" = 0 ] || die "must run as root (slurmd starts jobs as their user)"
    for p in slurmctld slurmd sinfo ss; do
        command -v "$p" >/dev/null 2>&1 || [ -x "/usr/sbin/$p" ] ||
            die "$p not found (Debian packages slurmctld, slurmd, slurm-client, iproute2)"
    done
    mkdir -p "$dir"/{state,spool,run,log,tmp} || die "cannot create $dir"
    dir=$(cd "$dir" && pwd)
    # One start at a time in DIR (two at once would share every file).
    exec 8>"$dir/run/start.lock"
    flock -n 8 || die "another start is running in $dir"
    if [ -f "$dir/run/slurmctld.pid" ] && pid_alive "$(cat "$dir/run/slurmctld.pid")"; then
        die "a cluster is already running in $dir (stop it first)"
    fi
    [ -z "${MM_SLURM_PORT:-}" ] || tries=1
    for _ in $(seq 1 $tries); do
        if [ -n "${MM_SLURM_PORT:-}" ]; then
            port=$MM_SLURM_PORT
        else
            port=$(pick_port) || die "no free TCP port pair found"
        fi
        start_daemons "$dir" "$port"
        rc=$?
        [ $rc = 0 ] && { echo "export SLURM_CONF=$SLURM_CONF"; return 0; }
        cmd_stop "$dir" >/dev/null 2>&1
        [ $rc = 2 ] || exit 1
        [ $tries = 1 ] || echo "local-cluster: port $port or $((port + 1)) was taken meanwhile; trying another pair" >&2
    done
    die "port $port or $((port + 1)) is in use by another process${MM_SLURM_PORT:+ (MM_SLURM_PORT=$MM_SLURM_PORT)}"
}

kill_tree() { # PID: SIGKILL it and every descendant
    local c
    for c in $(pgrep -P "$1" 2>/dev/null); do kill_tree "$c"; done
    kill -KILL "$1" 2>/dev/null
}

cmd_stop() {
    local dir=$1 f pid left=0 jobs
    [ -d "$dir" ] || die "no such folder $dir"
    dir=$(cd "$dir" && pwd)
    # Cancel the cluster's jobs first, so that slurmd's steps end their
    # programs themselves (at most 15 s).
    if [ -f "$dir/run/slurmctld.pid" ] && pid_alive "$(cat "$dir/run/slurmctld.pid")"; then
        export SLURM_CONF=$dir/slurm.conf
        jobs=$(timeout 10 squeue -h -o '%A' 2>/dev/null | tr '\n' ' ')
        if [ -n "${jobs// /}" ]; then
            # shellcheck disable=SC2086
            timeout 10 scancel --quiet --full $jobs 2>/dev/null
            for _ in $(seq 1 30); do
                [ -z "$(timeout 5 squeue -h -o '%A' 2>/dev/null)" ] && break
                sleep 0.5
            done
        fi
    fi
    for f in slurmd slurmctld; do
        [ -f "$dir/run/$f.pid" ] || continue
        pid=$(cat "$dir/run/$f.pid")
        pid_alive "$pid" || continue
        kill -TERM "$pid" 2>/dev/null
        for _ in $(seq 1 40); do
            pid_alive "$pid" || break
            sleep 0.25
        done
        if pid_alive "$pid"; then
            kill -KILL "$pid" 2>/dev/null
            sleep 0.5
        fi
        pid_alive "$pid" && left=1
    done
    # Job steps a killed slurmd left behind: a slurmstepd is this
    # cluster's if it holds a file under DIR open (its log, its spool).
    for pid in $(our_stepds "$dir"); do
        kill_tree "$pid"
    done
    [ $left = 0 ] || die "a daemon of $dir survived SIGKILL"
    return 0
}

[ $# -ge 2 ] || die "usage: local-cluster.sh (start|stop|env) DIR"
case "$1" in
start) cmd_start "$2" ;;
stop) cmd_stop "$2" ;;
stepds) our_stepds "$(cd "$2" && pwd)" ;;
env) echo "export SLURM_CONF=$(cd "$2" && pwd)/slurm.conf" ;;
*) die "unknown command '$1' (start, stop, env)" ;;
esac
