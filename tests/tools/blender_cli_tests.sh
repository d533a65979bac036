#!/usr/bin/env bash
# Blender/Cycles end to end: the add-on in headless Blender, `galaxyvdb blender render`
# against `galaxyvdb render` (the CPU reference), the physical material, the domemaster fisheye, and
# bad input. Skips (77) only when Blender is not installed.
#   blender_cli_tests.sh GALAXYVDB SCRATCH SRC PART   PART: addon | parity | physical | fisheye | errors | resume | concurrent
set -uo pipefail
G=$1; T=$2; SRC=$3; PART=$4
PY=/usr/bin/python3 # Debian's modules (pyopenvdb, OpenImageIO, numpy) load only under this Python
BLENDER=${GALAXYVDB_BLENDER:-$(command -v blender || true)}
if [ -z "$BLENDER" ]; then echo "SKIP: Blender is not installed (apt-get install blender python3-openvdb)"; exit 77; fi
rm -rf "$T"; mkdir -p "$T"; cd "$T" || exit 1
source "$SRC/tests/tools/cli_lib.sh"
IMG="$PY $SRC/tests/blender/images.py"

"$G" synth -o s.vdb --resolution 64 --bake-emission --table-photons 20000 -q 2>/dev/null || "$G" synth -o s.vdb --resolution 64 --bake-emission --table-photons 20000 >/dev/null 2>&1

case $PART in
addon)
  "$G" flyby s.vdb -o orbit --path orbit --path-only -q || bad "flyby --path-only"
  for cam in perspective fisheye; do
    "$G" blender render s.vdb -o "jobs/$cam" --camera $cam --path orbit/path.json --frames 5 --width 64 --height 64 --job-only -q \
      || bad "blender render --job-only $cam"
  done
  "$BLENDER" -b --factory-startup --python-exit-code 1 -P "$SRC/tests/blender/blender_addon_tests.py" -- \
    "$SRC/blender" "$T/s.vdb" "$T/addon" "$T/orbit/path.json" "$T/jobs" >addon.log 2>&1 && ok || { tail -30 addon.log; bad "add-on tests in Blender"; }
  # One test by name, on its own fresh scene (as when one fails and is rerun alone).
  "$BLENDER" -b --factory-startup --python-exit-code 1 -P "$SRC/tests/blender/blender_addon_tests.py" -- \
    "$SRC/blender" "$T/s.vdb" "$T/addon1" "$T/orbit/path.json" "$T/jobs" Addon.test_world_bounds_are_the_grids_bounds_times_the_scale >one.log 2>&1 &&
    grep -q "^Ran 1 test" one.log && ok || { tail -20 one.log; bad "one add-on test by name"; }
  $PY "$SRC/tests/blender/test_addon_pure.py" "$G" "$T/pure" >pure.log 2>&1 && ok || { tail -30 pure.log; bad "pure-Python add-on tests"; }
  # The zip installs and enables in a Blender as a user would (Preferences > Add-ons > Install), here
  # into a private user folder, and its import operator works.
  bash "$SRC/pipeline/addon_zip.sh" "$T/addon.zip" >/dev/null || bad "addon_zip.sh"
  BLENDER_USER_SCRIPTS=$T/user_scripts BLENDER_USER_CONFIG=$T/user_config "$BLENDER" -b --factory-startup --python-exit-code 1 --python-expr "
import bpy
bpy.ops.preferences.addon_install(filepath='$T/addon.zip')
bpy.ops.preferences.addon_enable(module='galaxyvdb')
bpy.ops.import_scene.galaxyvdb(filepath='$T/s.vdb')
assert [o.type for o in bpy.context.scene.objects].count('VOLUME') == 1
" >zip.log 2>&1 && ok || { tail -20 zip.log; bad "the add-on zip does not install and import"; }
  ;;
