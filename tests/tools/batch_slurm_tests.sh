#!/usr/bin/env bash
# galaxyvdb batch --slurm on a real single-node Slurm cluster that this test starts in its scratch folder (its own
# munged, slurmctld and slurmd, private config, key, ports, state and logs) and always stops again by the PIDs in
# their pid files (trap on exit). Submits the three-galaxy catalogue of the local test, waits, and checks the same
# outputs as a local run (the same files, the same fit), --status, and that a resubmission skips everything. The
# output folder's name holds a space, '#' and '%' (read by sbatch from the quoted #SBATCH --output line).
# Skips (exit 77) only when Slurm or munge is not installed. Every wait has a deadline.
# Usage: batch_slurm_tests.sh GALAXYVDB SCRATCH_DIR
set -u
bin=$1; dir=$2
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
source "$here/batch_slurm_cluster.sh"
if missing=$(slurm_missing); then echo "SKIP: Slurm is not installed ($missing; Debian packages slurm-wlm and munge)"; exit 77; fi
rm -rf "$dir"; mkdir -p "$dir"; cd "$dir" || exit 1
dir=$(pwd)
source "$here/cli_lib.sh"
source "$here/batch_lib.sh"

# ---- The private cluster ---------------------------------------------------------------------------------------
cluster_start "$dir" 840 >cluster.msg 2>&1 && ok  # ctest's timeout is 900 s || { echo "FAIL: the private Slurm cluster did not start: $(cat cluster.msg)"; exit 1; }

# ---- The batch --------------------------------------------------------------------------------------------------
make_galaxies "$bin" || { bad "synthetic galaxies"; # All or nothing (issue 19, hole 6): this cluster's MaxArraySize is 8 (batch_slurm_cluster.sh); a fly-by of 12 frames
# a task per frame for each of 3 galaxies (indices 0-35) is refused before anything is queued.
sed 's/^chunk = 2$/chunk = 1/; s/^frames = 4$/frames = 12/' cat.toml > big.toml
timeout -k 5 60 "$bin" batch big.toml -o big --slurm --cpus-per-task 1 >big.out 2>big.err; rc=$?
[ "$rc" -ne 0 ] && grep -q "fly-by job array would reach index 35, and this cluster's MaxArraySize is 8" big.err && ok \
  || bad "an array over MaxArraySize: exit $rc, $(cat big.err)"
[ -z "$(timeout 10 squeue -h)" ] && [ ! -e big/slurm/jobs.json ] && ok || bad "jobs queued for a refused batch: $(timeout 10 squeue)"

finish "batch Slurm"; exit 1; }
write_catalog cat.toml
# The outputs in a folder whose name sbatch would misread unquoted (a space, '#', '%': the log path on #SBATCH).
so='s out #1 %p'
timeout -k 5 60 "$bin" batch cat.toml -o "$so" --slurm --cpus-per-task 1 --time 10 >submit.out 2>submit.err \
  && ok || bad "submit: $(cat submit.err)"
grep -qE "recon job [0-9]+ \(3 tasks\), fly-by job [0-9]+ \(6 tasks\), collect job [0-9]+" submit.out && ok || bad "job ids: $(cat submit.out)"
for f in recon.sbatch flyby.sbatch collect.sbatch submit.sh; do [ -s "$so/slurm/$f" ] && ok || bad "$so/slurm/$f missing"; done
grep -q "^#SBATCH --array=0,1,2$" "$so"/slurm/recon.sbatch && grep -q "^#SBATCH --array=0-5$" "$so"/slurm/flyby.sbatch && \
  grep -q "^#SBATCH --time=10$" "$so"/slurm/recon.sbatch && ok || bad "job arrays: $(grep SBATCH "$so"/slurm/*.sbatch)"
timeout -k 5 30 "$bin" batch --status "$so" >status1.txt && grep -q "^3 galaxies:" status1.txt && ok || bad "--status while running: $(cat status1.txt)"
wait_idle 600 && ok || bad "jobs still queued after 600 s: $(timeout 10 squeue)"
check_outputs "$so" "g1 g2 g3" && ok || bad "Slurm outputs incomplete"
check_summary "$so" "g1=ok g2=ok g3=ok" && ok || bad "Slurm summary.json"
ls "$so"/slurm/logs/recon_*_0.out "$so"/slurm/logs/flyby_*_5.out "$so"/slurm/logs/collect_*.out >/dev/null 2>&1 && ok || bad "task logs"
timeout -k 5 30 "$bin" batch --status "$so" >status2.txt && grep -q "3 done (0 failed), 0 running, 0 left; fly-by frames 12/12; finished" status2.txt \
  && ok || bad "--status at the end: $(cat status2.txt)"

# The same outputs as a local run: the same files in each galaxy's folder, the same fit (one thread per galaxy).
timeout -k 5 600 "$bin" batch cat.toml -o lout --threads 2 -q >local.out 2>local.err || bad "local run: $(tail -3 local.err)"
for g in g1 g2 g3; do
  [ "$(cd "$so/$g" && find . -type f | sort)" = "$(cd "lout/$g" && find . -type f | sort)" ] && ok || bad "$g: other files than locally"
  python3 -c "
import json,sys
a=json.load(open('$so/$g/fit.json'))['fit']['psnr_db']; b=json.load(open('lout/$g/fit.json'))['fit']['psnr_db']
sys.exit(0 if a==b else 1)" && ok || bad "$g: the fit differs from the local run's"
done

# Resubmitted unchanged: no recon or fly-by task, the collect step reports every galaxy skipped.
before=$(stamps "$so")
timeout -k 5 60 "$bin" batch cat.toml -o "$so" --slurm --cpus-per-task 1 >resubmit.out 2>&1 && ok || bad "resubmit: $(cat resubmit.out)"
grep -qE "recon job - \(0 tasks\), fly-by job - \(0 tasks\), collect job [0-9]+" resubmit.out && ok || bad "resubmit jobs: $(cat resubmit.out)"
[ ! -e "$so"/slurm/recon.sbatch ] && [ ! -e "$so"/slurm/flyby.sbatch ] && ok || bad "resubmit: scripts of jobs with nothing to do"
wait_idle 120 && ok || bad "collect still queued"
check_summary "$so" "g1=skipped g2=skipped g3=skipped" && ok || bad "resubmitted: not all skipped"
[ "$before" = "$(stamps "$so")" ] && ok || bad "resubmission rewrote outputs"

# All or nothing (issue 19, hole 6): this cluster's MaxArraySize is 8 (batch_slurm_cluster.sh); a fly-by of 12 frames
# a task per frame for each of 3 galaxies (indices 0-35) is refused before anything is queued.
sed 's/^chunk = 2$/chunk = 1/; s/^frames = 4$/frames = 12/' cat.toml > big.toml
timeout -k 5 60 "$bin" batch big.toml -o big --slurm --cpus-per-task 1 >big.out 2>big.err; rc=$?
[ "$rc" -ne 0 ] && grep -q "fly-by job array would reach index 35, and this cluster's MaxArraySize is 8" big.err && ok \
  || bad "an array over MaxArraySize: exit $rc, $(cat big.err)"
[ -z "$(timeout 10 squeue -h)" ] && [ ! -e big/slurm/jobs.json ] && ok || bad "jobs queued for a refused batch: $(timeout 10 squeue)"

finish "batch Slurm"
