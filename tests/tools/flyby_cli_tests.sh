#!/usr/bin/env bash
# galaxyvdb flyby and grade end to end: sequences, path.json, resuming after a kill (or a deleted,
# truncated frame and a stale temporary) gives the same bytes as an uninterrupted run, frame ranges,
# the domemaster overlay, grading, and clear errors with no partial output.
# Usage: flyby_cli_tests.sh GALAXYVDB SCRATCH_DIR
set -u
bin=$1; dir=$2
src=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd) # the repository (for blender/)
lib=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)/cli_lib.sh
rm -rf "$dir"; mkdir -p "$dir"; cd "$dir" || exit 1
source "$lib"
same_frames() { # same_frames DIR_A DIR_B N: frame_00001..N byte-identical
  local k f
  for k in $(seq 1 "$3"); do
    f=$(printf 'frame_%05d.exr' "$k")
    cmp -s "$1/$f" "$2/$f" || return 1
  done
}
same_pixels() { # same_pixels DIR_A DIR_B N: frame_00001..N with identical pixels and the same galaxyvdb:flyby signature
  local k f
  for k in $(seq 1 "$3"); do
    f=$(printf 'frame_%05d.exr' "$k")
    idiff -fail 0 -warn 0 "$1/$f" "$2/$f" >/dev/null 2>&1 || return 1
    [ "$(oiiotool --info -v "$1/$f" | grep galaxyvdb:flyby)" = "$(oiiotool --info -v "$2/$f" | grep galaxyvdb:flyby)" ] || return 1
  done
}

for c in flyby grade; do "$bin" $c --help >/dev/null 2>&1 && ok || bad "$c --help"; done
synth32 "$bin" g.vdb && [ -s g.vdb ] || { bad "synth"; exit 1; }
F=(--width 40 --height 24 --threads 2)

# A sequence, its path.json, and the same frames again from that file.
"$bin" flyby g.vdb -o ref --path orbit --frames 6 "${F[@]}" 2>log.txt \
  && [ "$(ls ref/frame_*.exr | wc -l)" -eq 6 ] && [ -s ref/path.json ] && ok || bad "flyby orbit: $(cat log.txt)"
grep -q "ETA" log.txt && ok || bad "progress with ETA on stderr"
/usr/bin/python3 -c "import json; j=json.load(open('ref/path.json')); assert j['format']=='galaxyvdb-camera-path' and len(j['keyframes'])==17 and j['loop']" \
  && ok || bad "path.json content"
oiiotool --info -v ref/frame_00003.exr 2>/dev/null | grep -q "galaxyvdb:flyby" && ok || bad "frames carry their signature"
oiiotool --info ref/frame_00001.exr 2>/dev/null | grep -q "40 x  *24" && ok || bad "frame size"
cmp -s ref/frame_00001.exr ref/frame_00002.exr && bad "frames 1 and 2 identical (camera not moving)" || ok
# (The same pixels and signature: the frames' command lines differ, --path orbit and --path ref/path.json.)
"$bin" flyby g.vdb -o fromfile --path ref/path.json --frames 6 "${F[@]}" -q && same_pixels ref fromfile 6 \
  && ok || bad "path file gives the preset's frames"

# Resume, simulated: delete one frame, truncate another, leave a stale temporary.
cp -r ref resumed
rm resumed/frame_00002.exr
head -c 200 ref/frame_00004.exr > resumed/frame_00004.exr
echo partial > resumed/.frame_00005.tmp99999.exr
"$bin" flyby g.vdb -o resumed --path orbit --frames 6 "${F[@]}" 2>log.txt
grep -q "2 rendered, 4 already complete" log.txt && ok || bad "resume re-renders exactly the missing and damaged frames: $(cat log.txt)"
same_frames ref resumed 6 && ok || bad "resumed frames are byte-identical"
[ -z "$(ls -A resumed | grep '^\.frame_')" ] && ok || bad "stale temporary removed"

