#!/usr/bin/env bash
# A single-node SLURM on this machine, for the test suite and for trying `cluster:` by hand.
#
#   tests/cluster/slurm.sh start DIR   install slurm-wlm and munge with apt-get if they are
#                                      missing (needs root), write DIR/slurm.conf with this
#                                      machine as the only node, start munged, slurmctld and
#                                      slurmd with all their state under DIR, wait until the
#                                      node is idle, and print `export SLURM_CONF=DIR/slurm.conf`
#   tests/cluster/slurm.sh stop DIR    stop the daemons that `start DIR` started (their pid
#                                      files under DIR), and nothing else
#
# Clients (sbatch, squeue, dask-jobqueue) find this SLURM through SLURM_CONF. No systemd and
# no cgroups are needed: proctrack/linuxproc, task/none, the daemons run as root.
set -euo pipefail

log() { echo "slurm.sh: $*" >&2; }
die() { log "error: $*"; exit 1; }

install_if_missing() {
    local missing=0
    for cmd in slurmctld slurmd sbatch munged mungekey; do
        command -v "$cmd" >/dev/null 2>&1 || missing=1
    done
    [ "$missing" -eq 0 ] && return 0
    [ "$(id -u)" -eq 0 ] || die "slurm-wlm and munge are not installed and this is not root; run: sudo apt-get install slurm-wlm munge"
    command -v apt-get >/dev/null 2>&1 || die "slurm-wlm and munge are not installed and there is no apt-get"
    log "installing slurm-wlm and munge with apt-get"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -q >&2
    apt-get install -y -q --no-install-recommends slurm-wlm munge >&2
}

free_port() {
    python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'
}

stop_pidfile() {
    local file=$1 pid
    [ -f "$file" ] || return 0
    pid=$(cat "$file" 2>/dev/null || true)
    if [ -n "$pid" ] && kill -0 "$pid" 2>/dev/null; then
        kill "$pid" 2>/dev/null || true
        for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
        kill -0 "$pid" 2>/dev/null && kill -9 "$pid" 2>/dev/null || true
    fi
    rm -f "$file"
}

start() {
    local dir=$1
    install_if_missing
    [ "$(id -u)" -eq 0 ] || die "starting slurmd needs root"
    mkdir -p "$dir"
    dir=$(cd "$dir" && pwd)
    chmod 700 "$dir"
    mkdir -p "$dir/munge" "$dir/state" "$dir/spool" "$dir/log"
    chmod 700 "$dir/munge"

    # munge: a key of our own and a socket under DIR
    [ -f "$dir/munge/munge.key" ] || mungekey --create --keyfile="$dir/munge/munge.key" >&2
    chmod 600 "$dir/munge/munge.key"
    munged --force --key-file="$dir/munge/munge.key" --socket="$dir/munge/munge.socket" \
        --pid-file="$dir/munge/munged.pid" --log-file="$dir/log/munged.log" \
        --seed-file="$dir/munge/munged.seed" >&2 || die "munged did not start (see $dir/log/munged.log)"

    local host node ctl_port d_port mem
    host=$(hostname -s)
    # this machine as slurmd sees it (CPUs, sockets, cores, threads), memory a little below
    node=$(slurmd -C | head -n 1)
    mem=$(echo "$node" | sed -nE 's/.*RealMemory=([0-9]+).*/\1/p')
    mem=$(( ${mem:-2048} * 9 / 10 ))
    node=$(echo "$node" | sed -E 's/ RealMemory=[0-9]+//')
    ctl_port=$(free_port)
    d_port=$(free_port)
    while [ "$d_port" = "$ctl_port" ]; do d_port=$(free_port); done
    cat > "$dir/slurm.conf" <<CONF
# written by tests/cluster/slurm.sh: a single-node SLURM for the gridnoise tests
ClusterName=gridnoise-test
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctl_port
SlurmdPort=$d_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$dir/munge/munge.socket
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool/%n
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SchedulerType=sched/builtin
SelectType=select/cons_tres
# cores are consumed, memory is not: jobs may ask for more memory than is left
SelectTypeParameters=CR_Core
ReturnToService=2
SlurmctldTimeout=30
SlurmdTimeout=30
InactiveLimit=0
KillWait=5
MinJobAge=300
MessageTimeout=10
$node NodeAddr=127.0.0.1 RealMemory=$mem State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
    export SLURM_CONF="$dir/slurm.conf"
    slurmctld -c -f "$SLURM_CONF" >&2 || die "slurmctld did not start (see $dir/log/slurmctld.log)"
    slurmd -f "$SLURM_CONF" >&2 || die "slurmd did not start (see $dir/log/slurmd.log)"

    local state=""
    for _ in $(seq 120); do
        state=$(sinfo -h -N -o '%t' 2>/dev/null | head -n 1 || true)
        [ "$state" = "idle" ] && break
        sleep 0.5
    done
    if [ "$state" != "idle" ]; then
        log "node state: ${state:-none}; $(sinfo -h -N -o '%N %t %E' 2>&1 | head -n 3)"
        tail -n 20 "$dir/log/slurmctld.log" "$dir/log/slurmd.log" >&2 || true
        die "the node did not become idle in 60 s"
    fi
    echo "export SLURM_CONF=$dir/slurm.conf"
}

stop() {
    local dir=$1
    [ -d "$dir" ] || return 0
    stop_pidfile "$dir/slurmd.pid"
    stop_pidfile "$dir/slurmctld.pid"
    stop_pidfile "$dir/munge/munged.pid"
}

case "${1:-}" in
    start) [ $# -eq 2 ] || die "usage: $0 start DIR"; start "$2" ;;
    stop) [ $# -eq 2 ] || die "usage: $0 stop DIR"; stop "$2" ;;
    *) die "usage: $0 start DIR | stop DIR" ;;
esac
