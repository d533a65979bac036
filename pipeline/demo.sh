#!/usr/bin/env bash
# The main job: set up, build, and reconstruct the bundled sample, the M81 photograph in tests/data/m81
# (credits there), into out/demo/m81/: galaxy.vdb (sparse OpenVDB dust and star-light grids), the EXR
# maps, fit.json and report.html (open it in a browser). Then a perspective view of the volume at 65 deg
# through the reference ray-marcher. Nothing interactive opens.
# Usage: bash pipeline/demo.sh [OUT_DIR]
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
out=${1:-$GALAXYVDB_ROOT/out/demo}
galaxyvdb_install
galaxyvdb_build -DGALAXYVDB_BUILD_TESTS=OFF
bin=$GALAXYVDB_BUILD/src/galaxyvdb
mkdir -p "$out"
"$bin" recon --visible "$GALAXYVDB_ROOT/tests/data/m81/m81-vasey.png" -o "$out/m81" --quality standard
"$bin" info "$out/m81/galaxy.vdb"
"$bin" render "$out/m81/galaxy.vdb" -o "$out/m81_perspective_65.exr" --png "$out/m81_perspective_65.png" \
    --camera perspective --inclination 65 --azimuth 20 --distance 32 --fov 50 --width 768 --height 512 -q
echo "galaxyvdb demo: wrote $out/m81/ (galaxy.vdb, fit.json, report.html, EXR maps) and $out/m81_perspective_65.{exr,png}"