# Resume after a real kill mid-sequence.
# 40 frames, killed once the second exists: however fast the machine, most are still to come.
"$bin" flyby g.vdb -o killed --path orbit --frames 40 --width 160 --height 96 --threads 1 -q &
pid=$!
for _ in $(seq 1 600); do [ -e killed/frame_00002.exr ] && break; sleep 0.02; done
kill -9 "$pid" 2>/dev/null; wait "$pid" 2>/dev/null
n=$(ls killed/frame_*.exr 2>/dev/null | wc -l)
[ "$n" -ge 1 ] && [ "$n" -lt 40 ] && ok || bad "kill mid-sequence left $n frames"
"$bin" flyby g.vdb -o killed --path orbit --frames 40 --width 160 --height 96 --threads 2 -q \
  && "$bin" flyby g.vdb -o unkilled --path orbit --frames 40 --width 160 --height 96 --threads 2 -q \
  && same_frames killed unkilled 40 && ok || bad "killed + resumed = uninterrupted"
[ -z "$(ls -A killed | grep '^\.frame_')" ] && ok || bad "no temporaries after resuming"

# --preview: half the size and twice the step, written into the frames; the final render then replaces every frame.
"$bin" flyby g.vdb -o preview --path orbit --frames 2 "${F[@]}" --preview -q \
  && oiiotool --info preview/frame_00001.exr | grep -Eq ": +20 x +12," \
  && [ "$(oiiotool --info -v preview/frame_00002.exr | grep 'galaxyvdb:step_voxels')" = '    galaxyvdb:step_voxels: "2.000000"' ] \
  && ok || bad "--preview frames are 20x12 at step 2: $(oiiotool --info -v preview/frame_00001.exr 2>&1 | grep -E 'x|step')"
"$bin" flyby g.vdb -o preview --path orbit --frames 2 "${F[@]}" 2>log.txt
grep -q "2 rendered, 0 already complete" log.txt && oiiotool --info preview/frame_00002.exr | grep -Eq ": +40 x +24," \
  && ok || bad "the final render replaces the preview: $(cat log.txt)"

# Changed settings re-render instead of mixing frames.
cp -r ref restep
"$bin" flyby g.vdb -o restep --path orbit --frames 6 "${F[@]}" --step 2 2>log.txt
grep -q "6 rendered, 0 already complete" log.txt && ok || bad "changed step re-renders: $(cat log.txt)"

# Frame ranges: two halves = the whole.
"$bin" flyby g.vdb -o split --path flythrough --frames 5 "${F[@]}" --start 1 --end 2 -q \
  && "$bin" flyby g.vdb -o split --path flythrough --frames 5 "${F[@]}" --start 3 -q \
  && "$bin" flyby g.vdb -o whole --path flythrough --frames 5 "${F[@]}" -q \
  && same_frames split whole 5 && ok || bad "split range = whole"
# The pure-Python reader for Blender (blender/galaxyvdb/camera_path.py) follows the same camera.
for k in 1 2 3 4 5; do
  t=$(oiiotool --info -v "whole/$(printf 'frame_%05d.exr' "$k")" | sed -n 's/.*galaxyvdb:time_s: "\(.*\)"/\1/p')
  cpp=$(oiiotool --info -v "whole/$(printf 'frame_%05d.exr' "$k")" | sed -n 's/.*galaxyvdb:camera: .*position (\([^)]*\)).*/\1/p')
  python3 "$src/blender/galaxyvdb/camera_path.py" whole/path.json "$t" | python3 -c "
import json, sys
p = json.loads(sys.stdin.read())['position']; c = [float(v) for v in '$cpp'.split(',')]
sys.exit(0 if all(abs(a - b) <= 1e-5 * max(1.0, abs(b)) for a, b in zip(p, c)) else 1)" \
    && ok || bad "Python path reader at frame $k (t = $t): C++ position ($cpp)"
