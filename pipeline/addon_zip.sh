#!/usr/bin/env bash
# The Blender add-on as a zip for Edit > Preferences > Add-ons > Install...: pipeline/addon_zip.sh [OUT.zip]
# (default out/galaxyvdb-blender.zip). The zip holds the galaxyvdb/ package of blender/ (no caches).
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
OUT=${1:-$ROOT/out/galaxyvdb-blender.zip}
mkdir -p "$(dirname "$OUT")"
python3 - "$ROOT/blender" "$OUT" <<'PY'
import os, sys, zipfile
src, out = sys.argv[1], sys.argv[2]
tmp = out + ".tmp"
with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
    for d, dirs, files in os.walk(os.path.join(src, "galaxyvdb")):
        dirs[:] = [x for x in dirs if x != "__pycache__"]
        for f in sorted(files):
            if f.endswith(".py"):
                p = os.path.join(d, f)
                z.write(p, os.path.relpath(p, src))
os.replace(tmp, out)
print(out)
PY
