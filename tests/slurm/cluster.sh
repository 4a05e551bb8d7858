#!/usr/bin/env bash
# A real single-node Slurm cluster for tests, started and stopped by the test itself (as root,
# no systemd): munged (the default socket), slurmctld and slurmd with a generated slurm.conf.
#
#   cluster.sh available   exit 0 when slurmctld, slurmd, sbatch, sinfo, munged are installed
#                          and we are root; else say why on stderr and exit 1
#   cluster.sh start DIR   start the cluster with everything (slurm.conf, state, spool, logs, pid
#                          files) under DIR/; wait until the node is idle; last line printed:
#                          `export SLURM_CONF=DIR/slurm.conf` (sbatch, squeue, ... need it)
#   cluster.sh stop DIR    cancel its jobs, stop its daemons by their pid files (munged only
#                          when this DIR's start started it); never fails when they are gone
#
# start first stops whatever a previous run left in DIR, and wipes DIR/{state,spool,log,run}
# (nothing else in DIR). Ports are picked free at start. One cluster at a time: a second
# DIR started meanwhile shares munged, and the stop of the DIR that started munged stops it.
# Debian: apt-get install slurmctld slurmd slurm-client munge (Slurm 22.05 on bookworm).
set -euo pipefail

export PATH="$PATH:/usr/sbin:/sbin:/usr/bin:/bin"

START_TIMEOUT=60 # seconds until the node must be idle
MUNGE_KEY=/etc/munge/munge.key
MUNGE_RUN=/run/munge
MUNGE_PIDFILE=$MUNGE_RUN/munged.pid

say() { echo "cluster.sh: $*" >&2; }

usage() {
  echo "usage: $0 available | start DIR | stop DIR" >&2
  exit 2
}

