#!/usr/bin/env bash
# galaxyvdb batch on this machine, end to end, on three small synthetic galaxies: a bad catalogue is refused with
# every problem and nothing written; the outputs are complete (each galaxy as recon -o writes it, stills, fly-by
# frames, summary.json, index.html); a rerun skips everything; killed (SIGKILL) and rerun, it finishes the rest
# without redoing what was complete; a changed option reruns only that galaxy; one bad input fails only its galaxy.
# Usage: batch_cli_tests.sh GALAXYVDB SCRATCH_DIR [PART]   (PART: all | run | kill | change | bad)
set -u
bin=$1; dir=$2; part=${3:-all}
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
rm -rf "$dir"; mkdir -p "$dir"; cd "$dir" || exit 1
source "$here/cli_lib.sh"
source "$here/batch_lib.sh"
make_galaxies "$bin" || { bad "synthetic galaxies"; finish "batch CLI"; exit 1; }
write_catalog cat.toml

if [ "$part" = all ] || [ "$part" = run ]; then
  # A bad catalogue: every problem at once, each naming the galaxy and the key; nothing written.
  cat > badcat.toml <<'EOF'
[defaults]
quality = "fast"
[[galaxy]]
name = "g1"
visible = "nope.png"
[[galaxy]]
name = "g1"
visible = "v2.png"
mapres = 3
EOF
  expect_error "bad catalogue" "badcat.toml: 4 problems, nothing done" "$bin" batch badcat.toml -o badout
  for want in "\[defaults\]: key 'quality'" "galaxy 'g1': key 'visible': nope.png: no such file" \
              "galaxy 'g1': key 'mapres': unknown key" "galaxy 'g1': key 'name': duplicate"; do
    grep -q "$want" err.txt && ok || bad "bad catalogue: '$want' not in '$(cat err.txt)'"
  done
  "$bin" batch cat.toml --check >/dev/null && ok || bad "--check of a valid catalogue"
  mkdir foreign && echo mine > foreign/notes.txt
  expect_error "foreign folder" "foreign.*not written by galaxyvdb" "$bin" batch cat.toml -o foreign
  rm -rf foreign

  # The whole catalogue: three galaxies, two at a time on one thread each.
  timeout -k 5 600 "$bin" batch cat.toml -o out --threads 2 >run.out 2>run.err && ok || bad "batch: $(tail -5 run.err)"
  check_outputs out "g1 g2 g3" && ok || bad "outputs incomplete"
  grep -qE "done .*running.* left" run.err && grep -q "ETA" run.err && ok || bad "progress lines: $(cat run.err)"
  grep -qE "^g2 +ok" run.out && ok || bad "summary table: $(cat run.out)"
  check_summary out "g1=ok g2=ok g3=ok" && ok || bad "summary.json"
  # The same folder as recon -o writes it, with the same fit (one thread each, as in the batch).
  timeout -k 5 300 "$bin" recon --visible v1.png -o ref1 --quality draft --map-res 24 --threads 1 -q && ok || bad "reference recon"
  [ "$(cd ref1 && ls -A | sort)" = "$(cd out/g1 && ls -A | grep -vxE 'stills|flyby|flyby_strip.png' | sort)" ] && ok || bad "files differ from recon -o"
  # The strip is what a browser can show of the EXR frames: one row of the four frames, 240 px each, the first and
  # the last (in the mean) as grade shows them.
  "$bin" grade out/g1/flyby/frame_00001.exr out/g1/flyby/frame_00004.exr -o graded -q && /usr/bin/python3 - <<'PY' && ok || bad "fly-by strip"
import OpenImageIO as oiio, sys
s = oiio.ImageBuf("out/g1/flyby_strip.png"); w, h = s.spec().width, s.spec().height
th = h
assert w == 4 * 240 + 3 * 2 and th == 160, (w, h)
def mean(buf, roi):
    return sum(oiio.ImageBufAlgo.computePixelStats(buf, roi).avg[:3]) / 3
