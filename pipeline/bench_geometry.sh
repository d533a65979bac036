#!/usr/bin/env bash
# `galaxyvdb geometry`'s time: pipeline/bench_geometry.sh <build-dir> [OTHER_GALAXYVDB LABEL]
# On the 18 real photographs (tests/data/real) and the bundled M81, 5 runs each, and with a second binary (a copy of
# another commit's build/src/galaxyvdb, which links the library statically) run interleaved with this one: per
# photograph the median of the command's own "seconds" (reading the picture and the geometry stage) and of the whole
# process's wall time (its start and OpenImageIO's module included), their ratios, and whether the two binaries print
# the same `--json` (less "seconds"); then the whole set as a catalogue, by one process against one process each.
# Prints a markdown table (also written to <build-dir>/bench/geometry_table.md).
# Timings are only meaningful on an otherwise idle machine; the CPU time used by other processes is printed.
set -euo pipefail
[[ $# -eq 1 || $# -eq 3 ]] || { echo "usage: $0 <build-dir> [OTHER_GALAXYVDB LABEL]" >&2; exit 2; }
BUILD=$(cd "$1" && pwd)
SRC=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
GVDB=$BUILD/src/galaxyvdb
OTHER=${2:-}
LABEL=${3:-}
[[ -x $GVDB ]] || { echo "bench_geometry.sh: $GVDB: not built" >&2; exit 1; }
[[ -z $OTHER || -x $OTHER ]] || { echo "bench_geometry.sh: $OTHER: not an executable" >&2; exit 1; }
mkdir -p "$BUILD/bench"
source "$SRC/pipeline/common.sh"
export GALAXYVDB_OIIO_MODULE=${GALAXYVDB_OIIO_MODULE:-$BUILD/lib/galaxyvdb/libgalaxyvdb_oiio.so}
export OCIO=${OCIO:-$SRC/pipeline/ocio/config.ocio}
galaxyvdb_busy_start
COMMIT=$(git -C "$SRC" rev-parse --short HEAD 2>/dev/null || echo unknown)
python3 - "$SRC" "$GVDB" "$OTHER" "$LABEL" "$COMMIT" "$(nproc)" "$(grep -m1 'model name' /proc/cpuinfo | sed 's/.*: //')" \
    <<'PY' > "$BUILD/bench/geometry_rows.md"
import json, statistics, subprocess, sys, time
src, gvdb, other, label, commit, ncores, cpu = sys.argv[1:]
files = sorted(f"tests/data/real/{g['file']}" for g in json.load(open(f"{src}/tests/data/real/galaxies.json")))
files.append("tests/data/m81/m81-vasey.png")
bins = [gvdb] + ([other] if other else [])
def run(b, f):
    t0 = time.perf_counter()
    out = subprocess.run([b, "geometry", f"{src}/{f}", "--json"], capture_output=True, text=True, check=True).stdout
    wall = time.perf_counter() - t0
    j = json.loads(out)
    return j.pop("seconds"), wall, j
print(f"Commit {commit}; {ncores} x {cpu}; 5 runs per photograph" + (f", interleaved with {label}" if other else "") + "; medians.\n")
head = "| photograph | pixels | seconds (in the command) | process wall (s) |"
rule = "|---|---:|---:|---:|"
if other:
    head += f" {label}: seconds | {label}: process wall (s) | ratio ({label} / now) | same output |"
    rule += "---:|---:|---:|---|"
print(head); print(rule)
ratios = []
for f in files:
    res = {b: [] for b in bins}
    for _ in range(5):
        for b in bins: res[b].append(run(b, f))
    js = res[gvdb][0][2]
    with open(f"{src}/{f}", "rb") as png: # the PNG header's IHDR: width and height, big-endian
        ihdr = png.read(24)[16:24]
    px = f"{int.from_bytes(ihdr[:4], 'big')}x{int.from_bytes(ihdr[4:], 'big')}"
    med = {b: (statistics.median(r[0] for r in res[b]), statistics.median(r[1] for r in res[b])) for b in bins}
    row = f"| {f.split('/')[-1]} | {px} | {med[gvdb][0]:.2f} | {med[gvdb][1]:.2f} |"
    if other:
        same = all(r[2] == res[other][0][2] for r in res[gvdb] + res[other])
        ratio = med[other][0] / med[gvdb][0]
        ratios.append(ratio)
        row += f" {med[other][0]:.2f} | {med[other][1]:.2f} | {ratio:.2f} | {'yes' if same else 'NO'} |"
    print(row)
if ratios:
    print(f"\nMedian ratio of the command's seconds, {label} / now: {statistics.median(ratios):.2f}.")
# A catalogue: all of them by one process (`geometry IMG...`) against one process each, interleaved, 3 runs.
paths = [f"{src}/{f}" for f in files]
alone, together, same = [], [], True
for _ in range(3):
    t0 = time.perf_counter()
    singles = [run(gvdb, f)[2] for f in files]
    alone.append(time.perf_counter() - t0)
    t0 = time.perf_counter()
    arr = json.loads(subprocess.run([gvdb, "geometry", "--json", "-q"] + paths, capture_output=True, text=True, check=True).stdout)
    together.append(time.perf_counter() - t0)
    same = same and [{k: v for k, v in j.items() if k != "seconds"} for j in arr] == singles
a, t = statistics.median(alone), statistics.median(together)
print(f"\nA catalogue of the {len(files)}: one process each {a:.2f} s, one process for all {t:.2f} s (medians of 3, "
      f"interleaved): {a / t:.2f} times faster; the same output: {'yes' if same else 'NO'}.")
PY
FOREIGN=$(galaxyvdb_foreign_cores)
{ cat "$BUILD/bench/geometry_rows.md"; echo; echo "Other processes kept $FOREIGN cores busy on average during the run."; } | tee "$BUILD/bench/geometry_table.md"
