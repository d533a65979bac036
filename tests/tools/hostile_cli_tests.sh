#!/usr/bin/env bash
# Hostile input and faults (issue 19): what a careful user's adversary would try.
#   SlurmScripts  a newline or a shell line in -o, --partition or --time is refused before anything is written; a
#                 DIR with spaces, quotes and shell metacharacters gives job scripts that bash accepts and that sbatch
#                 (a stand-in on PATH that parses the #SBATCH lines as sbatch does) reads back as the real path;
#                 the scripts run with bash write into that DIR. No Slurm cluster needed.
#   ReportHtml    an input file named like an HTML tag appears escaped in report.html and the batch's index.html.
#   FullDisk      on a full (small tmpfs) disk a batch's plan.json, summary.json and index.html keep their previous
#                 contents and the error names the file and "No space left on device"; a fly-by is refused before
#                 its first frame and a recon before its work, with the room they need (root only; else skipped, 77).
#   ForceKeepsInputs  recon refuses, before any work and even with --force, an output folder that holds an input;
#                 geometry a figure (or -o) that is one of its inputs, and a foreign -o folder without --force.
#   HugeVdb       a small VDB of active tiles declaring 1.4e11 voxels, and one of two voxels 4e9 apart: info says
#                 not valid, and why (a positive active fraction), render refuses at once, naming the file.
#   HugeFits      a 5.7 KB FITS whose header declares 100000 x 100000 pixels is refused before allocating, naming
#                 the declared and the real size; so are a 69-byte PNG declaring 20000 x 20000 (deflate's 1032:1 limit), a 2000-byte JPEG (a bit a block)
#                 and a 12 KB TIFF or BigTIFF (raw, PackBits, deflate or LZW: each codec's limit); a whole 6000 x 6000 picture
#                 whose geometry needs more than the memory left is refused from its header, the others measured.
#   ThicknessRatio  --thickness-ratio (recon and the batch catalogue), --depth and --smooth-snr have a range; its edge runs.
#   VoxelSize     a --radius-kpc, --scale-length-kpc or distance and pixel scale that make voxels outside what the
#                 renderers march (1e30 kpc rendered black, 1e-30 failed inside OpenVDB) is refused before any work,
#                 naming the option; the ends of the range run.
# Usage: hostile_cli_tests.sh GALAXYVDB SCRATCH_DIR PART
set -u
bin=$1; dir=$2; part=$3
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
mountpoint -q "$dir/small" 2>/dev/null && umount "$dir/small" # FullDisk's tmpfs, left by a killed run
rm -rf "$dir"; mkdir -p "$dir"; cd "$dir" || exit 1
dir=$(pwd)
source "$here/cli_lib.sh"

# One small synthetic galaxy picture, v.png, and a one-galaxy draft catalogue of it.
synth32 "$bin" g.vdb || { echo "FAIL: synth"; exit 1; }
"$bin" render g.vdb -o v.exr --png v.png --inclination 30 --width 64 --height 64 -q || { echo "FAIL: render"; exit 1; }
rm -f v.exr
one_galaxy() { # FILE VISIBLE
  printf '[defaults]\nquality = "draft"\nmap-res = 16\n\n[[galaxy]]\nname = "g1"\nvisible = "%s"\n' "$2" > "$1"
}

# A stand-in for sbatch: reads the script's #SBATCH lines as sbatch does (src/sbatch/opt.c, _get_argument: a backslash
# escapes the next character, '"' or "'" quote, an unquoted '#' ends the line; the header ends at the first command),
# logs "SCRIPT<TAB>OPTION" per argument to $FAKE_SBATCH_LOG and prints a job id.
fake_sbatch() {
  mkdir -p fakebin
  cat > fakebin/sbatch <<'PY'
#!/usr/bin/env python3
import os, sys
script = sys.argv[-1]
def arguments(line):
    out, i = [], 0
    while i < len(line):
        while i < len(line) and line[i].isspace(): i += 1
        if i >= len(line): break
        arg, q, esc = "", None, False
        while i < len(line) and (q or not line[i].isspace()):
            c = line[i]; i += 1
            if esc: esc = False; arg += c
            elif c == "\\": esc = True
            elif q:
                if c == q: q = None
                else: arg += c
            elif c in "\"'": q = c
            elif c == "#": i = len(line); break
            else: arg += c
        if arg: out.append(arg)
    return out
with open(os.environ["FAKE_SBATCH_LOG"], "a") as log:
    for n, line in enumerate(open(script).read().split("\n")):
        if n == 0 and line.startswith("#!"): continue
        if line.startswith("#SBATCH"):
            for a in arguments(line[len("#SBATCH"):]): log.write(script + "\t" + a + "\n")
        elif line.strip() and not line.lstrip().startswith("#"): break
n = int(open(os.environ["FAKE_SBATCH_LOG"] + ".n").read()) if os.path.exists(os.environ["FAKE_SBATCH_LOG"] + ".n") else 100
open(os.environ["FAKE_SBATCH_LOG"] + ".n", "w").write(str(n + 1))
if str(n) == os.environ.get("FAKE_SBATCH_FAIL_AT", ""):  # as sbatch refuses a job: a message, exit 1
    sys.stderr.write("sbatch: error: Batch job submission failed: Invalid job array specification\n")
    sys.exit(1)
print(n)
PY
  chmod +x fakebin/sbatch
}

# Stand-ins for scontrol (prints MaxArraySize = $FAKE_MAX_ARRAY among other lines) and scancel (logs its job ids to
# $FAKE_SBATCH_LOG.cancelled).
fake_scontrol_scancel() {
  mkdir -p fakebin
  printf '#!/bin/sh\n[ "$1 $2" = "show config" ] || exit 1\necho "Configuration data as of 2026-12-17T00:00:00"\necho "MaxArraySize            = ${FAKE_MAX_ARRAY:-1001}"\necho "MaxJobCount             = 10000"\n' > fakebin/scontrol
  printf '#!/bin/sh\necho "$@" >> "$FAKE_SBATCH_LOG.cancelled"\n' > fakebin/scancel
  chmod +x fakebin/scontrol fakebin/scancel
}

