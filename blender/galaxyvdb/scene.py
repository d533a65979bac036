"""The bpy side of the add-on: a galaxyvdb volume as a Blender Volume object with its materials,
cameras from galaxyvdb camera records, and Cycles settings for still and sequence renders.

The values come from the pure-Python modules (metadata, shading, cameras), which are tested without
Blender; this file only wires them into Blender's data.
"""
import math
import os

import bpy

from . import cameras, metadata, shading


def _attribute(nodes, name, x, y):
    n = nodes.new("ShaderNodeAttribute")
    n.attribute_name = name
    n.location = (x, y)
    return n


def _add_shaders(mat, a, b, location):
    """An Add Shader node of the sockets a and b; returns its output."""
    add = mat.node_tree.nodes.new("ShaderNodeAddShader")
    add.location = location
    mat.node_tree.links.new(a, add.inputs[0])
    mat.node_tree.links.new(b, add.inputs[1])
    return add.outputs[0]


def _finish(mat, output, dust, colour, kind, y):
    """Volume Emission of the colour socket (strength 1, per unit length) plus the dust, into the output."""
    emit = mat.node_tree.nodes.new("ShaderNodeEmission")
    emit.inputs["Strength"].default_value = 1.0
    emit.location = (0, y)
    mat.node_tree.links.new(colour, emit.inputs["Color"])
    mat.node_tree.links.new(_add_shaders(mat, dust, emit.outputs[0], (400, 0)), output.inputs["Volume"])
    mat["galaxyvdb_material"] = kind
    return mat


def _dust_nodes(mat, dust, x=-300, y=200):
    """Density attribute * scale -> Volume Absorption (and Volume Scatter) -> an Add chain."""
    nodes, links = mat.node_tree.nodes, mat.node_tree.links
    dens = _attribute(nodes, "density", x - 400, y)
    mul = nodes.new("ShaderNodeMath")
    mul.operation = "MULTIPLY"
    mul.inputs[1].default_value = dust.density_scale
    mul.location = (x - 200, y)
    mul.label = "kappa = r_max * density"
    links.new(dens.outputs["Fac"], mul.inputs[0])
    absorb = nodes.new("ShaderNodeVolumeAbsorption")
    absorb.inputs["Color"].default_value = (*dust.absorption_color, 1.0)
    absorb.location = (x, y)
    links.new(mul.outputs[0], absorb.inputs["Density"])
    out = absorb.outputs[0]
    if any(c > 0 for c in dust.scatter_color):
        scatter = nodes.new("ShaderNodeVolumeScatter")
        scatter.inputs["Color"].default_value = (*dust.scatter_color, 1.0)
        scatter.inputs["Anisotropy"].default_value = 0.0
        scatter.location = (x, y - 200)
        links.new(mul.outputs[0], scatter.inputs["Density"])
        out = _add_shaders(mat, out, scatter.outputs[0], (x + 200, y - 100))
    return out


def _new_material(name):
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    nodes = mat.node_tree.nodes
    for n in list(nodes):
        if n.type != "OUTPUT_MATERIAL":
            nodes.remove(n)
    output = next(n for n in nodes if n.type == "OUTPUT_MATERIAL")
    output.location = (600, 0)
    return mat, output


def match_material(meta, grids, name="galaxyvdb match"):
    """MODEL.md exactly, for Cycles with volume bounces 0: absorption r_c kappa_V + the baked emission."""
    if "emission" not in grids:
        raise metadata.GalaxyVdbError(f"{meta.path}: the match material needs the 'emission' grid: "
                                      "bake it with `galaxyvdb bake IN.vdb -o OUT.vdb` (or recon/synth --bake-emission)")
    mat, output = _new_material(name)
    nodes, links = mat.node_tree.nodes, mat.node_tree.links
    dust = _dust_nodes(mat, shading.match_dust(meta))
    em_attr = _attribute(nodes, "emission", -300, -200)
    return _finish(mat, output, dust, em_attr.outputs["Color"], "match", -200)


