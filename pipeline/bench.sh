#!/usr/bin/env bash
# The benchmarks: pipeline/bench.sh <build-dir>   (or `make bench` in the build dir)
#
#  1. galaxy_bench (tests/bench/render_bench.cpp): ray-marcher throughput, the accuracy knobs and the
#     P table, 3 repetitions, medians -> <build-dir>/bench/results.json, results.csv
#  2. side by side with OpenVDB's vdb_render (package libopenvdb-tools) on the synthetic galaxy at
#     resolution 256, the same perspective camera, 512x512, step 1 voxel, 2 threads; the two tools
#     alternate, 5 runs each, timed as whole processes -> <build-dir>/bench/vdb_render.csv
#     2b. the bundled M81: recon at standard quality, its galaxy.vdb's size and memory, a 2048x2048 domemaster frame
#     inside the galaxy, against issue 20's targets -> <build-dir>/bench/targets.csv
#     2c. that frame's step and t_min against a converged reference, at 512^2 and 2048^2 (and 4096^2, timed only)
#         -> <build-dir>/bench/knobs.csv
#  3. markdown tables -> stdout and <build-dir>/bench/tables.md
#
# Environment (for quick checks only): GALAXY_BENCH_ARGS, extra galaxy_bench flags (e.g.
# --benchmark_filter=BM_Render); BENCH_RUNS, runs per tool in step 2 (default 5); VDB_RENDER; TARGET_RUNS, runs of
# step 2b (default 3); BASELINE, another galaxyvdb binary run alternately in step 2b (side by side).
# Needs: galaxy_bench and galaxyvdb built in <build-dir>, vdb_render, python3. Takes about 5 minutes
# on 2 cores. Timings are only meaningful on an otherwise idle machine: the CPU time other processes
# used during the run is measured and printed with the tables.
set -euo pipefail