case $part in
NamesAndNumbers)
  # Hole 9: values and files that got an unclear error or a wrong result; each now a clear error, nothing written.
  synth32 "$bin" g.vdb && "$bin" render g.vdb -o v.exr --png v.png \
    --inclination 30 --width 64 --height 64 -q || bad "synthetic input"
  cp g.vdb keep.vdb
  expect_error "table over a VDB" "g.vdb: -o writes a CSV table .* needs the extension .csv" "$bin" table -o g.vdb --entries 5 --photons 100
  cmp -s g.vdb keep.vdb && ok || bad "table wrote over g.vdb"
  expect_error "centre off the picture" "v.png: the centre \(1e\+308, 1e\+308\) is outside the picture \(64 x 64 pixels" \
    "$bin" recon --visible v.png -o r1 --center 1e308,1e308 --quality draft -q
  expect_error "centre just outside" "the centre \(70, 10\) is outside the picture" "$bin" recon --visible v.png -o r2 --center 70,10 --quality draft -q
  oiiotool v.png -o v.jpg && head -c 1500 v.jpg > trunc.jpg && rm -f v.jpg || bad "a JPEG"
  expect_error "truncated JPEG" "trunc.jpg: damaged or truncated image: .*Premature end of JPEG file" \
    "$bin" recon --visible trunc.jpg -o r3 --quality draft -q
  expect_error "truncated JPEG, geometry" "trunc.jpg: damaged or truncated image" "$bin" geometry trunc.jpg
  # Several images, one damaged, one named like a shell line with a quote, a tag and a '?' (which OpenImageIO 2.4
  # read as options: "malformed filename"), one FITS named with brackets (cfitsio's extended syntax: "parse error"):
  # the names come back unchanged in the JSON array, as their figures' names and escaped in the contact sheet,
  # nothing runs, the damaged one is said and skipped.
  hostile=$'a "b" $(touch pwned) <i>?.png'
  cp v.png "$hostile"
  oiiotool v.png --ch R -d float -o 'cut[1].fits' || bad "a FITS file"
  "$bin" geometry v.png trunc.jpg "$hostile" 'cut[1].fits' --json -q -o figs > many.json 2> many.err; rc=$?
  python3 - "$hostile" <<'PY' && [ "$rc" = 1 ] && [ ! -e pwned ] && ok || bad "geometry of several images, one damaged (exit $rc): $(cat many.err)"
import html, json, os, sys, urllib.parse
a = json.load(open("many.json"))
assert [j["input"] for j in a] == ["v.png", "trunc.jpg", sys.argv[1], "cut[1].fits"], a
assert "damaged or truncated image" in a[1]["error"] and "inclination_deg" in a[2] and "inclination_deg" in a[3], a[1:]
assert sorted(os.listdir("figs")) == sorted([".galaxyvdb", "index.html", "v.png", sys.argv[1], "cut[1].png"]), os.listdir("figs")
page = open("figs/index.html").read()
assert "<i>" not in page and html.escape(sys.argv[1]) in page, "the name is not escaped in the sheet"
assert 'src="' + html.escape(urllib.parse.quote(sys.argv[1], safe="")) + '"' in page, "the figure's link is not percent-encoded"
assert "4 images: 3 measured" in page and "1 failed" in page
assert "1 of 4 images failed: trunc.jpg" in open("many.err").read()
PY
  # A movie in a folder named "100%" and named with ':' and '%d': ffmpeg read '%' in its frames' pattern (a scratch
  # folder named after the movie, beside it) and "a:" as a protocol; now every frame is in it.
  if [ -n "$(command -v ffmpeg)" ]; then
    mkdir -p '100%'
    "$bin" render g.vdb -o m1.exr --inclination 20 --width 32 --height 32 -q && "$bin" render g.vdb -o m2.exr --inclination 40 --width 32 --height 32 -q || bad "frames"
    "$bin" grade m1.exr m2.exr -o mpng --movie '100%/a:b %d.mp4' -q 2>mov.err \
      && [ "$(ffprobe -v error -count_frames -show_entries stream=nb_read_frames -of csv=p=0 'file:100%/a:b %d.mp4')" = 2 ] \
      && [ -z "$(ls -A '100%' | grep -vx 'a:b %d.mp4')" ] && ok || bad "a movie named '100%/a:b %d.mp4': $(cat mov.err)"
  else
    echo "note: ffmpeg not installed, a movie's hostile name not checked"
  fi
  ln -s loop1 loop2; ln -s loop2 loop1
  expect_error "symlink loop" "^galaxyvdb recon: loop1: Too many levels of symbolic links$" "$bin" recon --visible loop1 -o r4 -q
  grep -q "internal error" err.txt && bad "a symlink loop is an internal error" || ok
  # A tampered plan.json: "frames": 2e9 made --status loop for ever, a string an internal json error.
  one_galaxy cat.toml v.png
  "$bin" batch cat.toml -o b --threads 2 -q >/dev/null 2>&1 || bad "a batch"
  cp b/plan.json good.plan
  python3 -c "import json; p = json.load(open('good.plan')); p['galaxies'][0]['frames'] = 2000000000; json.dump(p, open('b/plan.json', 'w'))"
  expect_error "frames 2e9 in plan.json" "b/plan.json: damaged or edited by hand: galaxy #1's 'frames' must be an integer from 0 to 1000000, got 2000000000" \
    "$bin" batch --status b
  python3 -c "import json; p = json.load(open('good.plan')); p['galaxies'][0]['frames'] = 'many'; json.dump(p, open('b/plan.json', 'w'))"
  expect_error "a string in plan.json" "got \"many\"; plan the batch again" "$bin" batch --status b
  grep -q "internal error" err.txt && bad "a tampered plan is an internal error" || ok
  # A 1e308 keyframe rendered black frames and exited 0.
  "$bin" flyby g.vdb -o p --path orbit --path-only -q || bad "--path-only"
  python3 -c "import json; p = json.load(open('p/path.json')); p['keyframes'][1]['position'][0] = 1e308; json.dump(p, open('big.json', 'w'))"
  expect_error "a 1e308 keyframe" "keyframe 1: position \(1e\+308, .*\) is beyond 1e\+09 kpc from the origin" \
    "$bin" flyby g.vdb -o fb --path big.json --frames 3 --width 16 --height 16 -q
  ;;
