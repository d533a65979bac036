#!/usr/bin/env bash
# `galaxyvdb view` end to end. Usage: view_cli_tests.sh GALAXYVDB SCRATCH_DIR [headless|window]
#
#   headless (default): errors (no display, OpenGL below 4.3, grids over the GPU memory limit, bad
#            VDBs, bad flag combinations) exit non-zero with a clear message on stderr and leave no
#            output; a headless frame matches `galaxyvdb render` of the same camera.
#   window:  an interactive window under Xvfb (xvfb-run) draws 3 frames, saves a screenshot and quits;
#            the screenshot matches the CPU render of the viewer's starting camera. A window that
#            cannot get OpenGL 4.3 is a clear error. Exits 77 (ctest: skipped) without xvfb-run.
#
# OpenGL below 4.3 is simulated with Mesa's MESA_GL_VERSION_OVERRIDE=3.3 (llvmpipe then refuses a 4.3
# core context); on other drivers the variable is ignored and that check is skipped.
set -u
ulimit -f 102400 # no runaway output: files written by this script stay under 100 MiB
bin=$1; dir=$2; mode=${3:-headless}
lib=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)/cli_lib.sh
rm -rf "$dir"; mkdir -p "$dir"; cd "$dir" || exit 1
source "$lib"
# same_image NAME A.exr B.exr: both exist, same size, max |A - B| <= 3% of B's peak (any channel)
same_image() {
  local name=$1 a=$2 b=$3 peak
  [ -s "$a" ] && [ -s "$b" ] || { bad "$name: missing $a or $b"; return; }
  peak=$(oiiotool "$b" --printstats 2>/dev/null | awk '/Stats Max:/ { m = 0; for (i = 3; i <= 5; ++i) if ($i + 0 > m) m = $i + 0; print m }')
  awk -v p="${peak:-0}" 'BEGIN { exit !(p > 0) }' || { bad "$name: $b is black (peak '$peak')"; return; }
  local s; s=$(awk -v p="$peak" 'BEGIN { printf "%.9g", 1 / p }')
  if oiiotool "$a" --mulc "$s" "$b" --mulc "$s" --fail 0.03 --diff >diff.txt 2>&1; then ok
  else bad "$name: $a vs $b (normalised by peak $peak): $(tr '\n' ' ' < diff.txt)"; fi
  rm -f diff.txt
}

"$bin" synth -o g.vdb --resolution 64 --table-photons 2000 >/dev/null 2>&1 && [ -s g.vdb ] && ok || { echo "FAIL: synth"; exit 1; }
echo "not a volume" > text.vdb

