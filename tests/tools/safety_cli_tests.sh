#!/usr/bin/env bash
# Nothing lost, nothing partial: a folder galaxyvdb did not write survives every folder
# output unless --force; a bad option or a job too large for memory is refused before any output;
# `render -o` takes .exr only; `grade` takes EXRs only; an --inclination beyond the limit names it.
# Usage: safety_cli_tests.sh GALAXYVDB SCRATCH_DIR PART
#   PART: FolderOutputs | NothingPartial | MemoryBeforeAllocation | RenderOutputIsExr |
#         GradeRefusesNonExr | InclinationLimit | FrameProvenance | FpsAgree | DomeSubject | ReconEta | Report
set -u
bin=$1; dir=$2; part=$3
lib=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)/cli_lib.sh
rm -rf "$dir"; mkdir -p "$dir"; cd "$dir" || exit 1
source "$lib"

synth32 "$bin" g.vdb && [ -s g.vdb ] || { echo "FAIL: synth"; exit 1; }
F=(--width 24 --height 16 --threads 2 -q)
# foreign NAME: a folder of someone else's (notes.txt, sub/a.txt)
foreign() { mkdir -p "$1/sub"; echo mine > "$1/notes.txt"; echo "also mine" > "$1/sub/a.txt"; }
intact() { [ "$(cat "$1/notes.txt")" = mine ] && [ "$(cat "$1/sub/a.txt")" = "also mine" ]; }
# Address space for the memory tests: ordinary jobs fit, a 65536^2 image (48 GiB of floats) does not.
# (A command, not a function: expect_error runs it through timeout.)
limited=(bash -c 'ulimit -v 8388608 && exec "$@"' limited)
# gpu_expect_error NAME PATTERN CMD...: expect_error for a check of `view` or `flyby --gpu`; in a build
# without GPU support (ctest sets GALAXYVDB_WITH_GPU=OFF) CMD must instead refuse, naming the build option.
gpu_expect_error() {
  if [ "${GALAXYVDB_WITH_GPU:-ON}" = OFF ]; then
    local name=$1; shift 2
    expect_error "$name (built without GPU support)" "built without GPU support \(GALAXYVDB_WITH_GPU=OFF\)" "$@"
  else expect_error "$@"; fi
}