SlurmAllOrNothing)
  # Hole 6: a fly-by array larger than the cluster's MaxArraySize was refused by sbatch after the recon array was
  # queued (exit 1, no jobs.json, an orphaned job). Now arrays are checked against `scontrol show config` before
  # anything is submitted, and a refusal after a job went in cancels what went in.
  fake_sbatch
  fake_scontrol_scancel
  export FAKE_SBATCH_LOG=$dir/sbatch.log PATH=$dir/fakebin:$PATH
  synth32 "$bin" g.vdb && "$bin" render g.vdb -o v.exr --png v.png \
    --inclination 30 --width 64 --height 64 -q || bad "synthetic input"
  printf '[defaults]\nquality = "draft"\nmap-res = 16\n[defaults.renders]\nflyby = "orbit"\nframes = 6\nflyby-size = [16, 16]\nchunk = 1\n\n[[galaxy]]\nname = "g1"\nvisible = "v.png"\n' > fly.toml
  # MaxArraySize 4: the 6-chunk fly-by array (indices 0-5) is refused before any sbatch.
  FAKE_MAX_ARRAY=4 "$bin" batch fly.toml -o big --slurm >out.txt 2>err.txt; rc=$?
  [ "$rc" -ne 0 ] && ok || bad "an array over MaxArraySize was accepted"
  grep -q "fly-by job array would reach index 5, and this cluster's MaxArraySize is 4" err.txt && grep -q "nothing was submitted" err.txt \
    && ok || bad "MaxArraySize message: $(cat err.txt)"
  [ ! -s sbatch.log ] && [ ! -e big/slurm/jobs.json ] && ok || bad "something was submitted: $(cat sbatch.log 2>/dev/null)"
  # Within the limit it goes through.
  FAKE_MAX_ARRAY=6 "$bin" batch fly.toml -o ok6 --slurm >out.txt 2>err.txt && [ -s ok6/slurm/jobs.json ] && ok \
    || bad "6 chunks with MaxArraySize 6: $(cat err.txt)"
  rm -f sbatch.log sbatch.log.n sbatch.log.cancelled
  # sbatch refuses the second job (the fly-by; the recon is 100): the recon is cancelled, and the error says so.
  FAKE_SBATCH_FAIL_AT=101 "$bin" batch fly.toml -o half --slurm >out.txt 2>err.txt; rc=$?
  [ "$rc" -ne 0 ] && ok || bad "a refused fly-by job still exited 0"
  [ "$(cat sbatch.log.cancelled 2>/dev/null)" = "100" ] && ok || bad "the queued recon job was not cancelled: $(cat sbatch.log.cancelled 2>&1)"
  grep -q "sbatch refused the job" err.txt && grep -q "cancelled job(s) 100, which were already queued" err.txt \
    && ok || bad "rollback message: $(cat err.txt)"
  [ ! -e half/slurm/jobs.json ] && ok || bad "jobs.json written for a half-submitted batch"
  rm -f sbatch.log sbatch.log.n sbatch.log.cancelled
  # The collect job refused (third): both the recon and the fly-by are cancelled.
  FAKE_SBATCH_FAIL_AT=102 "$bin" batch fly.toml -o half2 --slurm >out.txt 2>err.txt
  [ "$(cat sbatch.log.cancelled 2>/dev/null)" = "100 101" ] && ok || bad "recon and fly-by not cancelled: $(cat sbatch.log.cancelled 2>&1)"
  ;;
SlurmScripts)
  fake_sbatch
  export FAKE_SBATCH_LOG=$dir/sbatch.log PATH=$dir/fakebin:$PATH
  one_galaxy cat.toml v.png
  rm -f out.txt err.txt
  # A newline in a value would end its #SBATCH line and start a command the job runs: refused, nothing written.
  expect_error "newline in -o" "-o 'x\\\\ntouch PWNED;#': contains a newline" "$bin" batch cat.toml -o $'x\ntouch PWNED;#' --slurm
  expect_error "newline in --partition" "--partition 'short\\\\ntouch PWNED': not a Slurm partition name" \
    "$bin" batch cat.toml -o p1 --slurm --partition $'short\ntouch PWNED'
  expect_error "shell in --partition" "--partition 'short;touch PWNED': not a Slurm partition name" \
    "$bin" batch cat.toml -o p2 --slurm --partition 'short;touch PWNED'
  expect_error "space in --partition" "--partition 'a b': not a Slurm partition name" "$bin" batch cat.toml -o p3 --slurm --partition 'a b'
  expect_error "newline in --time" "--time '10\\\\ntouch PWNED': not a Slurm time limit" \
    "$bin" batch cat.toml -o p4 --slurm --time $'10\ntouch PWNED'
  expect_error "shell in --time" "--time '10 #': not a Slurm time limit" "$bin" batch cat.toml -o p5 --slurm --time '10 #'
  expect_error "tab in -o" "-o 'a\\\\tb': contains a control character" "$bin" batch cat.toml -o $'a\tb' --slurm
  [ ! -e PWNED ] && [ ! -s sbatch.log ] && ok || bad "a refused value reached a script or sbatch"

  # A DIR with spaces, quotes, '#', '%', '$' and a command substitution works: the scripts pass bash -n, sbatch
  # reads the log path back whole, and the scripts run by bash write into that DIR and nowhere else.
  d='my out/it'"'"'s "q" #1 %p $(touch PWNED) `touch PWNED`'
  "$bin" batch cat.toml -o "$d" --slurm --partition short,debug --time 1-02:00:00 --cpus-per-task 1 >sub.out 2>sub.err \
    && ok || bad "submit into a DIR with metacharacters: $(cat sub.err)"
  grep -qE "recon job 100 \(1 tasks\), fly-by job - \(0 tasks\), collect job 101" sub.out && ok || bad "job ids: $(cat sub.out)"
  for f in recon.sbatch collect.sbatch submit.sh; do
    bash -n "$d/slurm/$f" 2>bashn.err && ok || bad "bash -n $f: $(cat bashn.err)"
  done
  python3 - "$dir/$d" sbatch.log <<'PY' && ok || bad "sbatch read other #SBATCH values: $(cat sbatch.log)"
