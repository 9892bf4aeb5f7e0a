#!/usr/bin/env bash
# A one-node SLURM cluster on this machine, for CI (Debian, root, no systemd):
#   .ci/slurm_cluster.sh install   apt-get install slurmctld slurmd slurm-client munge
#   .ci/slurm_cluster.sh start     write /etc/slurm/slurm.conf, start munged, slurmctld, slurmd
#   .ci/slurm_cluster.sh stop      stop the three daemons by their pid files
# State, logs and pid files live in $SLURM_STATE (default /tmp/isfaa-slurm).  Every wait
# is bounded by timeout.  No slurmdbd: sacct does not work, use squeue for job status
# (MinJobAge=300 keeps finished jobs visible to squeue).
set -euo pipefail
STATE=${SLURM_STATE:-/tmp/isfaa-slurm}
NODE=$(hostname -s)
MUNGE_PID=/run/munge/munged.pid

install() {
    export DEBIAN_FRONTEND=noninteractive
    timeout -k 10 300 apt-get update -q >/dev/null
    timeout -k 10 300 apt-get install -y -q slurmctld slurmd slurm-client munge >/dev/null
}

write_conf() {
    mkdir -p "$STATE/ctld" "$STATE/d" /etc/slurm
    cat > /etc/slurm/slurm.conf <<CONF
ClusterName=isfaa-ci
SlurmctldHost=${NODE}(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$STATE/ctld
SlurmdSpoolDir=$STATE/d
SlurmctldPidFile=$STATE/slurmctld.pid
SlurmdPidFile=$STATE/slurmd.pid
SlurmctldLogFile=$STATE/slurmctld.log
SlurmdLogFile=$STATE/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
MpiDefault=none
ReturnToService=2
MinJobAge=300
SchedulerType=sched/backfill
NodeName=${NODE} NodeAddr=127.0.0.1 CPUs=2 RealMemory=4000 State=UNKNOWN
PartitionName=debug Nodes=${NODE} Default=YES MaxTime=INFINITE State=UP
CONF
}

wait_for() {  # wait_for SECONDS DESCRIPTION COMMAND...
    local secs=$1 what=$2
    shift 2
    if ! timeout -k 5 "$secs" bash -c "until $*; do sleep 0.2; done"; then
        echo "slurm_cluster: $what not ready after ${secs}s" >&2
        tail -20 "$STATE"/*.log >&2 || true
        return 1
    fi
}

start() {
    write_conf
    mkdir -p /run/munge /var/log/munge /var/lib/munge
    chown munge:munge /run/munge /var/log/munge /var/lib/munge
    [ -s /etc/munge/munge.key ] || runuser -u munge -- /usr/sbin/mungekey --create
    runuser -u munge -- /usr/sbin/munged --pid-file="$MUNGE_PID"
    wait_for 10 munged "munge -n </dev/null | unmunge >/dev/null 2>&1"
    slurmctld
    wait_for 30 slurmctld "scontrol ping 2>/dev/null | grep -q UP"
    slurmd
    wait_for 30 "node $NODE" "sinfo -h -n $NODE -o %T 2>/dev/null | grep -q idle"
    sinfo
}

stop() {
    local pidfile pid
    for pidfile in "$STATE/slurmd.pid" "$STATE/slurmctld.pid" "$MUNGE_PID"; do
        pid=$(cat "$pidfile" 2>/dev/null) || continue
        kill "$pid" 2>/dev/null || true
        timeout -k 2 10 bash -c "while kill -0 $pid 2>/dev/null; do sleep 0.2; done" || kill -9 "$pid" 2>/dev/null || true
        rm -f "$pidfile"
    done
}

case "${1:-}" in
    install) install ;;
    start) start ;;
    stop) stop ;;
    *) echo "usage: $0 install|start|stop" >&2; exit 2 ;;
esac