cmd_available() {
  local missing=() b
  for b in slurmctld slurmd sbatch sinfo scontrol munged munge unmunge; do
    command -v "$b" >/dev/null 2>&1 || missing+=("$b")
  done
  if ((${#missing[@]})); then
    say "not installed: ${missing[*]} (apt-get install slurmctld slurmd slurm-client munge)"
    return 1
  fi
  if [[ $(id -u) != 0 ]]; then
    say "must run as root (the daemons run as root, munged as user munge)"
    return 1
  fi
}

# Pid from PIDFILE when that process is alive and is NAME (a stale pid file may name a reused pid).
live_pid() {
  local pidfile=$1 name=$2 pid comm
  [[ -r $pidfile ]] || return 1
  pid=$(tr -dc '0-9' <"$pidfile")
  [[ -n $pid && -r /proc/$pid/comm ]] || return 1
  comm=$(cat "/proc/$pid/comm" 2>/dev/null) || return 1
  [[ $comm == "$name"* ]] && running "$pid" || return 1
  echo "$pid"
}

# True while PID runs; a zombie counts as gone (pid 1 here may take a while to reap it).
running() {
  local st
  st=$(awk '{ print $3 }' "/proc/$1/stat" 2>/dev/null) || return 1
  [[ -n $st && $st != Z ]]
}

# Stop the process named in PIDFILE (TERM, then KILL after 15 s); remove the pid file.
stop_pidfile() {
  local pidfile=$1 name=$2 pid i
  if pid=$(live_pid "$pidfile" "$name"); then
    kill -TERM "$pid" 2>/dev/null || true
    for ((i = 0; i < 150; i++)); do
      running "$pid" || break
      sleep 0.1
    done
    if running "$pid"; then
      say "$name (pid $pid) still running after 15 s: SIGKILL"
      kill -KILL "$pid" 2>/dev/null || true
      for ((i = 0; i < 50; i++)); do
        running "$pid" || break
        sleep 0.1
      done
    fi
  fi
  rm -f "$pidfile"
}

munge_works() {
  local cred
  cred=$(timeout 5 munge -n 2>/dev/null) || return 1
  timeout 5 unmunge >/dev/null 2>&1 <<<"$cred"
}

# Make sure munged answers on the default socket; start it (as user munge) when it does not.
# Leaves DIR/run/munged.pid when this call started it, so that stop stops it.
ensure_munge() {
  local dir=$1 i
  if munge_works; then
    return 0
  fi
  getent passwd munge >/dev/null || { say "no user munge (is the munge package installed?)"; return 1; }
  install -d -o munge -g munge -m 0755 "$MUNGE_RUN" || return 1
  [[ -d /var/lib/munge ]] || install -d -o munge -g munge -m 0711 /var/lib/munge
  [[ -d /var/log/munge ]] || install -d -o munge -g munge -m 0700 /var/log/munge
  if [[ ! -s $MUNGE_KEY ]]; then
    [[ -d /etc/munge ]] || install -d -o munge -g munge -m 0700 /etc/munge
    mungekey --create --keyfile="$MUNGE_KEY" || return 1
  fi
  # munged refuses a key it does not own or that others can read.
  chown munge:munge "$MUNGE_KEY" && chmod 0600 "$MUNGE_KEY" || return 1
  # A munged killed hard leaves its pid file and socket behind; --force takes the socket over.
  if ! live_pid "$MUNGE_PIDFILE" munged >/dev/null; then
    rm -f "$MUNGE_PIDFILE"
  fi
  runuser -u munge -- munged --force </dev/null >"$dir/log/munged.out" 2>&1 || {
    say "munged did not start:"
    cat "$dir/log/munged.out" >&2
    tail -n 20 /var/log/munge/munged.log >&2 2>/dev/null || true
    return 1
  }
  for ((i = 0; i < 50; i++)); do
    if munge_works; then
      cp "$MUNGE_PIDFILE" "$dir/run/munged.pid"
      return 0
    fi
    sleep 0.2
  done
  say "munged started but munge -n | unmunge fails:"
  tail -n 20 /var/log/munge/munged.log >&2 2>/dev/null || true
  return 1
}

# A TCP port in 20000-29999 that nothing on this machine has bound (any address, any state).
free_port() {
  local used port i
  used=$(awk 'NR > 1 { split($2, a, ":"); print a[2] }' /proc/net/tcp /proc/net/tcp6 2>/dev/null || true)
  for ((i = 0; i < 100; i++)); do
    port=$((20000 + RANDOM % 10000))
    if ! grep -qix "$(printf '%04X' "$port")" <<<"$used" && [[ " ${PICKED_PORTS:-} " != *" $port "* ]]; then
      PICKED_PORTS="${PICKED_PORTS:-} $port"
      echo "$port"
      return 0
    fi
  done
  say "no free port found"
  return 1
}

show_logs() {
  local dir=$1 f
  for f in "$dir"/log/slurmctld.out "$dir"/log/slurmctld.log "$dir"/log/slurmd.out "$dir"/log/slurmd.log; do
    [[ -s $f ]] || continue
    echo "----- tail of $f" >&2
    tail -n 30 "$f" >&2
  done
}

write_conf() {
  local dir=$1 host=$2 ctld_port=$3 slurmd_port=$4 cpus mem_mb
  cpus=$(nproc)
  # 90 % of what slurmd will find: a node configured with more memory than it has is drained.
  mem_mb=$(awk '/^MemTotal:/ { m = int($2 / 1024 * 0.9); print (m < 100 ? 100 : m) }' /proc/meminfo)
  cat >"$dir/slurm.conf" <<EOF
# Generated by tests/slurm/cluster.sh; a throwaway single-node cluster.
ClusterName=qcartest
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/run/slurmctld.pid
SlurmdPidFile=$dir/run/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
# No cgroups: plain process tracking, no task binding, no accounting.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
MailProg=/bin/true
SwitchType=switch/none
# One CPU per array task, so that tasks run side by side.
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
ReturnToService=2
# sbatch --wait polls at 2 s, 8 s, 32 s, ... while 2 s < MinJobAge/2; with 5 it stays at 2 s.
MinJobAge=5
KillWait=5
InactiveLimit=0
SlurmdTimeout=60
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem_mb State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
}

cmd_start() {
  local dir=$1 host ctld_port slurmd_port state i
  cmd_available || return 1
  mkdir -p "$dir"
  dir=$(cd "$dir" && pwd -P)
  cmd_stop "$dir" # whatever a previous run left behind
  rm -rf "$dir/state" "$dir/spool" "$dir/log" "$dir/run"
  mkdir -p "$dir/state" "$dir/spool" "$dir/log" "$dir/run"
  chmod 0755 "$dir" "$dir/state" "$dir/spool" "$dir/log" "$dir/run"

  # Slurm names this node by the short host name (uname -n up to the first dot); NodeAddr and the
  # controller address are 127.0.0.1, so the name needs no resolving.
  host=$(uname -n)
  host=${host%%.*}
  ctld_port=$(free_port)
  slurmd_port=$(free_port)
  write_conf "$dir" "$host" "$ctld_port" "$slurmd_port"
  export SLURM_CONF=$dir/slurm.conf

  {
    flock -w 30 9 || { say "lock on munge start timed out"; return 1; }
    ensure_munge "$dir"
  } 9>/run/lock/qcar-slurm-munge.lock || return 1

  # Both daemonize; their output before the log file is open goes to DIR/log/*.out. No daemon
  # keeps the caller's stdout or stderr (a caller reading them to EOF would wait forever).
  if ! setsid slurmctld -f "$SLURM_CONF" </dev/null >"$dir/log/slurmctld.out" 2>&1; then
    say "slurmctld exited with an error"
    show_logs "$dir"
    return 1
  fi
  if ! setsid slurmd -f "$SLURM_CONF" -N "$host" </dev/null >"$dir/log/slurmd.out" 2>&1; then
    say "slurmd exited with an error"
    show_logs "$dir"
    cmd_stop "$dir"
    return 1
  fi

  state=
  for ((i = 0; i < START_TIMEOUT * 4; i++)); do
    state=$(timeout 5 sinfo -h -N -n "$host" -o %T 2>/dev/null || true)
    [[ $state == idle ]] && break
    if ((i > 8)) && ! live_pid "$dir/run/slurmctld.pid" slurmctld >/dev/null; then
      state="slurmctld died"
      break
    fi
    if ((i > 8)) && ! live_pid "$dir/run/slurmd.pid" slurmd >/dev/null; then
      state="slurmd died"
      break
    fi
    sleep 0.25
  done
  if [[ $state != idle ]]; then
    say "node $host not idle after ${START_TIMEOUT} s (state: ${state:-none})"
    show_logs "$dir"
    cmd_stop "$dir"
    return 1
  fi
  echo "cluster.sh: node $host idle; slurmctld port $ctld_port, slurmd port $slurmd_port" >&2
  echo "export SLURM_CONF=$dir/slurm.conf"
}

cmd_stop() {
  local dir=$1 ids
  [[ -d $dir ]] || return 0
  if [[ -f $dir/slurm.conf ]] && live_pid "$dir/run/slurmctld.pid" slurmctld >/dev/null \
    && munge_works; then
    # Cancel what still runs, so that no job step outlives its slurmd.
    ids=$(SLURM_CONF=$dir/slurm.conf timeout 5 squeue -h -o %A 2>/dev/null || true)
    if [[ -n $ids ]]; then
      # shellcheck disable=SC2086 # one word per job id
      SLURM_CONF=$dir/slurm.conf timeout 5 scancel $ids 2>/dev/null || true
      sleep 1
    fi
  fi
  stop_pidfile "$dir/run/slurmd.pid" slurmd
  stop_pidfile "$dir/run/slurmctld.pid" slurmctld
  if [[ -f $dir/run/munged.pid ]]; then
    # this DIR's start started munged
    if live_pid "$dir/run/munged.pid" munged >/dev/null; then
      stop_pidfile "$dir/run/munged.pid" munged
      rm -f "$MUNGE_PIDFILE"
    fi
    rm -f "$dir/run/munged.pid"
  fi
  return 0
}

case "${1:-}" in
  available) [[ $# == 1 ]] || usage; cmd_available ;;
  start) [[ $# == 2 ]] || usage; cmd_start "$2" ;;
  stop) [[ $# == 2 ]] || usage; cmd_stop "$2" ;;
  *) usage ;;
esac