import sys
d, log = sys.argv[1], sys.argv[2]
got = {}
for line in open(log):
    script, arg = line.rstrip("\n").split("\t")
    got.setdefault(script.rsplit("/", 1)[1], []).append(arg)
logs = d.replace("%", "%%") + "/slurm/logs/"  # sbatch's --output pattern: %% is one %
assert "--output=" + logs + "recon_%A_%a.out" in got["recon.sbatch"], got
assert "--output=" + logs + "collect_%j.out" in got["collect.sbatch"], got
for s in ("recon.sbatch", "collect.sbatch"):
    assert "--partition=short,debug" in got[s] and "--time=1-02:00:00" in got[s], got
    assert all(a.startswith("--") for a in got[s]), got
PY
  (cd / && SLURM_ARRAY_TASK_ID=0 SLURM_CPUS_PER_TASK=1 timeout -k 5 300 bash "$dir/$d/slurm/recon.sbatch") >task.out 2>&1 \
    && ok || bad "recon.sbatch run by bash: $(tail -3 task.out)"
  (cd / && timeout -k 5 120 bash "$dir/$d/slurm/collect.sbatch") >collect.out 2>&1 && ok || bad "collect.sbatch: $(tail -3 collect.out)"
  [ -s "$d/g1/report.html" ] && grep -q '"status": "ok"' "$d/summary.json" && ok || bad "the scripts did not write into '$d'"
  [ ! -e PWNED ] && [ ! -e /PWNED ] && [ ! -e "$d/PWNED" ] && ok || bad "a command in DIR ran"
  ;;
ReportHtml)
  # A file named like an HTML tag: report.html shows its name as text (title, heading), never as markup.
  h='<img src=x onerror=alert(1)>.png'
  cp v.png "$h"
  timeout -k 5 300 "$bin" recon --visible "$h" --quality draft --map-res 16 -o rep -q 2>recon.err && ok || bad "recon: $(cat recon.err)"
  grep -q '<title>galaxyvdb reconstruction: &lt;img src=x onerror=alert(1)&gt;.png</title>' rep/report.html && \
    grep -q '<h1>Reconstruction of &lt;img src=x onerror=alert(1)&gt;.png</h1>' rep/report.html && ok || bad "report.html: the name not escaped"
  ! grep -q '<img src=x' rep/report.html && ok || bad "report.html holds the raw tag: $(grep -o '.\{40\}<img src=x.\{20\}' rep/report.html)"
  # A --stars file of such a name (named in the table's star-light row) and one with quotes, for the attributes.
  s=$'"\'><svg onload=alert(2)>.png'
  cp v.png "$s"
  timeout -k 5 300 "$bin" recon --visible v.png --stars "$s" --quality draft --map-res 16 -o rep2 -q 2>recon2.err && ok || bad "recon --stars: $(cat recon2.err)"
  grep -qF '&quot;&#39;&gt;&lt;svg onload=alert(2)&gt;.png' rep2/report.html && ! grep -q '<svg onload' rep2/report.html \
    && ok || bad "report.html: the stars file's name not escaped"
  # A batch: names are plain (the catalogue refuses others), but a galaxy's error quotes its input's name; the
  # galaxy whose input is not a picture fails, and index.html shows the message as text.
  printf 'not a picture' > '<svg onload=alert(3)>.png'
  one_galaxy cat.toml "$h"
  printf '\n[[galaxy]]\nname = "g2"\nvisible = "<svg onload=alert(3)>.png"\n' >> cat.toml
  timeout -k 5 600 "$bin" batch cat.toml -o b --threads 2 -q >batch.out 2>batch.err
  grep -q '<svg onload=alert(3)' b/index.html && bad "index.html holds the raw tag: $(grep -o '.\{40\}<svg onload=alert(3).\{20\}' b/index.html)" || ok
  grep -q '&lt;svg onload=alert(3)&gt;.png' b/index.html && ok || bad "index.html: no escaped error message: $(grep err b/index.html)"
  grep -q '&lt;img src=x onerror=alert(1)&gt;.png' b/g1/report.html && ! grep -q '<img src=x' b/g1/report.html \
    && ok || bad "the batch's g1/report.html: the name not escaped"
  ;;
