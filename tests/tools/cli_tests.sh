#!/usr/bin/env bash
# The galaxyvdb CLI end to end: outputs exist and are valid, bad input gives a clear error naming the
# file, a non-zero exit and no partial output. Usage: cli_tests.sh GALAXYVDB SCRATCH_DIR
set -u
bin=$1; dir=$2
lib=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)/cli_lib.sh
rm -rf "$dir"; mkdir -p "$dir"; cd "$dir" || exit 1
source "$lib"

for c in synth render info table; do
  "$bin" $c --help >/dev/null 2>&1 && ok || bad "$c --help"
done
"$bin" synth -o g.vdb --resolution 32 --table-photons 2000 >/dev/null 2>&1 && [ -s g.vdb ] && ok || bad "synth"
# -q on every command that reports progress: nothing on stderr.
"$bin" synth -o q.vdb --resolution 16 --table-photons 2000 -q >/dev/null 2>q.err && [ -s q.vdb ] && [ ! -s q.err ] \
  && ok || bad "synth -q: $(cat q.err)"
"$bin" table -o q.csv --entries 5 --photons 200 -q 2>q.err && [ -s q.csv ] && [ ! -s q.err ] && ok || bad "table -q: $(cat q.err)"
rm -f q.vdb q.csv q.err
"$bin" render g.vdb -o f.exr --png f.png --width 40 --height 30 -q && [ -s f.exr ] && [ -s f.png ] && ok || bad "render"
"$bin" render g.vdb -o p.exr --camera perspective --inclination 60 --width 16 --height 16 --half -q && ok || bad "perspective"
"$bin" render g.vdb -o e.exr --camera fisheye --width 16 --height 16 -q && ok || bad "fisheye"
oiiotool --info -v f.exr 2>/dev/null | grep -q "galaxyvdb:camera" && ok || bad "EXR carries camera metadata"
oiiotool --info f.exr 2>/dev/null | grep -q "40 x  *30" && ok || bad "EXR size"
"$bin" info g.vdb --json > info.json && /usr/bin/python3 -c "import json,sys; j=json.load(open('info.json')); sys.exit(0 if j['galaxy_volume']['valid'] and len(j['grids'])==2 else 1)" && ok || bad "info --json"
"$bin" info g.vdb | grep -q "grid 'density'" && ok || bad "info text"
# info --json: numbers as numbers, vec3 as arrays, the whole P table (synth's default: 101 entries, P(0) = 0).
"$bin" info g.vdb --json > info.json && /usr/bin/python3 -c "
import json, sys
m = json.load(open('info.json'))['metadata']
ok = isinstance(m['albedo'], float) and m['albedo'] == 0.6 and isinstance(m['model_version'], int)
ok = ok and len(m['star_color']) == 3 and all(isinstance(x, float) for x in m['star_color'])
ok = ok and len(m['p_table']) == 101 and m['p_table'][0] == 0 and all(isinstance(x, float) for x in m['p_table'])
sys.exit(0 if ok else 1)" && ok || bad "info --json typed metadata"
"$bin" table -o p.csv --entries 5 --photons 1000 2>/dev/null && [ "$(head -1 p.csv)" = "tau,P" ] && [ "$(wc -l < p.csv)" -eq 6 ] && ok || bad "table"
rm -f out.txt err.txt

