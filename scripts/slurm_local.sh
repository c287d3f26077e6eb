#!/usr/bin/env bash
# A one-host Slurm cluster on this machine, for trying the cluster path
# (experiments/slurm/sweep.sbatch) and for its test (tests/slurm_test.py): munged,
# slurmctld and slurmd from Debian's packages (scripts/install_deps.sh installs them),
# configured for localhost in a folder of their own, nothing of the system's
# configuration touched but the munge key it creates when there is none.
#
#   scripts/slurm_local.sh start DIR    # prints the line to export: SLURM_CONF=DIR/slurm.conf
#   scripts/slurm_local.sh stop DIR
#
# Needs root (the daemons run as root here). Exit codes: 0 started (or stopped); 3 Slurm
# cannot start here, with the reason on stderr (not root, a package missing, a daemon that
# does not come up); 1 another error.
set -euo pipefail

usage() { echo "usage: scripts/slurm_local.sh start|stop DIR" >&2; exit 1; }
[ $# -eq 2 ] || usage
action=$1
dir=$(mkdir -p "$2" && cd "$2" && pwd)
conf=$dir/slurm.conf

# One line with the reason, the daemons this start began stopped again, exit 3.
cannot() {
  echo "slurm_local: Slurm cannot start here: $*" >&2
  stop
  exit 3
}

stop() {
  for name in slurmd slurmctld munged; do
    if [ -f "$dir/$name.pid" ]; then
      pid=$(cat "$dir/$name.pid")
      kill "$pid" 2>/dev/null || true
      for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
      kill -9 "$pid" 2>/dev/null || true
      rm -f "$dir/$name.pid"
    fi
  done
}

if [ "$action" = stop ]; then
  stop
  exit 0
fi
[ "$action" = start ] || usage

[ "$(id -u)" -eq 0 ] || cannot "not root (the daemons need it)"
for tool in munged mungekey slurmctld slurmd sbatch sinfo scontrol; do
  command -v "$tool" >/dev/null 2>&1 || cannot "$tool is not installed (apt-get install munge slurmctld slurmd slurm-client)"
done

stop  # what an earlier start in this folder left running
mkdir -p "$dir/spool" "$dir/state" "$dir/munge" "$dir/log"
host=$(hostname -s)
# Two free ports in a row from 6917 on (another cluster of this script may be running):
# a connection to a free port is refused.
port_free() { ! (exec 3<>"/dev/tcp/127.0.0.1/$1") 2>/dev/null; }
ctld_port=6917
while ! port_free "$ctld_port" || ! port_free $((ctld_port + 1)); do
  ctld_port=$((ctld_port + 2))
  [ "$ctld_port" -lt 7100 ] || cannot "no two free ports between 6917 and 7100"
done
cpus=$(nproc)
memory=$(awk '/MemTotal/ { print int($2 / 1024 * 0.9) }' /proc/meminfo)

# munge: the key of the system if there is one (created once otherwise), a socket of its own.
if [ ! -s /etc/munge/munge.key ]; then
  mkdir -p /etc/munge
  mungekey --create --keyfile /etc/munge/munge.key
  chown munge:munge /etc/munge/munge.key 2>/dev/null || true
  chmod 600 /etc/munge/munge.key
fi
socket=$dir/munge/munge.socket
munged --force --socket "$socket" --pid-file "$dir/munged.pid" --log-file "$dir/log/munged.log" \
  --seed-file "$dir/munge/munge.seed" || cannot "munged did not start (see $dir/log/munged.log)"

cat > "$conf" <<EOF
# One-host cluster of scripts/slurm_local.sh.
ClusterName=quadsim-local
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CryptoType=crypto/munge
# cred_expire: how long a requeued batch job is held before it may start again (Slurm's
# default 120 s; a job started earlier by hand finds its credential revoked and fails).
AuthInfo=socket=$socket,cred_expire=10
SlurmctldPort=$ctld_port
SlurmdPort=$((ctld_port + 1))
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmdSpoolDir=$dir/spool
StateSaveLocation=$dir/state
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
SwitchType=switch/none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
JobRequeue=1
KillWait=10
MinJobAge=300
InactiveLimit=0
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$memory State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP OverSubscribe=NO
EOF

export SLURM_CONF=$conf
# The first error a daemon logged, for the one line that says why it did not start.
first_error() { grep -m1 -o 'error: .*' "$1" 2>/dev/null || echo "see $1"; }
slurmctld -f "$conf" || cannot "slurmctld did not start: $(first_error "$dir/log/slurmctld.log")"
slurmd -f "$conf" || cannot "slurmd did not start: $(first_error "$dir/log/slurmd.log")"
for _ in $(seq 150); do
  if sinfo -h -o '%T' 2>/dev/null | grep -qE '^(idle|mixed|allocated)'; then
    echo "SLURM_CONF=$conf"
    exit 0
  fi
  sleep 0.2
done
cannot "the node did not come up within 30 s (see $dir/log/slurmctld.log, $dir/log/slurmd.log)"
