"""Blender operators and UI of the add-on: File > Import > galaxyvdb volume, a camera from a galaxyvdb
camera path (perspective for flat screens, the 180-degree domemaster fisheye), and the View3D sidebar's
galaxyvdb tab: both imports, and for the active galaxyvdb volume its file and scale, a one-click switch
between the match and physical materials, and the Cycles set-up that renders it right."""
import math
import os

import bpy
import mathutils
from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty, StringProperty
from bpy_extras.io_utils import ImportHelper

from . import camera_path, cameras, metadata, scene, shading

_MATERIALS = (("match", "Match", "galaxyvdb's own model (volume bounces 0): the image galaxyvdb render makes"),
              ("physical", "Physical", "Stars emit, dust absorbs and scatters: Cycles path-traces the scattering"))


def _bounces(material):
    return 0 if material == "match" else 8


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
        items=_MATERIALS + (("none", "None", "No material"),),
        default="match")
    units_per_kpc: FloatProperty(name="Blender units per kpc", default=1.0, min=1e-9, soft_max=1000.0)
    star_emission: FloatProperty(name="Star emission (physical)", default=1.0, min=0.0, soft_max=10.0)
    setup_render: BoolProperty(name="Set up Cycles", description="Cycles CPU settings that render the volume right", default=True)
    frame_camera: BoolProperty(name="Frame the galaxy", default=True,
                               description="Make the scene camera a camera outside the disk looking at the galaxy (inclination 60)")
    remove_cube: BoolProperty(name="Remove the default cube", default=True,
                              description="Delete the start-up file's cube if untouched (it would sit inside the galaxy)")

    def execute(self, context):
        try:
            obj, meta, st = scene.import_volume(self.filepath, self.units_per_kpc,
                                                None if self.material == "none" else self.material,
                                                self.star_emission, context=context)
        except (metadata.GalaxyVdbError, ValueError) as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        used = obj["galaxyvdb_imported_material"]
        if self.remove_cube:
            scene.remove_default_cube(context.scene)
        if self.frame_camera:
            scene.frame_galaxy(context.scene, obj)
        context.view_layer.objects.active = obj  # selected and active, so the sidebar shows its settings
        obj.select_set(True)
        if self.setup_render:
            scene.setup_cycles(context.scene, samples=64, bounces=_bounces(used if used != "none" else self.material),
                               max_steps=st["volume_max_steps"])
        for w in meta.warnings:
            self.report({"WARNING"}, w)
        self.report({"INFO"}, f"galaxyvdb: imported {obj.name} ({used})")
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


class GALAXYVDB_OT_set_material(bpy.types.Operator):
    """Give the active galaxyvdb volume the match or the physical material (built from its file's metadata)"""
    bl_idname = "galaxyvdb.set_material"
    bl_label = "galaxyvdb material"
    bl_options = {"REGISTER", "UNDO"}
    material: EnumProperty(name="Material", items=_MATERIALS, default="match")
    star_emission: FloatProperty(name="Star emission (physical)", default=1.0, min=0.0, soft_max=10.0)
    setup_render: BoolProperty(name="Set up Cycles", description="Bounces for this material (0 match, 8 physical)",
                               default=True)

    @classmethod
    def poll(cls, context):
        return scene.is_galaxyvdb_object(context.active_object)

    def execute(self, context):
        obj = context.active_object
        try:
            scene.set_material(obj, self.material, self.star_emission)
        except (metadata.GalaxyVdbError, ValueError) as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        if self.setup_render:
            _setup_for(context.scene, obj, self.material)
        self.report({"INFO"}, f"galaxyvdb: {obj.name} now has the {self.material} material")
        return {"FINISHED"}


def _setup_for(bl_scene, obj, material):
    """setup_cycles for obj's material, keeping the scene's sample count."""
    voxel = obj["galaxyvdb_voxel_size_kpc"]
    lo, hi = obj["galaxyvdb_bounds_kpc"]
    st = shading.volume_settings(voxel, math.dist(lo, hi), obj.data.render.step_size / voxel)
    samples = bl_scene.cycles.samples if bl_scene.render.engine == "CYCLES" else 64
    scene.setup_cycles(bl_scene, samples=samples, bounces=_bounces(material), max_steps=st["volume_max_steps"])


class GALAXYVDB_OT_setup_cycles(bpy.types.Operator):
    """Cycles settings that render the active galaxyvdb volume right (bounces for its material, steps, black world)"""
    bl_idname = "galaxyvdb.setup_cycles"
    bl_label = "Set up Cycles"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return scene.is_galaxyvdb_object(context.active_object)

    def execute(self, context):
        obj = context.active_object
        _setup_for(context.scene, obj, scene.material_kind(obj) or "match")
        return {"FINISHED"}


class GALAXYVDB_PT_sidebar(bpy.types.Panel):
    """View3D > Sidebar > galaxyvdb"""
    bl_idname = "GALAXYVDB_PT_sidebar"
    bl_label = "galaxyvdb"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "galaxyvdb"

    def draw(self, context):
        layout = self.layout
        col = layout.column(align=True)
        col.operator(GALAXYVDB_OT_import.bl_idname, text="Import volume", icon="IMPORT")
        col.operator(GALAXYVDB_OT_camera_path.bl_idname, text="Import camera path", icon="CAMERA_DATA")
        obj = context.active_object
        if not scene.is_galaxyvdb_object(obj):
            layout.label(text="Select a galaxyvdb volume for its settings")
            return
        box = layout.box()
        box.label(text=obj.name, icon="VOLUME_DATA")
        box.label(text=os.path.basename(obj["galaxyvdb_file"]))
        box.label(text=f"{obj['galaxyvdb_units_per_kpc']:g} Blender units per kpc")
        box.label(text=f"voxel {obj['galaxyvdb_voxel_size_kpc']:.4g} kpc, albedo {obj['galaxyvdb_albedo']:.3g}")
        kind = scene.material_kind(obj)
        box.label(text=f"material: {kind or 'none'}")
        row = box.row(align=True)
        for value, label, _ in _MATERIALS:
            op = row.operator(GALAXYVDB_OT_set_material.bl_idname, text=label, depress=(kind == value))
            op.material = value
        box.operator(GALAXYVDB_OT_setup_cycles.bl_idname, icon="SCENE")


def _menu_import(self, context):
    self.layout.operator(GALAXYVDB_OT_import.bl_idname, text="galaxyvdb volume (.vdb)")
    self.layout.operator(GALAXYVDB_OT_camera_path.bl_idname, text="galaxyvdb camera path (.json)")


_CLASSES = (GALAXYVDB_OT_import, GALAXYVDB_OT_camera_path, GALAXYVDB_OT_set_material, GALAXYVDB_OT_setup_cycles,
            GALAXYVDB_PT_sidebar)


def register():
    for c in _CLASSES:
        bpy.utils.register_class(c)
    bpy.types.TOPBAR_MT_file_import.append(_menu_import)


def unregister():
    bpy.types.TOPBAR_MT_file_import.remove(_menu_import)
    for c in reversed(_CLASSES):
        bpy.utils.unregister_class(c)
