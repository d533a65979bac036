#!/usr/bin/env bash
# galaxyvdb recon end to end: the output folder is complete and valid; bad input gives a clear error
# naming the file, a non-zero exit, and no output (an existing output folder is left as it was).
# Usage: recon_cli_tests.sh GALAXYVDB SCRATCH_DIR TEST_DATA_DIR
set -u
bin=$1; dir=$2; data=$3
lib=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)/cli_lib.sh
rm -rf "$dir"; mkdir -p "$dir"; cd "$dir" || exit 1
source "$lib"

"$bin" recon --help >/dev/null 2>&1 && ok || bad "recon --help"
# A synthetic galaxy seen at 45 degrees, as an 8-bit sRGB picture (linearised through OCIO on input).
"$bin" synth -o g.vdb --resolution 64 --table-photons 2000 >/dev/null 2>&1 || bad "synth"
"$bin" render g.vdb -o v.exr --png v.png --inclination 45 --roll -20 --width 128 --height 128 -q || bad "render"
"$bin" recon --visible v.png -o out --quality draft --map-res 32 --bake-emission >recon.log 2>&1 && ok || { bad "recon: $(tail -3 recon.log)"; }
for f in galaxy.vdb fit.json report.html geometry.png deprojected.exr render_initial.exr render_final.exr residual.exr dust_map.exr \
         star_map.exr render_60.exr input.png render.png difference.png dust.png render_60.png; do
  [ -s "out/$f" ] && ok || bad "recon output $f missing"
done
grep -q "recon: fit" recon.log && grep -q "recon: maps" recon.log && ok || bad "recon progress lines (preprocess, maps, fit): $(grep '^recon: ' recon.log | head -5)"
# The last line says what each stage cost, in the order they ran, the same seconds fit.json's wall_seconds holds.
/usr/bin/python3 - recon.log out/fit.json <<'PY' && ok || bad "recon's stage costs: $(grep 'stage costs' recon.log)"
import json, re, sys
log = open(sys.argv[1]).read().replace("\r", "\n")
line = [l for l in log.splitlines() if l.startswith("recon: stage costs: ")][-1]
got = [(k, float(v)) for k, v in re.findall(r"([a-z_]+) ([0-9.]+) s", line)]
want = json.load(open(sys.argv[2]))["wall_seconds"]
order = ["read", "preprocess", "maps_and_shape", "fit", "refine", "volume", "render"]
assert [k for k, _ in got][:len(order)] == order, got
for k, v in got:
    assert abs(v - want[k]) <= 0.006, (k, v, want[k])
PY
"$bin" info out/galaxy.vdb --json > info.json && /usr/bin/python3 - <<'PY' && ok || bad "recon outputs: galaxy.vdb or fit.json content"
import json, sys
info = json.load(open("info.json"))
fit = json.load(open("out/fit.json"))
assert info["galaxy_volume"]["valid"], info
assert any(g["name"] == "emission" and g["type"] == "vec3s" for g in info["grids"]), "recon --bake-emission: no emission grid"
for k in ("ssd", "psnr_db", "iterations", "objective_evaluations", "column_marches", "convergence"):
    assert k in fit["fit"], k
for k in ("center_px", "position_angle_deg", "position_angle_convention", "axis_ratio", "inclination_deg"):
    assert k in fit["deprojection"], k
assert abs(fit["deprojection"]["inclination_deg"] - 45) < 4, fit["deprojection"]
assert abs(fit["deprojection"]["position_angle_deg"] - 20) < 5, fit["deprojection"]
assert min(fit["fit"]["psnr_db"]) > 30, fit["fit"]["psnr_db"]
for k in ("read", "preprocess", "fit", "volume", "render", "total"):
    assert k in fit["wall_seconds"], k
assert fit["active_voxels"]["density"] > 0 and fit["vdb_file_bytes"] > 0
# float grids are stored as 16-bit halves by default (README, File size)
assert all(g["saved_as_half"] for g in info["grids"] if g["type"] in ("float", "vec3s")), info["grids"]
PY
# --float-grids keeps 32-bit floats, and the file is larger than the default's (neither baking emission)
"$bin" recon --visible v.png -o outh --quality draft --map-res 32 -q &&
"$bin" recon --visible v.png -o outf --quality draft --map-res 32 --float-grids -q && "$bin" info outf/galaxy.vdb --json > infof.json &&
  /usr/bin/python3 -c "