FullDisk)
  # A full disk: a state file that cannot be written whole is not written at all (the good one stays), and the
  # message names the file and the reason. A small tmpfs of its own needs root: skipped otherwise, with a message.
  [ "$(id -u)" = 0 ] || { echo "SKIP: the full-disk test mounts a small tmpfs, which needs root"; exit 77; }
  mkdir small
  mount -t tmpfs -o size=256k tmpfs small 2>mount.err || { echo "SKIP: cannot mount a tmpfs: $(cat mount.err)"; exit 77; }
  trap 'umount "$dir/small"' EXIT
  fake_sbatch
  export FAKE_SBATCH_LOG=$dir/sbatch.log PATH=$dir/fakebin:$PATH
  one_galaxy cat.toml v.png
  "$bin" batch cat.toml -o small/b --slurm >s1.out 2>s1.err && ok || bad "submit: $(cat s1.err)"
  "$bin" batch cat.toml -o small/b --task collect >c1.out 2>c1.err # g1 never ran: it fails, the summary is written
  for f in plan.json summary.json index.html slurm/jobs.json slurm/collect.sbatch; do
    [ -s "small/b/$f" ] && cp "small/b/$f" "good.$(basename "$f")" && ok || bad "small/b/$f not written"
  done
  dd if=/dev/zero of=small/fill bs=4096 >/dev/null 2>&1 # until no block is left
  [ "$(df --output=avail small | tail -1 | tr -d ' ')" = 0 ] && ok || bad "the tmpfs is not full: $(df small)"
  # Planning again: g1's recon has no room. Refused before anything is written, saying why (it used to fail only at
  # plan.json); the previous plan stays and --status reads it.
  "$bin" batch cat.toml -o small/b --slurm >s2.out 2>s2.err && bad "submit on a full disk: exit 0"
  grep -q "small/b: the outputs of 1 galaxie(s) still to do need at least about .* of disk, but only 0 bytes is free there" s2.err \
    && ok || bad "full disk, plan: '$(cat s2.err)'"
  cmp -s small/b/plan.json good.plan.json && cmp -s small/b/slurm/jobs.json good.jobs.json && \
    cmp -s small/b/slurm/collect.sbatch good.collect.sbatch && ok || bad "a full disk changed plan.json, jobs.json or the scripts"
  "$bin" batch --status small/b >status.txt 2>&1 && grep -q "^1 galaxies:" status.txt && ok || bad "--status after a full disk: $(cat status.txt)"
  # The collect step: summary.json and index.html stay as they were.
  "$bin" batch cat.toml -o small/b --task collect >c2.out 2>c2.err && bad "collect on a full disk: exit 0"
  grep -q "No space left on device" c2.err && ok || bad "full disk, collect: '$(cat c2.err)'"
  cmp -s small/b/summary.json good.summary.json && cmp -s small/b/index.html good.index.html && ok || bad "a full disk changed summary.json or index.html"
  [ -z "$(find small -name '.*tmp*')" ] && ok || bad "temporaries left: $(find small -name '.*tmp*')"
  # A fly-by onto the full disk is refused before its first frame, saying how much it needs; nothing is written.
  synth32 "$bin" g.vdb || bad "synth"
  "$bin" flyby g.vdb -o small/fly --path orbit --frames 50 --width 64 --height 64 -q >f.out 2>f.err && bad "flyby on a full disk: exit 0"
  grep -q "small/fly: 50 frame(s) of 64x64 need at least about .* of disk, but only 0 bytes is free there" f.err && ok \
    || bad "flyby on a full disk: '$(cat f.err)'"
  [ ! -e small/fly ] && ok || bad "flyby on a full disk left small/fly"
  # So is a recon, before its work (it was found only after the whole reconstruction).
  "$bin" recon --visible v.png -o small/r --quality draft -q >r.out 2>r.err && bad "recon on a full disk: exit 0"
  grep -q "small/r: the reconstruction's outputs need at least about .* of disk, but only 0 bytes is free there" r.err && ok \
    || bad "recon on a full disk: '$(cat r.err)'"
  grep -q "recon: \(read\|preprocess\)" r.err && bad "recon on a full disk started its work: '$(cat r.err)'" || ok
  [ ! -e small/r ] && ok || bad "recon on a full disk left small/r"
  ;;
ForceKeepsInputs)
  # Replacing the output folder deletes what is in it: an input there is refused before any work, --force or not.
  R=(--quality draft --map-res 16 -q)
  mkdir photos && cp v.png photos/m.png && echo mine > photos/notes.txt
  rm -f out.txt err.txt
  expect_error "--visible inside -o, --force" "photos: holds the input photos/m.png, which replacing this folder would delete" \
    "$bin" recon --visible photos/m.png -o photos --force "${R[@]}"
  expect_error "--visible inside -o/, --force" "holds the input photos/./m.png" "$bin" recon --visible photos/./m.png -o photos/ --force "${R[@]}"
  ln -s photos alias
  expect_error "--visible through a link to -o" "holds the input alias/m.png" "$bin" recon --visible alias/m.png -o photos --force "${R[@]}"
  expect_error "--stars inside -o" "holds the input photos/m.png" "$bin" recon --visible v.png --stars photos/m.png -o photos --force "${R[@]}"
  expect_error "--dust inside -o" "holds the input photos/m.png" \
    "$bin" recon --visible v.png --dust v.png --dust photos/m.png -o photos --force "${R[@]}"
  cmp -s photos/m.png v.png && [ "$(cat photos/notes.txt)" = mine ] && ok || bad "the inputs' folder changed"
  # A recon folder's own render as the next recon's input, into that folder: refused without --force too.
  timeout -k 5 300 "$bin" recon --visible v.png -o r1 "${R[@]}" && ok || bad "recon r1"
  cp r1/render.png render.copy
  expect_error "an input inside its recon folder" "r1: holds the input r1/render.png" "$bin" recon --visible r1/render.png -o r1 "${R[@]}"
  cmp -s r1/render.png render.copy && ok || bad "r1/render.png changed"
  # Beside the folder or below the input's folder is fine: a folder only named alike, and an output inside photos/.
  cp v.png r1x.png
  timeout -k 5 300 "$bin" recon --visible r1x.png -o r1 "${R[@]}" && [ -s r1x.png ] && ok || bad "an input beside -o was refused"
  timeout -k 5 300 "$bin" recon --visible photos/m.png -o photos/out "${R[@]}" && cmp -s photos/m.png v.png && ok \
    || bad "an output inside the input's folder"
  # galaxyvdb geometry's figures are named after the photographs: into the photographs' folder they replaced them (and
  # `-o m.png` for m.png too), --force or not; a foreign folder needs --force; a second run into one is refused.
  cp v.png photos/n.png
  expect_error "geometry figures over their photographs" "photos/m.png: writing there would replace the input photos/m.png" \
    "$bin" geometry photos/m.png photos/n.png -o photos --force -q
  expect_error "geometry -o its input" "photos/m.png: writing there would replace the input photos/m.png" "$bin" geometry photos/m.png -o photos/m.png
  ln -s m.png photos/link.png
  expect_error "geometry -o a link to its input" "photos/link.png: writing there would replace the input photos/m.png" \
    "$bin" geometry photos/m.png -o photos/link.png
  cmp -s photos/m.png v.png && cmp -s photos/n.png v.png && ok || bad "geometry changed its inputs"
  mkdir -p theirs && echo mine > theirs/m.png
  expect_error "geometry into a foreign folder" "theirs: this folder is not empty and was not written by galaxyvdb" \
    "$bin" geometry photos/m.png photos/n.png -o theirs -q
  [ "$(cat theirs/m.png)" = mine ] && ok || bad "geometry wrote into a foreign folder"
  "$bin" geometry photos/m.png photos/n.png -o geo -q >/dev/null && "$bin" geometry photos/m.png photos/n.png -o geo -q >/dev/null \
    && [ -s geo/m.png ] && [ -s geo/index.html ] && ok || bad "geometry into its own folder, twice"
  ;;