echo "not a volume" > text.vdb
expect_error "render missing file" "galaxyvdb render: nope.vdb: no such file" "$bin" render nope.vdb -o x.exr
expect_error "render not a vdb" "galaxyvdb render: text.vdb: not a VDB file" "$bin" render text.vdb -o x.exr
expect_error "render bad camera" "unknown camera 'pinhole'" "$bin" render g.vdb -o x.exr --camera pinhole
expect_error "render bad step" "step must be a positive" "$bin" render g.vdb -o x.exr --step 0
expect_error "render into missing folder" "no/x.exr: output folder 'no' does not exist" "$bin" render g.vdb -o no/x.exr -q
expect_error "synth into missing folder" "no/g.vdb: output folder 'no' does not exist" "$bin" synth -o no/g.vdb --resolution 16
expect_error "synth bad resolution" "resolution must be a multiple of 8" "$bin" synth -o r.vdb --resolution 20
expect_error "table bad albedo" "albedo must be in \(0, 1\], got 0" "$bin" table -o t.csv --albedo 0
expect_error "table albedo above one" "albedo must be in \(0, 1\], got 1.5" "$bin" table -o t.csv --albedo 1.5
expect_error "info not a vdb" "galaxyvdb info: text.vdb: not a VDB file" "$bin" info text.vdb
head -c $(( $(stat -c %s g.vdb) / 2 )) g.vdb > cut.vdb # in the grids' data: a cut in the header can make OpenVDB allocate gigabytes
expect_error "render truncated" "cut.vdb: .*truncated" "$bin" render cut.vdb -o x.exr

# Flag errors: the documented "galaxyvdb <cmd>: <what is wrong>" format, the nearest flag suggested, the missing
# required option named.
expect_error "misspelt flag" "^galaxyvdb render: unknown option --widht; did you mean --width\?" "$bin" render g.vdb -o x.exr --widht 8
expect_error "misspelt flag with =" "galaxyvdb recon: unknown option --inclinaton; did you mean --inclination\?" "$bin" recon --visible v.png -o r --inclinaton=30
expect_error "unknown flag, nothing near" "^galaxyvdb synth: unknown option --frobnicate \(see --help\)" "$bin" synth -o s.vdb --frobnicate
expect_error "missing required option" "^galaxyvdb recon: --visible is required" "$bin" recon -o r

# OpenImageIO is a module that only the commands reading or writing pictures open (src/galaxy/image/oiio_module.h):
# the binary does not link it, a render to EXR works without it, and without it a command that needs it fails
# with a message that says what is missing, and writes nothing.
! ldd "$bin" | grep -q libOpenImageIO && ok || bad "galaxyvdb links OpenImageIO (its ~260 libraries load in every process)"
rm -rf lone && mkdir -p lone/bin && cp "$bin" lone/bin/galaxyvdb
GALAXYVDB_OIIO_MODULE=$PWD/nowhere.so lone/bin/galaxyvdb render g.vdb -o lone.exr --width 8 --height 8 -q && [ -s lone.exr ] \
  && ok || bad "render to EXR without the OpenImageIO module"
"$bin" render g.vdb -o lone.exr --png lone.png --width 8 --height 8 -q # a picture for recon
GALAXYVDB_OIIO_MODULE=$PWD/nowhere.so expect_error "no OpenImageIO module" \
  "cannot load galaxyvdb's OpenImageIO module libgalaxyvdb_oiio.so \(tried .*nowhere.so" lone/bin/galaxyvdb recon --visible lone.png -o lone_out -q
GALAXYVDB_OIIO_MODULE=$PWD/g.vdb expect_error "not a module" "g.vdb \(.*\)" lone/bin/galaxyvdb recon --visible lone.png -o lone_out -q
# A catalogue without the module: the error once, not once an image; every image listed as failed, each in --json.
cp lone.png lone2.png && cp lone.png lone3.png
GALAXYVDB_OIIO_MODULE=$PWD/nowhere.so lone/bin/galaxyvdb geometry lone.png lone2.png lone3.png --json > many.json 2> many.err
[ $? = 1 ] && [ "$(grep -c "cannot load galaxyvdb's OpenImageIO module" many.err)" = 1 ] \
  && grep -q "3 of 3 images failed: lone.png, lone2.png, lone3.png" many.err \
  && [ "$(grep -c '"error"' many.json)" = 3 ] && ok || bad "geometry of 3 images without the module: $(cat many.err)"

finish "CLI"
