"""The add-on inside headless Blender: registers, imports a small volume with the right bounds, grids
and material values, and refuses bad files with a clear error.

    blender -b --factory-startup --python-exit-code 1 -P tests/blender/blender_addon_tests.py -- \
        ADDON_DIR GOOD.vdb SCRATCH PATH.json JOBS_DIR [TEST ...]
TEST: run only these, by name (e.g. Addon.test_physical_material); every test starts from an empty factory scene.
(GOOD.vdb: a galaxyvdb volume with an emission grid, e.g. `galaxyvdb synth --bake-emission`; PATH.json:
`galaxyvdb flyby GOOD.vdb --path orbit --path-only`'s; JOBS_DIR/{perspective,fisheye}/job.json:
`galaxyvdb blender render GOOD.vdb --path PATH.json --frames 5 --job-only` for those cameras.)
"""
import math
import os
import sys
import unittest

ADDON, GOOD, SCRATCH, PATH_JSON, JOBS = sys.argv[sys.argv.index("--") + 1:][:5]
ONLY = sys.argv[sys.argv.index("--") + 6:]
sys.path.insert(0, ADDON)

import bpy  # noqa: E402
import mathutils  # noqa: E402
import pyopenvdb  # noqa: E402

import galaxyvdb  # noqa: E402
from galaxyvdb import metadata, shading  # noqa: E402


def fresh():
    bpy.ops.wm.read_factory_settings(use_empty=True)


class _Layout:
    """Records what a panel's draw() puts in it (background Blender draws no UI), checking each call's keywords
    and icon against bpy.types.UILayout's own (a bad one would fail only when a user opens the sidebar)."""
    def __init__(self, out):
        self.out = out

    @staticmethod
    def _check(function, kw):
        rna = bpy.types.UILayout.bl_rna.functions[function]
        params = {p.identifier for p in rna.parameters}
        assert set(kw) <= params, f"UILayout.{function} has no {set(kw) - params}"
        if "icon" in kw:
            assert kw["icon"] in rna.parameters["icon"].enum_items.keys(), f"no icon {kw['icon']}"

    def column(self, **kw):
        return self

    def row(self, **kw):
        return self

    def box(self):
        return self

    def label(self, text="", **kw):
        self._check("label", kw)
        self.out.append(text)

    def operator(self, idname, text="", **kw):
        self._check("operator", kw)
        assert hasattr(getattr(bpy.ops, idname.split(".")[0]), idname.split(".")[1]), f"no operator {idname}"
        self.out.append(f"[{text or idname}]")
        return type("Props", (), {})()


def _draw_panel():
    out = []
    panel = type("P", (), {"layout": _Layout(out)})()
    bpy.types.GALAXYVDB_PT_sidebar.draw(panel, bpy.context)
    return out


