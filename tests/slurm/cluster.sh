#!/usr/bin/env bash
# A one-node Slurm cluster on localhost for tests, everything under one temporary folder: munged with its own
# key and socket, slurmctld and slurmd (ProctrackType=proctrack/linuxproc, TaskPlugin=task/none, SlurmUser
# root), on free ports.
#   source tests/slurm/cluster.sh; cluster_start DIR || skip; ...; cluster_stop DIR
# cluster_start exports SLURM_CONF for sbatch/squeue and returns non-zero, with the reason on stderr, when a
# daemon cannot start. cluster_stop stops the daemons it started, by their pid files.
cluster_free_port() {
  /usr/bin/python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'
}

cluster_start() {
  local d=$1
  mkdir -p "$d/state" "$d/spool" "$d/munge"
  for c in munged mungekey slurmctld slurmd sbatch squeue sinfo; do
    command -v "$c" >/dev/null || { echo "cluster: $c not installed (slurm-wlm, munge)" >&2; return 1; }
  done
  [[ $(id -u) == 0 ]] || { echo "cluster: needs root (SlurmUser=root)" >&2; return 1; }
  mungekey --create --keyfile="$d/munge/munge.key" 2>"$d/mungekey.log" || { echo "cluster: mungekey failed: $(cat "$d/mungekey.log")" >&2; return 1; }
  chmod 700 "$d/munge"
  chmod 400 "$d/munge/munge.key"
  munged --force --key-file="$d/munge/munge.key" --socket="$d/munge/munge.sock" \
    --pid-file="$d/munge/munged.pid" --log-file="$d/munge/munged.log" --seed-file="$d/munge/munged.seed" \
    2>"$d/munged.err" || { echo "cluster: munged did not start: $(cat "$d/munged.err")" >&2; return 1; }
  local ctld_port slurmd_port
  ctld_port=$(cluster_free_port)
  slurmd_port=$(cluster_free_port)
  cat >"$d/slurm.conf" <<CONF
ClusterName=vhgrasptest
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$d/munge/munge.sock
CredType=cred/munge
StateSaveLocation=$d/state
SlurmdSpoolDir=$d/spool
SlurmctldPidFile=$d/slurmctld.pid
SlurmdPidFile=$d/slurmd.pid
SlurmctldLogFile=$d/slurmctld.log
SlurmdLogFile=$d/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SlurmctldTimeout=30
SlurmdTimeout=30
NodeName=vhgrasptest NodeHostname=$(hostname -s) NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=test Nodes=vhgrasptest Default=YES MaxTime=INFINITE State=UP
CONF
  export SLURM_CONF=$d/slurm.conf
  slurmctld -f "$d/slurm.conf" -i 2>"$d/slurmctld.err" || { echo "cluster: slurmctld did not start: $(cat "$d/slurmctld.err") $(tail -5 "$d/slurmctld.log" 2>/dev/null)" >&2; return 1; }
  slurmd -f "$d/slurm.conf" -N vhgrasptest 2>"$d/slurmd.err" || { echo "cluster: slurmd did not start: $(cat "$d/slurmd.err") $(tail -5 "$d/slurmd.log" 2>/dev/null)" >&2; return 1; }
  for _ in $(seq 1 60); do
    sinfo -h -N -o "%T" 2>/dev/null | grep -qE "^idle" && return 0
    sleep 0.5
  done
  echo "cluster: the node did not become idle: $(sinfo -N 2>&1 | tail -2) $(tail -5 "$d/slurmctld.log") $(tail -5 "$d/slurmd.log")" >&2
  return 1
}

cluster_stop() {
  local d=$1 f
  for f in "$d/slurmd.pid" "$d/slurmctld.pid" "$d/munge/munged.pid"; do
    [[ -s "$f" ]] && kill "$(cat "$f")" 2>/dev/null
  done
  for _ in $(seq 1 40); do
    local alive=0
    for f in "$d/slurmd.pid" "$d/slurmctld.pid" "$d/munge/munged.pid"; do
      [[ -s "$f" ]] && kill -0 "$(cat "$f")" 2>/dev/null && alive=1
    done
    [[ $alive == 0 ]] && return 0
    sleep 0.25
  done
  for f in "$d/slurmd.pid" "$d/slurmctld.pid" "$d/munge/munged.pid"; do
    [[ -s "$f" ]] && kill -9 "$(cat "$f")" 2>/dev/null
  done
  return 0
}
