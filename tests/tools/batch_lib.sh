# Shared by the batch tests (local and Slurm); source after cli_lib.sh, in the scratch folder.
#   make_galaxies BIN            three small synthetic galaxies as 8-bit pictures v1.png, v2.png, v3.png
#   write_catalog FILE           their catalogue: draft recon, a still, a 4-frame fly-by in chunks of 2
#   check_outputs DIR "NAMES"    every galaxy folder complete, index.html linking to each report and showing the
#                                fly-by's strip
#   check_summary DIR "N=S ..."  summary.json lists exactly these names with these statuses, numbers for ok ones
#   stamps DIR                   modification times of every file below DIR (to tell what was rewritten)

make_galaxies() {
  local bin=$1
  "$bin" synth -o g.vdb --resolution 64 --table-photons 2000 --threads 2 >/dev/null 2>&1 || return 1
  "$bin" render g.vdb -o v1.exr --png v1.png --inclination 30 --roll 10 --width 112 --height 112 --threads 2 -q || return 1
  "$bin" render g.vdb -o v2.exr --png v2.png --inclination 45 --roll -20 --width 112 --height 112 --threads 2 -q || return 1
  "$bin" render g.vdb -o v3.exr --png v3.png --inclination 20 --roll 60 --width 112 --height 112 --threads 2 -q || return 1
  rm -f v1.exr v2.exr v3.exr
}

write_catalog() {
  cat > "$1" <<'EOF'
# Three synthetic galaxies, draft quality, small renders (the batch tests).
[defaults]
quality = "draft"
map-res = 24

[defaults.renders]
stills = [60]
still-size = 64
flyby = "orbit"
frames = 4
flyby-size = [48, 32]
chunk = 2

[[galaxy]]
name = "g1"
visible = "v1.png"

[[galaxy]]
name = "g2"
visible = "v2.png"

[[galaxy]]
name = "g3"
visible = "v3.png"
inclination = 20
EOF
}

check_outputs() {
  local d=$1 g f rc=0
  [ "$(head -1 "$d/.galaxyvdb" 2>/dev/null)" = "galaxyvdb batch" ] || { echo "  $d/.galaxyvdb is not batch's"; rc=1; }
  for g in $2; do
    for f in galaxy.vdb fit.json report.html render.png render_60.png stills/still_060.png stills/still_060.exr \
             flyby/path.json flyby/frame_00001.exr flyby/frame_00002.exr flyby/frame_00003.exr flyby/frame_00004.exr \
             flyby_strip.png; do
      [ -s "$d/$g/$f" ] || { echo "  $d/$g/$f missing"; rc=1; }
    done
    [ -e "$d/$g/flyby/frame_00005.exr" ] && { echo "  $d/$g: a fifth frame"; rc=1; }
    grep -q "href=\"$g/report.html\"" "$d/index.html" 2>/dev/null || { echo "  index.html: no link to $g/report.html"; rc=1; }
    grep -q "src=\"$g/stills/still_060.png\"" "$d/index.html" 2>/dev/null || { echo "  index.html: no thumbnail of $g"; rc=1; }
    grep -q "src=\"$g/flyby_strip.png\" alt=\"$g fly-by, frames from first to last\"" "$d/index.html" 2>/dev/null \
      || { echo "  index.html: no fly-by strip of $g"; rc=1; }
  done
  return $rc
}

check_summary() {
  python3 - "$1/summary.json" "$2" <<'PY'
import json, math, sys
rows = json.load(open(sys.argv[1]))
want = dict(kv.split("=") for kv in sys.argv[2].split())
got = {r["name"]: r["status"] for r in rows}
if got != want:
    sys.exit(f"  statuses {got}, expected {want}")
for r in rows:
    assert set(r) == {"name", "status", "seconds", "psnr_db", "active_voxels", "vdb_bytes", "error"}, r
    if r["status"] in ("ok", "skipped"):
        assert r["error"] is None, r
        assert r["psnr_db"] > 25 and r["active_voxels"] > 0 and r["vdb_bytes"] > 0, r
    if r["status"] == "ok":
        assert r["seconds"] > 0, r
    if r["status"] == "skipped":
        assert r["seconds"] == 0, r
    if r["status"] == "failed":
        assert r["error"], r
PY
}

stamps() { find "$1" -type f ! -path '*/status/*' ! -path '*/logs/*' ! -path '*/slurm/*' ! -name summary.json ! -name index.html ! -name plan.json -printf '%P %T@\n' | sort; }