parity)
  # Cycles averages each pixel over its area; galaxyvdb render samples pixel centres: the reference is
  # galaxyvdb render at 4x the size, box-averaged to 64x64 (images.py).
  "$G" render s.vdb -o ref_face.exr --width 256 --height 256 -q
  "$G" blender render s.vdb -o face --width 64 --height 64 --samples 16 -q 2>blender_face.err || { cat blender_face.err; bad "blender render face-on"; }
  $IMG relrms ref_face.exr face/frame_00001.exr 0.02 && ok || bad "face-on ortho 64x64: Cycles match vs galaxyvdb render above 2% relative RMS"
  "$G" render s.vdb -o ref_p60.exr --camera perspective --inclination 60 --width 256 --height 256 -q
  "$G" blender render s.vdb -o p60 --camera perspective --inclination 60 --width 64 --height 64 --samples 16 -q 2>/dev/null || bad "blender render perspective"
  $IMG relrms ref_p60.exr p60/frame_00001.exr 0.02 && ok || bad "perspective 60 degrees 64x64: above 2% relative RMS"
  # A file without the emission grid is baked on the fly, in the output's staging folder, then removed.
  "$G" synth -o plain.vdb --resolution 64 --table-photons 20000 >/dev/null 2>&1
  "$G" blender render plain.vdb -o plain --width 64 --height 64 --samples 16 -q 2>/dev/null || bad "blender render of an unbaked file"
  $IMG relrms ref_face.exr plain/frame_00001.exr 0.02 >/dev/null && ok || bad "unbaked file: not the same image"
  [ "$(ls -A plain)" = "$(printf '.galaxyvdb\nframe_00001.exr')" ] && ok || bad "plain/ holds $(ls -A plain | tr '\n' ' ')"
  # galaxyvdb bake adds the same emission grid synth --bake-emission writes: the same Cycles image.
  "$G" bake plain.vdb -o baked.vdb -q || bad "bake"
  "$G" info --json baked.vdb | $PY -c "import json,sys; g={x['name']: x for x in json.load(sys.stdin)['grids']}; sys.exit(0 if g['emission']['type'] == 'vec3s' and g['emission']['active_voxels'] >= g['illumination']['active_voxels'] else 1)" \
    && ok || bad "bake: no vec3 emission grid over the illumination's voxels"
  "$G" blender render baked.vdb -o baked --width 64 --height 64 --samples 16 -q 2>/dev/null || bad "blender render of a baked file"
  $IMG relrms face/frame_00001.exr baked/frame_00001.exr 0.001 >/dev/null && ok || bad "baked file: not the image of synth --bake-emission"
  # The frames carry galaxyvdb's attributes, like flyby's.
  oiiotool --info -v face/frame_00001.exr | grep -q "galaxyvdb:renderer.*Cycles" && ok || bad "frame lacks galaxyvdb:renderer"
  # --png, as render has: a display-referred PNG beside each frame, the pixels grade makes of it; a rerun with the
  # same settings renders nothing and writes the PNGs from the EXRs.
  "$G" blender render s.vdb -o face --width 64 --height 64 --samples 16 --png 2>png.err && grep -q "already complete" png.err \
    && ok || bad "rerun with --png: $(cat png.err)"
  "$G" grade face/frame_00001.exr -o graded -q && oiiotool face/frame_00001.png graded/frame_00001.png --diff --fail 0.004 >/dev/null \
    && ok || bad "blender render --png: not grade's picture of the frame"
  "$G" blender render s.vdb -o png2 --camera perspective --inclination 60 --width 64 --height 64 --samples 4 --png -q 2>/dev/null \
    && [ "$(ls png2 | tr '\n' ' ')" = "frame_00001.exr frame_00001.png " ] && ok || bad "png2 holds $(ls png2 | tr '\n' ' ')"
  ;;
physical)
  "$G" blender render s.vdb -o phys --material physical --width 64 --height 64 --samples 32 -q 2>/dev/null || bad "physical render"
  "$G" blender render s.vdb -o match --width 64 --height 64 --samples 16 -q 2>/dev/null || bad "match render"
  out=$($IMG compare match/frame_00001.exr phys/frame_00001.exr) && ok || bad "physical frame unreadable or not finite"
  echo "physical vs match: $out"
  # Plausible: brighter than match (the stars emit L_ill per voxel length, more than the match model's
  # (eps + P) L_ill), but not wildly (both see the same dust).
  echo "$out" | $PY -c "import sys,re; v=[float(x) for x in re.findall(r'R ([0-9.]+) G ([0-9.]+) B ([0-9.]+)', sys.stdin.read())[0]]; sys.exit(0 if all(1.0 < x < 20.0 for x in v) else 1)" \
    && ok || bad "physical brightness not in (1, 20) x match: $out"
  # The star-colour map as a plane (what recon writes: an image texture in Blender) and as the 3D map of earlier
  # files (a grid attribute), the same colours: the same physical image up to Cycles' noise (1.2% at 32 samples,
  # 0.45% at 256), and not the image without colours (21%). The match material bakes the plane as the CPU does.
  "$G" synth -o plain.vdb --resolution 64 --table-photons 20000 >/dev/null 2>&1
  $PY "$SRC/tests/blender/make_colour_maps.py" plain.vdb plane.vdb map.vdb || bad "make_colour_maps"
  for f in plain plane map; do
    "$G" blender render $f.vdb -o phys_$f --material physical --camera perspective --inclination 60 --width 64 --height 64 --samples 32 -q 2>/dev/null \
      || bad "physical render of $f.vdb"
  done
  $IMG relrms phys_map/frame_00001.exr phys_plane/frame_00001.exr 0.02 && ok || bad "physical: the plane's colours are not the 3D map's"
  ! $IMG relrms phys_plain/frame_00001.exr phys_plane/frame_00001.exr 0.1 >/dev/null && ok || bad "physical: the plane's colours change nothing"
  "$G" render plane.vdb -o ref_plane.exr --camera perspective --inclination 60 --width 256 --height 256 -q
  "$G" blender render plane.vdb -o match_plane --camera perspective --inclination 60 --width 64 --height 64 --samples 16 -q 2>/dev/null \
    || bad "match render of plane.vdb"
  $IMG relrms ref_plane.exr match_plane/frame_00001.exr 0.02 && ok || bad "match with the plane: above 2% relative RMS from galaxyvdb render"
  ;;