def _plane_nodes(mat, path):
    """The star-colour plane as an image texture at the shading point's object-space (x, y) (shading.plane_texture);
    the image is packed into the .blend, so a saved scene does not need the VDB to show its colours. Returns the
    colour socket."""
    vdb = metadata._pyopenvdb()
    try:
        tex = shading.plane_texture(vdb.read(path, "star_color_plane"))
    except Exception as e:  # pyopenvdb's RuntimeError, or the layer check's ValueError
        raise metadata.GalaxyVdbError(f"{path}: cannot read the star-colour plane ({e})") from None
    image = bpy.data.images.new(f"{os.path.basename(path)} star colours", tex.width, tex.height, alpha=False, float_buffer=True)
    image.colorspace_settings.is_data = True  # multipliers, not colours: no transform, whatever the OCIO config names it
    image.pixels.foreach_set(tex.rgba.ravel())
    image.pack()
    nodes, links = mat.node_tree.nodes, mat.node_tree.links
    coords = nodes.new("ShaderNodeTexCoord")
    coords.location = (-1300, -500)
    shift = nodes.new("ShaderNodeVectorMath")
    shift.operation = "SUBTRACT"
    shift.inputs[1].default_value = tex.offset
    shift.location = (-1100, -500)
    to_uv = nodes.new("ShaderNodeVectorMath")
    to_uv.operation = "MULTIPLY"
    to_uv.inputs[1].default_value = tex.scale
    to_uv.location = (-900, -500)
    to_uv.label = "object (x, y) -> plane uv"
    node = nodes.new("ShaderNodeTexImage")
    node.image = image
    node.interpolation = "Linear"
    node.extension = "EXTEND"
    node.location = (-700, -500)
    node.label = "star_color_plane"
    links.new(coords.outputs["Object"], shift.inputs[0])
    links.new(shift.outputs["Vector"], to_uv.inputs[0])
    links.new(to_uv.outputs["Vector"], node.inputs["Vector"])
    return node.outputs["Color"]


def physical_material(meta, grids, voxel_size, star_emission=1.0, name="galaxyvdb physical"):
    """Stars emit k s c(x) L_ill / l; dust absorbs and scatters with the file's albedo (path traced)."""
    mat, output = _new_material(name)
    nodes, links = mat.node_tree.nodes, mat.node_tree.links
    dust = _dust_nodes(mat, shading.physical_dust(meta))
    ill = _attribute(nodes, "illumination", -700, -300)
    scale = nodes.new("ShaderNodeVectorMath")
    scale.operation = "SCALE"
    scale.inputs[0].default_value = shading.physical_emission_color(meta, voxel_size, star_emission)
    scale.location = (-400, -300)
    scale.label = "k s L_ill / l"
    links.new(ill.outputs["Fac"], scale.inputs["Scale"])
    colour = scale.outputs["Vector"]
    cmap = None
    if "star_color_plane" in grids:
        cmap = _plane_nodes(mat, meta.path)
    elif "star_color_map" in grids:
        cmap = _attribute(nodes, "star_color_map", -700, -500).outputs["Vector"]
    if cmap is not None:
        tint = nodes.new("ShaderNodeVectorMath")
        tint.operation = "MULTIPLY"
        tint.location = (-200, -400)
        links.new(colour, tint.inputs[0])
        links.new(cmap, tint.inputs[1])
        colour = tint.outputs["Vector"]
    mat["galaxyvdb_star_emission"] = star_emission
    return _finish(mat, output, dust, colour, "physical", -300)