class Addon(unittest.TestCase):
    def setUp(self):
        fresh()  # each test on its own empty scene, whatever ran before it

    def test_registers_its_operators(self):
        galaxyvdb.register()
        try:
            self.assertTrue(hasattr(bpy.ops.import_scene, "galaxyvdb"))
            self.assertTrue(hasattr(bpy.ops.galaxyvdb, "camera_path"))
            fresh()
            self.assertEqual(bpy.ops.import_scene.galaxyvdb(filepath=GOOD, units_per_kpc=2.0), {"FINISHED"})
            self.assertEqual(len([o for o in bpy.context.scene.objects if o.type == "VOLUME"]), 1)
        finally:
            galaxyvdb.unregister()

    def test_sidebar_switches_the_material_in_one_click(self):
        galaxyvdb.register()
        try:
            fresh()
            self.assertTrue(hasattr(bpy.types, "GALAXYVDB_PT_sidebar"))
            # Nothing selected: the material buttons are unavailable (poll), the panel says what to do.
            self.assertFalse(bpy.ops.galaxyvdb.set_material.poll())
            self.assertIn("Select a galaxyvdb volume", " ".join(_draw_panel()))
            self.assertEqual(bpy.ops.import_scene.galaxyvdb(filepath=GOOD, material="match"), {"FINISHED"})
            obj = bpy.context.active_object
            self.assertEqual(obj.type, "VOLUME")
            shown = " ".join(_draw_panel())
            self.assertIn(os.path.basename(GOOD), shown)
            self.assertIn("material: match", shown)
            self.assertEqual(bpy.context.scene.cycles.volume_bounces, 0)
            # Physical, as the import would have built it (the values of test_physical_material), bounces 8.
            self.assertEqual(bpy.ops.galaxyvdb.set_material(material="physical", star_emission=2.0), {"FINISHED"})
            self.assertEqual(len(obj.data.materials), 1)
            self.check_physical(obj, 2.0)
            self.assertEqual(bpy.context.scene.cycles.volume_bounces, 8)
            self.assertIn("material: physical", " ".join(_draw_panel()))
            # ... and back: the match material again, the old one gone, bounces 0.
            self.assertEqual(bpy.ops.galaxyvdb.set_material(material="match"), {"FINISHED"})
            attrs = {n.attribute_name for n in obj.data.materials[0].node_tree.nodes if n.bl_idname == "ShaderNodeAttribute"}
            self.assertEqual(attrs, {"density", "emission"})
            self.assertEqual(len([m for m in bpy.data.materials if m.get("galaxyvdb_material")]), 1)
            self.assertEqual(bpy.context.scene.cycles.volume_bounces, 0)
        finally:
            galaxyvdb.unregister()

    def test_world_bounds_are_the_grids_bounds_times_the_scale(self):
        fresh()
        scale = 2.5
        obj, meta, st = galaxyvdb.import_volume(GOOD, scale, "match")
        bpy.context.view_layer.update()
        # Independent: the active voxels' faces from pyopenvdb's own grids (the C++ Bounds rule).
        lo, hi = [1e30] * 3, [-1e30] * 3
        for name in ("density", "illumination"):
            g = pyopenvdb.read(GOOD, name)
            a, b = g.evalActiveVoxelBoundingBox()
            wa = g.transform.indexToWorld(tuple(c - 0.5 for c in a))
            wb = g.transform.indexToWorld(tuple(c + 0.5 for c in b))
            lo = [min(x, y) for x, y in zip(lo, wa)]
            hi = [max(x, y) for x, y in zip(hi, wb)]
        import mathutils
        # Where Blender puts each voxel's value: Cycles samples a value at its cell's centre, index
        # + 0.5 through the grid's matrix; it must land where OpenVDB's transform puts the voxel, times
        # the scale, so that the rendered volume fills exactly the grid's bounds in kpc x scale.
        g = next(g for g in obj.data.grids if g.name == "density")
        ref = pyopenvdb.read(GOOD, "density")
        for ijk in ((0, 0, 0), (5, -3, 2)):
            got = obj.matrix_world @ g.matrix_object @ mathutils.Vector(tuple(c + 0.5 for c in ijk))
            want = ref.transform.indexToWorld(ijk)
            for i in range(3):
                self.assertAlmostEqual(got[i], want[i] * scale, places=4)
        self.assertEqual(tuple(obj.scale), (scale, scale, scale))
        for i, c in enumerate(obj["galaxyvdb_bounds_kpc"][0]):
            self.assertAlmostEqual(c, lo[i], places=4)

    def test_grids_and_match_material_are_what_the_metadata_says(self):
        fresh()
        obj, meta, st = galaxyvdb.import_volume(GOOD, 1.0, "match")
        vol = obj.data
        self.assertEqual({g.name for g in vol.grids} >= {"density", "illumination", "emission"}, True)
        self.assertEqual(vol.render.clipping, 0.0)
        self.assertEqual(vol.render.space, "OBJECT")
        self.assertEqual(vol.render.precision, "FULL")
        nodes = vol.materials[0].node_tree.nodes
        absorb = next(n for n in nodes if n.bl_idname == "ShaderNodeVolumeAbsorption")  # Volume Absorption
        scale = next(n for n in nodes if n.bl_idname == "ShaderNodeMath").inputs[1].default_value
        md = pyopenvdb.readMetadata(GOOD)
        for c in range(3):
            self.assertAlmostEqual((1 - absorb.inputs["Color"].default_value[c]) * scale, md["extinction_ratio"][c], places=5)
        attrs = {n.attribute_name for n in nodes if n.bl_idname == "ShaderNodeAttribute"}
        self.assertEqual(attrs, {"density", "emission"})

    def check_physical(self, obj, star_emission):
        """obj's material is the physical one of the metadata: sigma_a + sigma_s = r_c kappa, sigma_s / kappa = a,
        emission k s / l."""
        nodes = obj.data.materials[0].node_tree.nodes
        scatter = next(n for n in nodes if n.bl_idname == "ShaderNodeVolumeScatter")
        absorb = next(n for n in nodes if n.bl_idname == "ShaderNodeVolumeAbsorption")
        scale = next(n for n in nodes if n.bl_idname == "ShaderNodeMath").inputs[1].default_value
        md = pyopenvdb.readMetadata(GOOD)
        for c in range(3):
            s = scatter.inputs["Color"].default_value[c] * scale
            a = (1 - absorb.inputs["Color"].default_value[c]) * scale
            self.assertAlmostEqual(s + a, md["extinction_ratio"][c], places=5)
            self.assertAlmostEqual(s / (s + a), md["albedo"], places=5)
        em = next(n for n in nodes if n.bl_idname == "ShaderNodeVectorMath" and n.operation == "SCALE").inputs[0].default_value
        vs = obj["galaxyvdb_voxel_size_kpc"]
        for c in range(3):
            self.assertAlmostEqual(em[c], star_emission * md["star_color"][c] / vs, places=4)

    def test_physical_material(self):
        fresh()
        obj, meta, st = galaxyvdb.import_volume(GOOD, 1.0, "physical", star_emission=2.0)
        self.check_physical(obj, 2.0)

    def test_camera_path_keys_the_cameras_galaxyvdb_computes(self):
        import json
        import math
        for cam, dome in (("perspective", False), ("fisheye", True)):
            fresh()
            with open(os.path.join(JOBS, cam, "job.json")) as f:
                records = json.load(f)["frames"]
            scale = 2.0
            obj = galaxyvdb.load_camera_path(bpy.context.scene, PATH_JSON, frames=5, dome=dome, scale=scale)
            for fr in records:
                bpy.context.scene.frame_set(fr["frame"])
                m, rec = obj.matrix_world, fr["camera"]
                for i in range(3):
                    self.assertAlmostEqual(m[i][3], rec["position"][i] * scale, places=4)
                    for col, key in ((0, "right"), (1, "up"), (2, "back")):
                        self.assertAlmostEqual(m[i][col], rec[key][i], places=4, msg=f"{cam} frame {fr['frame']} {key}")
                if dome:
                    self.assertEqual(obj.data.cycles.panorama_type, "FISHEYE_EQUIDISTANT")
                    self.assertAlmostEqual(obj.data.cycles.fisheye_fov, math.pi, places=6)
                else:
                    self.assertAlmostEqual(math.degrees(obj.data.angle_y), rec["fov_deg"], places=3)

    def test_the_first_click_on_a_default_recon_output_works(self):
        # A file as recon writes it by default (no baked emission) imported into Blender's start-up scene with the
        # operator's defaults: it imports (physical, with a warning that says how to get match), the untouched
        # default cube is gone, and the scene camera is outside the disk looking at the galaxy's centre with all
        # of the disk in its field of view (before: an error, then a grey cube in pink fog from inside the disk).
        bpy.ops.wm.read_factory_settings(use_empty=False)
        self.assertIn("Cube", bpy.context.scene.objects)
        grids = [g for g in pyopenvdb.readAll(GOOD)[0] if g.name in ("density", "illumination", "star_color_map", "star_color_plane")]
        unbaked = os.path.join(SCRATCH, "recon_default.vdb")
        pyopenvdb.write(unbaked, grids=grids, metadata=dict(pyopenvdb.readMetadata(GOOD)))
        galaxyvdb.register()
        try:
            self.assertEqual(bpy.ops.import_scene.galaxyvdb(filepath=unbaked), {"FINISHED"})
        finally:
            galaxyvdb.unregister()
        sc = bpy.context.scene
        self.assertNotIn("Cube", sc.objects)
        vols = [o for o in sc.objects if o.type == "VOLUME"]
        self.assertEqual(len(vols), 1)
        obj = vols[0]
        self.assertEqual(obj["galaxyvdb_imported_material"], "physical")
        self.assertEqual(obj.data.materials[0].get("galaxyvdb_material"), "physical")
        cam = sc.camera
        self.assertIsNotNone(cam)
        lo, hi = obj["galaxyvdb_bounds_kpc"]
        radius = 0.5 * max(hi[0] - lo[0], hi[1] - lo[1])
        centre = mathutils.Vector([0.5 * (a + b) for a, b in zip(lo, hi)]) + obj.location
        self.assertGreater((cam.location - centre).length, 2.0 * radius)  # outside the disk
        view = cam.matrix_world.to_quaternion() @ mathutils.Vector((0.0, 0.0, -1.0))
        self.assertLess(math.degrees(view.angle(centre - cam.location)), 0.5)  # looking at the centre
        half_fov = 0.5 * cam.data.angle  # the lens's wider angle
        self.assertLess(math.degrees(math.atan(radius / (cam.location - centre).length)), math.degrees(half_fov))
        self.assertGreater(cam.data.clip_end, (cam.location - centre).length + radius)
        # A cube the user moved is theirs: kept.
        bpy.ops.wm.read_factory_settings(use_empty=False)
        bpy.context.scene.objects["Cube"].location = (1.0, 2.0, 3.0)
        galaxyvdb.register()
        try:
            bpy.ops.import_scene.galaxyvdb(filepath=unbaked)
        finally:
            galaxyvdb.unregister()
        self.assertIn("Cube", bpy.context.scene.objects)

    def test_bad_files_are_refused_clearly(self):
        fresh()
        with self.assertRaisesRegex(metadata.GalaxyVdbError, "no such file"):
            galaxyvdb.import_volume(os.path.join(SCRATCH, "nope.vdb"))
        garbage = os.path.join(SCRATCH, "garbage.vdb")
        with open(garbage, "wb") as f:
            f.write(b"\0garbage" * 64)
        with self.assertRaisesRegex(metadata.GalaxyVdbError, "cannot read as VDB"):
            galaxyvdb.import_volume(garbage)
        # A VDB without galaxyvdb metadata (a plain smoke grid).
        g = pyopenvdb.FloatGrid()
        g.name = "density"
        g.getAccessor().setValueOn((0, 0, 0), 1.0)
        foreign = os.path.join(SCRATCH, "smoke.vdb")
        pyopenvdb.write(foreign, grids=[g])
        with self.assertRaisesRegex(metadata.GalaxyVdbError, "not a galaxyvdb volume"):
            galaxyvdb.import_volume(foreign)
        # galaxyvdb metadata, but no illumination grid.
        partial = os.path.join(SCRATCH, "no_illumination.vdb")
        pyopenvdb.write(partial, grids=[g], metadata=dict(pyopenvdb.readMetadata(GOOD)))
        with self.assertRaisesRegex(metadata.GalaxyVdbError, "missing grid\\(s\\) illumination"):
            galaxyvdb.import_volume(partial)
        # The match material needs the baked emission.
        ill = pyopenvdb.FloatGrid()
        ill.name = "illumination"
        ill.getAccessor().setValueOn((0, 0, 0), 1.0)
        unbaked = os.path.join(SCRATCH, "unbaked.vdb")
        pyopenvdb.write(unbaked, grids=[g, ill], metadata=dict(pyopenvdb.readMetadata(GOOD)))
        with self.assertRaisesRegex(metadata.GalaxyVdbError, "galaxyvdb bake"):
            galaxyvdb.import_volume(unbaked, material="match", strict=True)
        self.assertEqual(len(bpy.data.volumes), 0)  # nothing half-imported is left behind
        galaxyvdb.register()
        try:
            with self.assertRaisesRegex(RuntimeError, "garbage.vdb: cannot read as VDB"):  # the operator's ERROR report
                bpy.ops.import_scene.galaxyvdb(filepath=garbage)
        finally:
            galaxyvdb.unregister()


if __name__ == "__main__":
    os.makedirs(SCRATCH, exist_ok=True)
    result = unittest.main(argv=[sys.argv[0], "-v"] + ONLY, exit=False).result
    if not result.wasSuccessful():
        raise SystemExit(1)