fisheye)
  # Three blobs around the camera: red in front (+y), green on its left (-x), blue at the zenith (+z).
  "$G" synth -o tpl.vdb --resolution 16 --table-photons 2000 >/dev/null 2>&1
  $PY "$SRC/tests/blender/make_blobs.py" blobs.vdb tpl.vdb || bad "make_blobs"
  cat > still.json <<'EOF'
{"name": "still", "keyframes": [{"time": 0, "position": [0, 0, 0], "look_at": [0, 1, 0], "up": [0, 0, 1], "fov": 60},
 {"time": 1, "position": [0, 0, 0.0001], "look_at": [0, 1, 0.0001], "up": [0, 0, 1], "fov": 60}]}
EOF
  "$G" flyby blobs.vdb -o cpu --camera fisheye --path still.json --frames 1 --width 128 --height 128 -q || bad "flyby fisheye"
  "$G" blender render blobs.vdb -o cyc --camera fisheye --path still.json --frames 1 --width 128 --height 128 --samples 16 -q 2>/dev/null || bad "blender fisheye"
  $IMG centroids cpu/frame_00001.exr cyc/frame_00001.exr 1.0 && ok || bad "fisheye blobs more than 1 px apart"
  # And where the domemaster convention puts them (tilt 15): front below the centre, left on the left
  # rim, the zenith 15 degrees above the centre (r = theta / 90 x 64 px).
  $PY - cyc/frame_00001.exr <<'EOF' && ok || bad "fisheye blobs not where the dome convention puts them"
import sys, numpy as np, OpenImageIO as oiio
a = oiio.ImageBuf(sys.argv[1]).get_pixels(oiio.FLOAT)[..., :3]
y, x = np.mgrid[0:128, 0:128] + 0.5
c = [((a[..., k] * x).sum() / a[..., k].sum(), (a[..., k] * y).sum() / a[..., k].sum()) for k in range(3)]
want = [(64, 64 + 75 / 90 * 64), (64 - 64, 64), (64, 64 - 15 / 90 * 64)]  # red, green (rim), blue
err = [np.hypot(g[0] - w[0], g[1] - w[1]) for g, w in zip(c, want)]
print("dome positions", [tuple(round(v, 1) for v in g) for g in c], "errors px", [round(e, 1) for e in err])
sys.exit(0 if err[0] < 2 and err[2] < 2 and err[1] < 4 else 1)  # green sits half outside the rim
EOF
  ;;
errors)
  expect_error "no blender" "Blender '.*nope' .* is not an executable" env GALAXYVDB_BLENDER=$T/nope "$G" blender render s.vdb -o e1
  expect_error "no blender on PATH" "Blender not found" env -u GALAXYVDB_BLENDER PATH=/nonexistent "$G" blender render s.vdb -o e2
  expect_error "missing OCIO" "OCIO config .*missing.ocio not found" env OCIO=$T/missing.ocio "$G" blender render s.vdb -o e3
  printf 'garbage' > bad.vdb
  expect_error "bad VDB" "bad.vdb: not a VDB file" "$G" blender render bad.vdb -o e4
  $PY -c "