def import_volume(path, scale=1.0, material="match", star_emission=1.0, step=1.0, context=None, strict=False):
    """Loads a galaxyvdb VDB as a Volume object in kpc (times `scale` Blender units per kpc) with the
    chosen material ('match', 'physical' or None). 'match' on a file without the baked emission grid (what
    recon writes unless asked) falls back to 'physical' with a warning in meta.warnings, unless `strict`
    (then it is an error). Returns the object; raises GalaxyVdbError (missing file or grid, not a galaxyvdb
    file, unreadable file, python3-openvdb missing)."""
    if not scale > 0:
        raise metadata.GalaxyVdbError(f"{path}: Blender units per kpc must be positive, got {scale}")
    if material not in (None,) + shading.MATERIALS:
        raise metadata.GalaxyVdbError(f"unknown material '{material}' (expected match or physical)")
    path = os.path.abspath(path)
    meta = metadata.read(path)
    name = os.path.splitext(os.path.basename(path))[0]
    vol = bpy.data.volumes.new(name)
    vol.filepath = path
    if not vol.grids.load():
        msg = vol.grids.error_message
        bpy.data.volumes.remove(vol)
        raise metadata.GalaxyVdbError(f"{path}: Blender cannot load the grids ({msg})")
    grids = {g.name: g for g in vol.grids}
    missing = [g for g in metadata.REQUIRED_GRIDS if g not in grids]
    if missing:
        bpy.data.volumes.remove(vol)
        raise metadata.GalaxyVdbError(f"{path}: missing grid(s) {', '.join(missing)}: not a galaxyvdb volume")
    if material == "match" and "emission" not in grids and not strict:
        material = "physical"
        meta.warnings.append("no baked 'emission' grid, so the 'match' material cannot be built: imported with "
                             "'physical' (Cycles' own scattering; bake it with `galaxyvdb bake IN.vdb -o OUT.vdb` or "
                             "recon --bake-emission for 'match', the image galaxyvdb render makes)")
    voxel_size, bounds = grid_geometry(path)
    extent = math.dist(bounds[0], bounds[1])
    st = shading.volume_settings(voxel_size, extent, step)
    vol.render.clipping = st["clipping"]
    vol.render.precision = st["precision"]
    vol.render.space = st["space"]
    vol.render.step_size = st["step_size"]
    obj = bpy.data.objects.new(name, vol)
    obj.scale = (scale, scale, scale)
    # Cycles samples a VDB value at the middle of its voxel cell [i, i + 1] in index space, OpenVDB
    # (and galaxyvdb's renderers) at index i: measured as a half-voxel shift of the whole image.
    # Moving the object back by half a voxel puts every value where OpenVDB's transform puts it.
    obj.location = tuple(-0.5 * voxel_size * scale for _ in range(3))
    (context or bpy.context).scene.collection.objects.link(obj)
    try:
        if material == "match":
            vol.materials.append(match_material(meta, grids))
        elif material == "physical":
            vol.materials.append(physical_material(meta, grids, voxel_size, star_emission))
    except metadata.GalaxyVdbError:
        bpy.data.objects.remove(obj)
        bpy.data.volumes.remove(vol)
        raise
    obj["galaxyvdb_file"] = path
    obj["galaxyvdb_voxel_size_kpc"] = voxel_size
    obj["galaxyvdb_units_per_kpc"] = scale
    obj["galaxyvdb_bounds_kpc"] = [list(bounds[0]), list(bounds[1])]
    for k in ("albedo", "direct_emission", "length_unit"):
        obj["galaxyvdb_" + k] = getattr(meta, k)
    obj["galaxyvdb_extinction_ratio"] = list(meta.extinction_ratio)
    obj["galaxyvdb_star_color"] = list(meta.star_color)
    obj["galaxyvdb_imported_material"] = material or "none"
    for w in meta.warnings:
        print(f"galaxyvdb: {path}: warning: {w}")
    return obj, meta, st


def remove_default_cube(scene):
    """Removes the start-up file's cube when it is untouched (named Cube, its 8-vertex mesh, at the origin, unrotated,
    unscaled): imported into the default scene it would sit in the middle of the galaxy. Returns whether it did."""
    cube = scene.objects.get("Cube")
    if cube is None or cube.type != "MESH" or cube.data is None or len(cube.data.vertices) != 8:
        return False
    if tuple(cube.location) != (0.0, 0.0, 0.0) or tuple(cube.rotation_euler) != (0.0, 0.0, 0.0) or tuple(cube.scale) != (1.0, 1.0, 1.0):
        return False
    mesh = cube.data
    bpy.data.objects.remove(cube)
    if mesh.users == 0:
        bpy.data.meshes.remove(mesh)
    return True


