#!/usr/bin/env bash
# The reconstruction in 3D, per quality preset: face-on PSNR, observed-view PSNR, thickness (light-weighted
# z_rms / r_rms of the star light) and wall time, for the bundled M81 photograph and a synthetic galaxy (seed 1,
# 128^3, rendered at 50 degrees), optionally side by side with another build's galaxyvdb (the "before").
# Usage: bash pipeline/bench_recon3d.sh <build-dir> [<other galaxyvdb binary> <its label>]
# Runs alternate between the two binaries; standard is run 3 times (median), draft and final once. 2 threads.
# Prints a markdown table (also written to <build-dir>/bench/recon3d_table.md).
set -euo pipefail
[[ $# -eq 1 || $# -eq 3 ]] || { echo "usage: $0 <build-dir> [<other galaxyvdb> <label>]" >&2; exit 2; }
BUILD=$(cd "$1" && pwd)
SRC=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
NEW=$BUILD/src/galaxyvdb
OLD=${2:-}
OLD_LABEL=${3:-}
OUT=$BUILD/bench/recon3d
[[ -x $NEW ]] || { echo "bench_recon3d.sh: $NEW: not built" >&2; exit 1; }
rm -rf "$OUT"; mkdir -p "$OUT"
"$NEW" synth -o "$OUT/synth.vdb" --seed 1 --resolution 128 >/dev/null
"$NEW" render "$OUT/synth.vdb" -o "$OUT/synth_50.exr" --inclination 50 --roll -30 --width 256 --height 256 -q
declare -A IMG=([m81]="$SRC/tests/data/m81/m81-vasey.png" [synthetic]="$OUT/synth_50.exr")
run() { # binary tag input preset k
    local bin=$1 tag=$2 input=$3 q=$4 k=$5
    "$bin" recon --visible "${IMG[$input]}" -o "$OUT/${tag}_${input}_${q}_$k" --quality "$q" --threads 2 -q
    cp "$OUT/${tag}_${input}_${q}_$k/fit.json" "$OUT/${tag}_${input}_${q}_$k.json"
    rm -rf "$OUT/${tag}_${input}_${q}_$k"
}
for input in m81 synthetic; do
    for q in draft standard final; do
        n=1; [[ $q == standard ]] && n=3
        for ((k = 1; k <= n; ++k)); do
            run "$NEW" new "$input" "$q" "$k"
            [[ -n $OLD ]] && run "$OLD" old "$input" "$q" "$k"
        done
    done
done
COMMIT=$(git -C "$SRC" rev-parse --short HEAD 2>/dev/null || echo unknown)
python3 - "$OUT" "$COMMIT" "$OLD_LABEL" "$(nproc)" "$(grep -m1 'model name' /proc/cpuinfo | sed 's/.*: //')" <<'PY' | tee "$OUT/../recon3d_table.md"
import glob, json, statistics, sys
out, commit, old_label, ncores, cpu = sys.argv[1:]
print(f"Commit {commit}; {ncores} x {cpu}; 2 threads." + (f" 'before' is {old_label}, run alternately with it." if old_label else "") + "\n")
print("| input | preset | version | wall time (s) | face-on PSNR G (dB) | observed PSNR G (dB) | z_rms / r_rms | active voxels (density / illumination) | galaxy.vdb (MB) |")
print("|---|---|---|---:|---:|---:|---:|---:|---:|")
for inp in ("m81", "synthetic"):
    for q in ("draft", "standard", "final"):
        for tag, label in (("old", old_label or "before"), ("new", "this commit")):
            js = [json.load(open(f)) for f in sorted(glob.glob(f"{out}/{tag}_{inp}_{q}_*.json"))]
            if not js: continue
            js.sort(key=lambda j: j["wall_seconds"]["total"])
            j = js[len(js) // 2]
            walls = [x["wall_seconds"]["total"] for x in js]
            w = f"{statistics.median(walls):.1f}" + (f" (median of {len(walls)})" if len(walls) > 1 else "")
            obs = j["fit"].get("observed_psnr_db")
            th = j.get("shape_check", {}).get("light_weighted_z_rms_over_r_rms")
            a = j["active_voxels"]
            print(f"| {inp} | {q} | {label} | {w} | {j['fit']['psnr_db'][1]:.2f} | {obs[1]:.2f} |" if obs else
                  f"| {inp} | {q} | {label} | {w} | {j['fit']['psnr_db'][1]:.2f} | – |", end="")
            print(f" {th:.3f} |" if th is not None else " – |", end="")
            print(f" {a['density']:,} / {a['illumination']:,} | {j['vdb_file_bytes'] / 1e6:.1f} |")
PY
