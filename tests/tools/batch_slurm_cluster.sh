# A private single-node Slurm cluster in a folder (the Slurm test and pipeline/bench_batch.sh): its own munged
# (key, socket), slurmctld and slurmd (config, ports, state, logs, pid files), all under DIR/cluster. Source it.
#   slurm_missing             prints what is missing and returns 0 when Slurm or munge is not installed
#   cluster_start DIR [SECS]  starts it (exports SLURM_CONF; a trap stops it on exit; with SECS a detached watchdog
#                             also stops it after SECS seconds, should this shell be killed); non-zero with a message
#   cluster_stop              scancels everything, stops the daemons by their pid files (TERM, then KILL after 10 s)
#   wait_idle SECONDS [POLL]  waits until no job is left (at most SECONDS; POLL seconds between looks, default 1)
export PATH="$PATH:/usr/sbin:/sbin"

slurm_missing() {
  local p
  for p in munged munge unmunge slurmctld slurmd sbatch squeue sinfo scancel; do
    command -v "$p" >/dev/null || { echo "no $p"; return 0; }
  done
  return 1
}

stop_pid() { # pid file: TERM, up to 10 s, then KILL; a zombie (unreaped in a container) counts as stopped
  local f=$1 pid state _
  [ -s "$f" ] || return 0
  pid=$(cat "$f")
  kill -TERM "$pid" 2>/dev/null
  for _ in $(seq 50); do
    state=$(awk '/^State:/ {print $2}' "/proc/$pid/status" 2>/dev/null)
    { [ -z "$state" ] || [ "$state" = Z ]; } && return 0
    sleep 0.2
  done
  kill -KILL "$pid" 2>/dev/null
}

cluster_stop() {
  [ -n "${cluster_dir:-}" ] || return 0
  timeout -k 2 10 scancel --quiet --user="$(id -un)" >/dev/null 2>&1
  stop_pid "$cluster_dir/slurmd.pid"; stop_pid "$cluster_dir/slurmctld.pid"; stop_pid "$cluster_munge/munged.pid"
  [ "$cluster_munge" = "$cluster_dir/munge" ] || rm -rf "$cluster_munge"
  [ -s "$cluster_dir/watchdog.pid" ] && kill -TERM -- "-$(cat "$cluster_dir/watchdog.pid")" 2>/dev/null # its group: it and its sleep
  cluster_dir=""
}

cluster_write_conf() { # DIR SOCKET PORT USER
  cat > "$1/slurm.conf" <<EOF
ClusterName=galaxyvdbtest
SlurmctldHost=localhost
SlurmctldPort=$3
SlurmdPort=$(($3 + 1))
SlurmUser=$4
SlurmdUser=$4
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$2
StateSaveLocation=$1/state
SlurmdSpoolDir=$1/spool
SlurmctldPidFile=$1/slurmctld.pid
SlurmdPidFile=$1/slurmd.pid
SlurmctldLogFile=$1/log/slurmctld.log
SlurmdLogFile=$1/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
JobAcctGatherType=jobacct_gather/none
MpiDefault=none
MaxArraySize=8
ReturnToService=2
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=test Nodes=localhost Default=YES MaxTime=60 State=UP
EOF
}

cluster_start() {
  [ -n "$1" ] || { echo "cluster_start: no folder"; return 1; }
  local c=$1/cluster me munge_user socket idle _ m
  cluster_dir=$c
  cluster_munge=$c/munge
  trap cluster_stop EXIT
  trap 'exit 1' INT TERM
  mkdir -p "$c/munge" "$c/state" "$c/spool" "$c/log" || return 1
  me=$(id -un); munge_user=$me
  if [ "$(id -u)" -eq 0 ] && id munge >/dev/null 2>&1; then
    munge_user=munge
    # munged runs as munge: where it cannot reach the folder (a checkout under /root), its files go to a temporary one.
    runuser -u munge -- test -x "$c/munge" || cluster_munge=$(mktemp -d "${TMPDIR:-/tmp}/galaxyvdb-munge.XXXXXX")
  fi
  m=$cluster_munge
  chmod 755 "$m"  # munged wants its socket folder executable for all
  dd if=/dev/urandom of="$m/munge.key" bs=1 count=1024 status=none
  chmod 400 "$m/munge.key"
  [ "$munge_user" = "$me" ] || chown -R munge: "$m"
  socket=$m/munge.socket
  cluster_write_conf "$c" "$socket" $((20000 + RANDOM % 20000)) "$me"
  export SLURM_CONF=$c/slurm.conf
  if [ -n "${2:-}" ]; then # the daemons never outlive a killed test by more than SECS
    setsid bash -c 'sleep "$1"; for f in "$2/slurmd.pid" "$2/slurmctld.pid" "$3/munged.pid"; do
      [ -s "$f" ] && kill -KILL "$(cat "$f")" 2>/dev/null; done' watchdog "$2" "$c" "$m" </dev/null >/dev/null 2>&1 &
    echo $! > "$c/watchdog.pid"
  fi
  local run_munge=()
  [ "$munge_user" = "$me" ] || run_munge=(runuser -u "$munge_user" --)
  timeout 20 "${run_munge[@]}" munged --socket="$socket" --key-file="$m/munge.key" --pid-file="$m/munged.pid" \
    --log-file="$m/munged.log" --seed-file="$m/munged.seed" $([ "$munge_user" = root ] && echo --force) \
    || { echo "munged did not start: $(tail -3 "$m/munged.log" 2>/dev/null)"; return 1; }
  timeout 10 munge -n --socket="$socket" | timeout 10 unmunge --socket="$socket" >/dev/null \
    || { echo "munge credentials do not round-trip"; return 1; }
  timeout 30 slurmctld -c -f "$SLURM_CONF" || { echo "slurmctld: $(tail -5 "$c/log/slurmctld.log")"; return 1; }
  timeout 30 slurmd -N localhost -f "$SLURM_CONF" || { echo "slurmd: $(tail -5 "$c/log/slurmd.log")"; return 1; }
  for _ in $(seq 60); do
    idle=$(timeout 10 sinfo -h -N -o %T 2>/dev/null)
    case "$idle" in idle*|mix*) return 0;; esac
    sleep 0.5
  done
  echo "the node is not idle ('$idle'): $(tail -5 "$c/log/slurmd.log")"
  return 1
}

wait_idle() {
  local deadline=$((SECONDS + $1)) poll=${2:-1}
  while [ $SECONDS -lt $deadline ]; do
    [ -z "$(timeout 10 squeue -h -o %i 2>/dev/null)" ] && return 0
    sleep "$poll"
  done
  return 1
}