def frame_galaxy(scene, obj, inclination_deg=60.0, name="galaxyvdb camera"):
    """The scene camera outside the disk looking at the galaxy's centre, as galaxyvdb render's perspective default
    frames it: inclination 60 degrees, at 3 disk radii (the disk fills about 2/3 of a 50 mm lens's width), clip
    planes around the galaxy. Creates the camera (or reuses the one of that name). Returns it."""
    import mathutils

    lo, hi = obj["galaxyvdb_bounds_kpc"]
    k = obj["galaxyvdb_units_per_kpc"]
    centre = mathutils.Vector([0.5 * (a + b) * k for a, b in zip(lo, hi)]) + obj.location
    radius = 0.5 * max(hi[0] - lo[0], hi[1] - lo[1]) * k
    d = 3.0 * radius
    a = math.radians(inclination_deg)
    cam = scene.objects.get(name)
    if cam is None or cam.type != "CAMERA":
        cam = bpy.data.objects.new(name, bpy.data.cameras.new(name))
        scene.collection.objects.link(cam)
    cam.location = centre + mathutils.Vector((0.0, -d * math.sin(a), d * math.cos(a)))
    cam.rotation_euler = (centre - cam.location).to_track_quat("-Z", "Y").to_euler()
    cam.data.type = "PERSP"
    cam.data.lens = 50.0
    cam.data.clip_start = max(1e-4, 0.01 * radius)
    cam.data.clip_end = d + 4.0 * radius
    scene.camera = cam
    return cam


def is_galaxyvdb_object(obj):
    """Whether obj is a volume import_volume made (it carries the galaxyvdb_* properties)."""
    return obj is not None and obj.type == "VOLUME" and "galaxyvdb_file" in obj and "galaxyvdb_voxel_size_kpc" in obj


def set_material(obj, material, star_emission=1.0):
    """Replaces the material of a volume import_volume made by a new 'match' or 'physical' one, built from the
    file's metadata exactly as the import builds it (the old material is removed when nothing else uses it).
    Raises GalaxyVdbError for an object that is not a galaxyvdb volume, an unknown material, or 'match' on a
    file without the baked emission grid."""
    if not is_galaxyvdb_object(obj):
        raise metadata.GalaxyVdbError(f"{getattr(obj, 'name', 'nothing')} is not a galaxyvdb volume (import one first)")
    if material not in shading.MATERIALS:
        raise metadata.GalaxyVdbError(f"unknown material '{material}' (expected match or physical)")
    meta = metadata.read(obj["galaxyvdb_file"])
    vol = obj.data
    vol.grids.load()
    grids = {g.name: g for g in vol.grids}
    if material == "match":
        mat = match_material(meta, grids)
    else:
        mat = physical_material(meta, grids, obj["galaxyvdb_voxel_size_kpc"], star_emission)
    old = list(vol.materials)
    vol.materials.clear()
    vol.materials.append(mat)
    for m in old:
        if m is not None and m.users == 0:
            bpy.data.materials.remove(m)
    return mat


def material_kind(obj):
    """'match', 'physical' or None: the galaxyvdb material on obj."""
    mats = [m for m in getattr(obj.data, "materials", []) if m is not None]
    return mats[0].get("galaxyvdb_material") if mats else None