if [[ $# -ne 1 ]]; then
    echo "usage: $0 <build-dir>" >&2
    exit 2
fi
BUILD=$(cd "$1" && pwd)
SRC=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BENCH_BIN=$BUILD/tests/bench/galaxy_bench
GVDB=$BUILD/src/galaxyvdb
VDB_RENDER=${VDB_RENDER:-vdb_render}
OUT=$BUILD/bench
RUNS=${BENCH_RUNS:-5} # runs per tool in the vdb_render comparison
THREADS=2

for exe in "$BENCH_BIN" "$GVDB"; do
    [[ -x $exe ]] || { echo "bench.sh: $exe: not built (make galaxy_bench galaxyvdb)" >&2; exit 1; }
done
command -v "$VDB_RENDER" >/dev/null || { echo "bench.sh: $VDB_RENDER not found (apt install libopenvdb-tools)" >&2; exit 1; }
command -v python3 >/dev/null || { echo "bench.sh: python3 not found" >&2; exit 1; }

mkdir -p "$OUT"
WORK=$OUT/work
rm -rf "$WORK"
mkdir -p "$WORK"
export TMPDIR=$WORK # galaxy_bench's temporary half-float VDB goes here

# CPU use by other processes during the run (busy time of the whole machine minus this script's
# children), to judge whether the timings were disturbed.
busy_ticks() { awk '/^cpu / { print $2 + $3 + $4 + $7 + $8 + $9 }' /proc/stat; }
child_ticks() { awk '{ sub(/^.*\) /, ""); print $14 + $15 }' "/proc/$$/stat"; } # cutime + cstime
BUSY0=$(busy_ticks); CHILD0=$(child_ticks); WALL0=$(date +%s.%N)

COMMIT=$(git -C "$SRC" rev-parse --short HEAD 2>/dev/null || echo unknown)
if [[ -n $(git -C "$SRC" status --porcelain 2>/dev/null || true) ]]; then COMMIT="$COMMIT (uncommitted changes)"; fi
CPU=$(grep -m1 'model name' /proc/cpuinfo 2>/dev/null | sed 's/.*: //' || echo unknown)
echo "bench.sh: commit $COMMIT, $(nproc) cores ($CPU)"
B0=$(busy_ticks); sleep 2; B1=$(busy_ticks)
if awk -v b="$((B1 - B0))" -v hz="$(getconf CLK_TCK)" 'BEGIN { exit !(b / hz / 2 > 0.1) }'; then
    echo "bench.sh: warning: the machine is busy ($(( (B1 - B0) / 2 )) ticks/s of CPU in use before starting): timings will be noisy" >&2
fi

# ---- 1. galaxy_bench ----
echo "== galaxy_bench (3 repetitions, medians) =="
"$BENCH_BIN" --benchmark_repetitions=3 --benchmark_report_aggregates_only=true \
    --benchmark_out="$OUT/results.json" --benchmark_out_format=json ${GALAXY_BENCH_ARGS:-} | tee "$OUT/galaxy_bench.txt"

# ---- 2. vdb_render side by side ----
echo "== vdb_render vs galaxyvdb render ($RUNS runs each, alternating) =="
VDB=$WORK/galaxy256.vdb
"$GVDB" synth -o "$VDB" --resolution 256 --threads "$THREADS" >/dev/null 2>&1
# galaxyvdb's perspective camera (src/galaxy/render/camera.cpp): distance 2.5 x half the diagonal of
# the active bounds (union of all grids) from their centre, along (0, -sin i, cos i), fov 45 (vertical;
# vdb_render's -fov is horizontal, the same for a square image), up = the projection of +z.
read -r CX CY CZ PX PY PZ < <("$GVDB" info --json "$VDB" | python3 -c '
import json, math, sys
j = json.load(sys.stdin)
lo = [min(g["world_bounds"][0][k] for g in j["grids"] if "world_bounds" in g) for k in range(3)]
hi = [max(g["world_bounds"][1][k] for g in j["grids"] if "world_bounds" in g) for k in range(3)]
c = [0.5 * (a + b) for a, b in zip(lo, hi)]
d = 2.5 * 0.5 * math.dist(lo, hi)
i = math.radians(60.0)
p = [c[0], c[1] - d * math.sin(i), c[2] + d * math.cos(i)]
print(" ".join("%.6f" % v for v in c + p))')
VR_ARGS=(-name density -res 512x512 -step 1.0 -shadowstep 3.0 -camera persp -fov 45
         -translate "$PX,$PY,$PZ" -lookat "$CX,$CY,$CZ" -up 0,0,1 -cpus "$THREADS" -v)
GV_ARGS=(--camera perspective --inclination 60 --step 1 --threads "$THREADS" -q)
echo "vdb_render $VDB $WORK/vdb_render.exr ${VR_ARGS[*]}"
echo "galaxyvdb render $VDB -o $WORK/galaxyvdb.exr ${GV_ARGS[*]}"
now() { date +%s.%N; }
elapsed() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.4f", b - a }'; }
CSV=$OUT/vdb_render.csv
echo "tool,run,wall_s,render_s" >"$CSV"
for run in $(seq 1 "$RUNS"); do
    t0=$(now)
    "$VDB_RENDER" "$VDB" "$WORK/vdb_render.exr" "${VR_ARGS[@]}" >"$WORK/vdb_render.log" 2>&1
    t1=$(now)
    # -v prints "ray-tracing density..." then "...completed in T sec" for the ray-tracing alone.
    rt=$(awk '/ray-tracing/ { f = 1; next } f && /completed in/ { print $(NF - 1); exit }' "$WORK/vdb_render.log")
    echo "vdb_render,$run,$(elapsed "$t0" "$t1"),${rt:-}" >>"$CSV"
    t0=$(now)
    "$GVDB" render "$VDB" -o "$WORK/galaxyvdb.exr" "${GV_ARGS[@]}"
    t1=$(now)
    echo "galaxyvdb,$run,$(elapsed "$t0" "$t1")," >>"$CSV"
done
if command -v oiiotool >/dev/null; then
    echo "galaxyvdb's camera: $(oiiotool --info -v "$WORK/galaxyvdb.exr" | sed -n 's/.*galaxyvdb:camera: //p')"
fi
echo "vdb_render's camera: translate $PX,$PY,$PZ lookat $CX,$CY,$CZ up 0,0,1 fov 45"
# ---- 2b. what users wait for, against issue 20's targets ----
# The bundled M81 photograph: recon at standard quality (TARGET_RUNS runs, median wall), its galaxy.vdb (file size,
# the grids' memory as `info` reports it), and a 2048^2 domemaster frame inside the galaxy (fisheye 180 deg from
# 8 kpc above the centre, step 1 voxel; render's own time and the whole process, TARGET_RUNS runs, medians).
TRUNS=${TARGET_RUNS:-3}
echo "== M81: recon, galaxy.vdb, a 2048^2 domemaster frame ($TRUNS runs each) =="
TCSV=$OUT/targets.csv
echo "what,run,value" >"$TCSV"
M81=$SRC/tests/data/m81/m81-vasey.png
# BASELINE=<another galaxyvdb> (e.g. a build of the commit before a change): it runs the same recon and dome frame,
# alternating with this build, so the table has both side by side (a noisy machine moves both alike).
BASE=${BASELINE:-}
for run in $(seq 1 "$TRUNS"); do
    rm -rf "$WORK/m81"
    t0=$(now)
    "$GVDB" recon --visible "$M81" -o "$WORK/m81" --quality standard --threads "$THREADS" -q
    t1=$(now)
    echo "recon_s,$run,$(elapsed "$t0" "$t1")" >>"$TCSV"
    if [[ -n $BASE ]]; then
        rm -rf "$WORK/m81_base"
        t0=$(now)
        "$BASE" recon --visible "$M81" -o "$WORK/m81_base" --quality standard --threads "$THREADS" -q
        t1=$(now)
        echo "base_recon_s,$run,$(elapsed "$t0" "$t1")" >>"$TCSV"
    fi
done
"$GVDB" info --json "$WORK/m81/galaxy.vdb" | python3 -c '
import json, sys
j = json.load(sys.stdin)
print("file_bytes,1,%d" % j["file_size_bytes"])
print("memory_bytes,1,%d" % sum(g["memory_bytes"] for g in j["grids"]))' >>"$TCSV"
python3 -c 'import json, sys; d = json.load(open(sys.argv[1])); print("observed_psnr_g,1,%.3f" % d["fit"]["observed_psnr_db"][1]); print("face_on_psnr_g,1,%.3f" % d["fit"]["psnr_db"][1])' \
    "$WORK/m81/fit.json" >>"$TCSV" 2>/dev/null || true
for run in $(seq 1 "$TRUNS"); do
    t0=$(now)
    "$GVDB" render "$WORK/m81/galaxy.vdb" -o "$WORK/dome.exr" --camera fisheye --distance 8 --width 2048 --height 2048 \
        --step 1 --threads "$THREADS" 2>"$WORK/dome.log"
    t1=$(now)
    echo "dome_process_s,$run,$(elapsed "$t0" "$t1")" >>"$TCSV"
    echo "dome_render_s,$run,$(sed -n 's/.* samples\/s, \([0-9.e+-]*\) s$/\1/p' "$WORK/dome.log")" >>"$TCSV"
    if [[ -n $BASE ]]; then
        # The baseline renders its own recon's file (the file format of its day), from the same camera.
        t0=$(now)
        "$BASE" render "$WORK/m81_base/galaxy.vdb" -o "$WORK/dome_base.exr" --camera fisheye --distance 8 --width 2048 \
            --height 2048 --step 1 --threads "$THREADS" 2>"$WORK/dome_base.log"
        t1=$(now)
        echo "base_dome_process_s,$run,$(elapsed "$t0" "$t1")" >>"$TCSV"
        echo "base_dome_render_s,$run,$(sed -n 's/.* samples\/s, \([0-9.e+-]*\) s$/\1/p' "$WORK/dome_base.log")" >>"$TCSV"
    fi
done
if [[ -n $BASE ]]; then
    "$BASE" info --json "$WORK/m81_base/galaxy.vdb" | python3 -c '
import json, sys
j = json.load(sys.stdin)
print("base_file_bytes,1,%d" % j["file_size_bytes"])
print("base_memory_bytes,1,%d" % sum(g["memory_bytes"] for g in j["grids"]))' >>"$TCSV"
fi

# ---- 2c. the speed/accuracy knobs on that dome frame, at 512^2 and 2048^2 ----
# One run each (the medians above are the timing; these are the trade): step 0.25 / 0.5 / 1 / 2 voxels at t_min 1e-4,
# and t_min 1e-2 / 1e-6 at step 1, against step 0.25 with t_min 1e-6 (the converged reference).
KCSV=$OUT/knobs.csv
echo "size,step,t_min,render_s,exr" >"$KCSV"
for size in 512 2048; do
    for knob in "0.25 1e-6" "0.25 1e-4" "0.5 1e-4" "1 1e-4" "2 1e-4" "1 1e-2" "1 1e-6"; do
        read -r st tm <<<"$knob"
        exr=$WORK/knob_${size}_${st}_${tm}.exr
        "$GVDB" render "$WORK/m81/galaxy.vdb" -o "$exr" --camera fisheye --distance 8 --width "$size" --height "$size" \
            --step "$st" --tmin "$tm" --threads "$THREADS" 2>"$WORK/knob.log"
        echo "$size,$st,$tm,$(sed -n 's/.* samples\/s, \([0-9.e+-]*\) s$/\1/p' "$WORK/knob.log"),$exr" >>"$KCSV"
    done
done
# A 4K domemaster at the steps a show uses (no reference: step 0.25 would take about 45 s).
for st in 1 2; do
    "$GVDB" render "$WORK/m81/galaxy.vdb" -o "$WORK/knob_4096.exr" --camera fisheye --distance 8 --width 4096 --height 4096 \
        --step "$st" --threads "$THREADS" 2>"$WORK/knob.log"
    echo "4096,$st,1e-4,$(sed -n 's/.* samples\/s, \([0-9.e+-]*\) s$/\1/p' "$WORK/knob.log")," >>"$KCSV"
done
# Relative RMS error against the reference, with OpenImageIO's Python module (Debian: python3-openimageio).
/usr/bin/python3 - "$KCSV" <<'PYK' || echo "bench.sh: no python3-openimageio: knob errors left out" >&2
import csv, sys
import numpy as np
import OpenImageIO as oiio
rows = list(csv.DictReader(open(sys.argv[1])))
def img(p):
    return np.asarray(oiio.ImageBuf(p).get_pixels(oiio.FLOAT), dtype=np.float64)
for size in {r["size"] for r in rows}:
    refs = [r["exr"] for r in rows if r["size"] == size and r["step"] == "0.25" and r["t_min"] == "1e-6"]
    ref = img(refs[0]) if refs else None
    for r in rows:
        if r["size"] == size:
            r["rel_err"] = "" if ref is None else "%.3g" % (np.sqrt(((img(r["exr"]) - ref) ** 2).sum() / (ref ** 2).sum()))
with open(sys.argv[1], "w", newline="") as f:
    w = csv.DictWriter(f, fieldnames=["size", "step", "t_min", "render_s", "rel_err"], extrasaction="ignore")
    w.writeheader()
    w.writerows(rows)
PYK

BUSY1=$(busy_ticks); CHILD1=$(child_ticks); WALL1=$(date +%s.%N)
FOREIGN=$(awk -v b="$((BUSY1 - BUSY0))" -v c="$((CHILD1 - CHILD0))" -v w0="$WALL0" -v w1="$WALL1" \
    -v hz="$(getconf CLK_TCK)" 'BEGIN { f = (b - c) / hz / (w1 - w0); printf "%.2f", f < 0 ? 0 : f }')
echo "bench.sh: other processes kept $FOREIGN cores busy on average during the run"

# ---- 3. tables ----
VR_VERSION=$("$VDB_RENDER" -version 2>/dev/null | sed -n 's/OpenVDB library version: //p')
python3 - "$OUT" "$COMMIT" "$CPU" "$(nproc)" "$RUNS" "$THREADS" "$FOREIGN" "${VR_VERSION:-?}" <<'PY'
import csv, json, statistics, sys

out, commit, cpu, ncores, runs, threads, foreign, vr_version = sys.argv[1:]
with open(f"{out}/results.json") as f:
    res = json.load(f)
ctx = res["context"]
med = {}
for b in res["benchmarks"]:
    if b.get("run_type") == "aggregate" and b.get("aggregate_name") == "median":
        med[b["run_name"].removesuffix("/real_time")] = b

# results.csv: one row per median, all counters.
keys = sorted({k for b in med.values() for k in b} - {"name", "run_name", "run_type", "aggregate_name",
               "aggregate_unit", "family_index", "per_family_instance_index", "repetitions", "threads",
               "repetition_index", "time_unit", "iterations"})
with open(f"{out}/results.csv", "w", newline="") as f:
    w = csv.writer(f)
    w.writerow(["benchmark", "statistic", "time_unit"] + keys)
    for name, b in med.items():
        w.writerow([name, "median", b["time_unit"]] + [b.get(k, "") for k in keys])

def ms(b):
    scale = {"ns": 1e-6, "us": 1e-3, "ms": 1.0, "s": 1e3}[b["time_unit"]]
    return b["real_time"] * scale

def sci(v):
    return "%.2e" % v

L = []
L.append("# galaxyvdb benchmarks\n")
L.append(f"Commit {commit}; {ctx.get('date', '')}; {ncores} x {cpu} ({ctx.get('mhz_per_cpu', '?')} MHz); "
         f"other processes kept {foreign} cores busy on average during the run (0 = undisturbed). "
         f"Synthetic galaxy `synthesizeGalaxy` resolution 256 (256x256x64 voxels; "
         f"{ctx.get('density_active_voxels', '?')} active density voxels, "
         f"{ctx.get('illumination_active_voxels', '?')} active illumination voxels). "
         "Google Benchmark 1.7.1 (Debian's libbenchmark, which reports itself as a "
         f"{ctx.get('library_build_type', '?')} build: that concerns the harness, not the timed code); "
         "3 repetitions, medians of wall-clock time.\n")

L.append("## Ray-marcher throughput (512x512, step 1 voxel, t_min 1e-4, empty-space skipping)\n")
L.append("| view | threads | frame time (ms) | samples/s | samples/ray | speed-up |")
L.append("|---|---:|---:|---:|---:|---:|")
for view, label in [("ortho_faceon", "ortho, face-on"), ("perspective_i60", "perspective, inclination 60")]:
    t1 = med.get(f"BM_Render/{view}/threads:1")
    for n in (1, 2):
        b = med.get(f"BM_Render/{view}/threads:{n}")
        if not b:
            continue
        sp = f"{ms(t1) / ms(b):.2f}x" if t1 else "-"
        L.append(f"| {label} | {n} | {ms(b):.1f} | {b['samples/s'] / 1e6:.2f} M | {b['samples/ray']:.1f} | {sp} |")
L.append("")

L.append("## Accuracy knobs (256x256 ortho, all cores)\n")
L.append("rel_err: relative RMS error over all pixels and channels, sqrt(sum (I - R)^2 / sum R^2), against "
         "the finest setting R of the same view (step 0.25, t_min 1e-6, float storage). half: the volume "
         "written with `writeVolume(..., {.half = true})` and read back. Inclination 60 is the full table; "
         "the edge-on (90) rows show t_min where rays cross the most dust"
         + (" (at 60 no ray's transmittance falls below 1e-2 on this galaxy, so t_min changes nothing there)"
            if all(b["early/ray"] == 0 for n, b in med.items() if n.startswith("BM_Knob/i60/")) else "")
         + ".\n")
L.append("| inclination | step (voxels) | t_min | storage | time (ms) | rel_err | rays stopped by t_min |")
L.append("|---:|---:|---:|---|---:|---:|---:|")
knobs = [b for n, b in med.items() if n.startswith("BM_Knob/")]
knobs.sort(key=lambda b: (b["inclination"], b["half"], b["step"], -b["t_min"]))
for b in knobs:
    L.append(f"| {b['inclination']:g} | {b['step']:g} | {b['t_min']:.0e} | {'half' if b['half'] else 'float'} | "
             f"{ms(b):.1f} | {'0 (reference)' if b['rel_err'] == 0 else sci(b['rel_err'])} | "
             f"{100 * b['early/ray']:.2f}% |")
L.append("")

L.append("## P table (101 entries, albedo 0.6, tau_max 10, all cores)\n")
L.append("rms error against a 1e6-photon reference table (26 entries, independent seed) at the 26 shared tau "
         "values; expected: RMS of the binomial standard errors of those entries.\n")
L.append("| photons per entry | time (ms) | rms error | expected (MC sigma) |")
L.append("|---:|---:|---:|---:|")
tables = sorted((b for n, b in med.items() if n.startswith("BM_PTable/")), key=lambda b: b["photons"])
for b in tables:
    L.append(f"| {int(b['photons']):,} | {ms(b):.1f} | {sci(b['rms_err'])} | {sci(b['mc_sigma'])} |")
L.append("")

rows = list(csv.DictReader(open(f"{out}/vdb_render.csv")))
wall = {t: [float(r["wall_s"]) for r in rows if r["tool"] == t] for t in ("vdb_render", "galaxyvdb")}
vr_rt = [float(r["render_s"]) for r in rows if r["tool"] == "vdb_render" and r["render_s"]]
gv_rt = med.get(f"BM_Render/perspective_i60/threads:{threads}")
mw = {t: statistics.median(v) for t, v in wall.items()}
L.append(f"## Side by side with OpenVDB's vdb_render (perspective, inclination 60, 512x512, step 1 voxel, "
         f"{threads} threads; {runs} runs each, alternating)\n")
L.append(f"| | vdb_render (OpenVDB {vr_version}) | galaxyvdb render | ratio vdb_render / galaxyvdb (> 1: galaxyvdb faster) |")
L.append("|---|---:|---:|---:|")
L.append(f"| whole process, median (s) | {mw['vdb_render']:.3f} | {mw['galaxyvdb']:.3f} | "
         f"{mw['vdb_render'] / mw['galaxyvdb']:.2f} |")
if vr_rt and gv_rt:
    a, g = statistics.median(vr_rt), ms(gv_rt) / 1e3
    L.append(f"| ray-marching only, median (s) | {a:.3f} | {g:.3f} | {a / g:.2f} |")
L.append("")
L.append("Whole process = start to exit (`date +%s.%N`): reading the VDB, rendering, writing the EXR. "
         "vdb_render reads only the `density` grid; galaxyvdb reads and validates `density` and "
         "`illumination`. Ray-marching only: vdb_render's own `-v` timing; for galaxyvdb the "
         f"`BM_Render/perspective_i60/threads:{threads}` median above (the same settings in-process). "
         "The renderers do different work per sample: vdb_render (`tools::VolumeRender`, its lighting "
         "model) shades single scattering from one directional light, so at every primary sample with "
         "density >= its -cutoff 0.005 it also marches a shadow ray towards the light (shadow step 3 "
         "voxels), and it stops a ray when |T|^2 < 0.005 (T: RGB transmittance); galaxyvdb samples "
         "kappa_V and L_ill per step and integrates the 3-channel emission-absorption model of MODEL.md, "
         "with no shadow rays, stopping when max_c T_c < 1e-4. The images are not comparable, only the "
         "cost of one frame at the same camera, resolution and primary step.\n")

# Issue 20's targets, from this run, and the numbers the issue was filed with:
# galaxy.vdb 14.1 MB and 46 MB of grids in memory, recon 7.5 s, a 2048^2 dome frame about 9 s.
t = {}
for r in csv.DictReader(open(f"{out}/targets.csv")):
    t.setdefault(r["what"], []).append(float(r["value"]) if r["value"] else float("nan"))
def m(k):
    v = [x for x in t.get(k, []) if x == x]
    return statistics.median(v) if v else float("nan")
ratio = mw["galaxyvdb"] / mw["vdb_render"]
mem0 = 46e6
rows_t = [
    ("`galaxyvdb render` / `vdb_render`, whole process (above)", f"{ratio:.2f}x", "<= 0.4x", ratio <= 0.4),
    (f"M81 domemaster 2048^2, step 1, {threads} threads: render (whole process)",
     f"{m('dome_render_s'):.2f} s ({m('dome_process_s'):.2f} s)", "<= 3 s", m("dome_render_s") <= 3.0),
    (f"recon M81 standard, wall, {threads} threads", f"{m('recon_s'):.2f} s", "<= 4.5 s", m("recon_s") <= 4.5),
    ("M81 galaxy.vdb", f"{m('file_bytes') / 1e6:.2f} MB", "<= 7 MB", m("file_bytes") <= 7e6),
    ("M81 grids in memory (`info`)", f"{m('memory_bytes') / 1e6:.1f} MB ({100 * m('memory_bytes') / mem0:.0f}% of 46 MB)",
     "<= 60%", m("memory_bytes") <= 0.6 * mem0),
]
L.append(f"## Issue 20's targets, this run (median of {len(t.get('recon_s', []))} runs each; M81 observed PSNR G "
         f"{m('observed_psnr_g'):.2f} dB, face-on {m('face_on_psnr_g'):.2f} dB)\n")
has_base = "base_recon_s" in t
def before(i):
    k = [None, "base_dome_render_s", "base_recon_s", "base_file_bytes", "base_memory_bytes"][i]
    if not has_base or k is None:
        return "-"
    v, now_v = m(k), m(k.removeprefix("base_"))
    unit = (lambda x: f"{x / 1e6:.2f} MB") if "bytes" in k else (lambda x: f"{x:.2f} s")
    return f"{unit(v)} ({now_v / v:.2f}x)"
L.append("| what | measured | before (" + ("BASELINE, ratio now/before" if has_base else "no BASELINE given") + ") | target | met |")
L.append("|---|---:|---:|---:|---|")
for i, (what, val, target, met) in enumerate(rows_t):
    L.append(f"| {what} | {val} | {before(i)} | {target} | {'yes' if met else 'no'} |")
L.append("")

kn = list(csv.DictReader(open(f"{out}/knobs.csv")))
if kn and "rel_err" in kn[0]:
    L.append(f"## The knobs on that dome frame (M81, fisheye 180 deg from 8 kpc, {threads} threads, one run each)\n")
    L.append("rel_err: relative RMS error against step 0.25 voxels, t_min 1e-6 at the same size.\n")
    L.append("| size | step (voxels) | t_min | render (s) | rel_err |")
    L.append("|---:|---:|---:|---:|---:|")
    for r in sorted(kn, key=lambda r: (int(r["size"]), float(r["step"]), -float(r["t_min"]))):
        e = float(r["rel_err"]) if r["rel_err"] else None
        L.append(f"| {r['size']}^2 | {r['step']} | {r['t_min']} | {float(r['render_s']):.2f} | "
                 f"{'-' if e is None else '0 (reference)' if e == 0 else sci(e)} |")
    L.append("")

text = "\n".join(L)
open(f"{out}/tables.md", "w").write(text)
print(text)
PY
echo "bench.sh: wrote $OUT/results.json, results.csv, vdb_render.csv, tables.md"
