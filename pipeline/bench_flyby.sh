#!/usr/bin/env bash
# CPU fly-by cost per frame: pipeline/bench_flyby.sh <build-dir>
#
# The synthetic galaxy at resolution 256 (256x256x64 voxels), rendered by `galaxyvdb flyby` with the
# reference CPU ray-marcher on 2 threads: a 2048x2048 domemaster (fisheye 180, tilt 15; frame 1 of
# the dome-tour preset: the galaxy in front, low over the disk) and a 1920x1080 perspective frame
# (45 degrees; frame 1 of the orbit preset, inclination 60), at steps 0.5, 1 and 2 voxels. Each
# setting runs BENCH_RUNS times (default 3) in a fresh folder; the table gives the median of the
# render time flyby reports per frame (volume loading and the EXR write excluded) and of the whole
# process. Prints a markdown table (also <build-dir>/bench/flyby.md). Takes a few minutes on 2 cores;
# timings are only meaningful on an otherwise idle machine (the load average is printed with them).
set -euo pipefail

if [[ $# -ne 1 ]]; then
    echo "usage: $0 <build-dir>" >&2
    exit 2
fi
BUILD=$(cd "$1" && pwd)
GVDB=$BUILD/src/galaxyvdb
[[ -x $GVDB ]] || { echo "bench_flyby.sh: $GVDB: not built (make galaxyvdb)" >&2; exit 1; }
RUNS=${BENCH_RUNS:-3}
THREADS=2
OUT=$BUILD/bench
WORK=$OUT/flyby_work
rm -rf "$WORK"
mkdir -p "$WORK"

VDB=$WORK/galaxy256.vdb
"$GVDB" synth -o "$VDB" --resolution 256 --threads "$THREADS" >/dev/null 2>&1

now() { date +%s.%N; }
CSV=$OUT/flyby.csv
echo "camera,step,run,render_s,wall_s" >"$CSV"
LOAD0=$(cut -d' ' -f1 /proc/loadavg)
for step in 0.5 1 2; do
    for cam in dome perspective; do
        if [[ $cam == dome ]]; then
            ARGS=(--path dome-tour --camera fisheye --width 2048 --height 2048 --tilt 15)
        else
            ARGS=(--path orbit --inclination 60 --camera perspective --width 1920 --height 1080)
        fi
        for run in $(seq 1 "$RUNS"); do
            rm -rf "$WORK/seq"
            t0=$(now)
            "$GVDB" flyby "$VDB" -o "$WORK/seq" "${ARGS[@]}" --frames 1 --step "$step" --threads "$THREADS" 2>"$WORK/log.txt"
            t1=$(now)
            # "flyby: frame 1/1 (t = 0.000 s) 12.34 s; 0 left, ETA 0.0 s"
            r=$(sed -n 's/^flyby: frame 1\/1 (t = [^)]*) \([0-9.]*\) s;.*/\1/p' "$WORK/log.txt")
            echo "$cam,$step,$run,$r,$(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.3f", b - a }')" >>"$CSV"
        done
    done
done
LOAD1=$(cut -d' ' -f1 /proc/loadavg)
COMMIT=$(git -C "$(dirname "${BASH_SOURCE[0]}")" rev-parse --short HEAD 2>/dev/null || echo unknown)
CPU=$(grep -m1 'model name' /proc/cpuinfo 2>/dev/null | sed 's/.*: //' || echo unknown)

python3 - "$CSV" "$RUNS" "$COMMIT" "$CPU" "$(nproc)" "$LOAD0" "$LOAD1" <<'PY' | tee "$OUT/flyby.md"
import csv, statistics, sys
path, runs, commit, cpu, ncores, load0, load1 = sys.argv[1:]
rows = list(csv.DictReader(open(path)))
print(f"CPU fly-by, synthetic galaxy (resolution 256), 2 threads, median of {runs} runs; commit {commit}, "
      f"{ncores} x {cpu}; load average {load0} before, {load1} after.\n")
print("| frame | step (voxels) | render s/frame | whole process s/frame |")
print("|---|---:|---:|---:|")
label = {"dome": "domemaster 2048x2048 (dome-tour, tilt 15)", "perspective": "perspective 1920x1080 (orbit, i = 60)"}
for cam in ("dome", "perspective"):
    for step in ("0.5", "1", "2"):
        sel = [r for r in rows if r["camera"] == cam and r["step"] == step]
        if not sel:
            continue
        rs = statistics.median(float(r["render_s"]) for r in sel)
        ws = statistics.median(float(r["wall_s"]) for r in sel)
        print(f"| {label[cam]} | {step} | {rs:.2f} | {ws:.2f} |")
PY
