#!/usr/bin/env bash
# The geometry stage's peak memory against its estimate: pipeline/bench_geometry_memory.sh <build-dir> [OTHER_GALAXYVDB LABEL]
# Two photographs of tests/data/real (NGC 2997, RGBA, a crowded field; M95, RGB) scaled to 1024^2, 2048^2 and 3072^2
# by oiiotool, and NGC 2997's red channel alone (grey): `galaxyvdb geometry --json` on each, its peak resident memory
# (GNU time's %M) less the libraries' (the same run on a 64^2 crop of M95), against
# geometryPeakBytes (preprocess.h: (70 + 10 x channels) bytes a pixel and 64 MiB), and with a second binary (another
# commit's build/src/galaxyvdb) the same. Prints a markdown table (also written to <build-dir>/bench/geometry_memory.md).
set -euo pipefail
[[ $# -eq 1 || $# -eq 3 ]] || { echo "usage: $0 <build-dir> [OTHER_GALAXYVDB LABEL]" >&2; exit 2; }
BUILD=$(cd "$1" && pwd)
SRC=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
GVDB=$BUILD/src/galaxyvdb
OTHER=${2:-} LABEL=${3:-}
OUT=$BUILD/bench/geometry_memory
[[ -x $GVDB ]] || { echo "bench_geometry_memory.sh: $GVDB: not built" >&2; exit 1; }
[[ -x /usr/bin/time ]] || { echo "bench_geometry_memory.sh: GNU time is not installed (apt-get install time)" >&2; exit 1; }
command -v oiiotool > /dev/null || { echo "bench_geometry_memory.sh: oiiotool is not installed (apt-get install openimageio-tools)" >&2; exit 1; }
export GALAXYVDB_OIIO_MODULE=${GALAXYVDB_OIIO_MODULE:-$BUILD/lib/galaxyvdb/libgalaxyvdb_oiio.so}
export OCIO=${OCIO:-$SRC/pipeline/ocio/config.ocio}
rm -rf "$OUT"; mkdir -p "$OUT"
oiiotool "$SRC/tests/data/real/m95.png" --cut 64x64+224+224 -o "$OUT/base.png"
pictures=()
for s in 1024 2048 3072; do
    oiiotool "$SRC/tests/data/real/n2997.png" --resize ${s}x$s -o "$OUT/n2997_$s.png"
    oiiotool "$SRC/tests/data/real/m95.png" --resize ${s}x$s -o "$OUT/m95_$s.png"
    pictures+=("$OUT/n2997_$s.png" "$OUT/m95_$s.png")
done
oiiotool "$OUT/n2997_3072.png" --ch R -o "$OUT/n2997_3072_grey.png"
pictures+=("$OUT/n2997_3072_grey.png")
peak_kib() { /usr/bin/time -f %M -o "$OUT/t" "$1" geometry "$2" --json > /dev/null 2> /dev/null || true; cat "$OUT/t"; }
base=$(peak_kib "$GVDB" "$OUT/base.png")
[[ -n $OTHER ]] && obase=$(peak_kib "$OTHER" "$OUT/base.png")
{
    echo "Commit $(git -C "$SRC" rev-parse --short HEAD 2>/dev/null || echo unknown); the libraries (a 64^2 crop): $((base / 1024)) MB resident."
    echo
    echo "| picture | channels in the file | peak resident (MB) | less the libraries, bytes a pixel | estimate (MB) | estimate / measured |$([[ -n $OTHER ]] && echo " $LABEL: peak (MB) | $LABEL: bytes a pixel |")"
    echo "|---|---:|---:|---:|---:|---:|$([[ -n $OTHER ]] && echo "---:|---:|")"
    for p in "${pictures[@]}"; do
        read -r w h c <<< "$(oiiotool --info "$p" | awk '{gsub(",", ""); print $3, $5, $6}')"
        bc=$((c >= 3 ? 3 : 1))
        kib=$(peak_kib "$GVDB" "$p")
        row=$(python3 -c "
w, h, c, kib, base = $w, $h, $bc, $kib, $base
est = w * h * (70 + 10 * c) + (64 << 20)
used = (kib - base) * 1024
print('| %d | %.0f | %.1f | %.0f | %.2f |' % ($c, kib / 1024, used / (w * h), est / 2**20, est / used))")
        if [[ -n $OTHER ]]; then
            okib=$(peak_kib "$OTHER" "$p")
            row+=$(python3 -c "print(' %.0f | %.1f |' % ($okib / 1024, ($okib - $obase) * 1024 / ($w * $h)))")
        fi
        echo "| $(basename "$p") (${w}x$h) $row"
    done
} | tee "$OUT/../geometry_memory.md"
rm -rf "$OUT"