done
"$bin" flyby g.vdb -o fps --path approach --fps 0.5 "${F[@]}" -q && [ "$(ls fps/frame_*.exr | wc -l)" -eq 11 ] \
  && ok || bad "--fps without --frames covers the path (20 s at 0.5 fps = 11 frames)"

# Domemaster and overlay.
"$bin" flyby g.vdb -o dome --path dome-tour --frames 2 --camera fisheye --width 64 --height 64 --overlay --threads 2 -q \
  && [ -s dome/overlay.png ] && oiiotool --info dome/overlay.png | grep -q "64 x  *64, 4 channel" \
  && oiiotool --info -v dome/frame_00001.exr | grep -q "domemaster tilt 15" && ok || bad "domemaster + overlay"
cat > fov45.json <<'JSON'
{"keyframes": [{"time": 0, "position": [0, -20, 5], "look_at": [0, 0, 0], "fov": 45},
               {"time": 1, "position": [0, -15, 5], "look_at": [0, 0, 0], "fov": 45}]}
JSON
"$bin" flyby g.vdb -o dome45 --path fov45.json --frames 1 --camera fisheye --width 16 --height 16 -q \
  && oiiotool --info -v dome45/frame_00001.exr | grep -q "fov 180 " && ok || bad "a domemaster ignores the path's perspective fov"
"$bin" flyby g.vdb -o persp45 --path fov45.json --frames 1 --width 16 --height 16 --fov 30 -q \
  && oiiotool --info -v persp45/frame_00001.exr | grep -q "fov 30 " && ok || bad "--fov overrides the path's fov"
"$bin" flyby g.vdb -o pathonly --path dome-tour --path-only && [ -s pathonly/path.json ] && [ -z "$(ls pathonly | grep frame_)" ] \
  && ok || bad "--path-only"

# Grading.
"$bin" grade ref/frame_0000[1-3].exr -o png -q && [ "$(ls png/*.png | wc -l)" -eq 3 ] \
  && oiiotool --info png/frame_00001.png | grep -q "uint8" && ok || bad "grade to 8-bit PNG"
"$bin" grade ref/frame_00001.exr -o tif --bits 16 --format tif --display "Display P3" --view Filmic --look "High Contrast" --exposure 2 -q \
  && oiiotool --info tif/frame_00001.tif | grep -q "uint16" && ok || bad "grade to 16-bit TIFF"
"$bin" grade ref/frame_00001.exr -o png2 -q && cmp -s png/frame_00001.png png2/frame_00001.png && ok || bad "grading twice is identical"
# One flag name for the colour config, as in render, recon and view; the old --config still works, the same.
cfg=$(cd "$(dirname "${BASH_SOURCE[0]}")/../../pipeline/ocio" && pwd)/config.ocio
"$bin" grade ref/frame_00001.exr -o png3 --ocio "$cfg" -q && cmp -s png/frame_00001.png png3/frame_00001.png && ok || bad "grade --ocio"
"$bin" grade ref/frame_00001.exr -o png4 --config "$cfg" -q && cmp -s png/frame_00001.png png4/frame_00001.png && ok || bad "grade --config (old name)"
if [ -n "$(command -v ffmpeg)" ]; then
  "$bin" grade ref/frame_*.exr -o mov --movie mov/orbit.mp4 --fps 6 -q && [ -s mov/orbit.mp4 ] && ok || bad "--movie"
  ffprobe -v error -show_entries stream=codec_name,nb_frames,pix_fmt -of compact mov/orbit.mp4 \
    | grep -q "codec_name=h264|pix_fmt=yuv420p|nb_frames=6" && ok || bad "movie: 6 H.264 yuv420p frames"
  [ -z "$(ls -A mov | grep '^\.' | grep -vx '\.galaxyvdb')" ] && ok || bad "movie: no scratch files left (the folder's .galaxyvdb marker aside)"
  "$bin" flyby g.vdb -o odd --path orbit --frames 2 --width 21 --height 13 -q && "$bin" grade odd/frame_*.exr -o odd --movie odd/odd.mp4 -q \
    && ffprobe -v error -show_entries stream=width,height -of compact odd/odd.mp4 | grep -q "width=22|height=14" && ok || bad "movie pads odd sizes"