import pyopenvdb as v; g = v.FloatGrid(); g.name = 'density'; g.getAccessor().setValueOn((0, 0, 0), 1.0)
v.write('noill.vdb', grids=[g], metadata=dict(v.readMetadata('s.vdb')))"
  expect_error "missing grid" "noill.vdb: .*illumination" "$G" blender render noill.vdb -o e5
  expect_error "bad material" "--material must be match or physical" "$G" blender render s.vdb -o e6 --material glass
  expect_error "non-square fisheye" "square" "$G" blender render s.vdb -o e7 --camera fisheye --width 64 --height 32
  expect_error "frames without path" "--frames and --fps need --path" "$G" blender render s.vdb -o e8 --frames 3
  expect_error "unknown flag" "galaxyvdb blender render: unknown option --sample; did you mean --samples" "$G" blender render s.vdb -o e9 --sample 3
  # Blender itself failing (a fake Blender that exits 1): a clear message and no frame.
  printf '#!/bin/sh\necho "Error: Cycles exploded" >&2\nexit 1\n' > fake-blender; chmod +x fake-blender
  mkdir -p e10; "$G" flyby s.vdb -o e10 --path orbit --path-only -q # a galaxyvdb folder: it may be written into
  before=$(ls -A e10)
  if GALAXYVDB_BLENDER=$T/fake-blender "$G" blender render s.vdb -o e10 --width 32 --height 32 -q 2>err.txt; then bad "fake blender: exit 0"; else ok; fi
  grep -q "Blender failed (exit status 1); no frame written" err.txt && ok || bad "fake blender: message '$(cat err.txt)'"
  [ "$(ls -A e10)" = "$before" ] && ok || bad "fake blender left: $(ls -A e10 | tr '\n' ' ')"
  # ... and into a new folder: nothing is left, not even the folder.
  expect_error "fake blender, new folder" "Blender failed" env GALAXYVDB_BLENDER=$T/fake-blender "$G" blender render s.vdb -o e11 --width 32 --height 32 -q
  [ ! -e e11 ] && ok || bad "fake blender left the new folder e11"
  # A foreign folder is refused.
  mkdir -p mine; echo keep > mine/notes.txt
  expect_error "foreign folder" "not written by galaxyvdb" "$G" blender render s.vdb -o mine
  # A DIR written with a leading "//" (POSIX: "/"; Blender: relative to its cwd) lands where POSIX says (issue 19).
  mkdir -p cwd; (cd cwd && "$G" blender render "/$T/s.vdb" -o "/$T/dbl" --width 16 --height 16 --samples 1 -q) 2>dbl.err \
    && [ -s "$T/dbl/frame_00001.exr" ] && ok || bad "-o //DIR: $(cat dbl.err; ls "$T/dbl" 2>&1)"
  ;;