HugeVdb)
  # Counted without making the tiles voxels: the check must not allocate what it refuses (under ulimit -v, so that a
  # regression fails with bad_alloc instead of taking the machine).
  limited=(bash -c 'ulimit -v 8388608 && exec "$@"' limited)
  /usr/bin/python3 - <<'PY' || { echo "FAIL: pyopenvdb could not write the hostile VDBs"; exit 1; }
import pyopenvdb as v
meta, ref = dict(v.readMetadata("g.vdb")), v.read("g.vdb", "density")
def pair(name, fill):
    grids = []
    for n in ("density", "illumination"):
        g = v.FloatGrid(); g.name = n; g.transform = ref.transform; fill(g); grids.append(g)
    v.write(name, grids=grids, metadata=meta)
pair("tiles.vdb", lambda g: g.fill((0, 0, 0), (4095, 4095, 4095), 0.5, True))  # one root tile of 4096^3 voxels
def far(g):
    a = g.getAccessor(); a.setValueOn((-2000000000, 0, 0), 0.5); a.setValueOn((2000000000, 0, 0), 0.5)
pair("far.vdb", far)
PY
  [ "$(stat -c %s tiles.vdb)" -lt 1000000 ] && ok || bad "tiles.vdb is not small: $(stat -c %s tiles.vdb) bytes"
  "${limited[@]}" "$bin" info tiles.vdb >info1.txt 2>&1 && ok || bad "info tiles.vdb: $(tail -3 info1.txt)"
  grep -qE "NOT a valid galaxy volume: tiles.vdb: its grids declare 1.37439e\+11 active voxels \(2 active tiles among them\), which need about [0-9.]+ TiB of memory" \
    info1.txt && ok || bad "info tiles.vdb: $(grep -i valid info1.txt)"
  rm -f out.txt err.txt
  expect_error "render of tiles" "galaxyvdb render: tiles.vdb: its grids declare 1.37439e\+11 active voxels .* but only .* is available" \
    "${limited[@]}" "$bin" render tiles.vdb -o t.exr --width 32 --height 32 -q
  EXPECT_TIMEOUT=30 expect_error "flyby of tiles" "tiles.vdb: its grids declare" "${limited[@]}" "$bin" flyby tiles.vdb -o tf --path orbit --frames 2 --width 32 --height 32 -q
  # Two far voxels: the extent, in 64 bits (info printed a negative active fraction), refused before the march.
  "$bin" info --json far.vdb >info2.json 2>&1 && ok || bad "info --json far.vdb: $(tail -3 info2.json)"
  /usr/bin/python3 - info2.json <<'PY' && ok || bad "info --json far.vdb: $(head -c 600 info2.json)"
import json, sys
j = json.load(open(sys.argv[1]))
d = {g["name"]: g for g in j["grids"]}["density"]
assert 0 < d["active_fraction_of_bounds"] < 1e-9, d
assert not j["galaxy_volume"]["valid"] and "spans 4000000001 x 1 x 1 voxels" in j["galaxy_volume"]["problem"], j["galaxy_volume"]
PY
  "$bin" info far.vdb 2>&1 | grep -qE ", -[0-9][0-9.e+-]*% of its bounds active" && bad "info far.vdb: a negative active fraction" || ok
  EXPECT_TIMEOUT=20 expect_error "render of two far voxels" \
    "galaxyvdb render: far.vdb: grid 'density' spans 4000000001 x 1 x 1 voxels; more than 1048576 along an axis" \
    "$bin" render far.vdb -o f.exr --width 32 --height 32 -q
  ;;
HugeFits)
  # FITS headers are 2880-byte blocks of 80-character cards; the data follow, here one block of the 4e10 bytes declared.
  fits() { # FILE NAXIS1 NAXIS2 DATA_BYTES
    /usr/bin/python3 - "$@" <<'PY'
import sys
name, w, h, n = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
cards = ["SIMPLE  =                    T", "BITPIX  =                  -32", "NAXIS   =                    2",
         "NAXIS1  = %20d" % w, "NAXIS2  = %20d" % h, "END"]
head = "".join(c.ljust(80) for c in cards).ljust(2880).encode()
open(name, "wb").write(head + bytes(n))
PY
  }
  limited=(bash -c 'ulimit -v 8388608 && exec "$@"' limited)
  fits huge.fits 100000 100000 2880
  fits short.fits 1000 1000 2880
  fits fine.fits 64 64 17280 # 64 x 64 x 4 bytes, padded to whole blocks
  rm -f out.txt err.txt
  expect_error "a 100000 x 100000 header in 5.6 KiB" \
    "galaxyvdb recon: huge.fits: the header declares a 100000 x 100000 image of 4-byte pixels \(37(\.[0-9])? GiB of data\), but the file is only 5.6 KiB \(5760 bytes\)" \
    "${limited[@]}" "$bin" recon --visible huge.fits -o r1 --quality draft --map-res 16 -q
  grep -q "bad_alloc" err.txt && bad "huge.fits: bad_alloc" || ok
  expect_error "a 1000 x 1000 header, data short" "short.fits: the header declares a 1000 x 1000 image .* but the file is only .*\(5760 bytes\)" \
    "$bin" recon --visible short.fits -o r2 --quality draft --map-res 16 -q
  # A whole file passes the check: the error, if any, is about its pixels (all 0, no signal), not its size.
  timeout -k 5 120 "$bin" recon --visible fine.fits -o r3 --quality draft --map-res 16 -q 2>fine.err
  ! grep -q "the header declares" fine.err && ok || bad "a whole FITS refused: $(cat fine.err)"
  # A PNG (read through the OpenImageIO module) whose header declares 200000 x 200000 pixels: its size is checked
  # against the memory before any pixel is read (under ulimit -v, as a regression would fail, not take the machine).
  /usr/bin/python3 - v.png huge.png <<'PY'
import struct, sys, zlib
data = open(sys.argv[1], "rb").read()
i = data.index(b"IHDR")
ihdr = struct.pack(">II", 200000, 200000) + data[i + 12:i + 17]
open(sys.argv[2], "wb").write(data[:i + 4] + ihdr + struct.pack(">I", zlib.crc32(b"IHDR" + ihdr)) + data[i + 21:])
PY
  expect_error "a 200000 x 200000 PNG header" \
    "galaxyvdb recon: huge.png: the PNG header declares 200000 x 200000 pixels .* but the file is only" \
    "${limited[@]}" "$bin" recon --visible huge.png -o r4 --quality draft --map-res 16 -q
  # 20000 x 20000 fits in memory: a 69-byte file declaring it took 13 s and 4.8 GB to fail. Deflate expands at most
  # 1032:1, so its rows need at least 1.1 MiB; and a PNG deflated as far as zlib goes (all zeros, level 9) passes.
  /usr/bin/python3 - <<'PY'
