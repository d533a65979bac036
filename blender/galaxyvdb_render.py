"""Headless Cycles renders of a galaxyvdb job, run by `galaxyvdb blender render`:

    blender -b --factory-startup --python-exit-code 1 -P blender/galaxyvdb_render.py -- JOB.json

The job (written by the C++ tool, which also computed every camera with galaxyvdb's own Camera):
    {"volume": "g.vdb", "material": "match"|"physical", "samples": S, "bounces": B, "step": 1.0,
     "star_emission": 1.0, "threads": 0, "seed": 0, "quiet": false,
     "frames": [{"frame": k, "file": "DIR/.staging/frame_00001.exr", "camera": {...camera record...}}]}

Each frame is rendered to a temporary name beside its "file" and renamed to it when complete (the tool
then writes the final frame atomically, while the next one renders). Progress
goes to stderr as `galaxyvdb-blender: frame K done (I/N) in S s`; any error is an exception, which
--python-exit-code turns into a non-zero exit.
"""
import json
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import bpy  # noqa: E402

import galaxyvdb  # noqa: E402
from galaxyvdb import scene as gscene  # noqa: E402


def main(argv):
    if len(argv) != 1:
        raise SystemExit("usage: blender -b --factory-startup --python-exit-code 1 -P galaxyvdb_render.py -- JOB.json")
    with open(argv[0]) as f:
        job = json.load(f)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    sc = bpy.context.scene
    obj, meta, st = galaxyvdb.import_volume(job["volume"], 1.0, job["material"], job.get("star_emission", 1.0),
                                            job.get("step", 1.0), context=bpy.context, strict=True)  # the job's material or an error
    gscene.setup_cycles(sc, job["samples"], job["bounces"], st["volume_max_steps"], job.get("threads", 0), job.get("seed", 0))
    n = len(job["frames"])
    for i, fr in enumerate(job["frames"]):
        t0 = time.time()
        gscene.set_camera(sc, fr["camera"])
        # Rendered under a temporary name and renamed when complete: the tool writes each frame it finds
        # under its final name while Cycles renders the next.
        part = os.path.join(os.path.dirname(fr["file"]), "." + os.path.basename(fr["file"])[:-len(".exr")] + ".part.exr")
        sc.render.filepath = part
        bpy.ops.render.render(write_still=True)
        if not os.path.isfile(part):
            raise RuntimeError(f"Cycles wrote no image for frame {fr['frame']} ({part})")
        os.replace(part, fr["file"])
        if not job.get("quiet", False):
            sys.stderr.write(f"galaxyvdb-blender: frame {fr['frame']} done ({i + 1}/{n}) in {time.time() - t0:.2f} s\n")
            sys.stderr.flush()


if __name__ == "__main__":
    main(sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else [])
