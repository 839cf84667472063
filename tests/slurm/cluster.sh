#!/usr/bin/env bash
# A one-node Slurm cluster on localhost for the tests of `facetwin study submit`: munged,
# slurmctld and slurmd, run as root, with every file they write (key, sockets, state, spool,
# logs, pid files) under one folder.
#
#   tests/slurm/cluster.sh start DIR   writes DIR/slurm.conf, starts the three daemons, waits
#                                      until the node takes jobs; prints SLURM_CONF=DIR/slurm.conf
#   tests/slurm/cluster.sh stop DIR    stops the daemons it started there, by their process ids
#
# Clients find the cluster through SLURM_CONF=DIR/slurm.conf. The ports are
# ${FACETWIN_SLURM_PORT:-16817} (slurmctld) and the next one (slurmd).
# Needs the Debian packages slurm-wlm and munge (Slurm 22.05) and root.
set -euo pipefail

usage() {
  echo "usage: $0 start|stop DIR" >&2
  exit 2
}
[ $# -eq 2 ] || usage
what=$1
dir=$2

pid_files=(slurmd.pid slurmctld.pid munge/munged.pid)

stop() {
  local f pid
  for f in "${pid_files[@]}"; do
    [ -s "$dir/$f" ] || continue
    pid=$(cat "$dir/$f")
    if kill "$pid" 2>/dev/null; then
      # up to 10 s for it to exit, then SIGKILL
      for _ in $(seq 100); do
        kill -0 "$pid" 2>/dev/null || break
        sleep 0.1
      done
      kill -9 "$pid" 2>/dev/null || true
    fi
    rm -f "$dir/$f"
  done
}

start() {
  for exe in munged slurmctld slurmd sbatch; do
    command -v "$exe" >/dev/null 2>&1 || PATH="$PATH:/usr/sbin"
    command -v "$exe" >/dev/null 2>&1 || {
      echo "cluster.sh: $exe not found (apt-get install slurm-wlm munge)" >&2
      exit 1
    }
  done
  mkdir -p "$dir"
  dir=$(cd "$dir" && pwd)
  mkdir -p "$dir/munge" "$dir/state" "$dir/spool" "$dir/log"
  chmod 700 "$dir/munge"
  local port=${FACETWIN_SLURM_PORT:-16817}
  local host cpus mem_mib
  host=$(hostname -s)
  cpus=$(nproc)
  mem_mib=$(awk '/MemTotal/ { printf "%d", $2 / 1024 / 2 }' /proc/meminfo)

  # munged with its own key and socket
  if [ ! -s "$dir/munge/munge.key" ]; then
    dd if=/dev/urandom of="$dir/munge/munge.key" bs=1024 count=1 status=none
    chmod 400 "$dir/munge/munge.key"
  fi
  munged --force \
    --key-file="$dir/munge/munge.key" \
    --socket="$dir/munge/munge.socket" \
    --pid-file="$dir/munge/munged.pid" \
    --log-file="$dir/log/munged.log" \
    --seed-file="$dir/munge/munged.seed"

  cat >"$dir/slurm.conf" <<EOF
# One node on localhost, written by tests/slurm/cluster.sh.
ClusterName=facetwin-test
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$dir/munge/munge.socket
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
# Quick turnaround for tests: ended jobs stay listed 5 min, a killed task is gone in 2 s.
MinJobAge=300
KillWait=2
SchedulerParameters=sched_interval=1
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem_mib State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
  export SLURM_CONF="$dir/slurm.conf"
  slurmctld -f "$SLURM_CONF" -i
  slurmd -f "$SLURM_CONF"
  # until the node takes jobs (idle), at most 60 s
  local state=""
  for _ in $(seq 300); do
    state=$(sinfo --noheader --nodes="$host" --format=%t 2>/dev/null || true)
    case "$state" in
      idle | mix | alloc) break ;;
    esac
    sleep 0.2
  done
  case "$state" in
    idle | mix | alloc) ;;
    *)
      echo "cluster.sh: node $host is ${state:-not listed} after 60 s; logs in $dir/log" >&2
      tail -n 20 "$dir"/log/*.log >&2 || true
      stop
      exit 1
      ;;
  esac
  echo "SLURM_CONF=$SLURM_CONF"
}

case "$what" in
  start) start ;;
  stop) stop ;;
  *) usage ;;
esac