import struct, zlib
def chunk(t, d): return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d))
def png(name, w, h, idat):
    ihdr = struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)
    open(name, "wb").write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", idat) + chunk(b"IEND", b""))
png("lying.png", 20000, 20000, zlib.compress(b"\0" * 100))
png("zeros.png", 2048, 2048, zlib.compress(b"\0" * (2048 * (1 + 3 * 2048)), 9))
PY
  EXPECT_TIMEOUT=10 expect_error "a 69-byte PNG declaring 20000 x 20000" \
    "galaxyvdb geometry: lying.png: the PNG header declares 20000 x 20000 pixels \(1.1 GiB of rows, at least 1.1 MiB deflated\), but the file is only 69 bytes: truncated" \
    "${limited[@]}" "$bin" geometry lying.png
  "$bin" geometry zeros.png 2>zeros.err; grep -q "the image is constant" zeros.err && ok || bad "a PNG deflated to the limit: $(cat zeros.err)"
  # A JPEG codes each 8 x 8 block in at least a bit: 2000 bytes declaring 20000 x 20000 (32 s and 4.9 GB to fail) are
  # refused at once; a flat grey 2048 x 2048 JPEG (2 bits a block in its luminance, a few hundred a block in all) passes.
  oiiotool --pattern constant:color=0.5,0.5,0.5 2048x2048 3 -d uint8 -o grey.jpg && /usr/bin/python3 - <<'PY' || bad "a JPEG"
import struct
d = bytearray(open("grey.jpg", "rb").read())
i = 2
while d[i + 1] not in (0xC0, 0xC1, 0xC2):
    i += 2 + (d[i + 2] << 8 | d[i + 3])
d[i + 5:i + 9] = struct.pack(">HH", 20000, 20000)
open("lying.jpg", "wb").write(bytes(d[:2000]))
PY
  EXPECT_TIMEOUT=10 expect_error "a 2000-byte JPEG declaring 20000 x 20000" \
    "galaxyvdb geometry: lying.jpg: the JPEG header declares 20000 x 20000 pixels \(6250000 blocks of 8 x 8, each coded in at least one bit: at least 763 KiB\), but the file is only 2.0 KiB \(2000 bytes\): truncated" \
    "${limited[@]}" "$bin" geometry lying.jpg
  "$bin" geometry grey.jpg 2>grey.err; grep -q "the image is constant" grey.err && ok || bad "a flat JPEG: $(cat grey.err)"
  # A TIFF stores its samples raw or at most 64 (PackBits), 1032 (deflate) or 4096 (LZW) to 1: a 12 KB one declaring
  # 20000 x 20000 (29 s and 4.9 GB to fail) is refused; zeros in PackBits, 0.09% above its bound, and in deflate pass.
  oiiotool --pattern constant:color=0.5,0.5,0.5 64x64 3 -d uint8 --compression none -o t64.tif && /usr/bin/python3 - <<'PY' || bad "a TIFF"
import struct
d = bytearray(open("t64.tif", "rb").read())
bo = "<" if d[:2] == b"II" else ">"
ifd = struct.unpack(bo + "I", d[4:8])[0]
for k in range(struct.unpack(bo + "H", d[ifd:ifd + 2])[0]):
    e = ifd + 2 + 12 * k
    tag, typ = struct.unpack(bo + "HH", d[e:e + 4])
    if tag in (256, 257, 278):  # width, length, rows per strip
        d[e + 8:e + 12] = struct.pack(bo + "HH", 20000, 0) if typ == 3 else struct.pack(bo + "I", 20000)
open("lying.tif", "wb").write(bytes(d))
PY
  EXPECT_TIMEOUT=10 expect_error "a 12 KB TIFF declaring 20000 x 20000" \
    "galaxyvdb geometry: lying.tif: the TIFF header declares 20000 x 20000 pixels \(1.1 GiB of samples, at least 1.1 GiB as stored\), but the file is only 12 KiB" \
    "${limited[@]}" "$bin" geometry lying.tif
  # So is a BigTIFF (8-byte offsets, 20-byte entries) declaring it; a whole BigTIFF passes.
  oiiotool --pattern constant:color=0.5,0.5,0.5 64x64 3 -d uint8 --compression none --attrib tiff:bigtiff 1 -o b64.tif &&
    /usr/bin/python3 - <<'PY' || bad "a BigTIFF"
import struct
d = bytearray(open("b64.tif", "rb").read())
assert d[:4] == b"II+\0", d[:4]
ifd = struct.unpack("<Q", d[8:16])[0]
for k in range(struct.unpack("<Q", d[ifd:ifd + 8])[0]):
    e = ifd + 8 + 20 * k
    tag, typ = struct.unpack("<HH", d[e:e + 4])
    if tag in (256, 257, 278):  # width, length, rows per strip
        d[e + 12:e + 20] = struct.pack("<HHI", 20000, 0, 0) if typ == 3 else struct.pack("<II", 20000, 0) if typ == 4 else struct.pack("<Q", 20000)
open("lying_big.tif", "wb").write(bytes(d))
PY
  EXPECT_TIMEOUT=10 expect_error "a 12 KB BigTIFF declaring 20000 x 20000" \
    "galaxyvdb geometry: lying_big.tif: the BigTIFF header declares 20000 x 20000 pixels \(1.1 GiB of samples, at least 1.1 GiB as stored\), but the file is only 12 KiB" \
    "${limited[@]}" "$bin" geometry lying_big.tif
  "$bin" geometry b64.tif 2>b64.err; grep -q "the image is constant" b64.err && ok || bad "a whole BigTIFF: $(cat b64.err)"
  for c in packbits zip; do
    oiiotool --pattern constant:color=0,0,0 2048x2048 3 -d uint16 --compression $c -o zeros_$c.tif || bad "a $c TIFF"
    "$bin" geometry zeros_$c.tif 2>tif.err; grep -q "the image is constant" tif.err && ok || bad "zeros in a $c TIFF: $(cat tif.err)"
  done
  # A whole 6000 x 6000 picture fits as floats (860 MB) but its geometry does not fit under 3 GB (about 3.2 GB): it is
  # refused from its header, before a pixel is read, with the estimate (not killed, or bad_alloc, half-way). With
  # others, they are measured and it is the one that fails.
  /usr/bin/python3 - <<'PY'
