#!/usr/bin/env bash
# A throwaway single-node Slurm (munged + slurmctld + slurmd on this machine)
# for trying the job-array scripts without a real cluster, and for CI.
#
#   deploy/slurm/single-node.sh start DIR   # writes DIR/slurm.conf, starts daemons
#   export SLURM_CONF=DIR/slurm.conf        # then sinfo, sbatch, ... talk to it
#   deploy/slurm/single-node.sh stop DIR    # stops the daemons it started, by pid
#
# Everything (config, munge key and socket, state, spool, logs, pid files)
# lives under DIR, so it never touches /etc/slurm or a system munged. It needs
# root (slurmd starts job steps as the submitting user) and Debian's
# `slurm-wlm` and `munge` packages. Cgroup-free plugins are used so it also
# runs in containers and sandboxes without a writable cgroup hierarchy.
# Environment: SLURM_CTLD_PORT (default 6817), SLURMD_PORT (default 6818),
# SLURM_CPUS (default: nproc).
set -euo pipefail

usage() {
    echo "usage: $0 start|stop DIR" >&2
    exit 2
}

[[ $# -eq 2 ]] || usage
action=$1
dir=$2

# Waits up to $2 seconds for command $1 to succeed.
wait_for() {
    local check=$1 limit=$2 waited=0
    until eval "$check" >/dev/null 2>&1; do
        if ((waited >= limit)); then
            return 1
        fi
        sleep 1
        waited=$((waited + 1))
    done
}

write_config() {
    local host cpus
    host=$(hostname -s)
    cpus=${SLURM_CPUS:-$(nproc)}
    cat >"$dir/slurm.conf" <<EOF
# Written by deploy/slurm/single-node.sh: one node, no cgroups.
ClusterName=smectite-dev
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=${SLURM_CTLD_PORT:-6817}
SlurmdPort=${SLURMD_PORT:-6818}
SlurmUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$dir/munge/munge.socket
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
# No cgroups in sandboxes: track job processes through /proc.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
# Take the CPU count from this file, not from the detected topology.
SlurmdParameters=config_overrides
# A cancelled task gets SIGTERM, then SIGKILL after KillWait seconds.
KillWait=5
SlurmctldTimeout=30
SlurmdTimeout=30
InactiveLimit=0
MinJobAge=300
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=1024 State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
}

start() {
    for tool in munged slurmctld slurmd sinfo; do
        command -v "$tool" >/dev/null || {
            echo "error: $tool not found: install Debian's slurm-wlm and munge" >&2
            exit 1
        }
    done
    mkdir -p "$dir"/{munge,state,spool,log}
    dir=$(cd "$dir" && pwd)
    chmod 700 "$dir/munge"
    # A fresh key: this cluster trusts nothing outside DIR.
    dd if=/dev/urandom of="$dir/munge/munge.key" bs=1024 count=1 status=none
    chmod 400 "$dir/munge/munge.key"
    write_config

    munged --force --socket="$dir/munge/munge.socket" \
        --key-file="$dir/munge/munge.key" --pid-file="$dir/munge/munged.pid" \
        --seed-file="$dir/munge/munged.seed" --log-file="$dir/log/munged.log"
    wait_for "test -S '$dir/munge/munge.socket'" 10 || {
        echo "error: munged did not create its socket; see $dir/log/munged.log" >&2
        exit 1
    }

    export SLURM_CONF=$dir/slurm.conf
    slurmctld -f "$SLURM_CONF"
    slurmd -f "$SLURM_CONF"
    wait_for "sinfo -h -o %T | grep -qx idle" 60 || {
        echo "error: the node did not become idle within 60 s:" >&2
        sinfo -N -l >&2 || true
        tail -n 20 "$dir/log/slurmctld.log" "$dir/log/slurmd.log" >&2 || true
        exit 1
    }
    echo "single-node Slurm up: export SLURM_CONF=$SLURM_CONF"
}

no_jobs() {
    [[ -z $(squeue -h -o %A 2>/dev/null) ]]
}

# Sends SIGTERM to the pid in file $1, then SIGKILL after 10 s.
stop_pidfile() {
    local file=$1 pid
    [[ -s $file ]] || return 0
    pid=$(cat "$file")
    kill "$pid" 2>/dev/null || return 0
    wait_for "! kill -0 $pid" 10 || kill -9 "$pid" 2>/dev/null || true
}

stop() {
    # Every job here is ours: cancel them first, or their slurmstepd and
    # processes outlive slurmd.
    if [[ -s $dir/slurmctld.pid ]] && kill -0 "$(cat "$dir/slurmctld.pid")" 2>/dev/null; then
        export SLURM_CONF=$dir/slurm.conf
        local jobs
        mapfile -t jobs < <(squeue -h -o %A 2>/dev/null)
        if ((${#jobs[@]})); then
            scancel "${jobs[@]}" 2>/dev/null || true
            wait_for no_jobs 30 || echo "warning: jobs still running after 30 s: $(squeue -h)" >&2
        fi
    fi
    stop_pidfile "$dir/slurmd.pid"
    stop_pidfile "$dir/slurmctld.pid"
    stop_pidfile "$dir/munge/munged.pid"
}

case $action in
start) start ;;
stop) stop ;;
*) usage ;;
esac
