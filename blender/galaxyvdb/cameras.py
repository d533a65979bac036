"""galaxyvdb's camera conventions (MODEL.md §9) as Blender camera settings, in pure Python (no bpy).

A camera record is what `galaxyvdb blender render` writes per frame, computed by the C++ Camera class
itself (src/galaxy/render/camera.h), so Blender and `galaxyvdb render` share one definition:

    {"type": "ortho"|"perspective"|"fisheye", "width": W, "height": H,
     "position": [x, y, z], "right": [...], "up": [...], "back": [...],   # unit vectors, world (kpc)
     "ortho_width": w, "ortho_height": h,                                 # ortho: world extent
     "fov_deg": f}                                                        # perspective vertical / fisheye full

Blender's camera looks down its local -Z with +Y up and +X right, exactly galaxyvdb's (right, up, back)
frame, so the rotation matrix has those three vectors as columns. Cycles' equidistant fisheye maps the
square frame's inscribed circle to fov/2 at the rim, as galaxyvdb's does.

`pose_frame` rebuilds the same frame from a camera-path pose (position, look_at, up; the domemaster's
pitch), for the add-on's interactive path import; the headless renderer uses the C++ records.
"""
import math

TYPES = ("ortho", "perspective", "fisheye")


def _sub(a, b):
    return [a[i] - b[i] for i in range(3)]


def _cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _norm(a):
    n = math.sqrt(sum(c * c for c in a))
    return n, [c / n for c in a] if n > 0 else list(a)


def matrix_world(rec, scale=1.0):
    """4x4 row-major matrix (rows) placing a Blender camera at the record's pose; positions times
    `scale` (Blender units per kpc)."""
    r, u, b, p = rec["right"], rec["up"], rec["back"], rec["position"]
    return [[r[0], u[0], b[0], p[0] * scale], [r[1], u[1], b[1], p[1] * scale], [r[2], u[2], b[2], p[2] * scale], [0, 0, 0, 1]]


def blender_camera(rec, scale=1.0):
    """Blender camera data settings for a record: a dict of Camera / Camera.cycles attributes and the
    render's resolution and pixel aspect."""
    t = rec["type"]
    if t not in TYPES:
        raise ValueError(f"unknown camera type '{t}' (expected {', '.join(TYPES)})")
    w, h = int(rec["width"]), int(rec["height"])
    out = {"resolution": (w, h), "pixel_aspect": (1.0, 1.0), "clip_start": 1e-4 * scale, "clip_end": 1e6 * scale}
    if t == "ortho":
        ow, oh = rec["ortho_width"], rec["ortho_height"]
        # Pixel aspect: the face-on ortho view maps the bounds' x-y extent onto the whole frame, so
        # its pixels are square only when the frame's aspect is the extent's.
        px, py = ow / w, oh / h
        aspect = (1.0, py / px) if py >= px else (px / py, 1.0)
        out.update(type="ORTHO", sensor_fit="HORIZONTAL", ortho_scale=ow * scale, pixel_aspect=aspect)
    elif t == "perspective":
        out.update(type="PERSP", sensor_fit="VERTICAL", angle_y=math.radians(rec["fov_deg"]))
    else:
        if w != h:
            raise ValueError(f"a fisheye frame must be square in Cycles, got {w}x{h}")
        out.update(type="PANO", panorama_type="FISHEYE_EQUIDISTANT", fisheye_fov=math.radians(rec["fov_deg"]))
    return out


def pose_frame(position, look_at, up=(0.0, 0.0, 1.0), roll_deg=0.0, dome_tilt_deg=None):
    """(right, up, back) of galaxyvdb's explicit-pose camera (Camera::Camera), optionally pitched for a
    domemaster of tilt `dome_tilt_deg` (MODEL.md §9: axis = cos t * zenith + sin t * front)."""
    n, b = _norm(_sub(position, look_at))
    if not n > 0:
        raise ValueError("camera position and look-at point coincide")
    rn, r = _norm(_cross(list(up), b))
    if not rn > 1e-9:
        rn, r = _norm(_cross([0, 0, 1] if abs(b[2]) < 0.9 else [0, 1, 0], b))
    u = _cross(b, r)
    cr, sr = math.cos(math.radians(roll_deg)), math.sin(math.radians(roll_deg))
    right = [cr * r[i] + sr * u[i] for i in range(3)]
    upv = [-sr * r[i] + cr * u[i] for i in range(3)]
    back = b
    if dome_tilt_deg is not None:
        ct, st = math.cos(math.radians(dome_tilt_deg)), math.sin(math.radians(dome_tilt_deg))
        front, zen = [-c for c in back], upv
        axis = [ct * zen[i] + st * front[i] for i in range(3)]
        upv = [st * zen[i] - ct * front[i] for i in range(3)]
        back = [-c for c in axis]
    return right, upv, back
