#!/usr/bin/env bash
# galaxyvdb batch --slurm on a real single-node Slurm cluster that this test starts in its scratch folder (its own
# munged, slurmctld and slurmd, private config, key, ports, state and logs) and always stops again by the PIDs in
# their pid files (trap on exit). Submits the three-galaxy catalogue of the local test, waits, and checks the same
# outputs as a local run (the same files, the same fit), --status, and that a resubmission skips everything.
# Skips (exit 77) only when Slurm or munge is not installed. Every wait has a deadline.
# Usage: batch_slurm_tests.sh GALAXYVDB SCRATCH_DIR
set -u
bin=$1; dir=$2
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
export PATH="$PATH:/usr/sbin:/sbin"
for p in munged slurmctld slurmd sbatch squeue sinfo scancel; do
  command -v "$p" >/dev/null || { echo "SKIP: Slurm is not installed (no $p; Debian packages slurm-wlm and munge)"; exit 77; }
done
rm -rf "$dir"; mkdir -p "$dir"; cd "$dir" || exit 1
dir=$(pwd)
source "$here/cli_lib.sh"
source "$here/batch_lib.sh"

# ---- The private cluster ---------------------------------------------------------------------------------------
c=$dir/cluster
mkdir -p "$c/munge" "$c/state" "$c/spool" "$c/log"
chmod 755 "$c/munge"  # munged wants its socket folder executable for all
dd if=/dev/urandom of="$c/munge/munge.key" bs=1 count=1024 status=none
chmod 400 "$c/munge/munge.key"
me=$(id -un); munge_user=$me
if [ "$(id -u)" -eq 0 ] && id munge >/dev/null 2>&1; then munge_user=munge; chown -R munge: "$c/munge"; fi
socket=$c/munge/munge.socket
port=$((20000 + RANDOM % 20000))

stop_pid() { # pid file: TERM, up to 10 s, then KILL; a zombie counts as stopped
  local f=$1 pid state _
  [ -s "$f" ] || return 0
  pid=$(cat "$f")
  kill -TERM "$pid" 2>/dev/null
  for _ in $(seq 50); do
    state=$(awk '/^State:/ {print $2}' "/proc/$pid/status" 2>/dev/null)
    [ -z "$state" ] || [ "$state" = Z ] && return 0
    sleep 0.2
  done
  kill -KILL "$pid" 2>/dev/null
}
cleanup() {
  [ -n "${SLURM_CONF:-}" ] && timeout -k 2 10 scancel --quiet --user="$me" >/dev/null 2>&1
  stop_pid "$c/slurmd.pid"; stop_pid "$c/slurmctld.pid"; stop_pid "$c/munge/munged.pid"
}
trap cleanup EXIT
trap 'exit 1' INT TERM

cat > "$c/slurm.conf" <<EOF
ClusterName=galaxyvdbtest
SlurmctldHost=localhost
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=$me
SlurmdUser=$me
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$socket
StateSaveLocation=$c/state
SlurmdSpoolDir=$c/spool
SlurmctldPidFile=$c/slurmctld.pid
SlurmdPidFile=$c/slurmd.pid
SlurmctldLogFile=$c/log/slurmctld.log
SlurmdLogFile=$c/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
JobAcctGatherType=jobacct_gather/none
MpiDefault=none
ReturnToService=2
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=test Nodes=localhost Default=YES MaxTime=60 State=UP
EOF
export SLURM_CONF=$c/slurm.conf

if [ "$munge_user" = "$me" ]; then run_munge=(); else run_munge=(runuser -u "$munge_user" --); fi
timeout 20 "${run_munge[@]}" munged --socket="$socket" --key-file="$c/munge/munge.key" --pid-file="$c/munge/munged.pid" \
  --log-file="$c/munge/munged.log" --seed-file="$c/munge/munged.seed" $([ "$munge_user" = root ] && echo --force) \
  || { echo "FAIL: munged did not start: $(tail -3 "$c/munge/munged.log" 2>/dev/null)"; exit 1; }
timeout 10 munge -n --socket="$socket" | timeout 10 unmunge --socket="$socket" >/dev/null \
  || { echo "FAIL: munge credentials do not round-trip"; exit 1; }
timeout 30 slurmctld -c -f "$SLURM_CONF" || { echo "FAIL: slurmctld: $(tail -5 "$c/log/slurmctld.log")"; exit 1; }
timeout 30 slurmd -N localhost -f "$SLURM_CONF" || { echo "FAIL: slurmd: $(tail -5 "$c/log/slurmd.log")"; exit 1; }
idle=""
for _ in $(seq 60); do
  idle=$(timeout 10 sinfo -h -N -o %T 2>/dev/null)
  case "$idle" in idle*|mix*) break;; esac
  sleep 0.5
