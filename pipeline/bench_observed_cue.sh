#!/usr/bin/env bash
# Issue 17's cue (c), measured: would the observed-view fit of a quick reconstruction at a few candidate geometries
# decide the inclination? pipeline/bench_observed_cue.sh <build-dir>
# 1. A synthetic galaxy of known inclination (synth, rendered at 30, 50 and 65 degrees, 256^2): recon at draft quality
#    at trial inclinations about the truth (PA fixed at the truth's), the observed-view PSNR (G) of each.
# 2. Ten real photographs (the six misses and four that pass): recon at draft quality at the symmetry cue's geometry,
#    the outer isophotes' and the literature's; the observed-view PSNR (G) of each, the candidate of the two cues it
#    would pick, and whether that pick is within the tolerances (Geometry.RealPhotographs').
# Prints markdown tables (also written to <build-dir>/bench/observed_cue_table.md). About two minutes on 2 cores.
set -euo pipefail
[[ $# -eq 1 ]] || { echo "usage: $0 <build-dir>" >&2; exit 2; }
BUILD=$(cd "$1" && pwd)
SRC=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
GVDB=$BUILD/src/galaxyvdb
OUT=$BUILD/bench/observed_cue
[[ -x $GVDB ]] || { echo "bench_observed_cue.sh: $GVDB: not built" >&2; exit 1; }
export GALAXYVDB_OIIO_MODULE=${GALAXYVDB_OIIO_MODULE:-$BUILD/lib/galaxyvdb/libgalaxyvdb_oiio.so}
export OCIO=${OCIO:-$SRC/pipeline/ocio/config.ocio}
rm -rf "$OUT"; mkdir -p "$OUT"
observed_g() { # IMAGE INCLINATION PA -> the observed-view PSNR (G) of a draft recon at that geometry
    rm -rf "$OUT/r"
    "$GVDB" recon --visible "$1" -o "$OUT/r" --quality draft --inclination "$2" --pa "$3" --threads 2 -q > /dev/null
    python3 -c "import json, sys; print('%.2f' % json.load(open(sys.argv[1]))['fit']['observed_psnr_db'][1])" "$OUT/r/fit.json"
}
{
    echo "Commit $(git -C "$SRC" rev-parse --short HEAD 2>/dev/null || echo unknown); recon --quality draft; observed-view PSNR (G), dB."
    echo
    "$GVDB" synth -o "$OUT/g.vdb" --resolution 128 -q > /dev/null
    echo "| truth | trial inclination: observed PSNR (G) | best trial |"
    echo "|---:|---|---:|"
    for t in 30 50 65; do
        "$GVDB" render "$OUT/g.vdb" -o "$OUT/v.exr" --png "$OUT/v$t.png" --inclination $t --width 256 --height 256 -q
        row="" best="" bestp=-1
        for i in $(seq $((t - 20)) 5 $((t + 10))); do
            ((i < 0 || i > 75)) && continue
            p=$(observed_g "$OUT/v$t.png" $i 0)
            row+="$([[ $i == "$t" ]] && echo "**$i°: $p**" || echo "$i°: $p"), "
            if python3 -c "import sys; sys.exit(not float(sys.argv[1]) > float(sys.argv[2]))" "$p" "$bestp"; then best=$i bestp=$p; fi
        done
        echo "| $t° | ${row%, } | $best° |"
    done
    echo
    echo "| galaxy | literature i / PA | symmetry i / PA: PSNR | outer isophotes i / PA: PSNR | literature: PSNR | the fit picks (of the two cues) | within the tolerances |"
    echo "|---|---|---|---|---|---|---|"
    for f in n1433 n1097 n2997 n1300 ic342 n7793 m95 n300 n3621 m61; do
        img=$SRC/tests/data/real/$f.png
        "$GVDB" geometry "$img" --json > "$OUT/$f.json"
        read -r si sp oi op li lp lerr <<< "$(python3 - "$OUT/$f.json" "$SRC/tests/data/real/galaxies.json" "$f.png" <<'PY'
import json, math, sys
j = json.load(open(sys.argv[1]))
lit = next(g for g in json.load(open(sys.argv[2])) if g["file"] == sys.argv[3])
def incl(q, q0=j["q0"]):
    c2 = max(0.0, (q * q - q0 * q0) / (1 - q0 * q0))
    return math.degrees(math.acos(min(1.0, math.sqrt(c2))))
cues = {c["name"]: c for c in j["cues"] if c["ok"]}
s, o = cues["symmetry"], cues["outer isophotes"]
print("%.1f %.1f %.1f %.1f %.1f %.1f %.1f" % (incl(s["axis_ratio"]), s["position_angle_deg"], incl(o["axis_ratio"]), o["position_angle_deg"],
      lit["inclination_deg"], lit["expected_major_axis_angle_ccw_from_x_deg"], lit["inclination_err_deg"]))
PY
)"
        ps=$(observed_g "$img" "$si" "$sp"); po=$(observed_g "$img" "$oi" "$op"); pl=$(observed_g "$img" "$li" "$lp")
        python3 - "$f" "$si" "$sp" "$ps" "$oi" "$op" "$po" "$li" "$lp" "$pl" "$lerr" <<'PY'
import sys
f, si, sp, ps, oi, op, po, li, lp, pl, lerr = sys.argv[1], *map(float, sys.argv[2:])
pick = ("symmetry", si, sp) if ps >= po else ("outer isophotes", oi, op)
d_pa = abs((pick[2] - lp + 90) % 180 - 90)
ok = abs(pick[1] - li) <= max(5, lerr) and (li < 30 or d_pa <= 10)
print(f"| {f} | {li:.1f}° / {lp:.0f}° | {si:.1f}° / {sp:.0f}°: {ps:.2f} | {oi:.1f}° / {op:.0f}°: {po:.2f} | {pl:.2f} | "
      f"{pick[0]} ({pick[1]:.1f}°) | {'yes' if ok else 'no'} |")
PY
    done
} | tee "$OUT/../observed_cue_table.md"
rm -rf "$OUT/r"