case $part in
FolderOutputs)
  "$bin" render g.vdb -o v.exr --png v.png --inclination 40 --width 64 --height 64 -q || bad "render the recon input"
  R=(--visible v.png --quality draft --map-res 16 -q)
  rm -f out.txt err.txt
  # recon: a foreign folder is refused before the work and left as it was.
  foreign mine
  expect_error "recon -o a foreign folder" "galaxyvdb recon: mine: .*not written by galaxyvdb.*notes.txt, sub.*; pass --force to replace it" \
    "$bin" recon "${R[@]}" -o mine
  intact mine && ok || bad "recon changed a foreign folder"
  # ... an empty or missing folder is fine, and recon replaces its own folder whole.
  mkdir empty
  "$bin" recon "${R[@]}" -o empty && [ -s empty/fit.json ] && ok || bad "recon -o an empty folder"
  "$bin" recon "${R[@]}" -o own && [ -s own/fit.json ] && [ -s own/.galaxyvdb ] && ok || bad "recon -o a new folder"
  echo stale > own/stale.txt
  "$bin" recon "${R[@]}" -o own && [ -s own/galaxy.vdb ] && [ ! -e own/stale.txt ] && ok || bad "recon replaces its own folder"
  # ... and one written before the marker (fit.json says "galaxyvdb": "recon").
  cp -r own legacy && rm legacy/.galaxyvdb && echo stale > legacy/stale.txt
  "$bin" recon "${R[@]}" -o legacy && [ ! -e legacy/stale.txt ] && ok || bad "recon replaces an unmarked recon folder"
  # --force replaces a foreign folder, atomically (no temporary or old folder left beside it).
  foreign forced
  "$bin" recon "${R[@]}" -o forced --force && [ -s forced/fit.json ] && [ ! -e forced/notes.txt ] && ok || bad "recon --force"
  ls -a | grep -qE "\.forced\.(tmp|old)-" && bad "recon --force left a temporary folder" || ok
  # A file is not a folder, with or without --force.
  echo "a file" > afile
  expect_error "recon -o a file" "afile: exists and is not a folder" "$bin" recon "${R[@]}" -o afile --force

  # flyby: refuses a foreign folder, writes into it with --force (deleting nothing) ...
  foreign fmine
  expect_error "flyby -o a foreign folder" "galaxyvdb flyby: fmine: .*not written by galaxyvdb.*; pass --force to write into it anyway" \
    "$bin" flyby g.vdb -o fmine --path orbit --frames 2 "${F[@]}"
  "$bin" flyby g.vdb -o fmine --path orbit --frames 2 "${F[@]}" --force && [ -s fmine/frame_00002.exr ] && intact fmine \
    && ok || bad "flyby --force writes into a foreign folder, deleting nothing"
  # ... resumes in its own folder, also one written before the marker.
  "$bin" flyby g.vdb -o fly --path orbit --frames 3 "${F[@]}" && [ -s fly/.galaxyvdb ] || bad "flyby"
  "$bin" flyby g.vdb -o fly --path orbit --frames 3 --width 24 --height 16 --threads 2 2>log.txt \
    && grep -q "0 rendered, 3 already complete" log.txt && ok || bad "flyby resumes in its own folder: $(cat log.txt)"
  cp -r fly oldfly && rm oldfly/.galaxyvdb
  "$bin" flyby g.vdb -o oldfly --path orbit --frames 3 --width 24 --height 16 --threads 2 2>log.txt \
    && grep -q "0 rendered, 3 already complete" log.txt && ok || bad "flyby resumes in an unmarked fly-by folder: $(cat log.txt)"
  # view --headless --path is a fly-by: the same rule, checked before OpenGL starts.
  rm -f out.txt err.txt log.txt
  foreign vmine
  gpu_expect_error "view --headless --path -o a foreign folder" "galaxyvdb view: vmine: .*not written by galaxyvdb.*pass --force" \
    "$bin" view g.vdb --headless --path orbit --frames 2 -o vmine --width 16 --height 16 -q
  intact vmine && ok || bad "view --path changed a foreign folder"

  # grade: refuses a foreign folder; writes beside a fly-by's frames; --force writes into a foreign one.
  foreign gmine
  expect_error "grade -o a foreign folder" "galaxyvdb grade: gmine: .*not written by galaxyvdb.*pass --force to write into it anyway" \
    "$bin" grade fly/frame_00001.exr -o gmine -q
  "$bin" grade fly/frame_00001.exr -o fly -q && [ -s fly/frame_00001.png ] && ok || bad "grade into a fly-by folder"
  "$bin" grade fly/frame_00001.exr -o graded -q && "$bin" grade fly/frame_00002.exr -o graded -q \
    && [ -s graded/frame_00001.png ] && [ -s graded/frame_00002.png ] && ok || bad "grade twice into its own folder"
  "$bin" grade fly/frame_00001.exr -o gmine --force -q && [ -s gmine/frame_00001.png ] && intact gmine \
    && ok || bad "grade --force writes into a foreign folder, deleting nothing"
  ;;

NothingPartial)
  "$bin" render g.vdb -o ref.exr "${F[@]}" || bad "render"
  mkdir -p err_out
  expect_error "render: a bad --view writes no EXR" "has no view 'Filmicc'" \
    "$bin" render g.vdb -o y.exr --png y.png --view Filmicc "${F[@]}"
  expect_error "render: a bad --display writes no EXR" "has no display 'Rec.2020'" \
    "$bin" render g.vdb -o y.exr --png y.png --display Rec.2020 "${F[@]}"
  expect_error "render: a bad --png extension writes no EXR" "y.jpg: display-referred images are written as .png, .tif or .tiff" \
    "$bin" render g.vdb -o y.exr --png y.jpg "${F[@]}"
  expect_error "render: --png into a missing folder writes no EXR" "no/y.png: output folder 'no' does not exist" \
    "$bin" render g.vdb -o y.exr --png no/y.png "${F[@]}"
  expect_error "flyby 65536^2 leaves no path.json" "needs about .* of memory" \
    "${limited[@]}" "$bin" flyby g.vdb -o big --path orbit --frames 2 --width 65536 --height 65536 -q
  expect_error "flyby 65536^2 into its folder leaves no path.json" "needs about .* of memory" \
    "${limited[@]}" "$bin" flyby g.vdb -o err_out --path orbit --frames 2 --width 65536 --height 65536 -q
  expect_error "grade: --movie into a missing folder writes no image" "no/m.mp4: output folder 'no' does not exist" \
    "$bin" grade ref.exr -o graded --movie no/m.mp4 -q
  expect_error "grade: a bad --view writes nothing" "has no view 'Filmicc'" "$bin" grade ref.exr -o graded --view Filmicc -q
  gpu_expect_error "view --headless: a bad --view writes nothing" "has no view 'Filmicc'" \
    "$bin" view g.vdb --headless -o y.exr --png y.png --view Filmicc --width 16 --height 16 -q
  ;;

