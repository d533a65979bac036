#!/usr/bin/env bash
# The valley knob (recon --valley, recon/stage_refine.cpp): pipeline/bench_valley.sh <build-dir>
# On the bundled M81 and three photographs of tests/data/real where the free fit ends off the valley's best (NGC 3621,
# M90, M64), recon at standard quality without and with --valley, 2 threads, 3 runs each interleaved: the valley
# stage's and the whole recon's wall time (medians), the direct emission before and after, and the observed-view and
# face-on PSNRs. Prints a markdown table (also written to <build-dir>/bench/valley_table.md). Timings are only
# meaningful on an otherwise idle machine; the CPU time used by other processes is printed.
set -euo pipefail
[[ $# -eq 1 ]] || { echo "usage: $0 <build-dir>" >&2; exit 2; }
BUILD=$(cd "$1" && pwd)
SRC=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
GVDB=$BUILD/src/galaxyvdb
OUT=$BUILD/bench/valley
[[ -x $GVDB ]] || { echo "bench_valley.sh: $GVDB: not built" >&2; exit 1; }
rm -rf "$OUT"; mkdir -p "$OUT"
source "$SRC/pipeline/common.sh"
galaxyvdb_busy_start
for k in 1 2 3; do
    for g in m81:tests/data/m81/m81-vasey.png n3621:tests/data/real/n3621.png m90:tests/data/real/m90.png m64:tests/data/real/m64.png; do
        "$GVDB" recon --visible "$SRC/${g#*:}" -o "$OUT/${g%%:*}_free_$k" --threads 2 -q
        "$GVDB" recon --visible "$SRC/${g#*:}" -o "$OUT/${g%%:*}_valley_$k" --threads 2 -q --valley
    done
done
FOREIGN=$(galaxyvdb_foreign_cores)
COMMIT=$(git -C "$SRC" rev-parse --short HEAD 2>/dev/null || echo unknown)
python3 - "$OUT" "$COMMIT" "$FOREIGN" "$(nproc)" "$(grep -m1 'model name' /proc/cpuinfo | sed 's/.*: //')" <<'PY' | tee "$OUT/../valley_table.md"
import json, statistics, sys
out, commit, foreign, ncores, cpu = sys.argv[1:]
print(f"Commit {commit}; {ncores} x {cpu}; 2 threads; other processes kept {foreign} cores busy on average.\n")
print("| galaxy | run | direct emission | observed view R / G / B (dB) | face-on R / G / B (dB) | valley stage (s, median of 3) "
      "| recon (s, median of 3) |")
print("|---|---|---|---|---|---:|---:|")
for g, name in (("m81", "M81"), ("n3621", "NGC 3621"), ("m90", "M90"), ("m64", "M64")):
    for run in ("free", "valley"):
        js = [json.load(open(f"{out}/{g}_{run}_{k}/fit.json")) for k in (1, 2, 3)]
        j, f = js[0], js[0]["fit"]
        v = j["valley"]
        eps = (f"{v['free_direct_emission']:.2f} -> {v['chosen_direct_emission']:.2f}" if v["moved"] else f"{j['parameters']['direct_emission']:.2f}"
               + (" (kept)" if v["ran"] else ""))
        stage = statistics.median(x["wall_seconds"].get("valley", 0.0) for x in js)
        total = statistics.median(x["wall_seconds"]["total"] for x in js)
        print(f"| {name} | {'--valley' if run == 'valley' else 'default'} | {eps} | " + " / ".join(f"{x:.2f}" for x in f["observed_psnr_db"])
              + " | " + " / ".join(f"{x:.2f}" for x in f["psnr_db"]) + f" | {stage:.2f} | {total:.2f} |")
PY
