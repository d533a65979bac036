"""Blender operators and UI of the add-on: File > Import > galaxyvdb volume, and a camera from a
galaxyvdb camera path (perspective for flat screens, the 180-degree domemaster fisheye)."""
import math

import bpy
import mathutils
from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty, StringProperty
from bpy_extras.io_utils import ImportHelper

from . import camera_path, cameras, metadata, scene


def load_camera_path(bl_scene, path_file, frames, fps=24.0, dome=False, dome_tilt_deg=15.0, scale=1.0,
                     name="galaxyvdb path camera", default_fov_deg=45.0):
    """Keys a camera on frames 1..frames along a galaxyvdb camera path, spread over the path's duration
    as `galaxyvdb flyby --frames` spreads them (camera_path.frame_time).
    Domemasters: the 180-degree equidistant fisheye with the flyby's tilt. Returns the camera object."""
    path = camera_path.load(path_file)
    if frames < 1:
        raise ValueError("frames must be >= 1")
    cam = bpy.data.objects.new(name, bpy.data.cameras.new(name))
    bl_scene.collection.objects.link(cam)
    bl_scene.camera = cam
    if dome:
        cam.data.type = "PANO"
        cam.data.cycles.panorama_type = "FISHEYE_EQUIDISTANT"
        cam.data.cycles.fisheye_fov = math.pi
    else:
        cam.data.type = "PERSP"
        cam.data.sensor_fit = "VERTICAL"
    cam.data.clip_start, cam.data.clip_end = 1e-4 * scale, 1e6 * scale
    for k in range(1, frames + 1):
        pose = camera_path.evaluate(path, camera_path.frame_time(path, k, frames))
        r, u, b = cameras.pose_frame(pose["position"], pose["look_at"], pose["up"], 0.0, dome_tilt_deg if dome else None)
        cam.matrix_world = mathutils.Matrix(cameras.matrix_world({"right": r, "up": u, "back": b, "position": pose["position"]}, scale))
        cam.keyframe_insert("location", frame=k)
        cam.keyframe_insert("rotation_euler", frame=k)
        if not dome:
            # A key's fov < 0 means "the camera's own" (galaxyvdb's default 45 degrees), as in cameraSpecAt.
            cam.data.angle_y = math.radians(pose["fov"] if pose["fov"] >= 0 else default_fov_deg)
            cam.data.keyframe_insert("lens", frame=k)
    bl_scene.frame_start, bl_scene.frame_end = 1, frames
    bl_scene.render.fps = max(1, int(round(fps)))
    return cam


class GALAXYVDB_OT_import(bpy.types.Operator, ImportHelper):
    """Import a galaxyvdb volume (.vdb) with a Cycles material built from its metadata"""
    bl_idname = "import_scene.galaxyvdb"
    bl_label = "Import galaxyvdb volume"
    bl_options = {"REGISTER", "UNDO"}
    filename_ext = ".vdb"
    filter_glob: StringProperty(default="*.vdb", options={"HIDDEN"})
    material: EnumProperty(
        name="Material",
        items=(("match", "Match", "galaxyvdb's own model (volume bounces 0): the image galaxyvdb render makes"),
               ("physical", "Physical", "Stars emit, dust absorbs and scatters: Cycles path-traces the scattering"),
               ("none", "None", "No material")),
        default="match")
    units_per_kpc: FloatProperty(name="Blender units per kpc", default=1.0, min=1e-9, soft_max=1000.0)
    star_emission: FloatProperty(name="Star emission (physical)", default=1.0, min=0.0, soft_max=10.0)
    setup_render: BoolProperty(name="Set up Cycles", description="Cycles CPU settings that render the volume right", default=True)

    def execute(self, context):
        try:
            obj, meta, st = scene.import_volume(self.filepath, self.units_per_kpc,
                                                None if self.material == "none" else self.material,
                                                self.star_emission, context=context)
        except (metadata.GalaxyVdbError, ValueError) as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        if self.setup_render:
            bounces = 0 if self.material == "match" else 8
            scene.setup_cycles(context.scene, samples=64, bounces=bounces, max_steps=st["volume_max_steps"])
        for w in meta.warnings:
            self.report({"WARNING"}, w)
        self.report({"INFO"}, f"galaxyvdb: imported {obj.name} ({self.material})")
        return {"FINISHED"}


class GALAXYVDB_OT_camera_path(bpy.types.Operator, ImportHelper):
    """Key a camera along a galaxyvdb camera path (galaxyvdb flyby --path-only writes one)"""
    bl_idname = "galaxyvdb.camera_path"
    bl_label = "galaxyvdb camera path"
    bl_options = {"REGISTER", "UNDO"}
    filename_ext = ".json"
    filter_glob: StringProperty(default="*.json", options={"HIDDEN"})
    frames: IntProperty(name="Frames", default=240, min=1)
    fps: FloatProperty(name="FPS", default=24.0, min=1.0)
    dome: BoolProperty(name="Domemaster (180 fisheye)", default=False)
    tilt: FloatProperty(name="Dome tilt", default=15.0, min=0.0, max=90.0)
    units_per_kpc: FloatProperty(name="Blender units per kpc", default=1.0, min=1e-9)

    def execute(self, context):
        try:
            load_camera_path(context.scene, self.filepath, self.frames, self.fps, self.dome, self.tilt, self.units_per_kpc)
        except (camera_path.PathError, ValueError, OSError) as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        return {"FINISHED"}


def _menu_import(self, context):
    self.layout.operator(GALAXYVDB_OT_import.bl_idname, text="galaxyvdb volume (.vdb)")
    self.layout.operator(GALAXYVDB_OT_camera_path.bl_idname, text="galaxyvdb camera path (.json)")


_CLASSES = (GALAXYVDB_OT_import, GALAXYVDB_OT_camera_path)


def register():
    for c in _CLASSES:
        bpy.utils.register_class(c)
    bpy.types.TOPBAR_MT_file_import.append(_menu_import)


def unregister():
    bpy.types.TOPBAR_MT_file_import.remove(_menu_import)
    for c in reversed(_CLASSES):
        bpy.utils.unregister_class(c)
