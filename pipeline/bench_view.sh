#!/usr/bin/env bash
# Frame time of the GLSL viewer (headless, EGL) against the CPU reference ray-marcher on the same
# frame: pipeline/bench_view.sh <build-dir>
#
# The synthetic galaxy (synth --resolution 256, seed 1), two views (ortho face-on; perspective at
# inclination 60), step 1 voxel, t_min 1e-4 (the CLI's defaults), each frame size. Per view and size
# the two renderers alternate RUNS times, each run a fresh process:
#   GPU: `galaxyvdb view --headless --bench FRAMES`: one warm-up frame, then FRAMES timed frames
#        (draw + glFinish, no read-back); the run's value is the median of its frames. Set-up
#        (NanoVDB conversion, shader compile, upload) and the warm-up frame (the driver's first-draw
#        compilation) are reported apart.
#   CPU: `galaxyvdb render --threads THREADS`: its own timing of the ray-marching (no file I/O).
# The table gives the medians over the runs and their ratio (CPU / GPU: > 1, the GPU is faster), and
# the OpenGL renderer string, so each number names the GPU (or llvmpipe) that gave it.
#
# Environment: SIZES (default "256 512"; N or WxH, e.g. SIZES="1920x1080 4096" on an NVIDIA machine,
# where EGL's device platform is used), RUNS (default 5), FRAMES (default 5), THREADS (CPU threads,
# default all cores; llvmpipe also uses all cores), CPU=0 to time the GPU only (e.g. 4096^2), VIEWS
# ("ortho perspective"). Writes <build-dir>/bench/view.csv and view_table.md; prints the table.
set -euo pipefail

