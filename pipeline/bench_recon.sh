#!/usr/bin/env bash
# Reconstruction benchmarks: pipeline/bench_recon.sh <build-dir>
#  1. the bundled M81 photograph at each quality on 2 threads (standard: 3 runs, median; draft and
#     final: 1 run each): wall time, PSNR per channel, sweeps, column marches, active voxels, file size;
#  2. map resolutions 64, 128, 256, 512 at the standard preset: time against PSNR (table and an SVG plot,
#     pipeline/gallery/recon_tradeoff.svg);
#  3. the paper-faithful dense Powell against the separable fit on the same coarse maps (16^2 and 32^2),
#     run one after the other: wall time of the fit, column marches (pixels rendered), final SSD, PSNR.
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
source "$SRC/pipeline/common.sh"
galaxyvdb_busy_start
run() { # name, extra args...
    local name=$1; shift
    "$GVDB" recon --visible "$IMG" -o "$OUT/$name" --threads 2 -q "$@"
    cp "$OUT/$name/fit.json" "$OUT/$name.json"
}
for k in 1 2 3; do run "standard_$k" --quality standard; done
run draft --quality draft
run final --quality final
for n in 64 128 256 512; do run "res_$n" --quality standard --map-res "$n"; done
for n in 16 32; do
    run "separable_$n" --quality standard --map-res "$n"
    run "dense_$n" --quality standard --map-res "$n" --dense
done
FOREIGN=$(galaxyvdb_foreign_cores)
COMMIT=$(git -C "$SRC" rev-parse --short HEAD 2>/dev/null || echo unknown)
python3 - "$OUT" "$COMMIT" "$FOREIGN" "$(nproc)" "$(grep -m1 'model name' /proc/cpuinfo | sed 's/.*: //')" "$SRC/pipeline/gallery/recon_tradeoff.svg" <<'PY' | tee "$OUT/../recon_tables.md"
import json, math, statistics, sys
out, commit, foreign, ncores, cpu, svg = sys.argv[1:]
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
print("| map (standard preset) | levels | wall time (s) | fit (s) | PSNR R / G / B (dB) | column marches | galaxy.vdb (MB) |")
print("|---:|---:|---:|---:|---|---:|---:|")
pts = []
for n in (64, 128, 256, 512):
    j = J(f"res_{n}"); p = j["fit"]["psnr_db"]
    pts.append((n, j["wall_seconds"]["total"], sum(p) / 3))
    print(f"| {n}² | {j['fit']['levels']} | {j['wall_seconds']['total']:.1f} | {j['wall_seconds']['fit']:.2f} | {p[0]:.2f} / {p[1]:.2f} / {p[2]:.2f} | "
          f"{j['fit']['column_marches']:,} | {j['vdb_file_bytes'] / 1e6:.1f} |")
print()
print("| map | mode | fit time (s) | column marches (pixels rendered) | objective evaluations | final SSD (sum of channels) | SSD vs dense | PSNR G (dB) | fit time dense / separable |")
print("|---:|---|---:|---:|---:|---:|---:|---:|---:|")
for n in (16, 32):
    s, d = J(f"separable_{n}"), J(f"dense_{n}")
    sd = sum(d["fit"]["ssd"])
    for lab, j in (("separable", s), ("dense (paper)", d)):
        ratio = d["wall_seconds"]["fit"] / s["wall_seconds"]["fit"]
        ssd = sum(j["fit"]["ssd"])
        print(f"| {n}² | {lab} | {j['wall_seconds']['fit']:.3f} | {j['fit']['column_marches']:,} | {j['fit']['objective_evaluations']:,} | "
              f"{ssd:.5g} | {100 * (ssd / sd - 1):+.2f}% | {j['fit']['psnr_db'][1]:.2f} | {'%.0fx' % ratio if lab != 'separable' else ''} |")
# The trade-off plot: wall time (log) against mean PSNR, one point per map resolution.
W, H, ml, mr, mt, mb = 520, 300, 60, 20, 20, 45
tmin, tmax = min(p[1] for p in pts) / 1.5, max(p[1] for p in pts) * 1.5
pmin, pmax = math.floor(min(p[2] for p in pts)) - 1, math.ceil(max(p[2] for p in pts)) + 1
X = lambda t: ml + (W - ml - mr) * (math.log10(t) - math.log10(tmin)) / (math.log10(tmax) - math.log10(tmin))
Y = lambda p: mt + (H - mt - mb) * (pmax - p) / (pmax - pmin)
o = [f"<svg xmlns='http://www.w3.org/2000/svg' width='{W}' height='{H}' font-family='sans-serif' font-size='12'>",
     "<rect width='100%' height='100%' fill='white'/>",
     f"<rect x='{ml}' y='{mt}' width='{W - ml - mr}' height='{H - mt - mb}' fill='none' stroke='#888'/>"]
for p in range(int(pmin), int(pmax) + 1):
    o.append(f"<text x='{ml - 6}' y='{Y(p) + 4:.1f}' text-anchor='end'>{p}</text><line x1='{ml}' x2='{W - mr}' y1='{Y(p):.1f}' y2='{Y(p):.1f}' stroke='#eee'/>")
for t in (1, 2, 5, 10, 20, 50, 100, 200):
    if tmin <= t <= tmax:
        o.append(f"<text x='{X(t):.1f}' y='{H - mb + 16}' text-anchor='middle'>{t}</text>")
o.append(f"<text x='{(ml + W - mr) / 2}' y='{H - 8}' text-anchor='middle'>wall time, 2 threads (s, log scale)</text>")
o.append(f"<text x='14' y='{(mt + H - mb) / 2}' transform='rotate(-90 14 {(mt + H - mb) / 2})' text-anchor='middle'>mean PSNR (dB)</text>")
o.append("<polyline fill='none' stroke='#1f77b4' stroke-width='2' points='" + " ".join(f"{X(t):.1f},{Y(p):.1f}" for _, t, p in pts) + "'/>")
for n, t, p in pts:
    o.append(f"<circle cx='{X(t):.1f}' cy='{Y(p):.1f}' r='4' fill='#1f77b4'/><text x='{X(t) + 7:.1f}' y='{Y(p) - 7:.1f}'>{n}²</text>")
o.append("</svg>")
open(svg, "w").write("\n".join(o) + "\n")
print(f"\n(plot: pipeline/gallery/recon_tradeoff.svg)")
PY