for name, col, row in (("frame_00001", 0, 0), ("frame_00004", 3, 0)):
    tile = mean(s, oiio.ROI(col * 242, col * 242 + 240, row * (th + 2), row * (th + 2) + th, 0, 1, 0, 3))
    g = oiio.ImageBuf("graded/" + name + ".png"); want = mean(g, g.roi)
    print(name, tile, want)
    assert abs(tile - want) < 0.02 + 0.1 * want, (name, tile, want)
PY
  python3 -c "
import json,sys
a=json.load(open('ref1/fit.json'))['fit']['psnr_db']; b=json.load(open('out/g1/fit.json'))['fit']['psnr_db']
sys.exit(0 if a==b else 1)" && ok || bad "the batch's fit differs from recon -o's"
  # Unchanged: everything skipped, nothing rewritten.
  before=$(stamps out)
  timeout -k 5 120 "$bin" batch cat.toml -o out --threads 2 >rerun.out 2>rerun.err && ok || bad "rerun: $(tail -3 rerun.err)"
  check_summary out "g1=skipped g2=skipped g3=skipped" && ok || bad "rerun not all skipped"
  [ "$before" = "$(stamps out)" ] && ok || bad "rerun rewrote outputs"
  "$bin" batch --status out > status.txt && grep -q "3 galaxies: 3 done (0 failed)" status.txt && ok || bad "--status: $(cat status.txt)"
  # Only the renders changed: the reconstruction stays, the stills are new.
  sed -i 's/^stills = \[60\]/stills = [45]/' cat.toml
  vdb=$(stat -c %y out/g1/galaxy.vdb)
  timeout -k 5 300 "$bin" batch cat.toml -o out --threads 2 >r2.out 2>r2.err && ok || bad "renders rerun: $(tail -3 r2.err)"
  [ "$vdb" = "$(stat -c %y out/g1/galaxy.vdb)" ] && [ -s out/g1/stills/still_045.png ] && [ ! -e out/g1/stills/still_060.png ] \
    && ok || bad "a renders change redid the recon or kept old stills"
  sed -i 's/^stills = \[45\]/stills = [60]/' cat.toml
fi

if [ "$part" = all ] || [ "$part" = kill ]; then
  # Killed (SIGKILL) once g1 is complete and g2 is under way; the rerun redoes nothing of g1.
  "$bin" batch cat.toml -o kout --jobs 1 --threads 1 >k1.out 2>k1.err & bpid=$!
  for _ in $(seq 600); do grep -qs '"status": "ok"' kout/status/g1.json && break; sleep 0.2; done
  grep -qs '"status": "ok"' kout/status/g1.json && ok || bad "g1 never completed before the kill"
  sleep 0.5
  kill -KILL $bpid; wait $bpid 2>/dev/null
  # Its children die with it (PR_SET_PDEATHSIG): nothing goes on writing into kout.
  for _ in $(seq 50); do ps -eo args | grep -v grep | grep -q -- "-o $dir/kout/\|-o kout/" || break; sleep 0.2; done
  ps -eo args | grep -v grep | grep -q -- "kout/g" && bad "children of the killed batch still run" || ok
  # --status knows the killed batch's galaxy is not running any more (its process is gone).
  "$bin" batch --status kout > kstatus.txt && grep -q "0 running, 2 left.*; stopped (the batch was interrupted or killed" kstatus.txt && grep -q "g2 *interrupted" kstatus.txt && ok \
    || bad "--status after SIGKILL: $(cat kstatus.txt)"
  g1=$(stamps kout/g1)
  timeout -k 5 600 "$bin" batch cat.toml -o kout --threads 2 >k2.out 2>k2.err && ok || bad "rerun after kill: $(tail -3 k2.err)"
  check_summary kout "g1=skipped g2=ok g3=ok" && ok || bad "rerun after kill: statuses"
  [ "$g1" = "$(stamps kout/g1)" ] && ok || bad "rerun after kill redid g1"
  check_outputs kout "g1 g2 g3" && ok || bad "outputs after kill + rerun incomplete"
  # Ctrl-C (SIGINT) while g1 is under way (issue 22): exit 130 with one line, and --status says interrupted, as
  # after SIGKILL (it listed the galaxy as failed, "recon: interrupted", and the batch as finished).
  "$bin" batch cat.toml -o iout --jobs 1 --threads 1 >i1.out 2>i1.err & bpid=$!
  for _ in $(seq 600); do grep -qs '"status": "running"' iout/status/g1.json && break; sleep 0.1; done
  sleep 0.5
  kill -INT $bpid; wait $bpid; rc=$?
  [ $rc -eq 130 ] && grep -q "^galaxyvdb batch: interrupted; the galaxies completed so far are kept" i1.err && ok \
    || bad "batch SIGINT: rc $rc, $(tail -2 i1.err)"
  "$bin" batch --status iout > istatus.txt && grep -q "g1 *interrupted" istatus.txt && ! grep -q "failed  " istatus.txt \
    && grep -q "stopped (the batch was interrupted" istatus.txt && ok || bad "--status after SIGINT: $(cat istatus.txt)"
  timeout -k 5 600 "$bin" batch cat.toml -o iout --threads 2 -q >/dev/null 2>i2.err && check_summary iout "g1=ok g2=ok g3=ok" && ok \
    || bad "rerun after SIGINT: $(tail -3 i2.err)"