import json, os
info = json.load(open('infof.json'))
assert not any(g['saved_as_half'] for g in info['grids']), info['grids']
assert os.path.getsize('outf/galaxy.vdb') > os.path.getsize('outh/galaxy.vdb')  # by 7% on this 32^2 map, 36% on M81
" && ok || bad "recon --float-grids: not 32-bit floats, or not larger"
grep -q "<svg" out/report.html && grep -q "difference.png" out/report.html && ok || bad "report.html figures"
grep -q "geometry cues (decided by " out/report.html && grep -q "symmetry: i " out/report.html && ok || bad "report.html: the geometry cues"
rm -f out.txt err.txt

# Bad input: each a clear error naming the file, no output, and the existing out/ untouched.
sum_before=$(cd out && sha1sum * | sha1sum)
oiiotool --create 64x64 3 -d uint8 -o zero.png
oiiotool --pattern noise:type=uniform:min=0:max=1 64x64 3 -d uint8 -o noise.png
oiiotool --pattern constant:color=0.5,0.5,0.5 100x80 3 -d uint8 -o small.png
echo "not an image" > text.png
"$bin" render g.vdb -o edge.exr --inclination 88 --width 128 --height 128 -q
expect_error "all-zero image" "zero.png" "$bin" recon --visible zero.png -o out2 -q
expect_error "no galaxy" "noise.png.*(galaxy|signal)" "$bin" recon --visible noise.png -o out2 -q
expect_error "bands of different sizes" "small.png" "$bin" recon --visible v.png --stars small.png -o out2 -q
expect_error "unreadable file" "text.png" "$bin" recon --visible text.png -o out2 -q
expect_error "missing file" "nope.png" "$bin" recon --visible nope.png -o out2 -q
expect_error "edge-on beyond the limit" "75.*--(max-)?inclination|--(max-)?inclination.*75" "$bin" recon --visible edge.exr -o out2 -q
expect_error "bad centre" "--center" "$bin" recon --visible v.png --center 12 -o out2 -q
expect_error "bad quality" "quality" "$bin" recon --visible v.png --quality best -o out2 -q
expect_error "bad moments" "--moments must be 'ellipses', 'intensity' or 'isophote'" "$bin" recon --visible v.png --moments median -o out2 -q
expect_error "failure over an existing output" "zero.png" "$bin" recon --visible zero.png -o out -q
[ "$(cd out && sha1sum * | sha1sum)" = "$sum_before" ] && ok || bad "existing output changed by a failed run"
ls -a | grep -q "\.tmp-" && bad "temporary folder left behind" || ok

# An override given at all counts: --pa -20 is the axis at 160 deg (it was once taken for "unset"); a negative
# inclination is an error naming the value.
"$bin" recon --visible v.png --pa -20 -o outpa --quality draft --map-res 16 -q &&
  /usr/bin/python3 -c "import json,sys; d=json.load(open('outpa/fit.json'))['deprojection']; sys.exit(abs(d['position_angle_deg'] - 160) > 1e-9)" &&
  ok || bad "--pa -20 did not reach the fit as 160"
expect_error "negative inclination" "inclination -5 deg is outside \[0, 90\]" "$bin" recon --visible v.png --inclination -5 -o out3 -q

# Interrupted (SIGINT, as Ctrl-C) in the middle of the bundled M81's reconstruction: an error, no output
# folder and no temporary folder.
# Interrupted once its first progress line is out (not after a fixed sleep, which a fast machine outruns).
"$bin" recon --visible "$data/m81/m81-vasey.png" -o intr 2>intr.err & pid=$!
for i in $(seq 600); do grep -q "^recon: " intr.err 2>/dev/null && break; sleep 0.1; done
kill -INT $pid; wait $pid; rc=$?
[ $rc -eq 130 ] && grep -q "interrupted" intr.err && ok || bad "interrupt: rc $rc (130 wanted), stderr '$(cat intr.err)'"
[ ! -e intr ] && ! ls -a | grep -q "\.intr\." && ok || bad "interrupt left output: $(ls -a | grep intr)"

finish "recon CLI"
