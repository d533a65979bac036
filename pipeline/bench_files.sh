#!/usr/bin/env bash
# File size against accuracy: pipeline/bench_files.sh <build-dir>
# The bundled M81 and the synthetic galaxy reconstructed / written twice, with 32-bit float grids
# (--float-grids) and with recon's default 16-bit halves; each file's size and the relative RMS (over the
# float render's RMS) and largest difference (over its peak) of the same renders (ortho 60 deg 512^2, perspective grazing 80 deg 512x288) between
# the two. Prints a markdown table (also <build-dir>/bench/files_table.md). Deterministic: no timing.
set -euo pipefail
[[ $# -eq 1 ]] || { echo "usage: $0 <build-dir>" >&2; exit 2; }
BUILD=$(cd "$1" && pwd)
SRC=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
GVDB=$BUILD/src/galaxyvdb
OUT=$BUILD/bench/files
[[ -x $GVDB ]] || { echo "bench_files.sh: $GVDB: not built" >&2; exit 1; }
rm -rf "$OUT"; mkdir -p "$OUT"
"$GVDB" recon --visible "$SRC/tests/data/m81/m81-vasey.png" -o "$OUT/m81_float" --float-grids -q
"$GVDB" recon --visible "$SRC/tests/data/m81/m81-vasey.png" -o "$OUT/m81_half" -q
"$GVDB" synth -o "$OUT/synth_float.vdb" >/dev/null
"$GVDB" synth -o "$OUT/synth_half.vdb" --half >/dev/null
mkdir -p "$OUT/synth_float" "$OUT/synth_half"
mv "$OUT/synth_float.vdb" "$OUT/synth_float/galaxy.vdb"; mv "$OUT/synth_half.vdb" "$OUT/synth_half/galaxy.vdb"
views() { # dir
    "$GVDB" render "$1/galaxy.vdb" -o "$1/v60.exr" --inclination 60 --width 512 --height 512 -q
    "$GVDB" render "$1/galaxy.vdb" -o "$1/vp.exr" --camera perspective --inclination 80 --azimuth 30 --distance 20 --width 512 --height 288 -q
}
# oiiotool --diff's RMS and largest error, relative to the float render's RMS value and its peak
relerr() { # a b -> "rms_rel | max_rel"
    local rms max ref peak
    read -r rms max < <(oiiotool "$1" "$2" --diff 2>&1 | awk '/RMS error/ {r=$4} /Max error/ {m=$4} END {print r, m}' || true)
    read -r ref peak < <(oiiotool "$1" --printstats 2>&1 | awk '/Stats Max/ {for (i=3;i<=5;++i) if ($i>m) m=$i}
        /Stats Avg/ {for (i=3;i<=5;++i) a[i]=$i} /Stats StdDev/ {for (i=3;i<=5;++i) s+=a[i]*a[i]+$i*$i}
        END {print sqrt(s/3), m}')
    awk -v r="$rms" -v m="$max" -v a="$ref" -v p="$peak" 'BEGIN { printf "%.1e / %.1e", r / a, m / p }'
}
{
    echo "| galaxy | galaxy.vdb float (MB) | half (MB) | ratio | 60° render: relative RMS / max | grazing perspective: relative RMS / max |"
    echo "|---|---|---|---|---|---|"
    for g in m81 synth; do
        views "$OUT/${g}_float"; views "$OUT/${g}_half"
        f=$(stat -c %s "$OUT/${g}_float/galaxy.vdb"); h=$(stat -c %s "$OUT/${g}_half/galaxy.vdb")
        printf "| %s | %.1f | %.1f | %.2f | %s | %s |\n" "$g" "$(awk -v b="$f" 'BEGIN{print b/1e6}')" "$(awk -v b="$h" 'BEGIN{print b/1e6}')" \
            "$(awk -v a="$h" -v b="$f" 'BEGIN{print a/b}')" \
            "$(relerr "$OUT/${g}_float/v60.exr" "$OUT/${g}_half/v60.exr")" "$(relerr "$OUT/${g}_float/vp.exr" "$OUT/${g}_half/vp.exr")"
    done
} | tee "$BUILD/bench/files_table.md"
