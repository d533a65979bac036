"""The add-on's pure-Python logic (no bpy), checked against independent truths: the C++ tool's own
metadata and cameras, MODEL.md's formulas.

    /usr/bin/python3 tests/blender/test_addon_pure.py GALAXYVDB_BINARY SCRATCH_DIR
"""
import json
import math
import os
import subprocess
import sys
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "blender"))

from galaxyvdb import cameras, metadata, shading  # noqa: E402

GALAXYVDB, SCRATCH = sys.argv[1], sys.argv[2]
os.makedirs(SCRATCH, exist_ok=True)


def run(*args):
    subprocess.run([GALAXYVDB, *args], check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


class Metadata(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.vdb = os.path.join(SCRATCH, "pure.vdb")
        run("synth", "-o", cls.vdb, "--resolution", "16", "--table-photons", "2000", "--albedo", "0.7", "--direct-emission", "0.3")
        cls.info = json.loads(subprocess.run([GALAXYVDB, "info", "--json", cls.vdb], check=True, capture_output=True, text=True).stdout)

    def test_values_are_what_the_cpp_reader_reads(self):
        m = metadata.read(self.vdb)
        md = self.info["metadata"]
        self.assertAlmostEqual(m.albedo, 0.7, places=6)
        self.assertAlmostEqual(m.direct_emission, 0.3, places=6)
        for a, b in zip(m.extinction_ratio, md["extinction_ratio"]):
            self.assertAlmostEqual(a, b, places=5)
        self.assertEqual(len(m.p_table), len(md["p_table"]))
        self.assertEqual(m.warnings, [])

    def test_ccm89_default_matches_the_files_ratios(self):
        # A file without extinction_ratio falls back to CCM89 at its wavelengths: the C++ value.
        md = {"model_version": 1, "albedo": 0.6, "r_v": 3.1, "wavelengths_um": (0.65, 0.55, 0.45)}
        m = metadata.parse(md, "x.vdb")
        for a, b in zip(m.extinction_ratio, self.info["metadata"]["extinction_ratio"]):
            self.assertAlmostEqual(a, b, places=4)
        self.assertTrue(any("extinction_ratio" in w for w in m.warnings))

    def test_model_page_test_values(self):
        # MODEL.md §3: 1.3245 at 0.44 um, 0.7502 at 0.70 um, 0.4788 at 0.90 um (R_V 3.1).
        for lam, want in ((0.44, 1.3245), (0.70, 0.7502), (0.90, 0.4788)):
            self.assertAlmostEqual(metadata._ccm89(lam, 3.1), want, places=4)

    def test_errors_name_the_file_and_the_problem(self):
        with self.assertRaisesRegex(metadata.GalaxyVdbError, "y.vdb: not a galaxyvdb volume"):
            metadata.parse({"creator": "houdini"}, "y.vdb")
        with self.assertRaisesRegex(metadata.GalaxyVdbError, "albedo must be in"):
            metadata.parse({"model_version": 1, "albedo": 1.5}, "y.vdb")
        with self.assertRaisesRegex(metadata.GalaxyVdbError, "'star_color' must be a vec3"):
            metadata.parse({"model_version": 1, "albedo": 0.6, "star_color": "red"}, "y.vdb")
        with self.assertRaisesRegex(metadata.GalaxyVdbError, "model_version 2 is not supported"):
            metadata.parse({"model_version": 2}, "y.vdb")
        with self.assertRaisesRegex(metadata.GalaxyVdbError, "no such file"):
            metadata.read(os.path.join(SCRATCH, "missing.vdb"))
        bad = os.path.join(SCRATCH, "garbage.vdb")
        with open(bad, "wb") as f:
            f.write(b"not a vdb at all" * 10)
        with self.assertRaisesRegex(metadata.GalaxyVdbError, "garbage.vdb: cannot read as VDB"):
            metadata.read(bad)

    def test_p_table_interpolation(self):
        m = metadata.parse({"model_version": 1, "albedo": 0.6, "p_table": "0,0.2,0.3", "p_table_tau_max": 10.0}, "z")
        self.assertAlmostEqual(m.p_of(2.5), 0.1)
        self.assertAlmostEqual(m.p_of(7.5), 0.25)
        self.assertAlmostEqual(m.p_of(50.0), 0.3)  # clamped at tau_max (MODEL.md §6)


class Shading(unittest.TestCase):
    meta = metadata.parse({"model_version": 1, "albedo": 0.6, "extinction_ratio": (0.83, 1.0, 1.29)}, "m")

    def test_match_absorption_is_r_c_kappa(self):
        # Cycles: sigma_a = (1 - Color) * Density, Density = scale * kappa_V.
        d = shading.match_dust(self.meta)
        for c, r in zip(d.absorption_color, self.meta.extinction_ratio):
            self.assertAlmostEqual((1 - c) * d.density_scale, r)
            self.assertTrue(0 <= c <= 1)
        self.assertEqual(d.scatter_color, (0.0, 0.0, 0.0))

    def test_physical_splits_extinction_by_albedo(self):
        d = shading.physical_dust(self.meta)
        for ca, cs, r in zip(d.absorption_color, d.scatter_color, self.meta.extinction_ratio):
            sigma_a, sigma_s = (1 - ca) * d.density_scale, cs * d.density_scale
            self.assertAlmostEqual(sigma_a + sigma_s, r)       # extinction kappa_c / kappa_V
            self.assertAlmostEqual(sigma_s / (sigma_a + sigma_s), 0.6)  # albedo

    def test_volume_settings(self):
        s = shading.volume_settings(0.5, 100.0, 1.0)
        self.assertEqual(s["clipping"], 0.0)
        self.assertEqual(s["space"], "OBJECT")
        self.assertGreaterEqual(s["volume_max_steps"], 400)
        self.assertAlmostEqual(s["step_size"], 0.5)
        with self.assertRaises(ValueError):
            shading.volume_settings(0.0, 1.0)


class StarColourPlane(unittest.TestCase):
    """plane_texture: every voxel of the plane lands on its own pixel centre where Cycles samples that voxel."""

    def test_each_voxel_is_its_pixel_at_its_cell_centre(self):
        import numpy
        import pyopenvdb as vdb

        l = 0.25
        g = vdb.Vec3SGrid((1.0, 1.0, 1.0))
        g.transform = vdb.createLinearTransform(voxelSize=l)
        g.transform.translate((0.5 * l, 0.5 * l, 0.5 * l))  # voxel centres at (index + 0.5) l, as galaxyvdb writes
        g.name = "star_color_plane"
        rng = numpy.random.default_rng(3)
        values = {}
        acc = g.getAccessor()
        for i in range(-7, 5):
            for j in range(-3, 9):
                v = tuple(float(x) for x in rng.uniform(0.2, 5.0, 3))
                acc.setValueOn((i, j, 0), v)
                values[(i, j)] = v
        tex = shading.plane_texture(g)
        self.assertEqual((tex.width, tex.height), (12, 12))
        for (i, j), v in values.items():
            # Cycles reads voxel (i, j) at the middle of its index cell, object space indexToWorld(i + 0.5, ...).
            p = g.transform.indexToWorld((i + 0.5, j + 0.5, 0.5))
            u, w = ((p[a] - tex.offset[a]) * tex.scale[a] for a in range(2))
            px, py = u * tex.width - 0.5, w * tex.height - 0.5  # pixel coordinates, centres at integers
            self.assertAlmostEqual(px, i + 7, places=9)
            self.assertAlmostEqual(py, j + 3, places=9)
            for c in range(3):
                self.assertAlmostEqual(float(tex.rgba[j + 3, i + 7, c]), v[c], places=6)
        acc.setValueOn((0, 0, 2), (1.0, 1.0, 1.0))
        with self.assertRaisesRegex(ValueError, "one voxel layer"):
            shading.plane_texture(g)


class Cameras(unittest.TestCase):
    """pose_frame (the add-on's interactive path camera) against the C++ Camera's records."""

    @classmethod
    def setUpClass(cls):
        cls.vdb = os.path.join(SCRATCH, "cameras.vdb")
        run("synth", "-o", cls.vdb, "--resolution", "16", "--table-photons", "2000")
        cls.records = {}
        for cam in ("perspective", "fisheye"):
            out = os.path.join(SCRATCH, "job_" + cam)
            size = ["--width", "64", "--height", "64"]
            run("blender", "render", cls.vdb, "-o", out, "--camera", cam, "--path", "orbit", "--frames", "5", "--job-only", "--force", *size)
            with open(os.path.join(out, "job.json")) as f:
                cls.records[cam] = json.load(f)["frames"]
            # flyby's own resolved path for the same camera (a domemaster's preset is aimed at the dome's
            # sweet spot): blender render must follow the same path.
            run("flyby", cls.vdb, "-o", os.path.join(SCRATCH, "path_" + cam), "--camera", cam, "--path", "orbit",
                "--path-only", "--force", *size)

    def test_path_poses_give_the_cpp_frames(self):
        from galaxyvdb import camera_path
        for cam, dome in (("perspective", None), ("fisheye", 15.0)):
            path = camera_path.load(os.path.join(SCRATCH, "path_" + cam, "path.json"))
            for fr in self.records[cam]:
                k = fr["frame"]
                pose = camera_path.evaluate(path, camera_path.frame_time(path, k, 5))
                r, u, b = cameras.pose_frame(pose["position"], pose["look_at"], pose["up"], 0.0, dome)
                rec = fr["camera"]
                for got, want in ((r, rec["right"]), (u, rec["up"]), (b, rec["back"]), (pose["position"], rec["position"])):
                    for g, w in zip(got, want):
                        self.assertAlmostEqual(g, w, places=5, msg=f"{cam} frame {k}")

    def test_blender_settings(self):
        rec = self.records["perspective"][0]["camera"]
        s = cameras.blender_camera(rec)
        self.assertEqual(s["type"], "PERSP")
        self.assertAlmostEqual(math.degrees(s["angle_y"]), rec["fov_deg"])
        m = cameras.matrix_world(rec, 2.0)
        self.assertAlmostEqual(m[0][3], 2.0 * rec["position"][0])
        self.assertEqual([m[i][2] for i in range(3)], rec["back"])
        fish = cameras.blender_camera(self.records["fisheye"][0]["camera"])
        self.assertAlmostEqual(fish["fisheye_fov"], math.pi)
        with self.assertRaisesRegex(ValueError, "square"):
            cameras.blender_camera(dict(self.records["fisheye"][0]["camera"], width=64, height=32))
        ortho = {"type": "ortho", "width": 100, "height": 50, "ortho_width": 10.0, "ortho_height": 10.0}
        ortho.update(position=[0, 0, 1], right=[1, 0, 0], up=[0, 1, 0], back=[0, 0, 1])
        self.assertEqual(cameras.blender_camera(ortho)["pixel_aspect"], (1.0, 2.0))  # 0.1 x 0.2 kpc pixels


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0], "-v"])