fi

if [ "$part" = all ] || [ "$part" = change ]; then
  timeout -k 5 600 "$bin" batch cat.toml -o cout --threads 2 -q >c1.out 2>c1.err || bad "change: first run: $(tail -3 c1.err)"
  g1=$(stamps cout/g1); g2=$(stamps cout/g2); g3=$(stamps cout/g3)
  # g2 gets its own map resolution: only g2 is redone.
  sed -i '/^visible = "v2.png"/a map-res = 16' cat.toml
  timeout -k 5 600 "$bin" batch cat.toml -o cout --threads 2 >c2.out 2>c2.err && ok || bad "change: rerun: $(tail -3 c2.err)"
  check_summary cout "g1=skipped g2=ok g3=skipped" && ok || bad "changed option: statuses"
  [ "$g1" = "$(stamps cout/g1)" ] && [ "$g3" = "$(stamps cout/g3)" ] && ok || bad "changed option redid another galaxy"
  [ "$g2" != "$(stamps cout/g2)" ] && grep -q '"map_res": 16\|"n": 16' cout/g2/fit.json && ok || bad "g2 not redone with map-res 16"
  # g3 gets renders of its own ([galaxy.renders] after its [[galaxy]]): another still and no fly-by. Only g3's
  # renders are redone (not its reconstruction), and the others are untouched.
  g1=$(stamps cout/g1); vdb3=$(stat -c %y cout/g3/galaxy.vdb)
  cp cat.toml cat_before_g3.toml
  printf '[galaxy.renders]\nstills = [30]\nflyby = "none"\n' >> cat.toml
  timeout -k 5 600 "$bin" batch cat.toml -o cout --threads 2 >c3.out 2>c3.err && ok || bad "per-galaxy renders: $(tail -3 c3.err)"
  check_summary cout "g1=skipped g2=skipped g3=ok" && ok || bad "per-galaxy renders: statuses"
  [ "$g1" = "$(stamps cout/g1)" ] && [ "$vdb3" = "$(stat -c %y cout/g3/galaxy.vdb)" ] && ok || bad "per-galaxy renders redid g1 or g3's recon"
  [ -s cout/g3/stills/still_030.png ] && [ ! -e cout/g3/stills/still_060.png ] && [ ! -e cout/g3/flyby/frame_00001.exr ] \
    && [ -s cout/g1/stills/still_060.png ] && [ -s cout/g1/flyby/frame_00004.exr ] && ok || bad "per-galaxy renders: wrong files"
  "$bin" batch --status cout > c3status.txt && grep -qE "g3 +ok *$" c3status.txt && grep -qE "g1 +skipped +4/4 frames" c3status.txt \
    && ok || bad "per-galaxy renders: --status $(cat c3status.txt)"
  mv cat_before_g3.toml cat.toml
  sed -i '/^map-res = 16/d' cat.toml
