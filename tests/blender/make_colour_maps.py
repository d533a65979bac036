"""Writes two copies of a galaxyvdb volume with the same star colours, red centre and blue outer disk: PLANE.vdb
holds them as a star-colour plane (one voxel layer, what recon writes), MAP.vdb as the 3D star-colour map of files
written before the plane, every voxel of a column the same. Both layouts must render alike in every renderer.

    /usr/bin/python3 make_colour_maps.py IN.vdb PLANE.vdb MAP.vdb
"""
import math
import sys

import numpy
import pyopenvdb as vdb

src, plane_out, map_out = sys.argv[1:4]
grids, md = vdb.readAll(src)
grids = [g for g in grids if g.name in ("density", "illumination")]
ill = next(g for g in grids if g.name == "illumination")
(i0, j0, k0), (i1, j1, k1) = ill.evalActiveVoxelBoundingBox()
i0, j0, k0, i1, j1, k1 = i0 - 1, j0 - 1, k0 - 1, i1 + 1, j1 + 1, k1 + 1  # the trilinear support
w, h, d = i1 - i0 + 1, j1 - j0 + 1, k1 - k0 + 1
column = numpy.ones((w, h, 3), dtype=numpy.float32)
for i in range(w):
    for j in range(h):
        x, y, _ = ill.transform.indexToWorld((i0 + i, j0 + j, 0))
        t = min(max((math.hypot(x, y) - 2.0) / 4.0, 0.0), 1.0)
        column[i, j] = (1.3 - 0.5 * t, 1.0, 0.6 + 0.8 * t)
for out, name, depth, z0 in ((plane_out, "star_color_plane", 1, 0), (map_out, "star_color_map", d, k0)):
    g = vdb.Vec3SGrid((1.0, 1.0, 1.0))
    g.transform = ill.transform
    g.name = name
    g.gridClass = vdb.GridClass.FOG_VOLUME
    g.copyFromArray(numpy.repeat(column[:, :, None, :], depth, axis=2), ijk=(i0, j0, z0), tolerance=(0.0, 0.0, 0.0))
    # copyFromArray leaves values equal to the background (1, 1, 1) inactive; the renderers read those as 1 too.
    md["generator"] = "tests/blender/make_colour_maps.py"
    vdb.write(out, grids=grids + [g], metadata=md)
