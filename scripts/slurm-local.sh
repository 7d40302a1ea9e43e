#!/bin/bash
# A single-node Slurm cluster under one scratch folder, from Debian's slurm-wlm and munge
# (scripts/setup.sh installs them): for the campaign job-array test and to try a job script.
#   scripts/slurm-local.sh start DIR   # prints: export SLURM_CONF=DIR/etc/slurm.conf
#   scripts/slurm-local.sh stop DIR
# Needs root (slurmd runs the jobs as root here). Everything it makes (config, munge key and
# socket, state, spool, logs, pid files) lives in DIR; stop ends only the daemons whose pid
# files are in DIR. The controller listens on SLURM_LOCAL_PORT (default 16817), slurmd on the
# next port: give two clusters at once different ports. Exit codes: 0 done, 1 the cluster did
# not come up (its logs are in DIR/log), 2 bad usage or a missing program.
set -eu
cmd=${1:-}
if [[ ($cmd != start && $cmd != stop) || -z ${2:-} ]]; then
  echo "usage: slurm-local.sh start|stop DIR" >&2
  exit 2
fi
dir=$(realpath -m "$2")
stop() {
  # In reverse order of start; each waited for (5 s at most) so that nothing is left running.
  for d in slurmd slurmctld munged; do
    f=$dir/run/$d.pid
    if [ -f "$f" ]; then
      p=$(cat "$f")
      kill "$p" 2>/dev/null || true
      for _ in $(seq 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
      kill -9 "$p" 2>/dev/null || true
      rm -f "$f"
    fi
  done
}
if [ "$cmd" = stop ]; then stop; exit 0; fi
for b in munged slurmctld slurmd sbatch sinfo; do
  command -v $b >/dev/null || { echo "slurm-local: missing $b: apt-get install slurm-wlm munge" >&2; exit 2; }
done
mkdir -p "$dir"/{etc,state,spool,log,run,munge}
port=${SLURM_LOCAL_PORT:-16817}
host=$(hostname -s)
[ -f "$dir/munge/munge.key" ] || {
  dd if=/dev/urandom of="$dir/munge/munge.key" bs=1024 count=1 2>/dev/null
  chmod 400 "$dir/munge/munge.key"
}
# Facts that bite: munge's socket must be named to Slurm (AuthInfo), or every command fails to
# authenticate; the daemons talk over loopback (127.0.0.1, given as a number); Slurm 22.05
# resolves no address at all in a network namespace that has only loopback (getaddrinfo
# fails), so the cluster needs a machine with some other interface; the cgroup plugins need a systemd-managed cgroup tree that a container may not
# give, hence proctrack/linuxproc and task/none.
cat > "$dir/etc/slurm.conf" <<CONF
ClusterName=local
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$dir/munge/sock
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/run/slurmctld.pid
SlurmdPidFile=$dir/run/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
SlurmctldPort=$port
SlurmdPort=$((port + 1))
ReturnToService=2
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
NodeName=$host NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
munged --key-file="$dir/munge/munge.key" --socket="$dir/munge/sock" --pid-file="$dir/run/munged.pid" \
  --log-file="$dir/log/munged.log" --seed-file="$dir/munge/seed" -f
export SLURM_CONF=$dir/etc/slurm.conf
slurmctld -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF"
# Ready when the node is idle (20 s at most, each query bounded, then the daemons are stopped).
deadline=$((SECONDS + 20))
while ((SECONDS < deadline)); do
  timeout 5 sinfo -h -o %t 2>/dev/null | grep -q idle && { echo "export SLURM_CONF=$SLURM_CONF"; exit 0; }
  sleep 0.2
done
echo "slurm-local: the cluster did not come up within 20 s; see $dir/log" >&2
stop
exit 1
