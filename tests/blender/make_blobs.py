"""Writes a galaxyvdb volume of three glowing blobs around the origin, for the fisheye test:
red in front (+y), green on the left (-x, for a camera looking along +y with z up), blue at the
zenith (+z). The model metadata is copied from a galaxyvdb file (argument 2), so the volume is valid.

    /usr/bin/python3 make_blobs.py OUT.vdb TEMPLATE.vdb
"""
import sys

import pyopenvdb as vdb

out, template = sys.argv[1], sys.argv[2]
md = dict(vdb.readMetadata(template))
l = 0.25
xf = vdb.createLinearTransform(voxelSize=l)
dens, ill = vdb.FloatGrid(), vdb.FloatGrid()
cmap = vdb.Vec3SGrid((1.0, 1.0, 1.0))
for g, name in ((dens, "density"), (ill, "illumination"), (cmap, "star_color_map")):
    g.transform = xf
    g.name = name
    g.gridClass = vdb.GridClass.FOG_VOLUME
blobs = (((0.0, 5.0, 0.0), (1.0, 0.0, 0.0)), ((-5.0, 0.0, 0.0), (0.0, 1.0, 0.0)), ((0.0, 0.0, 5.0), (0.0, 0.0, 1.0)))
da, ia, ca = dens.getAccessor(), ill.getAccessor(), cmap.getAccessor()
r = 0.6  # blob radius, kpc
n = int(r / l) + 2
for (cx, cy, cz), colour in blobs:
    ci = [int(round(c / l)) for c in (cx, cy, cz)]
    for i in range(ci[0] - n, ci[0] + n + 1):
        for j in range(ci[1] - n, ci[1] + n + 1):
            for k in range(ci[2] - n, ci[2] + n + 1):
                d2 = (i * l - cx) ** 2 + (j * l - cy) ** 2 + (k * l - cz) ** 2
                ca.setValueOn((i, j, k), colour)
                if d2 <= r * r:
                    ia.setValueOn((i, j, k), 1.0)
                    da.setValueOn((i, j, k), 1e-3)
md["generator"] = "tests/blender/make_blobs.py"
vdb.write(out, grids=[dens, ill, cmap], metadata=md)