MemoryBeforeAllocation)
  "${limited[@]}" "$bin" render g.vdb -o small.exr --png small.png "${F[@]}" && [ -s small.exr ] \
    && ok || bad "an ordinary render fits the memory limit of these tests"
  rm -f out.txt err.txt
  expect_error "render 65536^2 is refused before allocating" \
    "galaxyvdb render: a render of 65536x65536 \(image buffers\) needs about [0-9.]+ GiB of memory, but only [0-9.]+ [GM]iB is available \(.*MemAvailable.*\)" \
    "${limited[@]}" "$bin" render g.vdb -o big.exr --width 65536 --height 65536 -q
  grep -q "bad_alloc" err.txt && bad "render: bad_alloc" || ok
  expect_error "render --png 65536^2 is refused" "needs about .* of memory" \
    "${limited[@]}" "$bin" render g.vdb -o big.exr --png big.png --width 65536 --height 65536 -q
  expect_error "flyby 65536^2 is refused before allocating" \
    "galaxyvdb flyby: a fly-by frame of 65536x65536 \(image buffers\) needs about .* of memory, but only .* is available" \
    "${limited[@]}" "$bin" flyby g.vdb -o big --path orbit --frames 2 --width 65536 --height 65536 -q
  gpu_expect_error "flyby --gpu 65536^2 is refused before OpenGL" "needs about .* of memory" \
    "${limited[@]}" "$bin" flyby g.vdb -o big --path orbit --frames 2 --width 65536 --height 65536 --gpu -q
  gpu_expect_error "view --headless 65536^2 is refused before OpenGL" \
    "galaxyvdb view: a headless frame of 65536x65536 \(image buffers\) needs about .* of memory" \
    "${limited[@]}" "$bin" view g.vdb --headless -o big.exr --width 65536 --height 65536 -q
  gpu_expect_error "view --headless --path 65536^2 is refused" "needs about .* of memory" \
    "${limited[@]}" "$bin" view g.vdb --headless --path orbit --frames 2 -o big --width 65536 --height 65536 -q
  ;;

RenderOutputIsExr)
  expect_error "render -o shot.png" "galaxyvdb render: shot.png: -o writes a scene-linear EXR .*--png shot.png" \
    "$bin" render g.vdb -o shot.png "${F[@]}"
  expect_error "render -o shot.tif" "shot.tif: -o writes a scene-linear EXR" "$bin" render g.vdb -o shot.tif "${F[@]}"
  gpu_expect_error "view --headless -o shot.png" "galaxyvdb view: shot.png: -o writes a scene-linear EXR" \
    "$bin" view g.vdb --headless -o shot.png --width 16 --height 16 -q
  "$bin" render g.vdb -o shot.EXR "${F[@]}" && [ -s shot.EXR ] && ok || bad "render -o shot.EXR (any case)"
  ;;

GradeRefusesNonExr)
  "$bin" render g.vdb -o f.exr --png f.png "${F[@]}" || bad "render"
  cp f.png disguised.exr; cp f.png other.png
  rm -f out.txt err.txt
  expect_error "grade a PNG" "galaxyvdb grade: f.png: not an OpenEXR file but png; a scene-linear EXR is needed" \
    "$bin" grade f.png -o graded -q
  expect_error "grade a PNG named .exr" "disguised.exr: not an OpenEXR file but png" "$bin" grade disguised.exr -o graded -q
  expect_error "grade an EXR and a PNG writes nothing" "other.png: not an OpenEXR file" "$bin" grade f.exr other.png -o graded -q
  "$bin" grade f.exr -o graded -q && [ -s graded/f.png ] && ok || bad "grade an EXR"
  ;;

