#!/usr/bin/env bash
# The main job: set up, build, and run galaxyvdb on the bundled sample. Until the reconstruction
# lands, the sample is the synthetic galaxy: make it, then render it face-on and at 60 degrees to
# linear EXR and display-referred PNG (through the project's OpenColorIO config) in out/demo/.
# Usage: bash pipeline/demo.sh [OUT_DIR]
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
out=${1:-$GALAXYVDB_ROOT/out/demo}
galaxyvdb_install
galaxyvdb_build -DGALAXYVDB_BUILD_TESTS=OFF
bin=$GALAXYVDB_BUILD/src/galaxyvdb
mkdir -p "$out"
"$bin" synth -o "$out/synthetic_galaxy.vdb" --seed 1 --resolution 256
"$bin" info "$out/synthetic_galaxy.vdb"
"$bin" render "$out/synthetic_galaxy.vdb" -o "$out/face_on.exr" --png "$out/face_on.png"
"$bin" render "$out/synthetic_galaxy.vdb" -o "$out/inclined_60.exr" --png "$out/inclined_60.png" --inclination 60
echo "galaxyvdb demo: wrote $out/{synthetic_galaxy.vdb,face_on.exr,face_on.png,inclined_60.exr,inclined_60.png}"
