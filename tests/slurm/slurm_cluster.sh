# A one-node Slurm cluster on this machine, for the farm test and benchmark: sourced, not run.
#
#   source tests/slurm/slurm_cluster.sh
#   slurm_cluster_start || exit 77     # sets SLURM_CONF; says why on stderr when it cannot
#   ...sbatch, squeue, sinfo...
#   slurm_cluster_stop                 # also run by the EXIT trap slurm_cluster_start sets
#
# Everything lives in one temporary folder: slurm.conf, the state, the spool, the logs, the
# MUNGE key and socket, and the daemons' PID files, by which they are stopped (munged,
# slurmctld and slurmd; nothing else is signalled). Loopback only (127.0.0.1, ports picked
# at random); the node is this host with 2 CPUs; jobs run as root (SlurmUser=root).
# slurm_cluster_start installs slurm-wlm and munge with apt-get where they are missing.

slurm_cluster_dir=""

slurm_cluster_say() { echo "slurm_cluster: $*" >&2; }

# Stops the daemons by their PID files (TERM, then KILL after 10 s), then removes the folder.
slurm_cluster_stop() {
  [[ -n "$slurm_cluster_dir" && -d "$slurm_cluster_dir" ]] || return 0
  local pidfile pid i
  for pidfile in "$slurm_cluster_dir"/slurmd.pid "$slurm_cluster_dir"/slurmctld.pid "$slurm_cluster_dir"/munged.pid; do
    [[ -s "$pidfile" ]] || continue
    pid="$(cat "$pidfile")"
    [[ "$pid" =~ ^[0-9]+$ ]] || continue
    kill -TERM "$pid" 2>/dev/null || continue
    for ((i = 0; i < 100; i++)); do
      kill -0 "$pid" 2>/dev/null || break
      sleep 0.1
    done
    kill -KILL "$pid" 2>/dev/null || true
  done
  if [[ -n "${SLURM_CLUSTER_KEEP:-}" ]]; then
    slurm_cluster_say "kept $slurm_cluster_dir"
  else
    rm -rf "$slurm_cluster_dir"
  fi
  slurm_cluster_dir=""
}

# Waits up to $1 seconds for `$2...` to succeed.
slurm_cluster_wait() {
  local seconds="$1"
  shift
  local deadline=$((SECONDS + seconds))
  until "$@" >/dev/null 2>&1; do
    ((SECONDS < deadline)) || return 1
    sleep 0.5
  done
}

slurm_node_idle() { [[ "$(sinfo -h -N -n "$slurm_cluster_node" -o %t 2>/dev/null)" == idle ]]; }

# Starts munged, slurmctld and slurmd and waits until sinfo shows the node idle. Returns 1,
# having said why, where it cannot (not root, no packages, a daemon that does not start).
slurm_cluster_start() {
  if [[ "$(id -u)" -ne 0 ]]; then
    slurm_cluster_say "not root: cannot install or start slurmctld, slurmd and munged"
    return 1
  fi
  if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null || ! command -v munged >/dev/null ||
    ! command -v sbatch >/dev/null; then
    slurm_cluster_say "installing slurm-wlm and munge"
    if ! DEBIAN_FRONTEND=noninteractive apt-get install -y -qq -o DPkg::Lock::Timeout=120 --no-install-recommends \
      slurm-wlm munge >&2; then
      slurm_cluster_say "cannot install slurm-wlm and munge (apt-get failed; offline?)"
      return 1
    fi
  fi
  slurm_cluster_dir="$(mktemp -d /tmp/probedeform-slurm.XXXXXX)"
  trap slurm_cluster_stop EXIT
  local d="$slurm_cluster_dir"
  slurm_cluster_node="$(hostname -s)"
  mkdir -p "$d/state" "$d/spool"
  head -c 1024 /dev/urandom >"$d/munge.key"
  chmod 400 "$d/munge.key"
  if ! munged --force --key-file="$d/munge.key" --socket="$d/munge.sock" --pid-file="$d/munged.pid" \
    --log-file="$d/munged.log" --seed-file="$d/munge.seed" 2>"$d/munged.err"; then
    slurm_cluster_say "munged did not start: $(tail -1 "$d/munged.err")"
    slurm_cluster_stop
    return 1
  fi
  local port=$((20000 + RANDOM % 20000))
  cat >"$d/slurm.conf" <<CONF
ClusterName=probedeform
SlurmctldHost=$slurm_cluster_node(127.0.0.1)
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$d/munge.sock
StateSaveLocation=$d/state
SlurmdSpoolDir=$d/spool
SlurmctldPidFile=$d/slurmctld.pid
SlurmdPidFile=$d/slurmd.pid
SlurmctldLogFile=$d/slurmctld.log
SlurmdLogFile=$d/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
SlurmctldTimeout=30
SlurmdTimeout=30
InactiveLimit=0
KillWait=2
MinJobAge=600
JobCompType=jobcomp/none
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
SchedulerParameters=sched_interval=1,bf_interval=1
NodeName=$slurm_cluster_node NodeAddr=127.0.0.1 CPUs=2 State=UNKNOWN
PartitionName=test Nodes=$slurm_cluster_node Default=YES MaxTime=INFINITE State=UP
CONF
  export SLURM_CONF="$d/slurm.conf"
  if ! slurmctld -c -f "$SLURM_CONF" 2>"$d/slurmctld.err" || ! slurm_cluster_wait 20 scontrol ping; then
    slurm_cluster_say "slurmctld did not start: $(tail -2 "$d/slurmctld.log" "$d/slurmctld.err" 2>/dev/null | tr '\n' ' ')"
    slurm_cluster_stop
    return 1
  fi
  if ! slurmd -f "$SLURM_CONF" -N "$slurm_cluster_node" 2>"$d/slurmd.err" || ! slurm_cluster_wait 60 slurm_node_idle; then
    slurm_cluster_say "slurmd's node is not idle after 60 s: $(tail -2 "$d/slurmd.log" "$d/slurmd.err" 2>/dev/null | tr '\n' ' ')"
    slurm_cluster_stop
    return 1
  fi
}
