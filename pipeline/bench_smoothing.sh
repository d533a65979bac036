#!/usr/bin/env bash
# The faint disk's smoothing knob (--smooth-snr, preprocess/denoise.cpp): pipeline/bench_smoothing.sh <build-dir>
# On NGC 1433 (its sky's noise measured) and the bundled M81 (its sky clipped to black: the faint disk's noise), each
# --smooth-snr in 0 5 10 20, standard quality, 2 threads, 3 runs each interleaved: the pre-processing's wall time
# (median), what was smoothed, the observed-view and face-on PSNRs, the active voxels and galaxy.vdb's size.
# Prints a markdown table (also written to <build-dir>/bench/smoothing_table.md). Timings are only meaningful on an
# otherwise idle machine; the CPU time used by other processes is printed.
set -euo pipefail
[[ $# -eq 1 ]] || { echo "usage: $0 <build-dir>" >&2; exit 2; }
BUILD=$(cd "$1" && pwd)
SRC=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
GVDB=$BUILD/src/galaxyvdb
OUT=$BUILD/bench/smoothing
[[ -x $GVDB ]] || { echo "bench_smoothing.sh: $GVDB: not built" >&2; exit 1; }
rm -rf "$OUT"; mkdir -p "$OUT"
source "$SRC/pipeline/common.sh"
galaxyvdb_busy_start
for k in 1 2 3; do
    for g in n1433:tests/data/real/n1433.png m81:tests/data/m81/m81-vasey.png; do
        for s in 0 5 10 20; do
            "$GVDB" recon --visible "$SRC/${g#*:}" -o "$OUT/${g%%:*}_${s}_$k" --threads 2 -q --smooth-snr "$s"
        done
    done
done
FOREIGN=$(galaxyvdb_foreign_cores)
COMMIT=$(git -C "$SRC" rev-parse --short HEAD 2>/dev/null || echo unknown)
python3 - "$OUT" "$COMMIT" "$FOREIGN" "$(nproc)" "$(grep -m1 'model name' /proc/cpuinfo | sed 's/.*: //')" <<'PY' | tee "$OUT/../smoothing_table.md"
import json, statistics, sys
out, commit, foreign, ncores, cpu = sys.argv[1:]
print(f"Commit {commit}; {ncores} x {cpu}; 2 threads; other processes kept {foreign} cores busy on average.\n")
print("| galaxy | --smooth-snr | noise (R, linear) from | pixels smoothed | median sigma (px) | pre-processing (s, median of 3) "
      "| observed view R / G / B (dB) | face-on R / G / B (dB) | active voxels (density / illumination) | galaxy.vdb (MB) |")
print("|---|---:|---|---:|---:|---:|---|---|---:|---:|")
for g, name in (("n1433", "NGC 1433"), ("m81", "M81")):
    for s in ("0", "5", "10", "20"):
        js = [json.load(open(f"{out}/{g}_{s}_{k}/fit.json")) for k in (1, 2, 3)]
        j = js[0]
        sm = j["bands"]["smoothing"]
        pre = statistics.median(x["wall_seconds"]["preprocess"] for x in js)
        noise = f"{sm['noise_sigma'][0]:.5f}, {sm['noise_from']}" if sm["noise_sigma"] else "off"
        f = j["fit"]
        print(f"| {name} | {s} | {noise} | {sm['smoothed_pixels']:,} | {sm['median_sigma_px']:.2f} | {pre:.2f} | "
              + " / ".join(f"{v:.2f}" for v in f["observed_psnr_db"]) + " | " + " / ".join(f"{v:.2f}" for v in f["psnr_db"])
              + f" | {j['active_voxels']['density']:,} / {j['active_voxels']['illumination']:,} | {j['vdb_file_bytes'] / 1e6:.2f} |")
PY
