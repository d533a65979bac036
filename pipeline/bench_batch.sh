#!/usr/bin/env bash
# Batch benchmarks: bash pipeline/bench_batch.sh <build-dir> [REPS] [PARTS]   (PARTS: all (default) | local | slurm)
#  1. Local throughput: a catalogue of four galaxies (the bundled M81 photograph under four names and noise seeds,
#     reconstruction only) at draft and at standard quality on a budget of 2 threads, split as 2 galaxies x 1 thread
#     (the batch's default) and as 1 galaxy x 2 threads, run alternately REPS times (default 3): the median wall
#     time of the whole batch and galaxies per hour.
#  2. Slurm overhead per task, on a private single-node cluster started here (tests/tools/batch_slurm_cluster.sh):
#     the same four galaxies at draft with a 4-frame fly-by in chunks of 2 (4 recon + 8 fly-by + 1 collect = 13
#     tasks) locally (2 x 1 thread) and on Slurm (--cpus-per-task 1 on the 2-CPU node: 2 tasks at a time), run
#     alternately: (median Slurm - median local) / 13, from submission to the last job's end (squeue polled every
#     0.2 s); and Slurm's own cost: a 13-task array of `true`, 2 at a time, from submission to its end.
# Prints markdown tables (also to <build-dir>/bench/batch_tables.md). Timings are only meaningful on an otherwise idle
# machine: the CPU time other processes used during part 1 is printed.
set -euo pipefail
[[ $# -ge 1 ]] || { echo "usage: $0 <build-dir> [REPS]" >&2; exit 2; }
BUILD=$(cd "$1" && pwd)
REPS=${2:-3}
PARTS=${3:-all}
SRC=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
GVDB=$BUILD/src/galaxyvdb
OUT=$BUILD/bench/batch
[[ -x $GVDB ]] || { echo "bench_batch.sh: $GVDB: not built" >&2; exit 1; }
rm -rf "$OUT"; mkdir -p "$OUT"
cd "$OUT"
ln -s "$SRC/tests/data/m81/m81-vasey.png" m81.png

catalog() { # FILE QUALITY [RENDERS]
  { printf '[defaults]\nquality = "%s"\n' "$2"
    [ -z "${3:-}" ] || printf '%b' "$3"
    for k in 1 2 3 4; do printf '[[galaxy]]\nname = "m81-seed%d"\nvisible = "m81.png"\nseed = %d\n' "$k" "$k"; done
  } > "$1"
}
catalog draft.toml draft
catalog standard.toml standard
catalog slurm.toml draft '[defaults.renders]\nflyby = "orbit"\nframes = 4\nflyby-size = [160, 90]\nchunk = 2\n'

now() { date +%s.%N; }
busy() { awk '/^cpu / { print $2 + $3 + $4 + $7 + $8 + $9 }' /proc/stat; }
mine() { awk '{ sub(/^.*\) /, ""); print $14 + $15 + $16 + $17 }' "/proc/$$/stat"; }
timed() { # LABEL CMD... -> "LABEL SECONDS" in times.txt
  local label=$1 t0; shift
  t0=$(now)
  "$@" >/dev/null 2>>"$OUT/errors.txt" || { echo "bench_batch.sh: $label failed (see $OUT/errors.txt)" >&2; exit 1; }
  echo "$label $(awk -v a="$(now)" -v b="$t0" 'BEGIN { printf "%.3f", a - b }')" >> times.txt
}

# ---- 1. Local throughput ----
B0=$(busy); C0=$(mine); W0=$(now)
for r in $(seq "$REPS"); do
  [ "$PARTS" = slurm ] && break
  for q in draft standard; do
    rm -rf "l2x1_$q" "l1x2_$q"
    timed "local_${q}_2x1" "$GVDB" batch "$q.toml" -o "l2x1_$q" --threads 2 --jobs 2 -q
    timed "local_${q}_1x2" "$GVDB" batch "$q.toml" -o "l1x2_$q" --threads 2 --jobs 1 -q
  done
done
B1=$(busy); C1=$(mine); W1=$(now)
others=$(awk -v b="$((B1 - B0))" -v c="$((C1 - C0))" -v t="$(getconf CLK_TCK)" -v w0="$W0" -v w1="$W1" \
  'BEGIN { printf "%.2f", (b - c) / t / (w1 - w0) }')

# ---- 2. Slurm overhead ----
slurm_note=""
source "$SRC/tests/tools/batch_slurm_cluster.sh"
if [ "$PARTS" = local ]; then
  slurm_note="Part 2 not run (PARTS=local)."
elif missing=$(slurm_missing); then
  slurm_note="Slurm not installed ($missing): part 2 skipped."
elif ! cluster_start "$OUT" > cluster.msg 2>&1; then
  slurm_note="The private Slurm cluster did not start: $(cat cluster.msg)"
else
  slurm_run() {
    rm -rf sout
    "$GVDB" batch slurm.toml -o sout --slurm --cpus-per-task 1 -q >/dev/null
    wait_idle 900 0.2
    grep -q '"status": "failed"' sout/summary.json && { echo "bench_batch.sh: a Slurm task failed" >&2; exit 1; }
    true
  }
  trivial_run() {
    sbatch --parsable --array=0-12 --cpus-per-task 1 --output=/dev/null --wrap true >/dev/null
    wait_idle 300 0.2
  }
  for r in $(seq "$REPS"); do
    rm -rf lout
    timed slurm_local "$GVDB" batch slurm.toml -o lout --threads 2 --jobs 2 -q
    timed slurm_cluster slurm_run
    timed slurm_trivial trivial_run
  done
  cluster_stop
fi

# ---- Tables ----
/usr/bin/python3 - "$REPS" "$others" "$slurm_note" "$(nproc)" "$(git -C "$SRC" rev-parse --short HEAD 2>/dev/null || echo '?')" <<'PY' | tee batch_tables.md
import statistics, sys, collections
reps, others, note, cores, commit = sys.argv[1:6]
t = collections.defaultdict(list)
for line in open("times.txt"):
    k, v = line.split()
    t[k].append(float(v))
med = {k: statistics.median(v) for k, v in t.items()}
print(f"Commit {commit}; {cores} cores; {reps} runs each, alternating, medians.\n")
if "local_draft_2x1" in med:
    print(f"Part 1: other processes used {others} cores on average during it.\n")
    print("| quality | split of 2 threads | 4 galaxies (s) | galaxies / hour | runs (s) |")
    print("|---|---|---:|---:|---|")
    for q in ("draft", "standard"):
        for s, name in (("2x1", "2 galaxies x 1 thread (default)"), ("1x2", "1 galaxy x 2 threads")):
            k = f"local_{q}_{s}"
            print(f"| {q} | {name} | {med[k]:.1f} | {4 * 3600 / med[k]:.0f} | {', '.join(f'{v:.1f}' for v in t[k])} |")
    for q in ("draft", "standard"):
        print(f"\n{q}: 2 x 1 thread is {med[f'local_{q}_1x2'] / med[f'local_{q}_2x1']:.2f}x as fast as 1 x 2 threads.", end="")
    print("\n")
if "slurm_cluster" in med:
    loc, sl = med["slurm_local"], med["slurm_cluster"]
    print("| 4 galaxies, draft, 4-frame fly-by in chunks of 2 (13 tasks) | median (s) | runs (s) |")
    print("|---|---:|---|")
    print(f"| local, 2 x 1 thread | {loc:.1f} | {', '.join(f'{v:.1f}' for v in t['slurm_local'])} |")
    print(f"| Slurm, 2 tasks at a time (--cpus-per-task 1) | {sl:.1f} | {', '.join(f'{v:.1f}' for v in t['slurm_cluster'])} |")
    tr = med["slurm_trivial"]
    print(f"| Slurm, 13 tasks of `true`, 2 at a time | {tr:.1f} | {', '.join(f'{v:.1f}' for v in t['slurm_trivial'])} |")
    print(f"\nSlurm overhead: {sl - loc:.1f} s in all, {(sl - loc) / 13:.2f} s per task against the local run; "
          f"Slurm's own dispatch: {tr / 13 * 2:.2f} s per task slot ({tr:.1f} s for 13 empty tasks on 2 slots).")
else:
    print(note)
PY