def grid_geometry(path):
    """Voxel size (kpc) and world bounds of the active voxels' faces of all grids (as the C++ Bounds),
    from the grids' file metadata (pyopenvdb reads it without loading the trees)."""
    vdb = metadata._pyopenvdb()
    try:
        grids = vdb.readAllGridMetadata(path)
    except Exception as e:
        raise metadata.GalaxyVdbError(f"{path}: cannot read the grids' metadata ({e})") from None
    lo, hi, vs = [math.inf] * 3, [-math.inf] * 3, None
    for g in grids:
        if g.name not in ("density", "illumination", "emission", "star_color_map", "star_color_plane") or "file_bbox_min" not in g:
            continue
        if int(g["file_voxel_count"]) == 0:
            continue
        vs = g.transform.voxelSize()[0]
        imin, imax = g["file_bbox_min"], g["file_bbox_max"]
        a = g.transform.indexToWorld(tuple(c - 0.5 for c in imin))
        b = g.transform.indexToWorld(tuple(c + 0.5 for c in imax))
        for i in range(3):
            lo[i], hi[i] = min(lo[i], a[i], b[i]), max(hi[i], a[i], b[i])
    if vs is None:
        raise metadata.GalaxyVdbError(f"{path}: the volume has no active voxels")
    return vs, (tuple(lo), tuple(hi))


def set_camera(scene, rec, scale=1.0, name="galaxyvdb camera"):
    """Creates (or updates) the scene camera from a galaxyvdb camera record."""
    import mathutils

    cam = scene.camera
    if cam is None or cam.name != name:
        cam = bpy.data.objects.new(name, bpy.data.cameras.new(name))
        scene.collection.objects.link(cam)
        scene.camera = cam
    s = cameras.blender_camera(rec, scale)
    cam.matrix_world = mathutils.Matrix(cameras.matrix_world(rec, scale))
    d = cam.data
    d.type = s["type"]
    d.clip_start, d.clip_end = s["clip_start"], s["clip_end"]
    if s["type"] == "ORTHO":
        d.sensor_fit = s["sensor_fit"]
        d.ortho_scale = s["ortho_scale"]
    elif s["type"] == "PERSP":
        d.sensor_fit = s["sensor_fit"]
        d.angle_y = s["angle_y"]
    else:
        d.cycles.panorama_type = s["panorama_type"]
        d.cycles.fisheye_fov = s["fisheye_fov"]
    scene.render.resolution_x, scene.render.resolution_y = s["resolution"]
    scene.render.resolution_percentage = 100
    scene.render.pixel_aspect_x, scene.render.pixel_aspect_y = s["pixel_aspect"]
    return cam


def setup_cycles(scene, samples=64, bounces=0, max_steps=1024, threads=0, seed=0):
    """Cycles CPU, black world, no denoising, a 1-pixel box filter, linear float EXR output, exposure 0.

    Cycles averages each pixel over its area (measured: a narrower filter width changes nothing),
    where galaxyvdb render samples the pixel centre; compare the two with galaxyvdb render at a
    multiple of the size, box-averaged down (tests/blender)."""
    scene.render.engine = "CYCLES"
    c = scene.cycles
    c.device = "CPU"
    c.samples = samples
    c.use_denoising = False
    c.use_adaptive_sampling = False
    c.max_bounces = bounces
    c.volume_bounces = bounces
    c.diffuse_bounces = c.glossy_bounces = c.transmission_bounces = c.transparent_max_bounces = 0
    c.volume_step_rate = 1.0
    c.volume_max_steps = max_steps
    c.filter_width = 1.0
    c.seed = seed
    c.pixel_filter_type = "BOX"
    scene.render.threads_mode = "FIXED" if threads > 0 else "AUTO"
    if threads > 0:
        scene.render.threads = threads
    world = scene.world or bpy.data.worlds.new("galaxyvdb black")
    scene.world = world
    world.use_nodes = True
    bg = world.node_tree.nodes.get("Background")
    if bg:
        bg.inputs["Strength"].default_value = 0.0
    scene.view_settings.exposure = 0.0
    scene.view_settings.gamma = 1.0
    scene.render.film_transparent = False
    im = scene.render.image_settings
    im.file_format = "OPEN_EXR"
    im.color_mode = "RGB"
    im.color_depth = "32"
    im.exr_codec = "ZIP"
    scene.render.use_file_extension = False