import struct, zlib
def chunk(t, d): return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d))
ihdr = struct.pack(">IIBBBBB", 6000, 6000, 8, 2, 0, 0, 0)
idat = zlib.compress(b"\0" * (6000 * (1 + 3 * 6000)), 9)
open("big.png", "wb").write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", idat) + chunk(b"IEND", b""))
PY
  EXPECT_TIMEOUT=10 expect_error "a 6000 x 6000 picture under 3 GB" \
    "galaxyvdb geometry: big.png: the geometry of a 6000 x 6000 picture needs about 3.4 GiB of memory, but only .* is available \(address space left under ulimit -v.*\); bin or crop it" \
    bash -c 'ulimit -v 3145728 && exec "$@"' limited "$bin" geometry big.png
  cp v.png v2.png; rm -f out.txt err.txt
  EXPECT_TIMEOUT=60 expect_error "big.png among others under 3 GB" \
    "galaxyvdb geometry: 1 of 3 images failed: big.png\$" \
    bash -c 'ulimit -v 3145728 && exec "$@"' limited "$bin" geometry v.png big.png v2.png --json -q
  grep -q "big.png: the geometry of a 6000 x 6000 picture needs about" err.txt && ok || bad "big.png's error: $(cat err.txt)"
  /usr/bin/python3 -c 'import json, sys; a = json.load(open("out.txt")); sys.exit([("error" in e) for e in a] != [False, True, False])' &&
    ok || bad "the two others were not measured: $(head -c 600 out.txt)"
  ;;
ThicknessRatio)
  # 1e-6 allocated until bad_alloc, 0.01 ran for minutes, 1e-300 built a thin disk (under ulimit -v: a regression
  # fails instead of taking the machine).
  limited=(bash -c 'ulimit -v 8388608 && exec "$@"' limited)
  R=(--visible v.png --quality draft --map-res 16 -q)
  rm -f out.txt err.txt
  for t in 1e-6:1e-06 0.01:0.01 1e-300:1e-300 0:0 0.99:0.99 51:51 nan:nan; do
    EXPECT_TIMEOUT=30 expect_error "--thickness-ratio ${t%%:*}" \
      "the thickness ratio h_R / h_z \(--thickness-ratio\) must be between 1 \(a disk as thick as it is long\) and 50 .*, got ${t#*:}\$" \
      "${limited[@]}" "$bin" recon "${R[@]}" -o t --thickness-ratio "${t%%:*}"
  done
  EXPECT_TIMEOUT=30 expect_error "--depth 100000" "depth must be an even number of voxels, at most 8192" \
    "${limited[@]}" "$bin" recon "${R[@]}" -o t --depth 100000
  for t in -1:-1 nan:nan 1001:1001; do
    EXPECT_TIMEOUT=30 expect_error "--smooth-snr ${t%%:*}" \
      "the faint disk's smoothing \(--smooth-snr\) must be between 0 \(off\) and 1000 noise sigmas, got ${t#*:}\$" \
      "${limited[@]}" "$bin" recon "${R[@]}" -o t --smooth-snr "${t%%:*}"
  done
  # The catalogue has recon's range.
  one_galaxy cat.toml v.png
  printf 'thickness-ratio = 0.01\n' >> cat.toml
  expect_error "catalogue thickness-ratio 0.01" "thickness-ratio.*0.01 is out of range \[1, 50\]" "$bin" batch cat.toml --check
  # The thickest disk allowed: its automatic depth is bounded, and it runs in the time of any draft.
  timeout -k 5 300 "$bin" recon "${R[@]}" -o thick --thickness-ratio 1 2>thick.err && [ -s thick/galaxy.vdb ] && ok \
    || bad "--thickness-ratio 1: $(tail -3 thick.err)"
  ;;
VoxelSize)
  R=(--visible v.png --quality draft --map-res 16 -q)
  range="outside the 0.0001 to 1e\\+04 kpc galaxyvdb renders"
  expect_error "--radius-kpc 1e-30" "v.png: the scale \(from the map radius\) makes voxels of 1.25e-31 kpc, $range.*check --radius-kpc\$" \
    "$bin" recon "${R[@]}" -o t --radius-kpc 1e-30
  expect_error "--radius-kpc 1e30" "makes voxels of 1.25e\+29 kpc, $range.*check --radius-kpc\$" "$bin" recon "${R[@]}" -o t --radius-kpc 1e30
  expect_error "--scale-length-kpc 1e30" "the scale \(from the scale length\) makes voxels of .*check --scale-length-kpc\$" \
    "$bin" recon "${R[@]}" -o t --scale-length-kpc 1e30
  expect_error "--distance-mpc 1e20" "the scale \(from the distance\) makes voxels of .*check --distance-mpc and the pixel scale\$" \
    "$bin" recon "${R[@]}" -o t --distance-mpc 1e20 --pixel-scale-arcsec 1
  [ ! -e t ] && ok || bad "a refused recon left its folder"
  # The ends of the range: 16 texels across 2 R, so R = 8 l.
  for l in 0.0001 10000; do
    r=$(python3 -c "print(8 * $l * 0.999 if $l > 1 else 8 * $l * 1.001)")
    timeout -k 5 300 "$bin" recon "${R[@]}" -o "end$l" --radius-kpc "$r" 2>end.err && [ -s "end$l/galaxy.vdb" ] \
      && "$bin" render "end$l/galaxy.vdb" -o "end$l/v.exr" --width 32 --height 32 -q && ok || bad "--radius-kpc $r: $(tail -3 end.err)"
  done
  ;;
*) echo "unknown part $part"; exit 2 ;;
esac
finish "hostile $part"