InclinationLimit)
  "$bin" render g.vdb -o v.exr --png v.png --inclination 40 --width 64 --height 64 -q || bad "render"
  rm -f out.txt err.txt
  expect_error "--inclination beyond --max-inclination" \
    "v.png: the given inclination 85 deg \(--inclination DEG\) exceeds the de-projection limit of 75 deg \(--max-inclination DEG\)" \
    "$bin" recon --visible v.png --inclination 85 -o out -q
  grep -q "override the inclination" err.txt && bad "the message still tells the user to pass --inclination" || ok
  expect_error "--inclination beyond a lowered --max-inclination" "the given inclination 50 deg .* exceeds the de-projection limit of 45 deg" \
    "$bin" recon --visible v.png --inclination 50 --max-inclination 45 -o out -q
  ;;

FrameProvenance)
  # Item 12: every EXR the tools write carries the scene-linear chromaticities (Rec.709, D65); fly-by frames
  # carry their command line like render's (without -o, the range and threads: split frames stay identical).
  chroma="chromaticities: 0.64, 0.33, 0.3, 0.6, 0.15, 0.06, 0.3127, 0.329"
  "$bin" render g.vdb -o r.exr "${F[@]}" || bad "render"
  "$bin" flyby g.vdb -o fly --path orbit --frames 3 "${F[@]}" || bad "flyby"
  "$bin" render g.vdb -o v.exr --png v.png --inclination 40 --width 64 --height 64 -q || bad "render the recon input"
  "$bin" recon --visible v.png --quality draft --map-res 16 -o rec -q || bad "recon"
  exrs=(r.exr fly/frame_00001.exr rec/render_final.exr rec/dust_map.exr rec/perspective.exr)
  if "$bin" view g.vdb --headless -o view.exr --width 16 --height 16 >/dev/null 2>&1; then exrs+=(view.exr)
  else echo "note: no headless OpenGL here, view's EXR not checked"; fi
  for f in "${exrs[@]}"; do
    oiiotool --info -v "$f" 2>/dev/null | grep -qF "$chroma" && ok || bad "$f lacks the Rec.709/D65 chromaticities"
  done
  oiiotool --info -v fly/frame_00002.exr | grep -qF 'galaxyvdb:command_line: "galaxyvdb flyby g.vdb --path orbit --frames 3 --width 24 --height 16"' \
    && ok || bad "flyby frames carry the command line: $(oiiotool --info -v fly/frame_00002.exr | grep command_line)"
  "$bin" flyby g.vdb -o fly2 --path orbit --frames 3 "${F[@]}" --start 2 --end 2 && cmp -s fly/frame_00002.exr fly2/frame_00002.exr \
    && ok || bad "a frame of a split range is byte-identical to the whole run's"
  # The default OCIO config is found beside the binary, not through a source path compiled in.
  src=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
  grep -qaF "$src/pipeline/ocio" "$bin" && bad "the binary holds the source tree's OCIO path" || ok
  ;;

FpsAgree)
  # Item 7: one default rate (24) for flyby and grade; grade's movie takes the frames' own rate.
  "$bin" flyby --help | grep -q "default: 24" && "$bin" grade --help | grep -q "else 24" && ok || bad "--help states the one default"
  "$bin" flyby g.vdb -o f12 --path orbit --fps 0.5 "${F[@]}" || bad "flyby --fps 0.5"
  [ "$(ls f12/frame_*.exr | wc -l)" -eq 12 ] && ok || bad "24 s orbit at 0.5 fps: 12 frames"
  oiiotool --info -v f12/frame_00001.exr | grep -q "framesPerSecond: 1/2" && ok || bad "frames carry OpenEXR's standard framesPerSecond 1/2"
  "$bin" flyby g.vdb -o fdef --path approach --duration 0.25 "${F[@]}" || bad "flyby with no --frames or --fps"
  [ "$(ls fdef/frame_*.exr | wc -l)" -eq 7 ] && oiiotool --info -v fdef/frame_00001.exr | grep -q 'galaxyvdb:fps: "24"' \
    && ok || bad "no --frames or --fps: 24 fps on the path's clock (0.25 s: 7 frames)"
  if [ -n "$(command -v ffmpeg)" ]; then
    "$bin" grade f12/frame_*.exr -o g12 --movie g12/m.mp4 -q \
      && ffprobe -v error -show_entries stream=r_frame_rate -of csv=p=0 g12/m.mp4 | grep -qx "1/2" && ok || bad "grade takes the frames' 0.5 fps"
    "$bin" grade f12/frame_0000[1-3].exr -o g30 --movie g30/m.mp4 --fps 30 -q \
      && ffprobe -v error -show_entries stream=r_frame_rate -of csv=p=0 g30/m.mp4 | grep -qx "30/1" && ok || bad "grade --fps overrides"
  else echo "note: ffmpeg not installed, movie rates not checked"; fi
  ;;

