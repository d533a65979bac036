#!/usr/bin/env bash
# `cmake --install`: the binary, its OpenImageIO module, the OpenColorIO config, the GLSL sources and the
# Blender add-on land in <prefix>/bin and <prefix>/share/galaxyvdb, where the binary finds them; the
# install still works when moved elsewhere (nothing absolute compiled in), and without its data it says
# where it looked instead of falling back to the source tree.
# Usage: install_tests.sh BUILD_DIR SCRATCH_DIR
set -u
build=$1; dir=$2
lib=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)/cli_lib.sh
src=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
rm -rf "$dir"; mkdir -p "$dir"; cd "$dir" || exit 1
source "$lib"
unset OCIO

cmake --install "$build" --prefix "$dir/prefix" >install.log 2>&1 && ok || { bad "cmake --install: $(cat install.log)"; exit 1; }
mv prefix moved # the install, moved: it must not depend on where it was installed
for f in bin/galaxyvdb lib/galaxyvdb/libgalaxyvdb_oiio.so share/galaxyvdb/ocio/config.ocio share/galaxyvdb/ocio/luts/filmic.spi1d \
         share/galaxyvdb/shaders/model.glsl.h share/galaxyvdb/blender/galaxyvdb_render.py share/galaxyvdb/blender/galaxyvdb/__init__.py; do
  [ -s "moved/$f" ] && ok || bad "installed $f missing"
done
bin=$dir/moved/bin/galaxyvdb
"$bin" --version >/dev/null && ok || bad "the installed binary runs"
grep -qaF "$src/pipeline" "$bin" && bad "the installed binary holds a path into the source tree" || ok

"$bin" synth -o g.vdb --resolution 32 --table-photons 2000 >/dev/null 2>&1 || bad "synth"
"$bin" render g.vdb -o r.exr --png r.png --width 32 --height 32 -q && [ -s r.png ] && ok || bad "render --png with the default OCIO config"
"$bin" grade r.exr -o graded --view Filmic -q && [ -s graded/r.png ] && ok || bad "grade (Filmic: the config's LUT) with the default config"
if "$build/src/galaxyvdb" view g.vdb --headless -o probe.exr --width 8 --height 8 >/dev/null 2>&1; then
  "$bin" view g.vdb --headless -o v.exr --png v.png --width 32 --height 32 >/dev/null 2>&1 && [ -s v.png ] \
    && ok || bad "view --headless --png with the default config (the GPU OCIO path)"
else
  echo "note: no headless OpenGL here, view not checked"
fi

# Without its data the binary names the place it looked, and writes nothing.
mv moved/share moved/share.away
expect_error "no OCIO config beside the binary" "share/galaxyvdb/ocio/config.ocio: the project's OpenColorIO config is not there.*pass --ocio CONFIG or set \\\$OCIO" \
  "$bin" render g.vdb -o r2.exr --png r2.png --width 8 --height 8 -q
"$bin" render g.vdb -o r3.exr --png r3.png --width 8 --height 8 --ocio "$src/pipeline/ocio/config.ocio" -q && ok || bad "--ocio still works"
mv moved/share.away moved/share

finish "install"