if [ "$mode" = window ]; then
  command -v xvfb-run >/dev/null || { echo "xvfb-run not found: skipped"; exit 77; }
  # xvfb-run -a picks a free display; timeout guards against a viewer that never quits.
  xv() { timeout -k 5 60 xvfb-run -a -s "-screen 0 640x480x24" "$@"; }
  # The starting camera: the default ortho face-on becomes perspective at inclination 50 in a window.
  if xv "$bin" view g.vdb --exit-after-frames 3 --screenshot shot.exr --width 96 --height 96 >out.txt 2>err.txt; then
    grep -q "frame 3: 96x96" err.txt && ok || bad "window: no frame-time lines: $(cat err.txt)"
    grep -q "screenshot shot.exr" err.txt && ok || bad "window: screenshot not reported: $(cat err.txt)"
    "$bin" render g.vdb -o cpu.exr --camera perspective --inclination 50 --width 96 --height 96 -q \
      && same_image "window screenshot vs CPU render" shot.exr cpu.exr || bad "window: CPU render"
  else
    bad "window run (exit $?): $(tail -5 err.txt)"
  fi
  # An explicit camera is kept.
  if xv "$bin" view g.vdb --exit-after-frames 1 --screenshot fly.exr --camera perspective --inclination 60 \
       --azimuth 20 --width 64 --height 48 >out.txt 2>err.txt; then
    "$bin" render g.vdb -o cpu2.exr --camera perspective --inclination 60 --azimuth 20 --width 64 --height 48 -q \
      && same_image "window explicit camera vs CPU render" fly.exr cpu2.exr || bad "window: CPU render 2"
  else
    bad "window run 2 (exit $?): $(tail -5 err.txt)"
  fi
  rm -f shot.exr fly.exr cpu.exr cpu2.exr
  if MESA_GL_VERSION_OVERRIDE=3.3 xv glxinfo 2>/dev/null | grep -q "OpenGL core profile version string: 3.3" \
     || ! command -v glxinfo >/dev/null; then
    expect_error "window below OpenGL 4.3" "galaxyvdb view: cannot open an OpenGL 4.3 window|OpenGL 4.3 or newer is needed" \
      env MESA_GL_VERSION_OVERRIDE=3.3 MESA_GLSL_VERSION_OVERRIDE=330 timeout -k 5 60 \
      xvfb-run -a -s "-screen 0 640x480x24" "$bin" view g.vdb --exit-after-frames 1 --screenshot s.exr --width 32 --height 32
  else
    echo "note: MESA_GL_VERSION_OVERRIDE has no effect here: OpenGL below 4.3 in a window not checked"
  fi
  echo "$pass passed, $fail failed"
  [ "$fail" -eq 0 ]
  exit
fi

"$bin" view --help >help.txt 2>&1 && grep -q -- "--headless" help.txt && grep -q -- "--gpu-memory-limit" help.txt && ok || bad "view --help"
rm -f help.txt

# A headless frame matches the CPU reference of the same camera, and carries the GL renderer.
"$bin" view g.vdb --headless -o v.exr --png v.png --camera perspective --inclination 60 --width 64 --height 64 -q \
  && [ -s v.png ] && ok || bad "view --headless"
"$bin" render g.vdb -o r.exr --camera perspective --inclination 60 --width 64 --height 64 -q || bad "render"
same_image "headless perspective vs CPU render" v.exr r.exr
oiiotool --info -v v.exr 2>/dev/null | grep -q "galaxyvdb:gl: \"\?OpenGL" && ok || bad "EXR names the GL renderer"
"$bin" view g.vdb --headless -o o.exr --width 48 --height 40 -q && "$bin" render g.vdb -o ro.exr --width 48 --height 40 -q \
  && same_image "headless ortho vs CPU render" o.exr ro.exr || bad "ortho headless"
"$bin" view g.vdb --headless --bench 2 --width 32 --height 32 >bench.txt 2>/dev/null \
  && grep -q "^gl: OpenGL" bench.txt && grep -qE "^frame_ms: [0-9.]+ [0-9.]+$" bench.txt && grep -q "^setup_ms: " bench.txt \
  && ok || bad "view --bench: $(cat bench.txt)"
rm -f v.exr v.png r.exr o.exr ro.exr bench.txt out.txt err.txt

# Errors: non-zero exit, a clear message, no output.
expect_error "window without a display" "galaxyvdb view: no display to open a window on .*--headless" \
  env -u DISPLAY -u WAYLAND_DISPLAY "$bin" view g.vdb --screenshot s.exr --exit-after-frames 1
if MESA_GL_VERSION_OVERRIDE=3.3 "$bin" view g.vdb --headless --bench 1 --width 1 --height 1 >/dev/null 2>&1; then
  echo "note: MESA_GL_VERSION_OVERRIDE=3.3 is ignored by this driver: OpenGL below 4.3 not checked"
else
  expect_error "headless below OpenGL 4.3" "galaxyvdb view: EGL cannot create an OpenGL 4.3 core context|OpenGL 4.3 or newer is needed" \
    env MESA_GL_VERSION_OVERRIDE=3.3 MESA_GLSL_VERSION_OVERRIDE=330 "$bin" view g.vdb --headless -o x.exr