done
case "$idle" in idle*|mix*) ok;; *) echo "FAIL: the node is not idle ('$idle'): $(tail -5 "$c/log/slurmd.log")"; exit 1;; esac

# Waits (at most $1 s) until the private cluster has no jobs left.
wait_idle() {
  local deadline=$((SECONDS + $1))
  while [ $SECONDS -lt $deadline ]; do
    [ -z "$(timeout 10 squeue -h -o %i 2>/dev/null)" ] && return 0
    sleep 1
  done
  return 1
}

# ---- The batch --------------------------------------------------------------------------------------------------
make_galaxies "$bin" || { bad "synthetic galaxies"; finish "batch Slurm"; exit 1; }
write_catalog cat.toml
timeout -k 5 60 "$bin" batch cat.toml -o sout --slurm --cpus-per-task 1 --time 10 >submit.out 2>submit.err \
  && ok || bad "submit: $(cat submit.err)"
grep -qE "recon job [0-9]+ \(3 tasks\), fly-by job [0-9]+ \(6 tasks\), collect job [0-9]+" submit.out && ok || bad "job ids: $(cat submit.out)"
for f in recon.sbatch flyby.sbatch collect.sbatch submit.sh; do [ -s "sout/slurm/$f" ] && ok || bad "sout/slurm/$f missing"; done
grep -q "^#SBATCH --array=0,1,2$" sout/slurm/recon.sbatch && grep -q "^#SBATCH --array=0-5$" sout/slurm/flyby.sbatch && \
  grep -q "^#SBATCH --time=10$" sout/slurm/recon.sbatch && ok || bad "job arrays: $(grep SBATCH sout/slurm/*.sbatch)"
timeout -k 5 30 "$bin" batch --status sout >status1.txt && grep -q "^3 galaxies:" status1.txt && ok || bad "--status while running: $(cat status1.txt)"
wait_idle 600 && ok || bad "jobs still queued after 600 s: $(timeout 10 squeue)"
check_outputs sout "g1 g2 g3" && ok || bad "Slurm outputs incomplete"
check_summary sout "g1=ok g2=ok g3=ok" && ok || bad "Slurm summary.json"
ls sout/slurm/logs/recon_*_0.out sout/slurm/logs/flyby_*_5.out sout/slurm/logs/collect_*.out >/dev/null 2>&1 && ok || bad "task logs"
timeout -k 5 30 "$bin" batch --status sout >status2.txt && grep -q "3 done (0 failed), 0 running, 0 left; fly-by frames 12/12; finished" status2.txt \
  && ok || bad "--status at the end: $(cat status2.txt)"

# The same outputs as a local run: the same files in each galaxy's folder, the same fit (one thread per galaxy).
timeout -k 5 600 "$bin" batch cat.toml -o lout --threads 2 -q >local.out 2>local.err || bad "local run: $(tail -3 local.err)"
for g in g1 g2 g3; do
  [ "$(cd "sout/$g" && find . -type f | sort)" = "$(cd "lout/$g" && find . -type f | sort)" ] && ok || bad "$g: other files than locally"
  python3 -c "
import json,sys
a=json.load(open('sout/$g/fit.json'))['fit']['psnr_db']; b=json.load(open('lout/$g/fit.json'))['fit']['psnr_db']
sys.exit(0 if a==b else 1)" && ok || bad "$g: the fit differs from the local run's"
done

# Resubmitted unchanged: no recon or fly-by task, the collect step reports every galaxy skipped.
before=$(stamps sout)
timeout -k 5 60 "$bin" batch cat.toml -o sout --slurm --cpus-per-task 1 >resubmit.out 2>&1 && ok || bad "resubmit: $(cat resubmit.out)"
grep -qE "recon job - \(0 tasks\), fly-by job - \(0 tasks\), collect job [0-9]+" resubmit.out && ok || bad "resubmit jobs: $(cat resubmit.out)"
[ ! -e sout/slurm/recon.sbatch ] && [ ! -e sout/slurm/flyby.sbatch ] && ok || bad "resubmit: scripts of jobs with nothing to do"
wait_idle 120 && ok || bad "collect still queued"
check_summary sout "g1=skipped g2=skipped g3=skipped" && ok || bad "resubmitted: not all skipped"
[ "$before" = "$(stamps sout)" ] && ok || bad "resubmission rewrote outputs"

finish "batch Slurm"
