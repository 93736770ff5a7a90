#!/usr/bin/env bash
# A one-node Slurm cluster on this machine, for trying and testing sweeps:
# munged + slurmctld + slurmd, all as root, no systemd needed.
#
#   scripts/slurm/local-slurm.sh start    install (if missing), configure, start, wait for the node
#   scripts/slurm/local-slurm.sh status   what runs, who started it, and sinfo
#                                         (exit 0 when the node answers idle; --quiet: no output)
#   scripts/slurm/local-slurm.sh stop     stop the daemons this script started (and only those)
#
# Environment:
#   TOC_SLURM_STATE    state dir with the pids this script started   (default /tmp/toc-slurm)
#   TOC_SLURM_TIMEOUT  seconds to wait for the node to become idle    (default 90)
#   TOC_SLURM_CONF     slurm.conf to write or use                     (default /etc/slurm/slurm.conf)
#   TOC_SLURM_PARTITION partition name written to a new slurm.conf    (default debug)
#
# Daemons that were already running when `start` was called (started by someone else) are used
# as they are and never stopped. A slurm.conf that this script did not write is left untouched.
set -euo pipefail

STATE=${TOC_SLURM_STATE:-/tmp/toc-slurm}
TIMEOUT=${TOC_SLURM_TIMEOUT:-90}
CONF=${TOC_SLURM_CONF:-/etc/slurm/slurm.conf}
PARTITION=${TOC_SLURM_PARTITION:-debug}
MARK="# Written by TOC Studio's scripts/slurm/local-slurm.sh (single-node test cluster)."
DAEMONS=(munged slurmctld slurmd)    # start order; stop goes in reverse

say() { echo "local-slurm: $*" >&2; }
die() { echo "local-slurm: error: $*" >&2; exit 1; }

usage() {
  awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"
}

# pid of a daemon this script started and that still runs, or nothing.
owned_pid() {
  local name=$1 f="$STATE/$1.pid" pid
  [ -r "$f" ] || return 1
  pid=$(cat "$f")
  [[ $pid =~ ^[0-9]+$ ]] || return 1
  # The pid must still be that daemon (pids get reused).
  [ "$(cat "/proc/$pid/comm" 2>/dev/null)" = "$name" ] || return 1
  echo "$pid"
}

# Is some process with exactly this name running (whoever started it)?
running_any() { pgrep -x "$1" >/dev/null 2>&1; }

munge_ok() { command -v munge >/dev/null && munge -n 2>/dev/null | unmunge >/dev/null 2>&1; }

node_state() { sinfo -h -N -n "$(hostname)" -o '%t' 2>/dev/null | head -n1 | tr -d ' *'; }

install_if_missing() {
  local missing=0 c
  for c in munged munge unmunge slurmctld slurmd sbatch sinfo scontrol squeue; do
    command -v "$c" >/dev/null 2>&1 || missing=1
  done
  [ "$missing" = 0 ] && return 0
  [ "$(id -u)" = 0 ] || die "Slurm is not installed and installing it needs root (apt-get install slurm-wlm munge)"
  say "installing slurm-wlm and munge (apt-get)"
  # Keep the packages' init scripts from starting daemons on their own: this script starts them
  # and must know their pids. Debian's container images already ship such a policy.
  local policy=/usr/sbin/policy-rc.d made_policy=0
  if [ ! -e "$policy" ]; then
    printf '#!/bin/sh\nexit 101\n' >"$policy"; chmod 755 "$policy"; made_policy=1
  fi
  local rc=0
  {
    apt-get update -qq &&
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends slurm-wlm munge >/dev/null
  } || rc=$?
  [ "$made_policy" = 1 ] && rm -f "$policy"
  [ "$rc" = 0 ] || die "apt-get install slurm-wlm munge failed (exit $rc)"
  for c in munged slurmctld slurmd sbatch sinfo; do
    command -v "$c" >/dev/null 2>&1 || die "installed slurm-wlm/munge but '$c' is still not on PATH"
  done
}

# Start a daemon in the foreground flag mode, detached into its own session; record its pid.
launch() {
  local name=$1; shift
  mkdir -p "$STATE"
  setsid "$@" </dev/null >>"$STATE/$name.log" 2>&1 &
  local pid=$!
  echo "$pid" >"$STATE/$name.pid"
  sleep 0.3
  if [ "$(cat "/proc/$pid/comm" 2>/dev/null)" != "$name" ]; then
    rm -f "$STATE/$name.pid"
    tail -n 20 "$STATE/$name.log" >&2 || true
    die "$name exited right after start (log: $STATE/$name.log)"
  fi
  say "started $name (pid $pid, log $STATE/$name.log)"
}

start_munge() {
  if owned_pid munged >/dev/null; then say "munged already started by this script (pid $(owned_pid munged))"; return; fi
  if running_any munged; then
    munge_ok || die "a munged not started by this script is running but 'munge -n | unmunge' fails"
    say "munged is already running (not started by this script): using it"
    return
  fi
  local key=/etc/munge/munge.key
  if [ ! -s "$key" ]; then
    say "creating $key (1024 random bytes)"
    mkdir -p /etc/munge
    dd if=/dev/urandom of="$key" bs=1024 count=1 status=none
  fi
  if id munge >/dev/null 2>&1; then
    chown munge:munge "$key"
    mkdir -p /run/munge /var/lib/munge /var/log/munge
    chown munge:munge /run/munge /var/lib/munge /var/log/munge
  fi
  chmod 400 "$key"
  chmod 755 /run/munge
  launch munged munged --foreground --force
  local i
  for i in $(seq 50); do munge_ok && return; sleep 0.1; done
  die "munged runs but 'munge -n | unmunge' fails (log: $STATE/munged.log)"
}

