#!/usr/bin/env bash
# A build configured with -DGALAXYVDB_WITH_GPU=OFF: `view` and `flyby --gpu` exit 1 with a message
# naming the build option and write nothing; the CPU fly-by still renders; --help lists no `view`.
# Usage: nogpu_cli_tests.sh GALAXYVDB SCRATCH_DIR
set -u
bin=$1; dir=$2
lib=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)/cli_lib.sh
rm -rf "$dir"; mkdir -p "$dir"; cd "$dir" || exit 1
source "$lib"

"$bin" synth -o g.vdb --resolution 32 --table-photons 2000 >/dev/null 2>&1 && [ -s g.vdb ] || { echo "FAIL: synth"; exit 1; }
msg="built without GPU support \(GALAXYVDB_WITH_GPU=OFF\)"
expect_error "view" "^galaxyvdb view: $msg" "$bin" view g.vdb
expect_error "view --headless" "^galaxyvdb view: $msg" "$bin" view g.vdb --headless -o v.exr --width 16 --height 16
expect_error "flyby --gpu" "^galaxyvdb flyby: --gpu: $msg" "$bin" flyby g.vdb -o fly --path orbit --frames 2 --width 16 --height 16 --gpu -q
"$bin" --help | grep -qE "^  view " && bad "--help lists view" || ok
"$bin" flyby g.vdb -o cpu --path orbit --frames 2 --width 16 --height 16 -q && [ -s cpu/frame_00002.exr ] \
  && ok || bad "the CPU fly-by renders"
finish nogpu_cli_tests