fi

if [ "$part" = all ] || [ "$part" = damaged ]; then
  # Resume verifies (issue 19, hole 7): a truncated galaxy.vdb, a 100-byte frame and a still overwritten with
  # garbage of its own size were all "skipped" on rerun. Now each is redone, and only it.
  timeout -k 5 600 "$bin" batch cat.toml -o dout --threads 2 -q >/dev/null 2>d1.err && ok || bad "batch: $(tail -3 d1.err)"
  truncate -s 5000 dout/g1/galaxy.vdb
  head -c 100 /dev/urandom > dout/g2/flyby/frame_00002.exr
  still=dout/g3/stills/still_060.png; head -c "$(stat -c %s "$still")" /dev/urandom > "$still"; garbage=$(md5sum < "$still")
  f1=$(stat -c %y dout/g2/flyby/frame_00001.exr); v3=$(stat -c %y dout/g3/galaxy.vdb)
  timeout -k 5 600 "$bin" batch cat.toml -o dout --threads 2 -q >d2.out 2>d2.err && ok || bad "rerun: $(tail -3 d2.err)"
  check_summary dout "g1=ok g2=ok g3=ok" && ok || bad "damaged outputs were skipped"
  "$bin" info dout/g1/galaxy.vdb >/dev/null 2>&1 && ok || bad "g1's truncated galaxy.vdb was not reconstructed again"
  /usr/bin/python3 -c "
import OpenImageIO as oiio, sys
b = oiio.ImageBuf('dout/g2/flyby/frame_00002.exr'); b.read(force=True); sys.exit(0 if b.spec().width == 48 and not b.has_error else 1)" && ok \
    || bad "g2's 100-byte frame was not rendered again"
  [ "$f1" = "$(stat -c %y dout/g2/flyby/frame_00001.exr)" ] && ok || bad "g2's intact frame 1 was rendered again"
  [ "$(md5sum < "$still")" != "$garbage" ] && ok || bad "g3's garbage still was kept"
  [ "$v3" = "$(stat -c %y dout/g3/galaxy.vdb)" ] && ok || bad "g3's intact reconstruction was redone for a still"
  timeout -k 5 120 "$bin" batch cat.toml -o dout --threads 2 -q >/dev/null 2>&1
  check_summary dout "g1=skipped g2=skipped g3=skipped" && ok || bad "the repaired batch is not skipped whole"
fi

if [ "$part" = all ] || [ "$part" = bad ]; then
  # One galaxy's picture is not an image: it alone fails, the batch exits non-zero at the end.
  echo "not an image" > broken.png
  { cat cat.toml; printf '[[galaxy]]\nname = "g4"\nvisible = "broken.png"\n'; } > badinput.toml
  timeout -k 5 600 "$bin" batch badinput.toml -o bout --threads 2 >b.out 2>b.err; rc=$?
  [ $rc -ne 0 ] && ok || bad "a failed galaxy gave exit 0"
  grep -q "1 of 4 galaxies failed" b.err && ok || bad "failure count: $(tail -3 b.err)"
  check_summary bout "g1=ok g2=ok g3=ok g4=failed" && ok || bad "bad input: statuses"
  python3 -c "
import json,sys
g4=[g for g in json.load(open('bout/summary.json')) if g['name']=='g4'][0]
sys.exit(0 if 'broken.png' in g4['error'] and g4['psnr_db'] is None else 1)" && ok || bad "g4's error does not name its file"
  check_outputs bout "g1 g2 g3" && ok || bad "the other galaxies' outputs"
  [ ! -e bout/g4/galaxy.vdb ] && ok || bad "partial output for g4"
  grep -q "broken.png" bout/index.html && ok || bad "index.html lacks g4's error"
fi

finish "batch CLI ($part)"