write_conf() {
  if [ -e "$CONF" ] && ! grep -qF "$MARK" "$CONF"; then
    say "using the existing $CONF (not written by this script; left untouched)"
    return
  fi
  local host cpus
  host=$(hostname)
  cpus=$(nproc)
  mkdir -p "$(dirname "$CONF")" /var/spool/slurmctld /var/spool/slurmd /var/log/slurm
  cat >"$CONF.tmp" <<CONF
$MARK
# Regenerated on every start; edit a copy without the line above to keep changes.
ClusterName=toc-local
SlurmctldHost=$host
AuthType=auth/munge
CredType=cred/munge
SlurmUser=root
SlurmdUser=root
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
MpiDefault=none
ReturnToService=2
SchedulerType=sched/backfill
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
SlurmctldPidFile=/run/slurmctld.pid
SlurmdPidFile=/run/slurmd.pid
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
JobCompType=jobcomp/none
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
MinJobAge=600
NodeName=$host CPUs=$cpus State=UNKNOWN
PartitionName=$PARTITION Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
  mv "$CONF.tmp" "$CONF"
  say "wrote $CONF (node $host, $cpus CPUs, partition $PARTITION)"
}

start_slurm_daemon() {
  local name=$1
  if owned_pid "$name" >/dev/null; then say "$name already started by this script (pid $(owned_pid "$name"))"; return; fi
  if running_any "$name"; then say "$name is already running (not started by this script): using it"; return; fi
  local extra=()
  [ "$CONF" = /etc/slurm/slurm.conf ] || extra=(-f "$CONF")
  launch "$name" "$name" -D "${extra[@]}"
}

wait_idle() {
  local t0=$SECONDS st=""
  while :; do
    st=$(node_state || true)
    case "$st" in
      idle|mix|mixed|alloc|allocated|comp|completing) say "node $(hostname) is $st"; return 0 ;;
    esac
    if [ $((SECONDS - t0)) -ge "$TIMEOUT" ]; then
      sinfo -N -l >&2 2>/dev/null || true
      sinfo -R >&2 2>/dev/null || true
      say "last lines of the logs:"
      tail -n 5 "$STATE"/*.log /var/log/slurm/*.log >&2 2>/dev/null || true
      die "node $(hostname) not idle after ${TIMEOUT}s (state: '${st:-no answer}')"
    fi
    sleep 0.5
  done
}

cmd_start() {
  local t0=$SECONDS
  install_if_missing
  mkdir -p "$STATE"
  start_munge
  if ! running_any slurmctld; then write_conf; fi
  start_slurm_daemon slurmctld
  start_slurm_daemon slurmd
  wait_idle
  say "ready in $((SECONDS - t0)) s; submit with sbatch, stop with: $0 stop"
}

cmd_stop() {
  local name pid any=0 i
  for ((i=${#DAEMONS[@]}-1; i>=0; i--)); do
    name=${DAEMONS[i]}
    if pid=$(owned_pid "$name"); then
      any=1
      say "stopping $name (pid $pid)"
      kill -TERM "$pid" 2>/dev/null || true
      local n=0
      while [ -e "/proc/$pid" ] && [ "$(cat "/proc/$pid/comm" 2>/dev/null)" = "$name" ]; do
        n=$((n + 1))
        if [ "$n" -eq 150 ]; then say "$name (pid $pid) still there after 15 s: SIGKILL"; kill -KILL "$pid" 2>/dev/null || true; fi
        [ "$n" -gt 250 ] && die "$name (pid $pid) does not exit"
        sleep 0.1
      done
    fi
    rm -f "$STATE/$name.pid"
  done
  [ "$any" = 1 ] || say "no daemon started by this script is running; nothing to stop"
  for name in "${DAEMONS[@]}"; do
    if running_any "$name"; then say "note: a $name not started by this script still runs (left alone)"; fi
  done
  return 0
}

cmd_status() {
  local quiet=${1:-} name pid usable=1
  for name in "${DAEMONS[@]}"; do
    if pid=$(owned_pid "$name"); then line="running, started by this script (pid $pid)"
    elif running_any "$name"; then line="running, not started by this script"
    else line="not running"; usable=0
    fi
    [ -n "$quiet" ] || printf '%-10s %s\n' "$name" "$line"
  done
  if [ "$usable" = 1 ]; then
    case "$(node_state || true)" in
      idle|mix|mixed|alloc|allocated|comp|completing) ;;
      *) usable=0 ;;
    esac
  fi
  if [ -z "$quiet" ]; then
    command -v sinfo >/dev/null && { sinfo 2>&1 || true; }
  fi
  [ "$usable" = 1 ]
}

case "${1:-}" in
  start) cmd_start ;;
  stop) cmd_stop ;;
  status) if [ "${2:-}" = "--quiet" ]; then cmd_status quiet; else cmd_status; fi ;;
  -h|--help|help) usage ;;
  "") usage >&2; exit 2 ;;
  *) echo "local-slurm: unknown command '$1' (start, stop, status, --help)" >&2; exit 2 ;;
esac
