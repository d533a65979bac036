#!/usr/bin/env bash
# `galaxyvdb geometry`'s work counted, not timed: pipeline/count_geometry.sh <build-dir> [--other GALAXYVDB] [IMAGE...]
# Under valgrind's callgrind with its branch simulator, per picture: the instructions executed, the conditional
# branches and the mispredicted ones (the whole process: its start and OpenImageIO's module included), for this
# build's galaxyvdb and, when given, a second binary (a copy of another commit's build/src/galaxyvdb). The counts
# repeat to the instruction for the same binary and picture whatever else the machine is doing, where this machine's
# wall times move by up to 40%: the README's instruction counts come from here. Slow (about 40 s a picture).
# Default pictures: NGC 2997 and NGC 4945, the crowded fields.
#
# valgrind 3.19 does not decode RDTSCP on some CPUs, which libhwy (loaded with OpenImageIO) runs as it loads; a
# stub of its hwy::platform::TimerResolution, built here into a temporary folder and preloaded, stands in for it.
# Only the measurement uses it.
set -euo pipefail
[[ $# -ge 1 ]] || { echo "usage: $0 <build-dir> [--other GALAXYVDB] [IMAGE...]" >&2; exit 2; }
BUILD=$(cd "$1" && pwd)
shift
SRC=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
GVDB=$BUILD/src/galaxyvdb
OTHER=""
if [[ ${1:-} == --other ]]; then
    [[ $# -ge 2 && -x $2 ]] || { echo "count_geometry.sh: --other needs an executable galaxyvdb" >&2; exit 2; }
    OTHER=$2
    shift 2
fi
IMAGES=("$@")
[[ ${#IMAGES[@]} -gt 0 ]] || IMAGES=("$SRC/tests/data/real/n2997.png" "$SRC/tests/data/real/n4945.png")
[[ -x $GVDB ]] || { echo "count_geometry.sh: $GVDB: not built" >&2; exit 1; }
command -v valgrind > /dev/null || { echo "count_geometry.sh: valgrind is not installed (apt-get install valgrind)" >&2; exit 1; }
for img in "${IMAGES[@]}"; do [[ -f $img ]] || { echo "count_geometry.sh: $img: no such picture" >&2; exit 1; }; done
export GALAXYVDB_OIIO_MODULE=${GALAXYVDB_OIIO_MODULE:-$BUILD/lib/galaxyvdb/libgalaxyvdb_oiio.so}
export OCIO=${OCIO:-$SRC/pipeline/ocio/config.ocio}
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
cat > "$TMP/hwy_stub.cpp" << 'CPP'
#include <cstdint>
namespace hwy::platform {
std::uint64_t TimerResolution() { return 1; } // the real one times RDTSCP, which valgrind cannot run here
}
CPP
g++ -shared -fPIC -O2 -o "$TMP/hwy_stub.so" "$TMP/hwy_stub.cpp"
count() { # binary image -> "instructions conditional-branches mispredicted"
    LD_PRELOAD="$TMP/hwy_stub.so" valgrind --tool=callgrind --branch-sim=yes --callgrind-out-file="$TMP/out" \
        "$1" geometry "$2" --json > /dev/null 2> "$TMP/log" || { cat "$TMP/log" >&2; echo "count_geometry.sh: $1 failed on $2" >&2; exit 1; }
    awk '/Collected :/ {print $4, $5, $6}' "$TMP/log"
}
fmt() { awk '{printf "%.3f G | %.1f M | %.2f M", $1 / 1e9, $2 / 1e6, $3 / 1e6}'; }
echo "| picture | instructions | conditional branches | mispredicted |$([[ -n $OTHER ]] && echo " other: instructions | other: conditional | other: mispredicted |")"
echo "|---|---:|---:|---:|$([[ -n $OTHER ]] && echo "---:|---:|---:|")"
for img in "${IMAGES[@]}"; do
    row="| $(basename "$img") | $(count "$GVDB" "$img" | fmt) |"
    [[ -n $OTHER ]] && row+=" $(count "$OTHER" "$img" | fmt) |"
    echo "$row"
done