fi
expect_error "grids over the GPU memory limit" \
  "galaxyvdb view: the grids need [0-9]+ bytes on the GPU, more than the shader storage block limit of 1048 bytes" \
  "$bin" view g.vdb --headless -o x.exr --gpu-memory-limit 0.001
expect_error "bad GPU memory limit" "gpu-memory-limit" "$bin" view g.vdb --headless -o x.exr --gpu-memory-limit -1
expect_error "view missing file" "galaxyvdb view: nope.vdb: no such file" "$bin" view nope.vdb --headless -o x.exr
expect_error "view not a vdb" "galaxyvdb view: text.vdb: not a VDB file" "$bin" view text.vdb --headless -o x.exr
expect_error "view not a vdb (window)" "galaxyvdb view: text.vdb: not a VDB file" "$bin" view text.vdb
head -c $(( $(stat -c %s g.vdb) / 2 )) g.vdb > cut.vdb # in the grids' data, past the header
expect_error "view truncated" "cut.vdb: .*truncated" "$bin" view cut.vdb --headless -o x.exr
expect_error "headless without -o" "--headless needs -o OUT.exr" "$bin" view g.vdb --headless
expect_error "-o without --headless" "-o is for --headless" "$bin" view g.vdb -o x.exr
expect_error "headless bad camera" "unknown camera 'pinhole'" "$bin" view g.vdb --headless -o x.exr --camera pinhole
expect_error "headless bad step" "step must be a positive" "$bin" view g.vdb --headless -o x.exr --step 0
expect_error "headless into missing folder" "no/x.exr: output folder 'no' does not exist" "$bin" view g.vdb --headless -o no/x.exr -q
expect_error "headless bad OCIO display" "galaxyvdb view: .*(display|Nope)" \
  "$bin" view g.vdb --headless -o x.exr --png x.png --display Nope -q

# Camera paths headless on the GPU: the same frames (names, count, cameras) as the CPU fly-by, each
# matching the CPU frame; a rerun resumes (skips every complete frame).
if timeout -k 5 300 "$bin" view g.vdb --headless --path orbit --frames 3 -o gseq --camera perspective \
     --width 48 --height 48 -q 2>err.txt; then
  [ -s gseq/frame_00001.exr ] && [ -s gseq/frame_00003.exr ] && [ ! -e gseq/frame_00004.exr ] && [ -s gseq/path.json ] \
    && ok || bad "view --path: frames: $(ls gseq)"
  "$bin" flyby g.vdb -o cseq --path orbit --frames 3 --camera perspective --width 48 --height 48 -q || bad "flyby (CPU)"
  for k in 1 2 3; do same_image "view --path frame $k vs CPU flyby" "gseq/frame_0000$k.exr" "cseq/frame_0000$k.exr"; done
  oiiotool --info -v gseq/frame_00002.exr 2>/dev/null | grep -q "GLSL" && ok || bad "view --path frames name the GLSL renderer"
  timeout -k 5 300 "$bin" view g.vdb --headless --path orbit --frames 3 -o gseq --camera perspective \
     --width 48 --height 48 2>resume.txt && grep -q "0 rendered, 3 already complete" resume.txt && ok \
    || bad "view --path resume: $(cat resume.txt)"
  "$bin" view g.vdb --headless --path dome-tour --frames 2 --end 1 -o gdome --camera fisheye --width 48 --height 48 -q \
    && "$bin" flyby g.vdb -o cdome --path dome-tour --frames 2 --end 1 --camera fisheye --width 48 --height 48 -q \
    && same_image "view --path domemaster vs CPU" gdome/frame_00001.exr cdome/frame_00001.exr || bad "view --path domemaster"
else
  bad "view --path: $(tail -3 err.txt)"
fi
expect_error "view --path needs --headless" "--headless" "$bin" view g.vdb --path orbit --frames 2
expect_error "view --path bad preset" "neither a preset \(orbit" "$bin" view g.vdb --headless --path spiral --frames 2 -o bad

echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
