#!/usr/bin/env bash
# Cycles (Blender, CPU) against galaxyvdb's CPU reference, per frame: pipeline/bench_blender.sh <build-dir>
#
# The synthetic galaxy at resolution 128 (128x128x32 voxels, emission baked), one perspective frame at
# inclination 60 (45 degree fov), at 256x256 and 1024x1024: `galaxyvdb render` (step 1, all cores)
# and `galaxyvdb blender render` with the match material (bounces 0) and the physical one (8
# bounces) at several sample counts. Cycles' time is the render Blender reports for the frame
# (Blender's start-up and the volume load excluded, printed separately); galaxyvdb's is its render
# time. The image difference is against galaxyvdb render at 4x the size box-averaged to the frame
# (Cycles averages each pixel over its area). Each setting runs BENCH_RUNS times (default 3), medians.
# Prints a markdown table (also <build-dir>/bench/blender.md). Takes about 15 minutes on 2 cores.
set -euo pipefail

if [[ $# -ne 1 ]]; then
    echo "usage: $0 <build-dir>" >&2
    exit 2
fi
BUILD=$(cd "$1" && pwd)
GVDB=$BUILD/src/galaxyvdb
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
[[ -x $GVDB ]] || { echo "bench_blender.sh: $GVDB: not built" >&2; exit 1; }
command -v blender >/dev/null || [[ -n ${GALAXYVDB_BLENDER:-} ]] || { echo "bench_blender.sh: Blender not installed" >&2; exit 1; }
RUNS=${BENCH_RUNS:-3}
SIZES=${SIZES:-"256 1024"}
OUT=$BUILD/bench
WORK=$OUT/blender_work
rm -rf "$WORK"
mkdir -p "$WORK"
cd "$WORK"
"$GVDB" synth -o g.vdb --resolution 128 --bake-emission >/dev/null 2>&1
CAM=(--camera perspective --inclination 60)
median() { sort -g | awk '{a[NR]=$1} END {print (NR % 2) ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2}'; }
cpu_time() { "$GVDB" render g.vdb -o "$1" "${CAM[@]}" --width "$2" --height "$2" 2>&1 | sed -n 's/.*samples\/s, \([0-9.]*\) s$/\1/p'; }
cycles() { # size material samples -> "render_s total_s" of one run
    rm -rf c
    local t0 t1
    t0=$(date +%s.%N)
    "$GVDB" blender render g.vdb -o c "${CAM[@]}" --width "$1" --height "$1" --material "$2" --samples "$3" 2>c.err >/dev/null
    t1=$(date +%s.%N)
    echo "$(sed -n 's/.*done (1\/1) in \([0-9.]*\) s/\1/p' c.err) $(echo "$t1 - $t0" | bc -l)"
}
LOAD0=$(cut -d' ' -f1 /proc/loadavg)
{
echo "| frame | renderer | samples | render s (median) | whole command s | / galaxyvdb render | relative RMS vs reference | brightness vs reference (G) |"
echo "|---|---|---|---|---|---|---|---|"
for size in $SIZES; do
    "$GVDB" render g.vdb -o ref.exr "${CAM[@]}" --width $((4 * size)) --height $((4 * size)) -q
    cpu=$(for r in $(seq "$RUNS"); do cpu_time cpu.exr "$size"; done | median)
    cpu_diff=$(/usr/bin/python3 "$ROOT/tests/blender/images.py" relrms ref.exr cpu.exr 1 | sed -n 's/relative RMS \([0-9.]*\).*G \([0-9.]*\).*/\1 \2/p')
    echo "| ${size}² | galaxyvdb render (CPU, step 1) | 1 ray | $cpu | | 1 | ${cpu_diff% *} | ${cpu_diff#* } |"
    for spec in "match 4" "match 16" "match 64" "physical 16" "physical 64"; do
        set -- $spec
        [[ $size -ge 1024 && $2 -gt 16 ]] && continue # minutes a frame: the two lower counts tell the trend
        runs=$( [[ $size -ge 1024 ]] && echo 1 || echo "$RUNS")
        : >times.txt
        for r in $(seq "$runs"); do cycles "$size" "$1" "$2" >>times.txt; done
        rs=$(cut -d' ' -f1 times.txt | median)
        ws=$(cut -d' ' -f2 times.txt | median)
        d=$(/usr/bin/python3 "$ROOT/tests/blender/images.py" relrms ref.exr c/frame_00001.exr 100 | sed -n 's/relative RMS \([0-9.]*\).*G \([0-9.]*\).*/\1 \2/p')
        printf '| %s² | Cycles %s | %s | %.2f | %.1f | %.1fx | %s | %s |\n' "$size" "$1" "$2" "$rs" "$ws" "$(echo "$rs / $cpu" | bc -l)" "${d% *}" "${d#* }"
    done
done
echo
echo "(load average $LOAD0 at the start, $(cut -d' ' -f1 /proc/loadavg) at the end; $(nproc) cores; $(blender --version 2>/dev/null | head -1))"
} | tee "$OUT/blender.md"
