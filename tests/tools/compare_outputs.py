#!/usr/bin/python3
"""Compares two recon output folders by content, for a change that must not change what recon writes (a
refactoring): every EXR and PNG pixel, every voxel of every grid in galaxy.vdb, fit.json's values, report.html's text.
Dates, timings, the command line and galaxy.vdb's size in bytes (it holds the command line) are left out.

    /usr/bin/python3 tests/tools/compare_outputs.py BEFORE_DIR AFTER_DIR     # exit 1 when anything differs
"""
import json
import os
import re
import sys

import numpy as np
import OpenImageIO as oiio
import pyopenvdb as vdb
a, b = sys.argv[1], sys.argv[2]


def strip(o):
    if isinstance(o, dict):
        return {k: strip(v) for k, v in o.items() if not re.search(r'seconds|date|wall|time|vdb_file_bytes', k)}
    if isinstance(o, list): return [strip(v) for v in o]
    return o
bad = 0
for root, _, files in os.walk(a):
    for f in sorted(files):
        pa = os.path.join(root, f); pb = os.path.join(b, os.path.relpath(pa, a))
        if not os.path.exists(pb): print('MISSING', pb); bad += 1; continue
        if f.endswith('.json'):
            same = strip(json.load(open(pa))) == strip(json.load(open(pb)))
        elif f.endswith('.exr') or f.endswith('.png'):
            x = oiio.ImageBuf(pa).get_pixels(oiio.FLOAT); y = oiio.ImageBuf(pb).get_pixels(oiio.FLOAT)
            same = x.shape == y.shape and np.array_equal(x, y, equal_nan=True)
        elif f.endswith('.vdb'):
            ga = vdb.readAllGridMetadata(pa); names = sorted(g.name for g in ga)
            same = names == sorted(g.name for g in vdb.readAllGridMetadata(pb))
            for n in names:
                A = vdb.read(pa, n); B = vdb.read(pb, n)
                if A.activeVoxelCount() != B.activeVoxelCount(): same = False; continue
                bb = A.evalActiveVoxelBoundingBox()
                if bb != B.evalActiveVoxelBoundingBox(): same = False; continue
                shape = tuple(int(bb[1][i] - bb[0][i] + 1) for i in range(3))
                isvec = 'Vec3' in type(A).__name__
                da = np.zeros(shape + ((3,) if isvec else ()), np.float32); db = da.copy()
                A.copyToArray(da, ijk=bb[0]); B.copyToArray(db, ijk=bb[0])
                same = same and np.array_equal(da, db)
        elif f.endswith('.html'):
            # the convergence plot's time axis and the stage costs change run to run: their SVGs are left out
            clean = lambda s: re.sub(r'<svg.*?</svg>|wall time \(s\)</th><td>[\d.]+|\d+\.\d+ s\b|\d{4}-\d\d-\d\dT[\d:]+Z', 'T', s, flags=re.S)
            same = clean(open(pa).read()) == clean(open(pb).read())
        else:
            same = open(pa, 'rb').read() == open(pb, 'rb').read()
        if not same: print('DIFF', pa); bad += 1
print('compared', a, b, 'differences:', bad)
sys.exit(1 if bad else 0)
