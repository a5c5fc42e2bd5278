#!/usr/bin/env bash
# A single-node Slurm on this machine, for the tests of `pevsize slurm`.
#
#   ci/slurm-single-node.sh up     install (Debian packages, when missing),
#                                  configure and start munged, slurmctld and
#                                  slurmd; wait until the node is idle
#   ci/slurm-single-node.sh down   stop the daemons that `up` started
#   ci/slurm-single-node.sh status exit 0 when a controller answers and the
#                                  node is idle (whoever started it)
#
# Runs as root, without systemd: the daemons are started directly, their
# PIDs recorded in the state folder ($PEVSIZE_SLURM_STATE, default
# /var/tmp/pevsize-slurm), and `down` stops only those PIDs. No cgroups are
# needed (proctrack/linuxproc, task/none). The configuration is written to
# /etc/slurm/slurm.conf, marked as ours; a slurm.conf not written by this
# script is never replaced. Exit status 0 when the node is idle (or is down
# after `down`), 1 otherwise, with the reason on stderr.
set -euo pipefail

STATE=${PEVSIZE_SLURM_STATE:-/var/tmp/pevsize-slurm}
CONF=/etc/slurm/slurm.conf
MARK="# Written by pevsize ci/slurm-single-node.sh"
WAIT_S=60
PORT=6817

say() { echo "slurm-single-node: $*" >&2; }
fail() { say "$*"; exit 1; }

install_packages() {
  local missing=()
  command -v munged >/dev/null || missing+=(munge)
  command -v slurmctld >/dev/null || missing+=(slurmctld)
  command -v slurmd >/dev/null || missing+=(slurmd)
  command -v sbatch >/dev/null || missing+=(slurm-client)
  [ ${#missing[@]} -eq 0 ] && return 0
  [ "$(id -u)" -eq 0 ] || fail "not root: cannot install ${missing[*]}"
  command -v apt-get >/dev/null || fail "no apt-get: cannot install ${missing[*]}"
  say "installing ${missing[*]}"
  # Keep the packages' init scripts from starting the daemons themselves.
  local policy=/usr/sbin/policy-rc.d made_policy=
  if [ ! -e "$policy" ]; then
    printf '#!/bin/sh\nexit 101\n' >"$policy" && chmod +x "$policy" && made_policy=1
  fi
  local ok=1
  apt-get update -qq >"$STATE/apt.log" 2>&1 || ok=
  [ -n "$ok" ] && { DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
    --no-install-recommends "${missing[@]}" >>"$STATE/apt.log" 2>&1 || ok=; }
  [ -n "$made_policy" ] && rm -f "$policy"
  [ -n "$ok" ] || fail "apt-get install ${missing[*]} failed (see $STATE/apt.log)"
}

write_conf() {
  if [ -e "$CONF" ] && ! grep -qxF "$MARK" "$CONF"; then
    fail "$CONF exists and was not written by this script: not replacing it"
  fi
  local host cpus
  host=$(hostname -s)
  cpus=$(nproc)
  mkdir -p "$(dirname "$CONF")" "$STATE/ctld" "$STATE/spool"
  cat >"$CONF" <<CONF
$MARK
# One node ($host, $cpus CPUs) that is controller and compute node at once.
ClusterName=pevsize-ci
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$PORT
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
# No cgroups, no systemd: track processes by parent PID, no task binding.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
# Schedule at once: no batch delay, backfill every second.
SchedulerType=sched/backfill
SchedulerParameters=batch_sched_delay=0,sched_min_interval=0,bf_interval=1
MpiDefault=none
ReturnToService=2
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
MinJobAge=300
StateSaveLocation=$STATE/ctld
SlurmdSpoolDir=$STATE/spool
SlurmctldPidFile=$STATE/slurmctld.pid
SlurmdPidFile=$STATE/slurmd.pid
SlurmctldLogFile=$STATE/slurmctld.log
SlurmdLogFile=$STATE/slurmd.log
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
}

start_munged() {
  if munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
    say "munged already answers: using it"
    return 0
  fi
  mkdir -p /run/munge /var/log/munge /var/lib/munge
  chown munge:munge /run/munge /var/log/munge /var/lib/munge
  [ -s /etc/munge/munge.key ] || fail "no /etc/munge/munge.key"
  runuser -u munge -- munged --pid-file=/run/munge/munged.pid \
    || fail "munged does not start (see /var/log/munge/munged.log)"
  cp /run/munge/munged.pid "$STATE/munged.pid"
}

start_slurm() {
  # -c: no jobs recovered from an earlier run.
  slurmctld -c -f "$CONF" || fail "slurmctld does not start (see $STATE/slurmctld.log)"
  # Slurm's clients and slurmd back off for seconds when the controller's
  # port is not open yet: start slurmd once it is.
  local deadline=$((SECONDS + WAIT_S))
  until listening; do
    [ $SECONDS -lt $deadline ] || fail "slurmctld does not listen (see $STATE/slurmctld.log)"
    sleep 0.05
  done
  slurmd -f "$CONF" || fail "slurmd does not start (see $STATE/slurmd.log)"
}

# Whether a controller listens on this machine (a quick test: sinfo takes
# seconds to give up on a closed port).
listening() {
  (exec 3<>"/dev/tcp/127.0.0.1/$PORT") 2>/dev/null
}

wait_idle() {
  local deadline=$((SECONDS + WAIT_S)) state=
  while [ $SECONDS -lt $deadline ]; do
    state=$(sinfo -h -N -o %t 2>/dev/null | head -1 || true)
    [ "$state" = idle ] && return 0
    sleep 0.5
  done
  fail "the node is not idle after ${WAIT_S} s (sinfo says '${state:-nothing}'; logs in $STATE)"
}

is_up() {
  listening && [ "$(sinfo -h -N -o %t 2>/dev/null | head -1)" = idle ]
}

up() {
  mkdir -p "$STATE"
  if is_up; then
    say "already up"
    return 0
  fi
  [ "$(id -u)" -eq 0 ] || fail "not root: cannot start the daemons"
  install_packages
  write_conf
  start_munged
  start_slurm
  wait_idle
  say "up: $(sinfo -h -N -o '%N %c CPUs %t')"
}

# The PID in file $1 when it still runs program $2.
live_pid() {
  local pid
  pid=$(cat "$1" 2>/dev/null || true)
  if [ -n "$pid" ] && [ "$(cat /proc/"$pid"/comm 2>/dev/null)" = "$2" ]; then
    echo "$pid"
  fi
}

down() {
  local pids=() pid name
  for name in slurmd slurmctld munged; do
    pid=$(live_pid "$STATE/$name.pid" "$name")
    [ -n "$pid" ] && pids+=("$pid")
  done
  [ ${#pids[@]} -gt 0 ] && kill "${pids[@]}" 2>/dev/null
  for _ in $(seq 100); do
    pid=
    for p in "${pids[@]}"; do [ -d /proc/"$p" ] && pid=$p; done
    [ -z "$pid" ] && break
    sleep 0.1
  done
  for p in "${pids[@]}"; do [ -d /proc/"$p" ] && kill -9 "$p" 2>/dev/null; done
  rm -f "$STATE"/slurmd.pid "$STATE"/slurmctld.pid "$STATE"/munged.pid
  say "down"
}

case "${1:-}" in
  up) up ;;
  down) down ;;
  status) is_up ;;
  *) echo "usage: $0 up|down|status" >&2; exit 2 ;;
esac