DomeSubject)
  # Item 14: presets on a domemaster are aimed at the sweet spot (the rendered position is tested in
  # tests/path/dome_subject_tests.cpp); --subject-elevation aims any path, and is checked before any output.
  "$bin" flyby g.vdb -o dome --path dome-tour --camera fisheye --path-only -q || bad "dome path"
  "$bin" flyby g.vdb -o persp --path dome-tour --path-only -q || bad "perspective path"
  "$bin" flyby g.vdb -o aimed --path persp/path.json --subject-elevation 40 --path-only -q || bad "a path file aimed"
  python3 - dome/path.json persp/path.json aimed/path.json <<'PY' && ok || bad "dome-tour on a dome is aimed 40 degrees, a perspective one not"
import json, math, sys
def elev(path_file, subject_file):
    keys, subj = json.load(open(path_file))["keyframes"], json.load(open(subject_file))["keyframes"]
    out = []
    for k, s in zip(keys, subj):
        d = [a - b for a, b in zip(s["look_at"], k["position"])]
        f = [a - b for a, b in zip(k["look_at"], k["position"])]
        cos = sum(a * b for a, b in zip(d, f)) / math.dist(s["look_at"], k["position"]) / math.dist(k["look_at"], k["position"])
        out.append(math.degrees(math.acos(min(1.0, cos))))
    return out
assert all(abs(e) < 1e-3 for e in elev("persp/path.json", "persp/path.json"))
assert all(abs(e - 40) < 1e-3 for e in elev("dome/path.json", "persp/path.json")), elev("dome/path.json", "persp/path.json")
assert all(abs(e - 40) < 1e-3 for e in elev("aimed/path.json", "persp/path.json"))
PY
  expect_error "--subject-elevation 90" "subject elevation must be within \(-90, 90\) degrees" \
    "$bin" flyby g.vdb -o bad --path orbit --frames 2 --subject-elevation 90
  ;;

ReconEta)
  # Item 10: the ETA comes from the stages' expected times: from the fit on, elapsed + ETA predicts the
  # run's time within a factor of 2.5 (the linear split of the stages predicted 4x at the fit's start).
  m81=$(cd "$(dirname "${BASH_SOURCE[0]}")/../data/m81" && pwd)/m81-vasey.png
  "$bin" recon --visible "$m81" --quality draft --threads 2 -o eta 2>eta.log || bad "recon: $(cat eta.log)"
  python3 - eta.log <<'PY' && ok || bad "the ETA from the fit on: $(cat eta.log)"
import re, sys
lines = [re.match(r"recon: (\w+)\s+(\d+)% \(([\d.]+)s, ETA ([\d.]+)s\)", l) for l in open(sys.argv[1])]
lines = [m for m in lines if m]
total = float([m for m in lines if m.group(1) == "done"][-1].group(3))
fit_on = False
for m in lines:
    fit_on = fit_on or m.group(1) == "fit"
    if not fit_on or m.group(1) == "done": continue
    predicted = float(m.group(3)) + float(m.group(4))
    print("%s %s%%: elapsed %s + ETA %s = %.1f s predicted, %.1f s actual" % (m.group(1), m.group(2), m.group(3), m.group(4), predicted, total))
    assert total / 2.5 <= predicted <= total * 2.5, m.group(0)