else
  echo "note: ffmpeg not installed, --movie encoding not exercised"
fi

rm -f out.txt err.txt log.txt
echo '{"keyframes": [' > broken.json
echo '{"keyframes": [{"time": 0, "position": [0, 1, 0], "look_at": [0, 0, 0]}]}' > one.json
mkdir -p err_out
echo 'not an image' > text.exr
expect_error "bad path JSON" "galaxyvdb flyby: broken.json: bad JSON" "$bin" flyby g.vdb -o err_out --path broken.json --frames 2
expect_error "one keyframe" "one.json: a camera path needs at least 2 keyframes" "$bin" flyby g.vdb -o err_out --path one.json --frames 2
expect_error "unknown preset/file" "galaxyvdb flyby: --path spiral: neither a preset \(orbit, .*\) nor an existing camera path file" "$bin" flyby g.vdb -o err_out --path spiral --frames 2
expect_error "missing volume" "galaxyvdb flyby: nope.vdb: no such file" "$bin" flyby nope.vdb -o err_out --path orbit --frames 2
expect_error "negative frame count" "--frames: must be positive" "$bin" flyby g.vdb -o err_out --path orbit --frames -1
# 0 is no "default": --fps 0 and --frames 0 once rendered 576 frames at 24 fps; now flag errors (exit 2), as NaN is.
expect_error "zero fps" "--fps: must be positive .*got 0" "$bin" flyby g.vdb -o err_out --path orbit --fps 0
expect_error "zero frames" "--frames: must be positive .*got 0" "$bin" flyby g.vdb -o err_out --path orbit --frames 0
expect_error "NaN exposure" "--exposure: must be a finite number, got nan" "$bin" render g.vdb -o err.exr --exposure nan
for args in "flyby g.vdb -o err_out --path orbit --fps 0" "render g.vdb -o err.exr --width abc" "frobnicate" "frobnicate --help" "render"; do
  "$bin" $args >/dev/null 2>err.txt; rc=$?
  [ $rc -eq 2 ] && ok || bad "flag error '$args' exited $rc, not 2 (README: flag errors exit 2)"
done
"$bin" rendr >/dev/null 2>err.txt; grep -q "unknown command 'rendr'; did you mean 'render'?" err.txt && ok || bad "unknown command: $(cat err.txt)"
expect_error "bad range" "frame range 3..9 is not within 1..4" "$bin" flyby g.vdb -o err_out --path orbit --frames 4 --start 3 --end 9
expect_error "non-square dome" "a domemaster frame is square" "$bin" flyby g.vdb -o err_out --path orbit --frames 2 --camera fisheye --width 64 --height 32
expect_error "overlay without dome" "--overlay needs --camera fisheye" "$bin" flyby g.vdb -o err_out --path orbit --frames 2 --overlay
expect_error "ortho flyby" "perspective or fisheye" "$bin" flyby g.vdb -o err_out --path orbit --frames 2 --camera ortho
expect_error "bad tilt" "dome tilt must be in \[0, 90\]" "$bin" flyby g.vdb -o err_out --path orbit --frames 2 --camera fisheye --width 16 --height 16 --tilt 120
expect_error "grade unknown view" "has no view 'ACES' \(available: Standard, Filmic, Raw\)" "$bin" grade ref/frame_00001.exr -o err_out --view ACES
expect_error "grade unknown display" "has no display 'Rec.2020' \(available: sRGB, Display P3\)" "$bin" grade ref/frame_00001.exr -o err_out --display Rec.2020
expect_error "grade unknown look" "has no look 'Punchy' \(available: High Contrast, Low Contrast\)" "$bin" grade ref/frame_00001.exr -o err_out --look Punchy
expect_error "grade bad bits" "--bits must be 8 or 16" "$bin" grade ref/frame_00001.exr -o err_out --bits 12
expect_error "grade missing input" "galaxyvdb grade: nope.exr: no such file" "$bin" grade nope.exr -o err_out
expect_error "grade not an exr" "galaxyvdb grade: text.exr: cannot open image" "$bin" grade text.exr -o err_out
expect_error "movie without ffmpeg" "needs ffmpeg, which is not on PATH \(install the Debian package ffmpeg\)" \
  env GALAXYVDB_FFMPEG=/nonexistent/ffmpeg "$bin" grade ref/frame_00001.exr -o err_out --movie err_out/m.mp4