resume)
  # A sequence renders only what is missing or was rendered otherwise (each frame's galaxyvdb:flyby signature),
  # and frames appear while Blender renders the next; a Blender that dies keeps the frames it finished.
  B="s.vdb -o seq --camera perspective --path orbit --frames 3 --width 32 --height 32"; A="$B --samples 4"
  "$G" blender render $A 2>run1.err && ok || { tail -5 run1.err; bad "first run"; }
  [ "$(ls -A seq | tr '\n' ' ')" = ".galaxyvdb frame_00001.exr frame_00002.exr frame_00003.exr " ] && ok || bad "seq holds $(ls -A seq | tr '\n' ' ')"
  grep -q "blender: frame 1/3 written; 2 left" run1.err && ok || bad "no per-frame progress: $(grep '^blender' run1.err)"
  md5() { md5sum "$1/frame_0000$2.exr" | cut -d' ' -f1; }
  m1=$(md5 seq 1); m2=$(md5 seq 2); m3=$(md5 seq 3)
  "$G" blender render $A 2>run2.err && ok || bad "second run"
  grep -q "all 3 frame(s) already complete" run2.err && ok || bad "rerun: $(grep '^blender' run2.err)"
  [ "$(md5 seq 1)$(md5 seq 2)$(md5 seq 3)" = "$m1$m2$m3" ] && ok || bad "rerun rewrote frames"
  rm seq/frame_00002.exr
  "$G" blender render $A 2>run3.err && ok || bad "third run"
  grep -q "1 of 3 frame(s) to render" run3.err && ok || bad "after removing frame 2: $(grep '^blender' run3.err)"
  [ "$(md5 seq 1)$(md5 seq 3)" = "$m1$m3" ] && [ -f seq/frame_00002.exr ] && ok || bad "frames 1 and 3 rewritten, or frame 2 missing"
  "$G" blender render $B --samples 8 2>run4.err && ok || bad "run with other samples"
  grep -q "3 of 3 frame(s) to render" run4.err && ok || bad "other samples did not re-render: $(grep '^blender' run4.err)"
  # A Blender that finishes one frame, then dies: that frame is written (complete), the message says so, the
  # staging folder is gone, and the next run renders the other two.
  printf '%s\n' "#!$PY" "import json, shutil, sys, time" \
    "job = json.load(open(sys.argv[sys.argv.index('--') + 1]))" \
    "shutil.copy('$T/seq/frame_00001.exr', job['frames'][0]['file'])" \
    "time.sleep(1.0)" "sys.stderr.write('Error: out of memory')" "sys.exit(3)" > dying-blender
  chmod +x dying-blender
  D="${A/-o seq/-o dying}"
  if GALAXYVDB_BLENDER=$T/dying-blender "$G" blender render $D 2>dying.err; then bad "dying blender: exit 0"; else ok; fi
  grep -q "Blender failed (exit status 3); 1 of 3 frame(s) written, each complete (a rerun renders the rest)" dying.err && ok || bad "dying blender: $(cat dying.err)"
  [ "$(ls -A dying | tr '\n' ' ')" = ".galaxyvdb frame_00001.exr " ] && ok || bad "dying blender left $(ls -A dying | tr '\n' ' ')"
  "$G" blender render $D 2>run5.err && ok || bad "resume after the dying blender"
  # Ctrl-C (issue 22): a stand-in Blender that finishes one frame, then works on; SIGINT to galaxyvdb stops it, keeps
  # the frame, removes the staging folder and exits 130 with one line saying so (it exited 130 silently, staging left).
  printf '%s\n' "#!$PY" "import json, shutil, sys, time" \
    "job = json.load(open(sys.argv[sys.argv.index('--') + 1]))" \
    "shutil.copy('$T/seq/frame_00001.exr', job['frames'][0]['file'])" \
    "time.sleep(60)" > slow-blender
  chmod +x slow-blender
  S="${A/-o seq/-o slow}"
  GALAXYVDB_BLENDER=$T/slow-blender "$G" blender render $S 2>slow.err & pid=$!
  for i in $(seq 300); do [ -e slow/frame_00001.exr ] && break; sleep 0.1; done
  kill -INT $pid; wait $pid; rc=$?
  [ $rc -eq 130 ] && grep -q "^galaxyvdb blender render: interrupted: 1 of 3 frame(s) written, each complete, and kept in" slow.err \
    && ok || bad "blender interrupt: rc $rc, $(tail -2 slow.err)"
  [ "$(ls -A slow | tr '\n' ' ')" = ".galaxyvdb frame_00001.exr " ] && ok || bad "after the interrupt: $(ls -A slow | tr '\n' ' ')"
  pgrep -f "$T/slow-blender" >/dev/null && bad "the stand-in Blender still runs" || ok
  grep -q "2 of 3 frame(s) to render" run5.err && ok || bad "resume after the dying blender: $(grep '^blender' run5.err)"
  ;;
concurrent)
  # Two runs into one DIR (issue 19, hole 3): while the first renders (its staging folder, of its own name, is
  # there), the second is refused at once, naming the first's pid, and deletes nothing; the first's frames survive.
  A="s.vdb -o two --camera perspective --path orbit --frames 3 --width 32 --height 32 --samples 4"
  "$G" blender render $A -q 2>first.err & first=$!
  for _ in $(seq 600); do compgen -G "two/.blender_staging*" >/dev/null && break; sleep 0.1; done
  [ -d "two/.blender_staging-$first" ] && ok || bad "the first run has no staging folder two/.blender_staging-$first: $(ls -A two 2>&1)"
  if "$G" blender render $A -q 2>second.err; then bad "the second run into two/: exit 0"; else ok; fi
  grep -q "two: another galaxyvdb blender render (pid $first) is writing into this folder" second.err && ok \
    || bad "the second run's message: '$(cat second.err)'"
  wait $first && ok || bad "the first run failed: $(tail -5 first.err)"
  [ "$(ls -A two | tr '\n' ' ')" = ".galaxyvdb frame_00001.exr frame_00002.exr frame_00003.exr " ] && ok || bad "two/ holds $(ls -A two | tr '\n' ' ')"
  # A failing run into that folder deletes none of its frames, and removes a staging folder a killed run left.
  mkdir two/.blender_staging-2147483646
  printf '#!/bin/sh\nexit 1\n' > fake-blender; chmod +x fake-blender
  if GALAXYVDB_BLENDER=$T/fake-blender "$G" blender render ${A/--samples 4/--samples 5} -q 2>fail.err; then bad "fake blender: exit 0"; else ok; fi
  [ "$(ls -A two | tr '\n' ' ')" = ".galaxyvdb frame_00001.exr frame_00002.exr frame_00003.exr " ] && ok || bad "after a failing run two/ holds $(ls -A two | tr '\n' ' ')"
  ;;
*) echo "unknown part $PART"; exit 2 ;;
esac
finish "blender $PART"