PY
  # Issue 22, item 6: the progress moves within the stages. The render stage says which view it renders (it was one
  # line for 4 s on M81, and the report's previews came after "done"); the fit's sweeps: Recon.ProgressMovesWithEverySweep.
  python3 - eta.log <<'PY' && ok || bad "progress within the stages: $(cat eta.log)"
import re, sys
log = open(sys.argv[1]).read()
for view in ("face-on", "60 degrees", "80 degrees", "edge-on", "observed view", "perspective", "close-up"):
    assert re.search(r"recon: render +\d+% .*: " + view + "$", log, re.M), view
PY
  ;;

Report)
  # Item 15: report.html reads for a producer: the convergence plot per texel with plain tick labels (read
  # back from the SVG against fit.json), what a PSNR means, the dust scale a percentile, an oblique view
  # and a perspective preview.
  "$bin" render g.vdb -o v.exr --png v.png --inclination 40 --width 96 --height 96 -q || bad "render the recon input"
  "$bin" recon --visible v.png --quality draft --map-res 64 -o rep -q || bad "recon"
  python3 - rep/report.html rep/fit.json <<'PY' && ok || bad "the convergence plot: objective per texel on a plainly labelled log axis"
import json, math, re, sys
h, fit = open(sys.argv[1]).read(), json.load(open(sys.argv[2]))["fit"]
svg = re.search(r"<svg.*?</svg>", h, re.S).group(0)
ticks = [(float(y), t) for y, t in re.findall(r"<line x1='[\d.]+' x2='[\d.]+' y1='([\d.]+)' y2='[\d.]+' stroke='#ddd'/>"
                                             r"<text x='[\d.]+' y='[\d.]+' text-anchor='end'>([^<]*)</text>", svg)]
assert len(ticks) >= 2, ticks
for _, t in ticks:
    assert re.fullmatch(r"\d+(\.\d+)?(e[-+]?\d+)?", t), "not a plain number: " + t
    m = float(t) / 10 ** math.floor(math.log10(float(t)))
    assert min(abs(m - k) for k in (1, 2, 5)) < 1e-9, "not 1, 2 or 5 x 10^k: " + t
(y0, t0), (y1, t1) = ticks[0], ticks[-1]
value = lambda y: 10 ** (math.log10(float(t0)) + (y - y0) / (y1 - y0) * (math.log10(float(t1)) - math.log10(float(t0))))
pts = [tuple(map(float, p.split(","))) for line in re.findall(r"points='([^']*)'", svg) for p in line.split()]
conv = fit["convergence"]
assert len(pts) == len(conv), (len(pts), len(conv))
for (x, y), c in zip(pts, conv):
    want = c["objective"] / c["n"] ** 2
    assert abs(value(y) / want - 1) < 0.01, (value(y), want, c)
PY
  grep -q "PSNR (peak signal-to-noise ratio, in dB)" rep/report.html && grep -q "Above 40 dB the two are indistinguishable" rep/report.html \
    && ok || bad "the report says what a PSNR means"
  grep -q "the 99.5th percentile of D" rep/report.html && ok || bad "the dust caption says its maximum is a percentile"
  grep -q "<img src='render_60.png' alt='the volume at 60 degrees inclination'><figcaption>an oblique view" rep/report.html && ok || bad "an oblique view"
  grep -q "<img src='perspective.png'" rep/report.html && oiiotool --info rep/perspective.png | grep -q "384 x  *256" \
    && ok || bad "a perspective preview"
  # ... from outside the galaxy, framing all of it: a dark border round a disk that fills part of the frame.
  /usr/bin/python3 - rep/perspective.exr <<'PY' && ok || bad "the perspective preview does not frame the galaxy from outside"
import sys
import numpy as np
import OpenImageIO as oiio
img = oiio.ImageInput.open(sys.argv[1])
px = img.read_image("float")[:, :, :3].max(axis=2)
img.close()
border = np.concatenate([px[0], px[-1], px[:, 0], px[:, -1]])
lit = (px > 0.1 * px.max()).mean()
print(f"perspective preview: border max {border.max() / px.max():.4f} of the peak, {lit:.3f} of the frame lit")
assert border.max() < 0.05 * px.max() and 0.03 < lit < 0.6
PY
  ;;

*) echo "unknown part '$part'"; exit 2 ;;
esac

finish "safety CLI ($part)"