if [[ $# -ne 1 ]]; then
    echo "usage: $0 <build-dir>" >&2
    exit 2
fi
BUILD=$(cd "$1" && pwd)
SRC=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
GVDB=$BUILD/src/galaxyvdb
[[ -x $GVDB ]] || { echo "bench_view.sh: $GVDB: not built (cmake --build $1 --target galaxyvdb)" >&2; exit 1; }
SIZES=${SIZES:-256 512}
RUNS=${RUNS:-5}
FRAMES=${FRAMES:-5}
THREADS=${THREADS:-$(nproc)}
CPU=${CPU:-1}
VIEWS=${VIEWS:-ortho perspective}
OUT=$BUILD/bench
WORK=$OUT/view_work
rm -rf "$WORK"
mkdir -p "$WORK"

COMMIT=$(git -C "$SRC" rev-parse --short HEAD 2>/dev/null || echo unknown)
if [[ -n $(git -C "$SRC" status --porcelain 2>/dev/null || true) ]]; then COMMIT="$COMMIT (uncommitted changes)"; fi
CPUNAME=$(grep -m1 'model name' /proc/cpuinfo 2>/dev/null | sed 's/.*: //' || echo unknown)
busy_ticks() { awk '/^cpu / { print $2 + $3 + $4 + $7 + $8 + $9 }' /proc/stat; }
B0=$(busy_ticks); sleep 2; B1=$(busy_ticks)
IDLE_NOTE=$(awk -v b="$((B1 - B0))" -v hz="$(getconf CLK_TCK)" 'BEGIN { printf "%.2f", b / hz / 2 }')
echo "bench_view.sh: commit $COMMIT, $(nproc) cores ($CPUNAME); $IDLE_NOTE cores busy before starting" >&2

VDB=$WORK/galaxy256.vdb
"$GVDB" synth -o "$VDB" --resolution 256 --seed 1 >/dev/null 2>&1

view_args() { # view -> camera flags
    case $1 in
        ortho) echo "--camera ortho --inclination 0" ;;
        perspective) echo "--camera perspective --inclination 60" ;;
        *) echo "bench_view.sh: unknown view $1" >&2; exit 2 ;;
    esac
}
CSV=$OUT/view.csv
echo "view,width,height,run,renderer,frame_ms,setup_ms,first_frame_ms,gl" >"$CSV"
for size in $SIZES; do
    if [[ $size == *x* ]]; then W=${size%x*}; H=${size#*x}; else W=$size; H=$size; fi
    for view in $VIEWS; do
        read -r -a CAM <<<"$(view_args "$view")"
        echo "bench_view.sh: $view ${W}x${H}, $RUNS runs" >&2
        for run in $(seq 1 "$RUNS"); do
            "$GVDB" view "$VDB" --headless --bench "$FRAMES" --width "$W" --height "$H" "${CAM[@]}" -q >"$WORK/gpu.txt"
            gl=$(sed -n 's/^gl: //p' "$WORK/gpu.txt" | tr ',' ';')
            echo "$view,$W,$H,$run,gpu,$(sed -n 's/^median_ms: //p' "$WORK/gpu.txt"),$(sed -n 's/^setup_ms: //p' "$WORK/gpu.txt"),$(sed -n 's/^first_frame_ms: //p' "$WORK/gpu.txt"),$gl" >>"$CSV"
            if [[ $CPU != 0 ]]; then
                "$GVDB" render "$VDB" -o "$WORK/cpu.exr" --width "$W" --height "$H" "${CAM[@]}" --threads "$THREADS" 2>"$WORK/cpu.txt" >/dev/null
                # "render: WxH, N samples, X M samples/s, T s"
                s=$(awk '/samples\/s/ { print $(NF - 1) }' "$WORK/cpu.txt" | tail -1)
                echo "$view,$W,$H,$run,cpu,$(awk -v s="$s" 'BEGIN { printf "%.3f", s * 1000 }'),,," >>"$CSV"
            fi
        done
    done
done

python3 - "$CSV" "$COMMIT" "$CPUNAME" "$(nproc)" "$RUNS" "$FRAMES" "$THREADS" "$IDLE_NOTE" <<'PY' | tee "$OUT/view_table.md"
import csv, statistics, sys
path, commit, cpu, ncores, runs, frames, threads, busy = sys.argv[1:]
rows = list(csv.DictReader(open(path)))
gls = sorted({r["gl"].replace(";", ",") for r in rows if r["renderer"] == "gpu"})
print(f"GPU: {' / '.join(gls)}. CPU: {ncores} x {cpu}, {threads} threads. Commit {commit}; "
      f"{busy} cores busy before the run. Synthetic galaxy, resolution 256; step 1 voxel, t_min 1e-4; "
      f"{runs} alternating runs per row, GPU {frames} frames per run after one warm-up frame; medians.\n")
print("| view | size | GPU frame (ms) | GPU fps | GPU set-up (ms) | GPU first frame (ms) | CPU frame (ms) | CPU / GPU |")
print("|---|---:|---:|---:|---:|---:|---:|---:|")
keys = []
for r in rows:
    k = (r["view"], int(r["width"]), int(r["height"]))
    if k not in keys:
        keys.append(k)
label = {"ortho": "ortho, face-on", "perspective": "perspective, inclination 60"}
for view, w, h in keys:
    sel = [r for r in rows if (r["view"], int(r["width"]), int(r["height"])) == (view, w, h)]
    med = lambda xs: statistics.median(xs) if xs else float("nan")
    g = med([float(r["frame_ms"]) for r in sel if r["renderer"] == "gpu"])
    su = med([float(r["setup_ms"]) for r in sel if r["renderer"] == "gpu"])
    ff = med([float(r["first_frame_ms"]) for r in sel if r["renderer"] == "gpu"])
    cs = [float(r["frame_ms"]) for r in sel if r["renderer"] == "cpu"]
    c = med(cs)
    cpu_txt = f"{c:.0f}" if cs else "-"
    ratio = f"{c / g:.2f}x" if cs else "-"
    print(f"| {label.get(view, view)} | {w}x{h} | {g:.1f} | {1000 / g:.1f} | {su:.0f} | {ff:.0f} | {cpu_txt} | {ratio} |")
PY
echo "bench_view.sh: wrote $CSV, $OUT/view_table.md" >&2
