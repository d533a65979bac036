#!/usr/bin/env bash
# Reconstruction benchmarks: pipeline/bench_recon.sh <build-dir>
#  1. the bundled M81 photograph at each quality on 2 threads (standard: 3 runs, median; draft and
#     final: 1 run each): wall time, PSNR per channel, sweeps, column marches, active voxels, file size;
#  2. the paper-faithful dense Powell against the separable fit on the same coarse maps (16^2 and 24^2),
#     run one after the other: wall time of the fit, column marches (pixels rendered), objective, PSNR.
# Prints markdown tables (also written to <build-dir>/bench/recon_tables.md). Timings are only
# meaningful on an otherwise idle machine; the CPU time used by other processes is printed.
set -euo pipefail
[[ $# -eq 1 ]] || { echo "usage: $0 <build-dir>" >&2; exit 2; }
BUILD=$(cd "$1" && pwd)
SRC=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
GVDB=$BUILD/src/galaxyvdb
IMG=$SRC/tests/data/m81/m81-vasey.png
OUT=$BUILD/bench/recon
[[ -x $GVDB ]] || { echo "bench_recon.sh: $GVDB: not built" >&2; exit 1; }
rm -rf "$OUT"; mkdir -p "$OUT"
busy() { awk '/^cpu / { print $2 + $3 + $4 + $7 + $8 + $9 }' /proc/stat; }
mine() { awk '{ sub(/^.*\) /, ""); print $14 + $15 }' "/proc/$$/stat"; }
B0=$(busy); C0=$(mine); W0=$(date +%s.%N)
run() { # name, extra args...
    local name=$1; shift
    "$GVDB" recon --visible "$IMG" -o "$OUT/$name" --threads 2 -q "$@"
    cp "$OUT/$name/fit.json" "$OUT/$name.json"
}
for k in 1 2 3; do run "standard_$k" --quality standard; done
run draft --quality draft
run final --quality final
for n in 16 24; do
    run "separable_$n" --quality standard --map-res "$n"
    run "dense_$n" --quality standard --map-res "$n" --dense
done
B1=$(busy); C1=$(mine); W1=$(date +%s.%N)
FOREIGN=$(awk -v b="$((B1 - B0))" -v c="$((C1 - C0))" -v w0="$W0" -v w1="$W1" -v hz="$(getconf CLK_TCK)" \
    'BEGIN { f = (b - c) / hz / (w1 - w0); printf "%.2f", f < 0 ? 0 : f }')
COMMIT=$(git -C "$SRC" rev-parse --short HEAD 2>/dev/null || echo unknown)
python3 - "$OUT" "$COMMIT" "$FOREIGN" "$(nproc)" "$(grep -m1 'model name' /proc/cpuinfo | sed 's/.*: //')" <<'PY' | tee "$OUT/../recon_tables.md"
import json, statistics, sys
out, commit, foreign, ncores, cpu = sys.argv[1:]
J = lambda n: json.load(open(f"{out}/{n}.json"))
print(f"Commit {commit}; {ncores} x {cpu}; 2 threads; other processes kept {foreign} cores busy on average.\n")
print("| M81 (512x512 photograph) | map | levels | wall time (s) | fit (s) | PSNR R / G / B (dB) | sweeps | column marches | active voxels (density / illumination) | galaxy.vdb (MB) |")
print("|---|---:|---:|---:|---:|---|---:|---:|---:|---:|")
def row(label, js):
    j = js[len(js) // 2]
    walls = sorted(x["wall_seconds"]["total"] for x in js)
    fits = sorted(x["wall_seconds"]["fit"] for x in js)
    w = statistics.median(walls); f = statistics.median(fits)
    wtxt = f"{w:.1f}" + (f" (median of {len(js)}: " + ", ".join(f"{v:.1f}" for v in walls) + ")" if len(js) > 1 else "")
    p = j["fit"]["psnr_db"]; a = j["active_voxels"]
    print(f"| {label} | {j['fit']['map_res']}² | {j['fit']['levels']} | {wtxt} | {f:.2f} | {p[0]:.2f} / {p[1]:.2f} / {p[2]:.2f} | "
          f"{j['fit']['iterations']} | {j['fit']['column_marches']:,} | {a['density']:,} / {a['illumination']:,} | {j['vdb_file_bytes'] / 1e6:.1f} |")
row("draft", [J("draft")])
std = [J(f"standard_{k}") for k in (1, 2, 3)]
std.sort(key=lambda x: x["wall_seconds"]["total"])
row("standard", std)
row("final", [J("final")])
print()
print("| map | mode | fit time (s) | column marches (pixels rendered) | objective evaluations | final objective | PSNR G (dB) | time ratio dense / separable |")
print("|---:|---|---:|---:|---:|---:|---:|---:|")
for n in (16, 24):
    s, d = J(f"separable_{n}"), J(f"dense_{n}")
    for lab, j in (("separable", s), ("dense (paper)", d)):
        ratio = d["wall_seconds"]["fit"] / s["wall_seconds"]["fit"]
        print(f"| {n}² | {lab} | {j['wall_seconds']['fit']:.2f} | {j['fit']['column_marches']:,} | {j['fit']['objective_evaluations']:,} | "
              f"{j['fit']['objective']:.5g} | {j['fit']['psnr_db'][1]:.2f} | {'%.1f' % ratio if lab != 'separable' else ''} |")
PY
