#!/usr/bin/env bash
# The pages users open first, in a real browser (headless Chromium, Debian's package): recon's report.html (for an
# input named like an HTML tag that would run a script) and batch's index.html (a galaxy with stills and a fly-by,
# one whose input is broken) and `galaxyvdb geometry`'s contact sheet (a figure named like a tag, with '?' and '#').
# Each page: every image loads, every local link resolves, no console error, no script dialog, alt text on every
# image, no sideways scrolling at 1366 px; a screenshot of each is left in SCRATCH/shots to look at. Skips (77) when Chromium is not installed.
# Usage: browser_tests.sh GALAXYVDB SCRATCH_DIR
set -u
bin=$1; dir=$2
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
command -v chromium >/dev/null || { echo "SKIP: Chromium is not installed (apt-get install chromium)"; exit 77; }
rm -rf "$dir"; mkdir -p "$dir/shots"; cd "$dir" || exit 1
source "$here/cli_lib.sh"
source "$here/batch_lib.sh"
check_page() { # PAGE SHOT
  python3 "$here/browser_check.py" "$1" "shots/$2" >"$2.log" 2>&1 && ok || bad "$(cat "$2.log")"
  [ -s "shots/$2" ] && ok || bad "no screenshot of $1"
}

make_galaxies "$bin" || { bad "synthetic galaxies"; finish "browser"; exit 1; }
# recon's report, for an input whose name is markup that would run a script if it were not escaped.
hostile='<img src=x onerror=alert(1)>.png'
cp v1.png "$hostile"
timeout -k 5 300 "$bin" recon --visible "$hostile" -o rep --quality draft --map-res 24 -q 2>recon.err || bad "recon: $(tail -3 recon.err)"
check_page rep/report.html report.png

# batch's index: two galaxies with stills and a fly-by (its strip), and one that fails.
write_catalog cat.toml
head -c 300 v2.png > broken.png
printf '\n[[galaxy]]\nname = "broken"\nvisible = "broken.png"\n' >> cat.toml
timeout -k 5 600 "$bin" batch cat.toml -o b --threads 2 >batch.out 2>batch.err
[ -s b/index.html ] && ok || bad "no index.html: $(tail -3 batch.err)"
grep -q "broken" b/index.html && ok || bad "index.html lacks the failed galaxy"
check_page b/index.html index.png
check_page b/g1/report.html g1_report.png

# galaxyvdb geometry's contact sheet of several images, one named like markup with a '?' and a '#' (each figure's
# link percent-encoded), one broken (its card says why).
hostile_geo='<img src=x onerror=alert(2)> #1?.png'
cp v2.png "$hostile_geo"
timeout -k 5 120 "$bin" geometry v1.png "$hostile_geo" broken.png v3.png -o geo -q >geo.out 2>geo.err
[ $? = 1 ] && grep -q "1 of 4 images failed: broken.png" geo.err && ok || bad "geometry of 4 images, one broken: $(tail -3 geo.err)"
check_page geo/index.html geometry_sheet.png
finish "browser"
