"""galaxyvdb for Blender 3.4: import a galaxyvdb volume (File > Import > galaxyvdb volume) with the
`match` material (Cycles renders what `galaxyvdb render` renders) or the `physical` one (Cycles' path
tracer scatters the star light), and key a camera from a galaxyvdb camera path.

Scripts:
    import galaxyvdb
    obj, meta, settings = galaxyvdb.import_volume("galaxy.vdb", scale=1.0, material="match")
    galaxyvdb.set_material(obj, "physical")            # the sidebar's Physical button
    galaxyvdb.load_camera_path(bpy.context.scene, "fly/path.json", frames=240)

The pure-Python modules (metadata, shading, cameras, camera_path) import without Blender.
"""
bl_info = {
    "name": "galaxyvdb",
    "author": "galaxyvdb",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "File > Import > galaxyvdb volume (.vdb); View3D > Sidebar > galaxyvdb",
    "description": "Spiral-galaxy volumes from galaxyvdb: matching and physical Cycles materials, camera paths, domemasters",
    "category": "Import-Export",
}

try:
    import bpy  # noqa: F401
    _HAVE_BPY = True
except ImportError:  # plain Python: only the pure modules
    _HAVE_BPY = False

if _HAVE_BPY:
    from .scene import import_volume, set_camera, set_material, setup_cycles  # noqa: F401
    from .ops import register, unregister, load_camera_path  # noqa: F401