expect_error "grade --movie .gif" "m.gif: --movie writes H.264 and needs the extension .mp4, .mov, .m4v or .mkv" \
  "$bin" grade ref/frame_00001.exr -o err_out --movie err_out/m.gif
expect_error "grade with an \$OCIO that does not exist" "no-such.ocio" env OCIO="$dir/no-such.ocio" "$bin" grade ref/frame_00001.exr -o err_out

# Ctrl-C (SIGINT) during a sequence (issue 22): exit 130 with one line saying what was kept; the frames written are
# complete, and the same command renders the rest (it exited 130 silently before).
"$bin" flyby g.vdb -o intr --path orbit --frames 40 --width 96 --height 96 --camera perspective 2>intr.err & pid=$!
for i in $(seq 600); do [ -e intr/frame_00002.exr ] && break; sleep 0.1; done
kill -INT $pid; wait $pid; rc=$?
[ $rc -eq 130 ] && grep -qE "^galaxyvdb flyby: interrupted before frame [0-9]+: [0-9]+ frame\(s\) rendered in this run, every frame written is complete and kept" intr.err \
  && ok || bad "flyby interrupt: rc $rc, stderr '$(tail -2 intr.err)'"
n=$(ls intr/frame_*.exr 2>/dev/null | wc -l)
[ "$n" -ge 2 ] && [ "$n" -lt 40 ] && ! ls -a intr | grep -q '\.tmp' && ok || bad "after the interrupt: $n frames, $(ls -a intr | tr '\n' ' ')"
"$bin" flyby g.vdb -o intr --path orbit --frames 40 --width 96 --height 96 --camera perspective -q 2>/dev/null && \
  [ "$(ls intr/frame_*.exr | wc -l)" -eq 40 ] && ok || bad "the rerun after an interrupt did not finish the sequence"

# One writer at a time: a folder another run holds (its lock taken with flock) is refused at once, naming
# the holder, and nothing is written into it; the same for a part of a sequence (parts share a folder with
# each other, as batch's Slurm tasks do: Cli.Batch.Slurm) and for grade.
mkdir -p held && printf 'flyby (pid 4242)\n' > held/.galaxyvdb.lock
( flock held/.galaxyvdb.lock sleep 20 ) & holder=$!
# Until the holder has the lock (a fixed sleep was not always enough on a loaded machine).
for _ in $(seq 1 200); do flock -n held/.galaxyvdb.lock true || break; sleep 0.05; done
expect_error "a folder another flyby is writing" "another galaxyvdb flyby \(pid 4242\) is writing into this folder" \
  "$bin" flyby g.vdb -o held --path orbit --frames 2 --width 32 --height 32
expect_error "a part (--start/--end) of a folder a whole run holds" "another galaxyvdb flyby \\(pid 4242\\) is writing into this folder" \
  "$bin" flyby g.vdb -o held --path orbit --frames 4 --start 2 --end 3 --width 32 --height 32
expect_error "a folder another grade is writing" "another galaxyvdb flyby \(pid 4242\) is writing into this folder" \
  "$bin" grade "$(ls intr/frame_*.exr | head -1)" -o held
kill "$holder" 2>/dev/null; wait "$holder" 2>/dev/null
[ -z "$(ls held)" ] && ok || bad "files written into a held folder: $(ls held)"

echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
